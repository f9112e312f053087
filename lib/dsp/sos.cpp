// sos.cpp — biquad cascade recurrence, responses and scipy-compatible forward-backward filtering.
#include "dsp/sos.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace dl::dsp {

namespace {

using cplx = std::complex<double>;

// e^{-j w k} for k = 0..2, the section's polynomial evaluation points.
struct Phasors {
  cplx e1, e2;
  explicit Phasors(double w) noexcept : e1(std::polar(1.0, -w)), e2(std::polar(1.0, -2.0 * w)) {}
};

// -d(arg P)/dw for P(w) = c0 + c1 e^{-jw} + c2 e^{-2jw}: Re(sum k c_k e^{-jwk} / P).
double poly_group_delay(double c0, double c1, double c2, const Phasors& e) noexcept {
  const cplx p = c0 + c1 * e.e1 + c2 * e.e2;
  const cplx dp = c1 * e.e1 + 2.0 * c2 * e.e2;
  if (std::abs(p) == 0.0) return 0.0;  // a zero on the unit circle: undefined, scipy reports 0 too
  return (dp / p).real();
}

bool finite(const Biquad& s) noexcept {
  return std::isfinite(s.b0) && std::isfinite(s.b1) && std::isfinite(s.b2) && std::isfinite(s.a1) &&
         std::isfinite(s.a2);
}

SosState scaled(const SosState& zi, std::size_t n, double x0) noexcept {
  SosState out{};
  for (std::size_t i = 0; i < n; ++i) out[i] = {zi[i][0] * x0, zi[i][1] * x0};
  return out;
}

}  // namespace

void sosfilt(const SosCoefficients& sos, std::span<double> buf, SosState& state) noexcept {
  for (std::size_t i = 0; i < sos.count; ++i) {
    const Biquad& s = sos.sections[i];
    double z0 = state[i][0];
    double z1 = state[i][1];
    for (double& v : buf) {
      const double x = v;
      const double y = s.b0 * x + z0;
      z0 = s.b1 * x - s.a1 * y + z1;
      z1 = s.b2 * x - s.a2 * y;
      v = y;
    }
    state[i] = {z0, z1};
  }
}

bool SosCoefficients::push(const Biquad& s) noexcept {
  if (count >= max_sections) return false;
  sections[count++] = s;
  return true;
}

cplx sos_response(const SosCoefficients& sos, double f_hz, double fs_hz) noexcept {
  const Phasors e(2.0 * std::numbers::pi * f_hz / fs_hz);
  cplx h = 1.0;
  for (const Biquad& s : sos.view()) {
    h *= (s.b0 + s.b1 * e.e1 + s.b2 * e.e2) / (1.0 + s.a1 * e.e1 + s.a2 * e.e2);
  }
  return h;
}

double sos_group_delay_samples(const SosCoefficients& sos, double f_hz, double fs_hz) noexcept {
  const Phasors e(2.0 * std::numbers::pi * f_hz / fs_hz);
  double tau = 0.0;
  for (const Biquad& s : sos.view()) {
    tau += poly_group_delay(s.b0, s.b1, s.b2, e) - poly_group_delay(1.0, s.a1, s.a2, e);
  }
  return tau;
}

bool sos_is_stable(const SosCoefficients& sos) noexcept {
  if (sos.count == 0) return false;
  for (const Biquad& s : sos.view()) {
    if (!finite(s)) return false;
    // Jury conditions for z^2 + a1 z + a2: both roots strictly inside the unit circle.
    if (!(std::abs(s.a2) < 1.0 && std::abs(s.a1) < 1.0 + s.a2)) return false;
  }
  return true;
}

SosState sos_steady_state(const SosCoefficients& sos) noexcept {
  // For a constant input u the section's output settles at G*u, G = B(1)/A(1); the DF2T state
  // then is z1 = b2 - a2 G, z0 = b1 + b2 - (a1 + a2) G (per unit input). Later sections see G
  // times the input, so the scale accumulates like scipy's sosfilt_zi.
  SosState zi{};
  double scale = 1.0;
  for (std::size_t i = 0; i < sos.count; ++i) {
    const Biquad& s = sos.sections[i];
    const double g = (s.b0 + s.b1 + s.b2) / (1.0 + s.a1 + s.a2);
    zi[i][1] = scale * (s.b2 - s.a2 * g);
    zi[i][0] = scale * (s.b1 + s.b2 - (s.a1 + s.a2) * g);
    scale *= g;
  }
  return zi;
}

bool SosFilter::configure(const SosCoefficients& sos, double sample_rate_hz) {
  sos_ = sos;
  fs_hz_ = sample_rate_hz;
  valid_ = std::isfinite(sample_rate_hz) && sample_rate_hz > 0.0 && sos_is_stable(sos);
  if (!valid_) sos_.count = 0;
  zi_unit_ = sos_steady_state(sos_);
  state_ = {};
  primed_ = false;
  last_output_ = 0.0;
  return valid_;
}

