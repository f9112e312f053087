// shuffle.hpp — damped frequency and damping of the shuffle oscillation after one TI or TO event.
//
// Design note. The input is the window the pipeline buffered after an event's trigger: samples of
// one signal (TIS speed by default; TOS, differential speed or prop-shaft torque work the same) at
// a fixed rate. The estimator finds where the free decay begins, fits it, and returns frequency,
// damping ratio, amplitude, quality figures and a status that says why an estimate was rejected.
// Two methods, selectable:
//
//  - ShuffleMethod::peaks — the dissertation's frqest/decfit (Appendix F), step for step:
//    zero-phase Chebyshev II band-pass (order 5, 20 dB; high-pass edge 1 Hz, low-pass 12 Hz), the
//    largest value within 1 s of the trigger, the span starting 25 samples (at 1024 Hz; scaled to
//    the rate) before it and lasting 1 s, the first 5 positive and 5 negative peaks (findpeaks
//    with MinPeakHeight 0, MinPeakDistance 100 samples at 1024 Hz), frequency = mean of fs / peak
//    spacing per envelope, sigma = -slope of a least-squares line through log(peak) vs time,
//    zeta = sigma / (2 pi f), r² of that line; an envelope counts when r² > 0.5 and the event's
//    figures are the means over the envelopes that count.
//
//  - ShuffleMethod::pencil — a parametric fit on the unfiltered window: the window is reduced to
//    ~50 Hz by block averages (a boxcar FIR: exponentials are eigenfunctions of any LTI filter, so
//    an FIR leaves the poles where they were — unlike an IIR band-pass, whose own decaying
//    transients and end effects fold into the fit and bias damping), a matrix pencil of model
//    order M (signal subspace from the Hankel matrix's Gram eigen-decomposition) gives the poles,
//    linear least squares their amplitudes, the largest-amplitude pole whose damped frequency lies
//    in [band_low_hz, band_high_hz] is the shuffle, and Levenberg–Marquardt (variable projection
//    over sigma and omega) refines it at the full rate on the model
//        y(t) = c0 + c1 t + c2 t² + e^{-sigma t} (a cos(omega t) + b sin(omega t)).
//    The pencil is also run at order M + 2; the relative distance from the order-M shuffle pole
//    to the nearest order-(M+2) pole is the model-order consistency figure (a real mode survives a
//    change of order, a pole fitted to the forced response or to noise moves).
//    Without an onset hint the span start is scanned (onset_step_s) over search_s: see
//    shuffle_pencil.cpp for the rule (smallest residual among starts their successor reproduces).
//
// Real-time contract: configure() sizes every matrix for the largest window and may allocate;
// estimate() allocates nothing (tests/estimate checks with a counting operator new) and is
// noexcept. Non-finite samples give status nonfinite_input, never NaN in the result.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string_view>

