// lash.hpp — total driveline lash and contact stiffnesses from one tip-in (Ch. 3.3, lashest /
// lashestimator / lashleadlag of Appendix F).
//
// Design note. Input: a window around one TI trigger of the speed upstream of the lash elements
// (TIS), the speed downstream of them projected to the TIS plane (differential ring or rear-wheel
// speed times gear ratio times final drive, Eq. 2–5; the caller projects), and the torque between
// them (prop-shaft torque; reflect it to the TIS plane by dividing by the gear ratio if the
// stiffness is wanted at the TIS plane — the estimator takes the torque as given). The window must
// start at least `range_pre_s` + `bias_s` before the torque reversal.
//
// Steps, after lashest / lashestimator:
//  1. zero-phase low-pass of all three signals with one filter (lashest: cheby2(5, 20, 32 Hz);
//     it filters the speeds but takes the torque unfiltered and causal filter() for the speeds,
//     which shifts torque against displacement — we filter all three alike, forward-backward);
//  2. the torque reversal: the first upward crossing of crossing_torque_nm after the trigger
//     (lashest's torqtrig with its threshold ttrig); the pipeline's trigger is the pedal's, which
//     can lead the torque by a few hundred ms;
//  3. relative speed up − down (deg/s) minus its mean over the `bias_s` before the range (the
//     steady pre-event relative speed is a sensor or slip bias, and integrated it is windup);
//  4. reset integration (Eq. 19): trapezoidal, reset to zero at the start of the range, in deg,
//     positive when the upstream side advances (drive);
//  5. the range (lashestimator): from range_pre_s before the reversal to the first maximum of the
//     displacement after it (the first shuffle overshoot), within range_max_s — or the first
//     maximum of the torque if that comes first (a slipping converter damps the overshoot away,
//     and past the torque peak the unloading branch would join the drive line);
//  6. the regions. lashestimator takes its knee points from outside (`indic`, picked by hand
//     against flexplate data) and lashleadlag's grow/reset search is commented out of lashest,
//     so the regions are chosen by torque level, relative to the steady torque before the event
//     T0 (< 0: coast contact) and the torque at the overshoot Tp (> 0: drive contact):
//       coast contact: before the reversal, torque rising from coast_from * T0 to coast_to * T0;
//       drive contact: after the reversal up to the overshoot, torque above drive_from * Tp;
//       free play: between the two, the middle half of the displacement travelled there;
//  7. the free-play mean torque is the torque offset (lashestimator's tqadj: a bridge offset or a
//     4WD split) and is removed; a least-squares line displacement = slope * torque + intercept is
//     fitted to each contact region (polyfit); lash = drive intercept − coast intercept
//     (lashestimator: the absolute difference; we require the order, as lashleadlag does),
//     stiffness = 1 / slope;
//  8. accepted when both lines have r² >= r2_accept (lashestimator: 0.2) and both stiffnesses
//     are within [k_min, k_max] (lashleadlag: positive slope and 10–1000 Nm/deg for its torque;
//     our default floor is 2 Nm/deg because the pipeline passes the torque at the TIS plane, where
//     a low gear's series stiffness is near 10 Nm/deg).
//  9. the uncertainty (issue 8: with tone-wheel noise r² stays near 1 while the value is far off,
//     because a random walk in the displacement is smooth and fits a line well). lash_sigma_deg
//     is the quadrature sum of
//     (a) the walk: the relative-speed noise sigma_v (rpm) is the rms of the raw relative speed
//         less its low-passed copy over the bias span and the range, scaled to the full band by
//         the filter's exact white-noise residual gain (computed in configure()). Modelled as
//         white at the grid rate, its integral is a random walk with a step of 6 sigma_v dt deg
//         (6 deg/s per rpm): between two points N samples apart, 6 sigma_v dt sqrt(N). The lash
//         is a linear functional of the displacement (the drive intercept's least-squares weights
//         less the coast's), so the walk's variance is computed exactly for the actual regions
//         (lash.cpp). The bias, a mean over B samples, adds 6 sigma_v dt N / sqrt(B) (its error
//         tilts the displacement over the traverse N). The low-pass does not change this: its DC
//         gain is 1 and the traverse is long against its impulse response. On the synthetic loop
//         the sigma comes out 8-10 % above the observed scatter (term (b) counts the
//         within-region walk a second time);
//     (b) the lines: the least-squares standard error of each intercept at zero torque, with
//         the residual degrees of freedom cut to the filter's independent samples (about
//         2 lowpass_hz per second: the residuals of filtered signals are correlated).
//     The white model is the conservative one for a tone wheel: a per-tooth pitch error repeats
//     every revolution, so its integral is bounded by the pattern's cumulative error instead of
//     growing like sqrt(N) — for a traverse of a revolution or more the walk overstates it. It
//     understates noise that is correlated at the grid rate (a speed held over a longer message
//     cycle); the per-gear statistics' Birge ratio then widens the interval (stats.hpp). Seen on
//     the twin's road recordings: per-event sigmas 0.15-0.46 deg against an event-to-event
//     scatter about twice that in 3rd and 5th (Birge 1.8-2.1) — what moves the displacement
//     there is not white speed noise. A tooth count per cycle is bounded, not a walk (the
//     counted angle is within one tooth of the true one), but one ring-gear tooth of a 40-tooth
//     wheel is 9 deg times the overall ratio at the TIS plane: the white estimate sees it as
//     tens of rpm of noise and the sigma as tens of degrees, which is the right verdict.
//     (c) the count: a downstream speed that is a tooth count per message cycle (a plain ABS or
//         ring-gear counter) integrates to the true angle within one count, so each intercept
//         errs by up to a count, uniformly: sigma = count / sqrt(6) for the difference. The
//         caller gives the count's angle at the TIS plane (LashWindow::downstream_count_deg; the
//         pipeline measures the speed's step between samples). A 40-tooth ring gear counted over
//         10 ms is 9 deg at the ring, 56 deg at the TIS plane in a 1.77 gear with a 3.55 axle:
//         five times that gear's lash, which such a sensor cannot resolve in one event. The
//         walk term (a) then sees the count's noise as speed noise too, so the sigma is
//         conservative (a 3 deg count on the synthetic loop: sigma 2.8 deg, rms error 1.05 deg).
//  10. rejected as too_uncertain when lash_sigma_deg > max_rel_sigma * max(|lash_deg|,
//     sigma_scale_floor_deg): a value whose own noise is comparable to it carries no information
//     the per-gear figure could use. A lash at or below zero within zero_sigmas of it is kept (a
//     driveline without free play measures about 0, half the time below): rejecting the negative
//     half would bias the per-gear mean upward.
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
  size_mismatch,  // the three windows differ in length
  too_short,      // not enough history before the reversal, or too few samples after it
  nonfinite_input,
  no_reversal,             // the torque does not cross crossing_torque_nm upward after the trigger
  no_overshoot,            // no displacement maximum after the reversal within range_max_s
  no_coast_contact,        // no coast torque before the event, or too few samples in the coast band
  no_drive_contact,        // no drive torque at the overshoot, or too few samples in the drive band
  poor_fit,                // a line's r² below r2_accept
  stiffness_out_of_range,  // a contact stiffness outside [k_min, k_max] (or a negative slope)
  bad_order,               // drive intercept below the coast one by more than zero_sigmas sigmas
  too_uncertain,           // lash_sigma_deg above max_rel_sigma * lash_deg
};
[[nodiscard]] std::string_view to_string(LashStatus s) noexcept;

