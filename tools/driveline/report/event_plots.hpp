// event_plots.hpp — what the run report draws for one event: the shuffle decay with its fitted
// damped sinusoid (Fig. 12), and the lash loop, displacement against torque, with the two
// contact lines (Fig. 72, 77).
//
// Design note. The estimators report numbers, not curves, and their numerics are not ours to
// touch, so the curves are rebuilt here from what they do report. Shuffle: the estimator's input
// is band-passed around the estimated frequency (zero-phase Butterworth, 0.6 f to 1.6 f: the slow
// swings the pencil fit carries as trend and nuisance modes would otherwise dominate the plot),
// and over the estimator's own span (start_s, span_s) an offset plus one damped sinusoid is
// fitted by linear least squares with the estimate's sigma and omega held fixed. What a reader
// judges is then whether the estimated decay is the one in the signal. Lash: the traces
// come from a LashEstimator re-run on the pipeline's own input (pipeline::lash_window), whose
// result the report checks against the pipeline's before it draws anything.
//
// Both thin their traces to at most max_points samples (a stride): a 6 Hz decay needs no 500 Hz
// in a plot, and an hour's report must stay small.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "estimate/lash.hpp"
#include "estimate/shuffle.hpp"

namespace dl::report {

struct ShuffleTrace {
  bool valid = false;
  double t0_s = 0.0;               // first sample, seconds from the trigger
  double dt_s = 0.0;               // spacing of the thinned samples
  std::vector<double> bandpassed;  // the input band-passed, over the span
  std::vector<double> fit;         // c + e^(-sigma t) (a cos(omega t) + b sin(omega t)), t from the span start
  double band_low_hz = 0.0;        // the display band-pass
  double band_high_hz = 0.0;
  double amplitude = 0.0;  // hypot(a, b): the sinusoid at the span start, signal units
  double sigma_1_s = 0.0;  // decay rate used (from freq_hz and zeta)
};

// `x` starts at the trigger and is sampled at rate_hz (the estimator's input). Not valid when the
// estimate is not ok, its span does not lie inside x or x is too short to filter.
[[nodiscard]] ShuffleTrace shuffle_trace(std::span<const double> x, double rate_hz, const estimate::ShuffleEstimate& e,
                                         std::size_t max_points);

struct LashLine {
  double slope_deg_per_nm = 0.0;
  double intercept_deg = 0.0;
  double torque_lo_nm = 0.0;  // torque span of the contact region (offset removed)
  double torque_hi_nm = 0.0;
};

struct LashTrace {
  bool valid = false;
  std::vector<double> torque_nm;         // filtered, offset removed, over the analysed range
  std::vector<double> displacement_deg;  // reset-integrated
  LashLine coast{};
  LashLine drive{};
};

// From a LashEstimator's last estimate `e` and its traces (displacement_deg(),
// filtered_torque_nm()). Not valid when the regions were not found (or the traces are empty).
[[nodiscard]] LashTrace lash_trace(const estimate::LashEstimate& e, std::span<const double> displacement_deg,
                                   std::span<const double> filtered_torque_nm, std::size_t max_points);

}  // namespace dl::report