namespace dl::estimate {

enum class ShuffleMethod : std::uint8_t { peaks, pencil };
[[nodiscard]] std::string_view to_string(ShuffleMethod m) noexcept;

enum class ShuffleStatus : std::uint8_t {
  ok,
  not_configured,   // configure() not called or it failed
  too_short,        // the window does not hold the onset search plus the fit span
  nonfinite_input,  // a NaN/inf sample inside the analysed span
  flat,             // no variation to fit (constant signal)
  too_few_peaks,    // peaks: fewer than 2 peaks on an envelope
  poor_fit,         // peaks: no envelope with r² > min_r2; pencil: quality below min_quality
  no_pole_in_band,  // pencil: no decaying oscillatory pole with its frequency in the band
  not_decaying,     // damping ratio <= 0 or >= 1
  out_of_band,      // the final frequency left [band_low_hz, band_high_hz]
  fit_diverged,     // pencil: the refinement produced a non-finite or singular solution
  too_damped,       // damping ratio above max_zeta: a transient, not a shuffle oscillation
  inconsistent,     // pencil: orders M and M + 2 disagree on the frequency by more than max_order_spread
};
[[nodiscard]] std::string_view to_string(ShuffleStatus s) noexcept;

struct ShuffleConfig {
  double sample_rate_hz = 500.0;  // (0, 20000]
  double max_window_s = 4.0;      // capacity of the windows estimate() accepts, (0, 30]
  ShuffleMethod method = ShuffleMethod::pencil;
  double band_low_hz = 2.0;  // accepted damped frequency band
  double band_high_hz = 8.0;
  double search_s = 1.0;       // the onset is looked for in the first search_s after the trigger
  double onset_step_s = 0.04;  // pencil: spacing of the span starts tried in the search
  // peaks (decfit): the analysed span (proj), peak count and acceptance
  double peaks_span_s = 1.0;
  int peaks_per_envelope = 5;
  double min_r2 = 0.5;
  double max_zeta = 0.5;           // both methods: a heavier damping is reported too_damped
  double bandpass_low_hz = 1.0;    // frqest: cheby2(5, 20, 1 Hz, 'high')
  double bandpass_high_hz = 12.0;  // frqest: cheby2(5, 20, 12 Hz, 'low')
  // pencil
  double fit_s = 1.5;              // analysed span of the free decay
  double pencil_rate_hz = 50.0;    // block-average rate of the pencil stage
  int model_order = 6;             // M, even, 2..16
  int refine_iterations = 12;      // Levenberg–Marquardt iterations at most
  double min_quality = 0.5;        // r² of the model against the detrended span
  double max_order_spread = 0.05;  // pencil: order_spread accepted
};

struct ShuffleEstimate {
  ShuffleStatus status = ShuffleStatus::not_configured;
  ShuffleMethod method = ShuffleMethod::pencil;
  double freq_hz = 0.0;         // damped frequency
  double zeta = 0.0;            // damping ratio
  double amplitude = 0.0;       // oscillation amplitude at the start of the span, signal units
  double r2 = 0.0;              // quality in [0, 1]: pencil, the model's r² on the detrended span;
                                // peaks, the smaller r² of the accepted envelope lines
  double residual_ratio = 0.0;  // pencil: rms residual / rms of the detrended span
  double order_spread = 0.0;    // pencil: |f(M+2) - f(M)| / f(M), nearest pole; peaks: |f_pos - f_neg| / f
  double start_s = 0.0;         // start of the analysed span, from the window's first sample
  double span_s = 0.0;          // its length
  int envelopes = 0;            // peaks: envelopes accepted (0..2)
  int iterations = 0;           // pencil: refinement iterations run
  [[nodiscard]] bool ok() const noexcept { return status == ShuffleStatus::ok; }
};

class ShuffleEstimator {
 public:
  ShuffleEstimator();
  ~ShuffleEstimator();
  ShuffleEstimator(ShuffleEstimator&&) noexcept;
  ShuffleEstimator& operator=(ShuffleEstimator&&) noexcept;
  ShuffleEstimator(const ShuffleEstimator&) = delete;
  ShuffleEstimator& operator=(const ShuffleEstimator&) = delete;

  // Validates and sizes the workspaces (allocates). False, and estimate() reports not_configured,
  // for an invalid setting; `error` (if given) then names it.
  bool configure(const ShuffleConfig& config, std::string_view* error = nullptr);
  [[nodiscard]] const ShuffleConfig& config() const noexcept { return config_; }
  [[nodiscard]] bool configured() const noexcept { return configured_; }

  // `window` starts at the event's trigger. A window longer than max_window_s is used up to that
  // length. `onset` (samples from the window start), when given, is where the search for the
  // free decay begins instead of the trigger (the caller knows the torque has settled by then, so
  // nothing before it is looked at); start_s stays measured from the window's first sample.
  [[nodiscard]] ShuffleEstimate estimate(std::span<const double> window) noexcept;
  [[nodiscard]] ShuffleEstimate estimate(std::span<const double> window, std::size_t onset) noexcept;
  // The same window with the other method (for comparisons); same real-time contract.
  [[nodiscard]] ShuffleEstimate estimate_with(ShuffleMethod method, std::span<const double> window) noexcept;

  // Samples the window must hold for the configured method (onset search + span).
  [[nodiscard]] std::size_t min_window_samples() const noexcept;

 private:
  struct Workspace;
  ShuffleEstimate run(ShuffleMethod method, std::span<const double> window, std::size_t onset,
                      bool have_onset) noexcept;
  ShuffleConfig config_{};
  bool configured_ = false;
  std::unique_ptr<Workspace> ws_;
};

}  // namespace dl::estimate
