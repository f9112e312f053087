// capture.hpp — the capture ring: a history of the last `pre_s` of rows and the fixed windows
// that accepted triggers fill.
//
// Design note. Each accepted trigger owns one of `max_captures` windows, `pre_s` before to
// `post_s` after the trigger: open() copies the pre-trigger part from the history ring (oldest
// first), append() adds one row per grid step until the window is full. An invalid sample
// repeats the signal's last valid value and is counted per signal, so the estimators get an
// unbroken series and know how much of it was held. configure() allocates every buffer;
// everything else is noexcept and allocates nothing. Which trigger may open a window and when a
// window is abandoned are the detector's rules, not the ring's.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "detect/detector_config.hpp"
#include "detect/detector_row.hpp"
#include "detect/event.hpp"

namespace dl::detect {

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
  std::size_t mismatch_run = 0;  // consecutive rows off the gear ratio
  int tcc_min = -1;              // least-locked TCM state seen in the window
  std::array<std::vector<double>, window_signal_count> data{};
  std::array<std::uint32_t, window_signal_count> invalid{};
};

class CaptureRing {
 public:
  void configure(const DetectorConfig& config, const std::array<bool, window_signal_count>& present);

  // The row's valid values become the last valid ones (what an invalid sample repeats).
  void hold(const DetectorRow& row) noexcept;
  // The row into the history ring (after the windows took it).
  void remember(const DetectorRow& row) noexcept;
  // A free window holding the history up to now_ns, its trigger at the current row; nullptr when
  // every window is in use. The caller fills in the event.
  [[nodiscard]] Capture* open(std::int64_t now_ns) noexcept;
  // The row onto the end of a window that is not full yet.
  void append(Capture& c, const DetectorRow& row) noexcept;
  // The active window of trigger `id`, or nullptr.
  [[nodiscard]] Capture* find(std::uint64_t id) noexcept;
  // A read-only view of a window's data (valid while the window stays untouched).
  void view(const Capture& c, EventWindow& w) const noexcept;

  [[nodiscard]] std::span<Capture> windows() noexcept { return captures_; }
  // A new time segment: no history and no open window carry across it.
  void restart() noexcept {
    history_head_ = 0;
    history_size_ = 0;
    last_valid_ = {};
    for (Capture& c : captures_) c.active = false;
  }
  [[nodiscard]] std::size_t window_samples() const noexcept { return pre_n_ + post_n_; }

 private:
  std::size_t pre_n_ = 0;
  std::size_t post_n_ = 0;
  std::int64_t period_ns_ = 0;
  double sample_rate_hz_ = 0.0;
  std::array<bool, window_signal_count> present_{};
  // History ring of the last pre_n_ rows (for the pre-trigger part of a window).
  std::array<std::vector<double>, window_signal_count> history_{};
  std::array<std::vector<std::uint8_t>, window_signal_count> history_valid_{};
  std::size_t history_head_ = 0;  // next slot to write
  std::size_t history_size_ = 0;
  std::array<double, window_signal_count> last_valid_{};
  std::vector<Capture> captures_;
};

}  // namespace dl::detect