void SosFilter::prime(double x) noexcept {
  state_ = scaled(zi_unit_, sos_.count, x);
  primed_ = true;
}

double SosFilter::run(double x) noexcept {
  double v = x;
  for (std::size_t i = 0; i < sos_.count; ++i) {
    const Biquad& s = sos_.sections[i];
    auto& z = state_[i];
    const double y = s.b0 * v + z[0];
    z[0] = s.b1 * v - s.a1 * y + z[1];
    z[1] = s.b2 * v - s.a2 * y;
    v = y;
  }
  return v;
}

double SosFilter::process(double x) noexcept {
  if (!std::isfinite(x)) {
    ++nonfinite_inputs_;
    return last_output_;
  }
  if (!valid_) {
    last_output_ = x;
    return x;
  }
  if (!primed_) prime(x);
  const double y = run(x);
  if (!std::isfinite(y)) {
    ++state_faults_;
    primed_ = false;
    return last_output_;
  }
  last_output_ = y;
  return y;
}

void SosFilter::process(std::span<const double> in, std::span<double> out) noexcept {
  const std::size_t n = std::min(in.size(), out.size());
  for (std::size_t i = 0; i < n; ++i) out[i] = process(in[i]);
}

cplx SosFilter::response(double f_hz) const noexcept {
  if (!valid_) return 1.0;
  return sos_response(sos_, f_hz, fs_hz_);
}

double SosFilter::group_delay_s(double f_hz) const noexcept {
  if (!valid_) return 0.0;
  return sos_group_delay_samples(sos_, f_hz, fs_hz_) / fs_hz_;
}

std::size_t sosfiltfilt_default_padlen(const SosCoefficients& sos) noexcept {
  std::size_t zero_b2 = 0;
  std::size_t zero_a2 = 0;
  for (const Biquad& s : sos.view()) {
    zero_b2 += s.b2 == 0.0 ? 1U : 0U;
    zero_a2 += s.a2 == 0.0 ? 1U : 0U;
  }
  const std::size_t ntaps = 2 * sos.count + 1 - std::min(zero_b2, zero_a2);
  return 3 * ntaps;
}

FiltfiltStatus sosfiltfilt(const SosCoefficients& sos, std::span<const double> x, std::span<double> y,
                           std::span<double> scratch, std::size_t padlen) noexcept {
  if (!sos_is_stable(sos)) return FiltfiltStatus::bad_filter;
  if (y.size() != x.size()) return FiltfiltStatus::size_mismatch;
  const std::size_t n = x.size();
  if (n <= padlen || n == 0) return FiltfiltStatus::too_short;
  if (scratch.size() < sosfiltfilt_scratch_size(n, padlen)) return FiltfiltStatus::scratch_too_small;
  if (!std::all_of(x.begin(), x.end(), [](double v) { return std::isfinite(v); })) {
    std::fill(y.begin(), y.end(), 0.0);
    return FiltfiltStatus::nonfinite_input;
  }
  // Odd extension: reflect the signal through its end points so the edges see no step.
  const std::span<double> ext = scratch.first(n + 2 * padlen);
  const double first = x[0];
  const double last = x[n - 1];
  for (std::size_t i = 0; i < padlen; ++i) {
    ext[i] = 2.0 * first - x[padlen - i];
    ext[padlen + n + i] = 2.0 * last - x[n - 2 - i];
  }
  std::copy(x.begin(), x.end(), ext.begin() + static_cast<std::ptrdiff_t>(padlen));

  const SosState zi = sos_steady_state(sos);
  SosState state = scaled(zi, sos.count, ext.front());
  sosfilt(sos, ext, state);
  std::reverse(ext.begin(), ext.end());
  state = scaled(zi, sos.count, ext.front());
  sosfilt(sos, ext, state);
  std::reverse(ext.begin(), ext.end());
  std::copy_n(ext.begin() + static_cast<std::ptrdiff_t>(padlen), n, y.begin());
  return FiltfiltStatus::ok;
}

FiltfiltStatus sosfiltfilt(const SosCoefficients& sos, std::span<const double> x, std::span<double> y,
                           std::span<double> scratch) noexcept {
  return sosfiltfilt(sos, x, y, scratch, sosfiltfilt_default_padlen(sos));
}

FiltfiltStatus sosfiltfilt(const SosCoefficients& sos, std::span<const double> x, std::vector<double>& y) {
  const std::size_t padlen = sosfiltfilt_default_padlen(sos);
  std::vector<double> scratch(sosfiltfilt_scratch_size(x.size(), padlen));
  y.assign(x.size(), 0.0);
  return sosfiltfilt(sos, x, y, scratch, padlen);
}

}  // namespace dl::dsp
