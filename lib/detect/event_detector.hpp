// event_detector.hpp — online tip-in / tip-out / throttle-stab detection (Eq. 8) with gear
// tracking, window capture and the per-event metrics of Ch. 2.3.
//
// Design note. The detector sees one analysis-grid row at a time (DetectorRow: speeds as
// measured, each on its own shaft) and composes small parts, each in its own file:
//
//  1. Trigger (trigger.hpp): pedal edges through `pedal_on_pct` / `pedal_off_pct`, or without a
//     pedal the torqtrigz boxcar of the CAN torque, both through one HysteresisEdge.
//  2. Stab rule (stab.hpp): a rise followed by a fall within `sb_max_s` is one SB stamped at the
//     rise; a rise is a TI once that time has passed; any other fall is a TO.
//  3. Gear tracking (gear_tracker.hpp): the gear from the gear channel or TIS/TOS, and with it
//     the row's speeds projected onto the TIS plane (projection.hpp); a trigger within
//     `shift_guard_s` of a gear change, a gear change inside the window, a window where TIS/TOS
//     stops matching the gear for `ratio_mismatch_s`, or no gear at all rejects the event (each
//     counted).
//  4. Capture (capture.hpp): each accepted trigger owns one of `max_captures` fixed windows
//     (`pre_s` before to `post_s` after the trigger; the pre-trigger part from a history ring).
//  5. Metrics (metrics.hpp): when a window is full and its type settled, the metrics are
//     computed from it once.
//
// The order of the steps per row is part of the behaviour: the row is projected with the gear
// known before it, then the gear is tracked, then the trigger may open a window (which takes
// this row as its first after the trigger), then every open window takes the row, and only then
// does the row enter the history and may a pending rise settle and a full window complete.
//
// configure() allocates every buffer; process() and finish() are noexcept, allocate nothing and
// only count what they reject. The completed event and its window stay readable until the next
// process() call.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "detect/capture.hpp"
#include "detect/detector_config.hpp"
#include "detect/detector_row.hpp"
#include "detect/event.hpp"
#include "detect/gear_tracker.hpp"
#include "detect/stab.hpp"
#include "detect/trigger.hpp"
#include "detect/window_filters.hpp"

namespace dl::detect {

class EventDetector {
 public:
  // Throws std::invalid_argument listing validate()'s problems; allocates every buffer.
  void configure(const DetectorConfig& config, const std::array<bool, window_signal_count>& present);

  // One grid row (speeds as measured); true when an event completed with it (see event() /
  // window()).
  bool process(const DetectorRow& row) noexcept;
  // End of input: a TI pending its stab classification for sb_max_s is settled (a shorter one
  // cannot be classified: dropped, counted); windows cut short are emitted, flagged truncated.
  // True when an event completed (call again until false).
  bool finish() noexcept;
  // A new time segment after finish() has returned false: the detector starts afresh (no history,
  // gear or pending trigger carried across the jump); counters are kept.
  void restart() noexcept;

  [[nodiscard]] const Event& event() const noexcept { return completed_; }
  [[nodiscard]] const EventWindow& window() const noexcept { return completed_window_; }
  [[nodiscard]] const DetectorCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] const DetectorConfig& config() const noexcept { return config_; }
  [[nodiscard]] int gear() const noexcept { return gear_.gear(); }
  [[nodiscard]] std::size_t window_samples() const noexcept { return captures_.window_samples(); }

 private:
  void release_completed() noexcept;
  void on_edge(const Edge& edge) noexcept;
  void on_rise(std::int64_t t_ns) noexcept;
  void on_fall(std::int64_t t_ns) noexcept;
  void settle(std::int64_t now_ns) noexcept;
  void start_capture(EventType type, std::int64_t t_ns, std::uint64_t id) noexcept;
  void append(const DetectorRow& row) noexcept;
  bool emit_ready(bool partial) noexcept;
  void compute_metrics(Capture& c) noexcept;

  DetectorConfig config_{};
  Trigger trigger_;
  StabRule stab_;
  GearTracker gear_;
  CaptureRing captures_;
  WindowFilters filters_;
  Event completed_{};
  EventWindow completed_window_{};
  Capture* completed_capture_ = nullptr;
  DetectorCounters counters_{};
  std::int64_t now_ns_ = 0;
};

}  // namespace dl::detect