struct LashConfig {
  double sample_rate_hz = 500.0;
  double max_window_s = 4.0;
  double lowpass_hz = 32.0;  // Chebyshev II stop-band edge (lashest: 32 Hz)
  int lowpass_order = 5;
  double lowpass_atten_db = 20.0;
  double crossing_torque_nm = 0.0;  // torqtrig's ttrig: the upward crossing that marks the reversal
  double bias_s = 0.2;              // relative-speed bias averaged over this span before the range
  double range_pre_s = 0.25;        // lashestimator: lshlow = trigger - 0.25 s
  double range_max_s = 1.0;         // the first displacement maximum is looked for within this
  double coast_from = 0.9;          // coast region: torque from coast_from * T0 ...
  double coast_to = 0.2;            // ... to coast_to * T0 (fractions of the pre-event torque)
  double drive_from = 0.5;          // drive region: torque above drive_from * Tp
  int min_region_samples = 5;
  double k_min_nm_per_deg = 2.0;
  double k_max_nm_per_deg = 1000.0;
  double r2_accept = 0.2;
  double max_rel_sigma = 0.5;  // reject when lash_sigma_deg > this * max(|lash_deg|, sigma_scale_floor_deg), (0, 10]
  // A lash near zero is a measurement too (a driveline without free play, or a twin with its lash
  // switched off): its sigma is judged against this floor instead of the value itself, [0, 30].
  double sigma_scale_floor_deg = 1.0;
  // A drive intercept below the coast one by at most this many sigmas is a lash consistent with
  // zero, kept with its (negative) value so the per-gear mean stays unbiased; further below, it is
  // bad_order, [0, 10].
  double zero_sigmas = 2.0;
};

