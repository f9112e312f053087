// shuffle.cpp — configuration, dispatch, the zero-phase band-pass and the dissertation's
// peak-picking method (decfit).
#include <algorithm>
#include <cmath>
#include <numbers>

#include "dsp/iir_design.hpp"
#include "estimate/shuffle_detail.hpp"

namespace dl::estimate {

std::string_view to_string(ShuffleMethod m) noexcept {
  switch (m) {
    case ShuffleMethod::peaks:
      return "peaks";
    case ShuffleMethod::pencil:
      return "pencil";
  }
  return "?";
}

std::string_view to_string(ShuffleStatus s) noexcept {
  switch (s) {
    case ShuffleStatus::ok:
      return "ok";
    case ShuffleStatus::not_configured:
      return "not_configured";
    case ShuffleStatus::too_short:
      return "too_short";
    case ShuffleStatus::nonfinite_input:
      return "nonfinite_input";
    case ShuffleStatus::flat:
      return "flat";
    case ShuffleStatus::too_few_peaks:
      return "too_few_peaks";
    case ShuffleStatus::poor_fit:
      return "poor_fit";
    case ShuffleStatus::no_pole_in_band:
      return "no_pole_in_band";
    case ShuffleStatus::not_decaying:
      return "not_decaying";
    case ShuffleStatus::out_of_band:
      return "out_of_band";
    case ShuffleStatus::fit_diverged:
      return "fit_diverged";
    case ShuffleStatus::too_damped:
      return "too_damped";
    case ShuffleStatus::inconsistent:
      return "inconsistent";
  }
  return "?";
}

struct ShuffleEstimator::Workspace : detail::ShuffleWorkspace {};

ShuffleEstimator::ShuffleEstimator() = default;
ShuffleEstimator::~ShuffleEstimator() = default;
ShuffleEstimator::ShuffleEstimator(ShuffleEstimator&&) noexcept = default;
ShuffleEstimator& ShuffleEstimator::operator=(ShuffleEstimator&&) noexcept = default;

namespace {

// The first invalid setting, or empty.
std::string_view check(const ShuffleConfig& c) {
  const double nyq = c.sample_rate_hz / 2.0;
  if (!(c.sample_rate_hz > 0.0 && c.sample_rate_hz <= 20000.0)) return "sample_rate_hz must be in (0, 20000]";
  if (!(c.max_window_s > 0.0 && c.max_window_s <= 30.0)) return "max_window_s must be in (0, 30]";
  if (!(c.band_low_hz > 0.0 && c.band_low_hz < c.band_high_hz && c.band_high_hz < nyq))
    return "band must satisfy 0 < band_low_hz < band_high_hz < fs/2";
  if (!(c.search_s > 0.0 && c.search_s < c.max_window_s)) return "search_s must be in (0, max_window_s)";
  if (!(c.onset_step_s > 0.0 && c.onset_step_s <= c.search_s)) return "onset_step_s must be in (0, search_s]";
  if (!(c.peaks_span_s > 0.0 && c.peaks_span_s <= c.max_window_s)) return "peaks_span_s must be in (0, max_window_s]";
  if (c.peaks_per_envelope < 2 || c.peaks_per_envelope > 50) return "peaks_per_envelope must be in [2, 50]";
  if (!(c.min_r2 >= 0.0 && c.min_r2 <= 1.0)) return "min_r2 must be in [0, 1]";
  if (!(c.max_zeta > 0.0 && c.max_zeta < 1.0)) return "max_zeta must be in (0, 1)";
  if (!(c.bandpass_low_hz > 0.0 && c.bandpass_low_hz < c.bandpass_high_hz && c.bandpass_high_hz < nyq))
    return "band-pass must satisfy 0 < bandpass_low_hz < bandpass_high_hz < fs/2";
  if (!(c.fit_s > 0.0 && c.fit_s <= c.max_window_s)) return "fit_s must be in (0, max_window_s]";
  if (!(c.pencil_rate_hz > 2.0 * c.band_high_hz && c.pencil_rate_hz <= c.sample_rate_hz))
    return "pencil_rate_hz must be in (2 band_high_hz, sample_rate_hz]";
  if (c.model_order < 2 || c.model_order > detail::max_order - 2 || c.model_order % 2 != 0)
    return "model_order must be even and in [2, 16]";
  if (c.refine_iterations < 0 || c.refine_iterations > 100) return "refine_iterations must be in [0, 100]";
  if (!(c.min_quality >= 0.0 && c.min_quality <= 1.0)) return "min_quality must be in [0, 1]";
  if (!(c.max_order_spread > 0.0)) return "max_order_spread must be > 0";
  return {};
}

}  // namespace

bool ShuffleEstimator::configure(const ShuffleConfig& config, std::string_view* error) {
  configured_ = false;
  std::string_view why = check(config);
  auto ws = std::make_unique<Workspace>();
  if (why.empty()) {
    dsp::FilterSpec hp{dsp::FilterFamily::chebyshev2,
                       dsp::FilterBand::highpass,
                       5,
                       config.sample_rate_hz,
                       config.bandpass_low_hz,
                       0.0,
                       20.0};
    dsp::FilterSpec lp = hp;
    lp.band = dsp::FilterBand::lowpass;
    lp.edge_hz = config.bandpass_high_hz;
    const dsp::DesignResult h = dsp::design_iir(hp), l = dsp::design_iir(lp);
    if (!h.ok() || !l.ok()) {
      why = "band-pass design failed";
    } else {
      ws->highpass = h.sos;
      ws->lowpass = l.sos;
    }
  }
  if (why.empty()) {
    const double fs = config.sample_rate_hz;
    ws->n_max = static_cast<std::size_t>(std::lround(config.max_window_s * fs));
    const std::size_t pad =
        std::max(dsp::sosfiltfilt_default_padlen(ws->highpass), dsp::sosfiltfilt_default_padlen(ws->lowpass));
    ws->band.assign(ws->n_max, 0.0);
    ws->stage.assign(ws->n_max, 0.0);
    ws->scratch.assign(dsp::sosfiltfilt_scratch_size(ws->n_max, pad), 0.0);
    ws->peaks.assign(ws->n_max, 0);
    ws->peak_flags.assign(ws->n_max, 0);
    const auto decim = std::max<long>(1, std::lround(fs / config.pencil_rate_hz));
    ws->decimated.assign(ws->n_max / static_cast<std::size_t>(decim) + 1, 0.0);
    ws->pencil.basis.assign(ws->decimated.size() * detail::max_order, 0.0);
    const auto fit_dec = static_cast<long>(std::floor(config.fit_s * fs / static_cast<double>(decim)));
    if (fit_dec / 2 < 3 * (config.model_order + 2)) why = "fit_s too short for the model order at pencil_rate_hz";
  }
  if (!why.empty()) {
    if (error != nullptr) *error = why;
    ws_.reset();
    return false;
  }
  config_ = config;
  ws_ = std::move(ws);
  configured_ = true;
  return true;
}

std::size_t ShuffleEstimator::min_window_samples() const noexcept {
  const double fs = config_.sample_rate_hz;
  const double span = config_.method == ShuffleMethod::peaks ? config_.peaks_span_s : config_.fit_s / 2.0;
  return static_cast<std::size_t>(std::lround((config_.search_s + span) * fs));
}

ShuffleEstimate ShuffleEstimator::estimate(std::span<const double> window) noexcept {
  return run(config_.method, window, 0, false);
}

ShuffleEstimate ShuffleEstimator::estimate(std::span<const double> window, std::size_t onset) noexcept {
  return run(config_.method, window, onset, true);
}

ShuffleEstimate ShuffleEstimator::estimate_with(ShuffleMethod method, std::span<const double> window) noexcept {
  return run(method, window, 0, false);
}

ShuffleEstimate ShuffleEstimator::run(ShuffleMethod method, std::span<const double> window, std::size_t onset,
                                      bool have_onset) noexcept {
  ShuffleEstimate e;
  e.method = method;
  if (!configured_) return e;
  if (window.size() > ws_->n_max) window = window.first(ws_->n_max);
  // An onset moves the origin of the search: the estimator never looks before it.
  const std::size_t shift = have_onset ? std::min(onset, window.size()) : 0;
  window = window.subspan(shift);
  if (std::any_of(window.begin(), window.end(), [](double v) { return !std::isfinite(v); })) {
    e.status = ShuffleStatus::nonfinite_input;
    return e;
  }
  e = method == ShuffleMethod::peaks ? detail::run_peaks(config_, *ws_, window)
                                     : detail::run_pencil(config_, *ws_, window);
  e.start_s += static_cast<double>(shift) / config_.sample_rate_hz;
  return e;
}

namespace detail {

bool bandpass(ShuffleWorkspace& ws, std::span<const double> window) noexcept {
  const std::size_t n = window.size();
  std::span<double> stage(ws.stage.data(), n), band(ws.band.data(), n);
  if (dsp::sosfiltfilt(ws.highpass, window, stage, ws.scratch) != dsp::FiltfiltStatus::ok) return false;
  return dsp::sosfiltfilt(ws.lowpass, stage, band, ws.scratch) == dsp::FiltfiltStatus::ok;
}

namespace {

// MATLAB findpeaks(sign * x, 'NPeaks', max_peaks, 'MinPeakDistance', min_dist, 'MinPeakHeight', 0):
// local maxima (the first sample of a flat top), strictly above 0, thinned tallest-first so no two
// lie within min_dist samples, then the first max_peaks by position. ('MaxPeakWidth', 512 at
// 1024 Hz, is not applied: a peak of the band-passed signal is about half a period wide at half
// prominence, so the limit binds only below ~1 Hz, outside the band-pass.) Returns the count.
std::size_t find_peaks(std::span<const double> x, double sign, std::size_t min_dist, std::size_t max_peaks,
                       std::span<std::size_t> out, std::span<std::uint8_t> flag) noexcept {
  std::size_t n = 0;
  for (std::size_t i = 1; i + 1 < x.size(); ++i) {
    const double v = sign * x[i];
    if (!(v > sign * x[i - 1]) || !(v > 0.0)) continue;
    std::size_t j = i;
    while (j + 1 < x.size() && sign * x[j + 1] == v) ++j;
    if (j + 1 < x.size() && sign * x[j + 1] < v) {
      flag[n] = 0;
      out[n++] = i;
    }
    i = j;
  }
  enum : std::uint8_t { open = 0, kept = 1, dropped = 2 };
  for (;;) {
    std::size_t best = n;
    for (std::size_t k = 0; k < n; ++k) {
      if (flag[k] == open && (best == n || sign * x[out[k]] > sign * x[out[best]])) best = k;
    }
    if (best == n) break;
    flag[best] = kept;
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t d = out[k] > out[best] ? out[k] - out[best] : out[best] - out[k];
      if (flag[k] == open && d <= min_dist) flag[k] = dropped;
    }
  }
  std::size_t w = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (flag[k] == kept) out[w++] = out[k];
  }
  return std::min(w, max_peaks);
}

struct LineFit {
  double slope = 0.0, intercept = 0.0, r2 = 0.0;
};

// Least-squares line y = slope * x + intercept and the squared correlation (polyfit, corrcoef).
LineFit fit_line(std::span<const double> x, std::span<const double> y) noexcept {
  const auto n = static_cast<double>(x.size());
  double mx = 0.0, my = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    mx += x[i];
    my += y[i];
  }
  mx /= n;
  my /= n;
  double sxx = 0.0, syy = 0.0, sxy = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    syy += (y[i] - my) * (y[i] - my);
    sxy += (x[i] - mx) * (y[i] - my);
  }
  LineFit f;
  if (sxx <= 0.0) return f;
  f.slope = sxy / sxx;
  f.intercept = my - f.slope * mx;
  f.r2 = syy > 0.0 ? sxy * sxy / (sxx * syy) : 1.0;
  return f;
}

