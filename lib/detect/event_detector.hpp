// event_detector.hpp — online tip-in / tip-out / throttle-stab detection (Eq. 8) with gear
// tracking, window capture and the per-event metrics of Ch. 2.3.
//
// Design note. The detector sees one analysis-grid row at a time (DetectorRow: speeds already on
// the TIS plane, see projection.hpp) and works in three layers:
//
//  1. Trigger. With a pedal, Eq. 8: the pedal rising through `pedal_on_pct` is a TI candidate,
//     falling through `pedal_off_pct` (< on, the hysteresis) a TO; a TI followed by a TO within
//     `sb_max_s` is one SB stamped at the TI. The crossing time is interpolated between grid rows.
//     Without a pedal channel the torque trigger of the dissertation's `torqtrigz` takes over: a
//     boxcar mean of the CAN torque over `torque_mean_s` crossing `torque_on_nm` / `torque_off_nm`
//     (torqtrigz compares 50-sample means with a 15 Nm threshold); the time is the crossing of
//     the mean minus half the boxcar (the mean's delay).
//  2. Gear tracking. The gear comes from the gear channel (or, without one, from TIS/TOS against
//     the ratios). A trigger within `shift_guard_s` of a gear change, a gear change inside the
//     window, a window where TIS/TOS stops matching the gear for `ratio_mismatch_s`, or no gear
//     at all rejects the event (each counted).
//  3. Capture and metrics. Each accepted trigger owns one of `max_captures` fixed windows
//     (`pre_s` before to `post_s` after the trigger; the pre-trigger part comes from a history
//     ring). When a window is full and its type settled, the metrics are computed from it once:
//     zero-phase band-passed (shuffle band) peak-to-peak speeds and seat acceleration, 10-90 %
//     torque ramp rates, peak torque, slip factor (Eq. 10) and engine flare (Eq. 16) with the
//     locked / controlled-slip / open class, and the lash crossings of the prop-shaft torque
//     (flat near-zero regions, Fig. 12; a negative-to-positive crossing impacts at the
//     differential, positive-to-negative at the transmission, Fig. 14-15).
//
// configure() allocates every buffer; process() and finish() are noexcept, allocate nothing and
// only count what they reject. The completed event and its window stay readable until the next
// process() call.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "detect/detector_config.hpp"
#include "detect/detector_row.hpp"
#include "detect/event.hpp"
#include "detect/projection.hpp"
#include "dsp/sos.hpp"

namespace dl::detect {

class EventDetector {
 public:
  // Throws std::invalid_argument listing validate()'s problems; allocates every buffer.
  void configure(const DetectorConfig& config, const std::array<bool, window_signal_count>& present);

  // One grid row; true when an event completed with it (see event() / window()).
  bool process(const DetectorRow& row) noexcept;
  // End of input: a TI pending its stab classification for sb_max_s is settled (a shorter one
  // cannot be classified: dropped, counted); windows cut short are emitted, flagged truncated.
  // True when an event completed (call again until false).
  bool finish() noexcept;

  [[nodiscard]] const Event& event() const noexcept { return completed_; }
  [[nodiscard]] const EventWindow& window() const noexcept { return completed_window_; }
  [[nodiscard]] const DetectorCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] const DetectorConfig& config() const noexcept { return config_; }
  [[nodiscard]] int gear() const noexcept { return gear_; }
  [[nodiscard]] std::size_t window_samples() const noexcept { return pre_n_ + post_n_; }

 private:
  struct Capture {
    bool active = false;
    bool settled = false;  // type final (a TI waits sb_max_s for its TO)
    Event event{};
    std::size_t size = 0;
    std::size_t trigger = 0;
    std::size_t release = 0;
    std::size_t onset = 0;
    std::size_t contact = 0;  // first lash crossing completed after the trigger (SB: release); 0 none
    std::int64_t t0_ns = 0;
    std::size_t mismatch_run = 0;
    int tcc_min = -1;  // least-locked TCM state seen in the window
    std::array<std::vector<double>, window_signal_count> data{};
    std::array<std::uint32_t, window_signal_count> invalid{};
  };

  void track_gear(const DetectorRow& row) noexcept;
  void remember(const DetectorRow& row) noexcept;
  void trigger(const DetectorRow& row) noexcept;
  bool pedal_edge(const DetectorRow& row, int& edge, std::int64_t& t_ns) noexcept;
  bool torque_edge(const DetectorRow& row, int& edge, std::int64_t& t_ns) noexcept;
  void on_rise(std::int64_t t_ns) noexcept;
  void on_fall(std::int64_t t_ns) noexcept;
  void settle_pending(std::int64_t now_ns) noexcept;
  void start_capture(EventType type, std::int64_t t_ns, std::uint64_t id) noexcept;
  Capture* find_capture(std::uint64_t id) noexcept;
  void append(Capture& c, const DetectorRow& row) noexcept;
  bool emit_ready(bool partial = false) noexcept;
  void compute_metrics(Capture& c) noexcept;
  void shuffle_metrics(const Capture& c, Event& e) noexcept;
  void torque_metrics(const Capture& c, Event& e) noexcept;
  void slip_metrics(const Capture& c, Event& e) noexcept;
  void lash_metrics(Capture& c, Event& e) noexcept;
  void onset_metric(Capture& c) noexcept;
  [[nodiscard]] bool usable(const Capture& c, WindowSignal s) const noexcept;
  [[nodiscard]] std::size_t metric_end(const Capture& c) const noexcept;
  bool zero_phase(const dsp::SosCoefficients& sos, const Capture& c, WindowSignal s) noexcept;

  DetectorConfig config_{};
  std::array<bool, window_signal_count> present_{};
  std::size_t pre_n_ = 0;
  std::size_t post_n_ = 0;
  std::int64_t period_ns_ = 2'000'000;
  dsp::SosCoefficients band_{};
  dsp::SosCoefficients lowpass_{};
  std::vector<double> scratch_;
  std::vector<double> filtered_;

  // History ring of the last pre_n_ rows (for the pre-trigger part of a window).
  std::array<std::vector<double>, window_signal_count> history_{};
  std::array<std::vector<std::uint8_t>, window_signal_count> history_valid_{};
  std::size_t history_head_ = 0;   // next slot to write
  std::size_t history_size_ = 0;
  std::array<double, window_signal_count> last_valid_{};

  // Trigger state.
  bool above_ = false;
  bool have_previous_ = false;
  double previous_value_ = 0.0;
  std::int64_t previous_ns_ = 0;
  std::vector<double> boxcar_;
  std::size_t boxcar_head_ = 0;
  std::size_t boxcar_size_ = 0;
  double boxcar_sum_ = 0.0;
  bool pending_ = false;  // a TI waiting to be classified TI or SB
  std::int64_t pending_ns_ = 0;
  std::uint64_t pending_id_ = 0;
  std::uint64_t next_id_ = 1;

  // Gear state.
  int gear_ = 0;
  std::int64_t gear_changed_ns_ = 0;
  bool gear_ever_ = false;

  std::vector<Capture> captures_;
  Event completed_{};
  EventWindow completed_window_{};
  Capture* completed_capture_ = nullptr;
  DetectorCounters counters_{};
  std::int64_t now_ns_ = 0;
};

}  // namespace dl::detect
