// lash.hpp — total driveline lash and contact stiffnesses from one tip-in (Ch. 3.3, lashest /
// lashestimator / lashleadlag of Appendix F).
//
// Design note. Input: a window around one TI trigger of the speed upstream of the lash elements
// (TIS), the speed downstream of them projected to the TIS plane (differential ring or rear-wheel
// speed times gear ratio times final drive, Eq. 2–5; the caller projects), and the torque between
// them (prop-shaft torque; reflect it to the TIS plane by dividing by the gear ratio if the
// stiffness is wanted at the TIS plane — the estimator takes the torque as given). The window must
// start at least `range_pre_s` + `bias_s` before the trigger (the pipeline keeps that history).
//
// Steps, after lashest:
//  1. zero-phase low-pass of all three signals with one filter (lashest: cheby2(5, 20, 32 Hz);
//     it filters the speeds but takes the torque unfiltered and causal filter() for the speeds,
//     which shifts torque against displacement — we filter all three alike, forward-backward);
//  2. relative speed up − down (rad/s) minus its mean over the `bias_s` before the range (the
//     steady pre-event relative speed is a sensor or slip bias, and integrated it is windup);
//  3. reset integration (Eq. 19): trapezoidal, reset to zero at the start of the range, in deg,
//     positive when the upstream side advances (drive);
//  4. the range (lashestimator): from range_pre_s before the trigger to the first local maximum
//     of the displacement after it (the first shuffle overshoot), within range_max_s;
//  5. the coast-contact line from the start of the range forward and the drive-contact line from
//     its end backward, found with lashleadlag's grow/reset search: a segment of segment_s is
//     fitted (displacement vs torque, least squares); it qualifies when the slope is positive
//     (our sign), the stiffness 1/slope is within [k_min, k_max] and r² > r2_grow; a qualifying
//     segment grows by grow_s (at most max_grows times, or until r² > r2_done); one that never
//     qualified is shifted by shift_s inward (at most max_resets times); one that qualified and
//     then failed keeps its last qualifying extent;
//  6. the free-play region is what lies between them; its mean torque is the torque offset
//     (lashestimator's tqadj: a bridge offset or a 4WD split) and is removed before the final
//     fits; lash = drive intercept − coast intercept at zero torque (lashestimator: the absolute
//     difference; we require the order, as lashleadlag does), stiffnesses = 1/slope;
//  7. accepted when both lines have r² >= r2_accept (lashestimator: 0.2).
//
// configure() allocates the window-sized buffers; estimate() allocates nothing and is noexcept.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string_view>

namespace dl::estimate {

enum class LashStatus : std::uint8_t {
  ok,
  not_configured,
  size_mismatch,     // the three windows differ in length
  too_short,         // not enough history before the trigger, or no samples after it
  nonfinite_input,
  no_overshoot,      // no displacement rise after the trigger (no lash crossing seen)
  no_coast_contact,  // the coast-contact line search failed
  no_drive_contact,  // the drive-contact line search failed
  regions_overlap,   // the two lines overlap: no free-play between them
  poor_fit,          // a line's r² below r2_accept
  bad_order,         // drive intercept not above the coast intercept
};
[[nodiscard]] std::string_view to_string(LashStatus s) noexcept;

struct LashConfig {
  double sample_rate_hz = 500.0;
  double max_window_s = 4.0;
  double lowpass_hz = 32.0;        // Chebyshev II stop-band edge (lashest: 32 Hz)
  int lowpass_order = 5;
  double lowpass_atten_db = 20.0;
  double bias_s = 0.2;             // relative-speed bias averaged over this span before the range
  double range_pre_s = 0.25;       // lashestimator: lshlow = trigger - 0.25 s
  double range_max_s = 1.0;        // the first displacement maximum is looked for within this
  // lashleadlag's search (its sample counts at 1024 Hz: rstrng 20, rstmv 10, growrt 10)
  double segment_s = 20.0 / 1024.0;
  double shift_s = 10.0 / 1024.0;
  double grow_s = 10.0 / 1024.0;
  int max_grows = 5;
  int max_resets = 10;
  double k_min_nm_per_deg = 10.0;
  double k_max_nm_per_deg = 1000.0;
  double r2_grow = 0.6;
  double r2_done = 0.9;
  double r2_accept = 0.2;
};

struct LashRegion {
  std::size_t begin = 0;  // sample indices into the window, [begin, end)
  std::size_t end = 0;
  double slope_deg_per_nm = 0.0;
  double intercept_deg = 0.0;  // displacement at zero (offset-corrected) torque
  double r2 = 0.0;
  [[nodiscard]] std::size_t size() const noexcept { return end > begin ? end - begin : 0; }
};

struct LashEstimate {
  LashStatus status = LashStatus::not_configured;
  double lash_deg = 0.0;             // at the plane of the speeds (TIS)
  double k_drive_nm_per_deg = 0.0;   // torque as given per displacement degree
  double k_coast_nm_per_deg = 0.0;
  double torque_offset_nm = 0.0;     // mean torque in the free-play region (removed)
  LashRegion coast{};
  LashRegion drive{};
  std::size_t range_begin = 0;       // window indices of the analysed range
  std::size_t range_end = 0;
  [[nodiscard]] bool ok() const noexcept { return status == LashStatus::ok; }
};

struct LashWindow {
  std::span<const double> upstream_rpm;    // TIS speed
  std::span<const double> downstream_rpm;  // projected to the TIS plane
  std::span<const double> torque_nm;
  std::size_t trigger = 0;                 // index of the TI trigger in the window
};

class LashEstimator {
 public:
  LashEstimator();
  ~LashEstimator();
  LashEstimator(LashEstimator&&) noexcept;
  LashEstimator& operator=(LashEstimator&&) noexcept;
  LashEstimator(const LashEstimator&) = delete;
  LashEstimator& operator=(const LashEstimator&) = delete;

  bool configure(const LashConfig& config, std::string_view* error = nullptr);
  [[nodiscard]] const LashConfig& config() const noexcept { return config_; }
  [[nodiscard]] bool configured() const noexcept { return configured_; }

  [[nodiscard]] LashEstimate estimate(const LashWindow& window) noexcept;

  // The last estimate's traces over the whole window (valid until the next call): reset-
  // integrated displacement (deg, zero at the range start) and the filtered torque (Nm, offset
  // not removed). Empty before the first estimate or after an input error.
  [[nodiscard]] std::span<const double> displacement_deg() const noexcept;
  [[nodiscard]] std::span<const double> filtered_torque_nm() const noexcept;

  // Samples of history the window must hold before the trigger.
  [[nodiscard]] std::size_t pre_trigger_samples() const noexcept;

 private:
  struct Workspace;
  LashConfig config_{};
  bool configured_ = false;
  std::unique_ptr<Workspace> ws_;
};

}  // namespace dl::estimate
