#include "estimate/frf.hpp"

#include "config/gears.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <type_traits>

#include <fftw3.h>

namespace dl::estimate {

namespace {

// Keeps a segment length from asking FFTW for an absurd plan (2^22 samples is over two hours
// at 500 Hz).
constexpr std::size_t max_segment_length = std::size_t{1} << 22;

struct FftwFree {
  void operator()(void* p) const noexcept { fftw_free(p); }
};
struct FftwPlanDestroy {
  void operator()(fftw_plan p) const noexcept { fftw_destroy_plan(p); }
};

}  // namespace

std::string_view to_string(FrfReject r) noexcept {
  switch (r) {
    case FrfReject::none:
      return "none";
    case FrfReject::not_configured:
      return "not configured";
    case FrfReject::mismatched:
      return "input and output lengths differ";
    case FrfReject::too_short:
      return "shorter than one segment";
    case FrfReject::nonfinite:
      return "non-finite sample";
  }
  return "unknown";
}

// FFTW's buffers (fftw_malloc: SIMD-aligned) and the r2c plan over them, owned together so a
// failed configure() leaves nothing behind and the old plan untouched.
struct FrfAccumulator::Plan {
  std::size_t n = 0;
  std::unique_ptr<double, FftwFree> in;
  std::unique_ptr<fftw_complex, FftwFree> out;
  std::unique_ptr<std::remove_pointer_t<fftw_plan>, FftwPlanDestroy> plan;
  std::vector<double> window;                // periodic Hann
  std::vector<std::complex<double>> x_bins;  // the input segment's spectrum, kept for Sxy
  double window_power = 0.0;                 // sum(w^2)

  std::size_t bins() const noexcept { return n / 2 + 1; }

  // Mean removed, windowed, transformed; the spectrum is left in `out`.
  void transform(const double* segment) noexcept {
    double mean = 0.0;
    for (std::size_t i = 0; i < n; ++i) mean += segment[i];
    mean /= static_cast<double>(n);
    double* buf = in.get();
    for (std::size_t i = 0; i < n; ++i) buf[i] = (segment[i] - mean) * window[i];
    fftw_execute(plan.get());
  }
  std::complex<double> bin(std::size_t k) const noexcept { return {out.get()[k][0], out.get()[k][1]}; }
};

FrfAccumulator::FrfAccumulator() = default;
FrfAccumulator::~FrfAccumulator() = default;
FrfAccumulator::FrfAccumulator(FrfAccumulator&&) noexcept = default;
FrfAccumulator& FrfAccumulator::operator=(FrfAccumulator&&) noexcept = default;

bool FrfAccumulator::configure(const FrfConfig& config, std::string_view* error) {
  const auto fail = [&](std::string_view why) {
    if (error != nullptr) *error = why;
    return false;
  };
  if (!(std::isfinite(config.sample_rate_hz) && config.sample_rate_hz > 0.0))
    return fail("frf: sample rate must be finite and positive");
  if (config.segment_length < 8) return fail("frf: segment length must be at least 8 samples");
  if (config.segment_length > max_segment_length) return fail("frf: segment length above 2^22 samples");
  if (config.overlap_samples >= config.segment_length) return fail("frf: overlap must be shorter than a segment");

  // Everything is built aside and swapped in at the end: a bad_alloc or a failed plan keeps the
  // previous configuration and its sums.
  const std::size_t n = config.segment_length;
  auto p = std::make_unique<Plan>();
  p->n = n;
  p->in.reset(fftw_alloc_real(n));
  p->out.reset(fftw_alloc_complex(n / 2 + 1));
  if (!p->in || !p->out) return fail("frf: FFTW could not allocate its buffers");
  p->plan.reset(fftw_plan_dft_r2c_1d(static_cast<int>(n), p->in.get(), p->out.get(), FFTW_ESTIMATE));
  if (!p->plan) return fail("frf: FFTW could not make a plan");
  p->window.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    // scipy's get_window('hann', n) is periodic (fftbins=True): the denominator is n, not n - 1.
    p->window[i] = 0.5 - 0.5 * std::cos(2.0 * std::numbers::pi * static_cast<double>(i) / static_cast<double>(n));
    p->window_power += p->window[i] * p->window[i];
  }
  p->x_bins.resize(p->bins());
  std::vector<double> sxx(p->bins(), 0.0);
  std::vector<double> syy(p->bins(), 0.0);
  std::vector<std::complex<double>> sxy(p->bins());

  config_ = config;
  plan_ = std::move(p);
  sxx_ = std::move(sxx);
  syy_ = std::move(syy);
  sxy_ = std::move(sxy);
  segments_ = windows_ = rejected_ = 0;
  rejected_by_.fill(0);
  last_reject_ = FrfReject::none;
  return true;
}