struct Envelope {
  bool valid = false;
  double freq_hz = 0.0, zeta = 0.0, r2 = 0.0, amplitude = 0.0;
};

// One envelope of decfit: mean of fs / peak spacing, log-decrement line through the peaks.
Envelope envelope(std::span<const double> x, double sign, std::size_t min_dist, std::size_t max_peaks, double fs,
                  ShuffleWorkspace& ws) noexcept {
  Envelope e;
  const std::span<std::size_t> locs(ws.peaks);
  const std::size_t n = find_peaks(x, sign, min_dist, max_peaks, locs, ws.peak_flags);
  if (n < 2) return e;
  std::array<double, 50> t{}, lp{};
  double f = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    t[k] = static_cast<double>(locs[k]) / fs;
    lp[k] = std::log(sign * x[locs[k]]);
    if (k > 0) f += fs / static_cast<double>(locs[k] - locs[k - 1]);
  }
  e.freq_hz = f / static_cast<double>(n - 1);
  const LineFit line = fit_line(std::span<const double>(t.data(), n), std::span<const double>(lp.data(), n));
  e.zeta = -line.slope / (2.0 * std::numbers::pi * e.freq_hz);  // decfit: zeta = sigma / (2 pi f)
  e.r2 = line.r2;
  e.amplitude = std::exp(line.intercept);
  e.valid = true;
  return e;
}