struct LashRegion {
  std::size_t begin = 0;  // sample indices into the window, [begin, end)
  std::size_t end = 0;
  double slope_deg_per_nm = 0.0;
  double intercept_deg = 0.0;  // displacement at zero (offset-corrected) torque
  double r2 = 0.0;
  double intercept_se_deg = 0.0;  // least-squares standard error, residual dof cut to the filter's
  [[nodiscard]] std::size_t size() const noexcept { return end > begin ? end - begin : 0; }
};

struct LashEstimate {
  LashStatus status = LashStatus::not_configured;
  double lash_deg = 0.0;            // at the plane of the speeds (TIS)
  double k_drive_nm_per_deg = 0.0;  // torque as given per displacement degree
  double k_coast_nm_per_deg = 0.0;
  double torque_offset_nm = 0.0;  // mean torque in the free-play region (removed)
  LashRegion coast{};
  LashRegion drive{};
  std::size_t reversal = 0;     // window index of the torque reversal
  std::size_t range_begin = 0;  // window indices of the analysed range
  std::size_t range_end = 0;
  double pre_torque_nm = 0.0;   // T0, the steady torque before the event
  double peak_torque_nm = 0.0;  // Tp, at the overshoot
  // Standard uncertainty of lash_deg (design note step 9) and its parts, also when not ok (0 when
  // the regions were not found).
  double lash_sigma_deg = 0.0;
  double walk_sigma_deg = 0.0;   // (a) the integrated speed noise over the traverse and the bias
  double fit_sigma_deg = 0.0;    // (b) both intercepts' standard errors in quadrature
  double count_sigma_deg = 0.0;  // (c) a counted downstream speed's count, downstream_count_deg / sqrt(6)
  double speed_noise_rpm = 0.0;  // sigma_v, the relative speed's white-noise estimate
  // N = sum c_k k: samples between the two intercepts' effective positions (signed: the drive
  // intercept extrapolates back in time to zero torque, often to before the coast line's).
  double traverse_samples = 0.0;
  [[nodiscard]] bool ok() const noexcept { return status == LashStatus::ok; }
};

struct LashWindow {
  std::span<const double> upstream_rpm;    // TIS speed
  std::span<const double> downstream_rpm;  // projected to the TIS plane
  std::span<const double> torque_nm;
  std::size_t trigger = 0;  // index of the TI trigger in the window
  // One count of the downstream speed as an angle at the TIS plane (deg): its step between samples
  // times the sample period, projected; 0 for a speed that is not a count (design note 9 (c)).
  double downstream_count_deg = 0.0;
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

  // Samples of history the window must hold before the torque reversal (the pipeline keeps at
  // least this much before its trigger, which comes earlier).
  [[nodiscard]] std::size_t pre_trigger_samples() const noexcept;

 private:
  struct Workspace;
  void integrate(std::size_t begin) noexcept;
  [[nodiscard]] static std::size_t overshoot(std::span<const double> x, std::size_t reversal,
                                             std::size_t last) noexcept;
  void fit_regions(LashEstimate& e) const noexcept;
  void uncertainty(const LashWindow& w, LashEstimate& e) const noexcept;
  LashConfig config_{};
  bool configured_ = false;
  std::unique_ptr<Workspace> ws_;
};

}  // namespace dl::estimate