FrfReject FrfAccumulator::check(std::span<const double> x, std::span<const double> y) const noexcept {
  if (!plan_) return FrfReject::not_configured;
  if (x.size() != y.size()) return FrfReject::mismatched;
  if (x.size() < plan_->n) return FrfReject::too_short;
  const auto finite = [](double v) { return std::isfinite(v); };
  if (!std::all_of(x.begin(), x.end(), finite) || !std::all_of(y.begin(), y.end(), finite)) return FrfReject::nonfinite;
  return FrfReject::none;
}

std::size_t FrfAccumulator::add(std::span<const double> x, std::span<const double> y) {
  last_reject_ = check(x, y);
  if (last_reject_ != FrfReject::none) {
    ++rejected_;
    ++rejected_by_[static_cast<std::size_t>(last_reject_)];
    return 0;
  }
  Plan& p = *plan_;
  const std::size_t step = p.n - config_.overlap_samples;
  std::size_t count = 0;
  // scipy's segments: starts 0, step, 2 step, ... while a whole segment fits (no padding).
  for (std::size_t start = 0; start + p.n <= x.size(); start += step, ++count) {
    p.transform(x.data() + start);
    for (std::size_t k = 0; k < p.bins(); ++k) {
      p.x_bins[k] = p.bin(k);
      sxx_[k] += std::norm(p.x_bins[k]);
    }
    p.transform(y.data() + start);
    for (std::size_t k = 0; k < p.bins(); ++k) {
      const std::complex<double> yk = p.bin(k);
      syy_[k] += std::norm(yk);
      sxy_[k] += std::conj(p.x_bins[k]) * yk;
    }
  }
  segments_ += count;
  ++windows_;
  return count;
}

FrfResult FrfAccumulator::result() const {
  FrfResult r;
  r.segments = segments_;
  r.windows = windows_;
  if (!plan_) return r;
  const std::size_t bins = plan_->bins();
  const std::size_t n = plan_->n;
  r.freq_hz.resize(bins);
  r.pxx.assign(bins, 0.0);
  r.pyy.assign(bins, 0.0);
  r.pxy.assign(bins, {});
  r.h1.assign(bins, {});
  r.coherence.assign(bins, 0.0);
  for (std::size_t k = 0; k < bins; ++k)
    r.freq_hz[k] = static_cast<double>(k) * config_.sample_rate_hz / static_cast<double>(n);
  if (segments_ == 0) return r;
  const double density = 1.0 / (config_.sample_rate_hz * plan_->window_power * static_cast<double>(segments_));
  for (std::size_t k = 0; k < bins; ++k) {
    // One-sided: the negative frequencies fold onto the positive ones, except DC and (even n) Nyquist.
    const bool single = k == 0 || (n % 2 == 0 && k == n / 2);
    const double scale = single ? density : 2.0 * density;
    r.pxx[k] = scale * sxx_[k];
    r.pyy[k] = scale * syy_[k];
    r.pxy[k] = scale * sxy_[k];
    if (r.pxx[k] > 0.0) r.h1[k] = r.pxy[k] / r.pxx[k];
    if (r.pxx[k] > 0.0 && r.pyy[k] > 0.0) r.coherence[k] = std::norm(r.pxy[k]) / (r.pxx[k] * r.pyy[k]);
  }
  return r;
}

void FrfAccumulator::reset() {
  std::fill(sxx_.begin(), sxx_.end(), 0.0);
  std::fill(syy_.begin(), syy_.end(), 0.0);
  std::fill(sxy_.begin(), sxy_.end(), std::complex<double>{});
  segments_ = windows_ = rejected_ = 0;
  rejected_by_.fill(0);
  last_reject_ = FrfReject::none;
}

bool FrfTable::configure(const FrfConfig& config, std::string_view* error) {
  std::vector<FrfAccumulator> gears(static_cast<std::size_t>(config::max_gears));
  for (auto& g : gears) {
    if (!g.configure(config, error)) return false;
  }
  gears_ = std::move(gears);
  rejected_gear_ = 0;
  return true;
}

std::size_t FrfTable::add(int gear, std::span<const double> torque_nm, std::span<const double> accel) {
  if (gear < 1 || gear > config::max_gears || gears_.empty()) {
    ++rejected_gear_;
    return 0;
  }
  return gears_[static_cast<std::size_t>(gear - 1)].add(torque_nm, accel);
}

const FrfAccumulator* FrfTable::gear(int gear) const noexcept {
  if (gear < 1 || gear > config::max_gears || gears_.empty()) return nullptr;
  return &gears_[static_cast<std::size_t>(gear - 1)];
}

}  // namespace dl::estimate