std::size_t scaled(double samples_at_1024, double fs) noexcept {
  return static_cast<std::size_t>(std::max(1L, std::lround(samples_at_1024 * fs / 1024.0)));
}

}  // namespace

ShuffleStatus physical_status(const ShuffleConfig& c, const ShuffleEstimate& e) noexcept {
  if (!(e.zeta > 0.0 && e.zeta < 1.0)) return ShuffleStatus::not_decaying;
  if (e.zeta > c.max_zeta) return ShuffleStatus::too_damped;
  if (e.freq_hz < c.band_low_hz || e.freq_hz > c.band_high_hz) return ShuffleStatus::out_of_band;
  return ShuffleStatus::ok;
}

ShuffleEstimate run_peaks(const ShuffleConfig& c, ShuffleWorkspace& ws, std::span<const double> window) noexcept {
  ShuffleEstimate e;
  e.method = ShuffleMethod::peaks;
  const double fs = c.sample_rate_hz;
  const auto proj = static_cast<std::size_t>(std::lround(c.peaks_span_s * fs));
  const auto search = static_cast<std::size_t>(std::lround(c.search_s * fs));
  const std::size_t n = window.size();
  if (n < search + proj + 1 || !bandpass(ws, window)) {
    e.status = ShuffleStatus::too_short;
    return e;
  }
  const std::span<const double> band(ws.band.data(), n);
  // decfit: the largest value within proj of the trigger; the span starts 25 samples earlier.
  const auto top = static_cast<std::size_t>(
      std::max_element(band.begin(), band.begin() + static_cast<std::ptrdiff_t>(search)) - band.begin());
  const std::size_t back = scaled(25.0, fs);
  const std::size_t start = top > back ? top - back : 0;
  const std::span<const double> span = band.subspan(start, proj + 1);
  e.start_s = static_cast<double>(start) / fs;
  e.span_s = static_cast<double>(proj) / fs;
  if (std::all_of(span.begin(), span.end(), [&](double v) { return v == span[0]; })) {
    e.status = ShuffleStatus::flat;
    return e;
  }
  const std::size_t min_dist = scaled(100.0, fs);
  const auto max_peaks = static_cast<std::size_t>(c.peaks_per_envelope);
  const Envelope pos = envelope(span, 1.0, min_dist, max_peaks, fs, ws);
  const Envelope neg = envelope(span, -1.0, min_dist, max_peaks, fs, ws);
  if (!pos.valid || !neg.valid) {
    e.status = ShuffleStatus::too_few_peaks;
    return e;
  }
  // decfit: the means over the envelopes with r² > 0.5; quality is the smaller accepted r².
  double f = 0.0, z = 0.0, a = 0.0, r2 = 1.0;
  for (const Envelope* env : {&pos, &neg}) {
    if (!(env->r2 > c.min_r2)) continue;
    ++e.envelopes;
    f += env->freq_hz;
    z += env->zeta;
    a += env->amplitude;
    r2 = std::min(r2, env->r2);
  }
  if (e.envelopes == 0) {
    e.status = ShuffleStatus::poor_fit;
    e.r2 = std::max(pos.r2, neg.r2);
    return e;
  }
  const double k = static_cast<double>(e.envelopes);
  e.freq_hz = f / k;
  e.zeta = z / k;
  e.amplitude = a / k;
  e.r2 = r2;
  e.order_spread = e.envelopes == 2 ? std::abs(pos.freq_hz - neg.freq_hz) / e.freq_hz : 0.0;
  e.status = physical_status(c, e);
  return e;
}

}  // namespace detail
}  // namespace dl::estimate
