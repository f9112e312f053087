// gear_tracker.hpp — the engaged gear, row by row, and the gear rules that reject an event.
//
// Design note. The gear comes from the gear channel or, without one (or when the channel says
// neutral while TIS/TOS match a gear under `GearSource::automatic`), from TIS/TOS against the
// ratios. A row with no valid source holds the last gear: a data gap is not a shift (a shift
// across the gap shows as a different gear after it, or as a ratio mismatch). An event is
// rejected (each counted) when it triggers without a gear or within `shift_guard_s` of a gear
// change, and its window is abandoned when the gear changes inside it or TIS/TOS stops matching
// its gear for longer than `ratio_mismatch_s`.
//
// The tracker also owns the projection onto the TIS plane (projection.hpp): a row's speeds are
// scaled with the gear the row reports when it is a driving gear, else with the gear tracked up
// to the previous row (neutral, a shift reported as 0 or a gap have no ratio of their own). The
// projection runs before the row is tracked, so the gear a row is projected with never depends
// on that row's own TIS/TOS.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>

#include "detect/detector_config.hpp"
#include "detect/detector_row.hpp"

namespace dl::detect {

class GearTracker {
 public:
  void configure(const DetectorConfig& config) noexcept;
  // The row's TOS, differential and wheel speeds scaled onto the TIS plane (invalid where the
  // gear has no ratio). Call before track(row).
  void project(DetectorRow& row) const noexcept;
  // Takes the row's gear (row as measured); also checks its TIS/TOS against that gear's ratio
  // (see holds()).
  void track(const DetectorRow& row, DetectorCounters& counters) noexcept;
  // A trigger at t_ns may open a window: in gear and not just after a shift (counted if not).
  [[nodiscard]] bool accepts(std::int64_t t_ns, DetectorCounters& counters) const noexcept;
  // A window opened in `window_gear` may take the row last tracked: still that gear, and TIS/TOS
  // off its ratio for no longer than ratio_mismatch_s (`mismatch_run` is the window's count of
  // consecutive mismatching rows). Counted if not.
  [[nodiscard]] bool holds(int window_gear, std::size_t& mismatch_run, DetectorCounters& counters) const noexcept;
  [[nodiscard]] int gear() const noexcept { return gear_; }
  // A new time segment: the gear is unknown until a row tells it again.
  void restart() noexcept {
    gear_ = 0;
    gear_ever_ = false;
    changed_ns_ = no_time;
    ratio_checked_ = false;
    ratio_mismatch_ = false;
  }

 private:
  static constexpr std::int64_t no_time = std::numeric_limits<std::int64_t>::min() / 4;

  [[nodiscard]] int gear_of(const DetectorRow& row, DetectorCounters& counters) const noexcept;
  void check_ratio(const DetectorRow& row) noexcept;

  GearSource source_ = GearSource::automatic;
  DrivelineRatios ratios_{};
  double ratio_tolerance_ = 0.0;
  double min_tos_rpm_ = 0.0;
  double ratio_mismatch_s_ = 0.0;
  double sample_rate_hz_ = 0.0;
  std::int64_t shift_guard_ns_ = 0;

  int gear_ = 0;
  bool gear_ever_ = false;
  std::int64_t changed_ns_ = no_time;
  bool ratio_checked_ = false;   // the last row could be checked against the gear's ratio ...
  bool ratio_mismatch_ = false;  // ... and did not match it
};

}  // namespace dl::detect
