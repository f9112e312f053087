// iso2631.cpp — Annex A analogue weightings and their per-section digital equivalents.
#include "dsp/iso2631.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

namespace dl::dsp {

namespace {

using cplx = std::complex<double>;
constexpr double two_pi = 2.0 * std::numbers::pi;
constexpr double inf = std::numeric_limits<double>::infinity();
const double q_butter = 1.0 / std::numbers::sqrt2;

// Fit band for the rolling-off sections: the top third-octave band (80 Hz) with margin, but never
// closer to Nyquist than 0.68 of it, where a biquad numerator cannot follow the analogue shape.
constexpr double fit_max_hz = 85.0;
constexpr double fit_max_fraction_of_rate = 0.34;
constexpr int fit_points = 400;  // per grid (log-spaced and linear), 800 in all

// c2 s^2 + c1 s + c0, s in rad/s.
struct SPoly {
  double c2 = 0.0, c1 = 0.0, c0 = 1.0;
  [[nodiscard]] cplx at(cplx s) const noexcept { return (c2 * s + c1) * s + c0; }
  [[nodiscard]] cplx slope(cplx s) const noexcept { return 2.0 * c2 * s + c1; }
};

// -d(arg P(j W))/dW = -Re(P'(jW) / P(jW)).
double phase_slope(const SPoly& p, double w) noexcept {
  const cplx s(0.0, w);
  const cplx v = p.at(s);
  return std::abs(v) == 0.0 ? 0.0 : -(p.slope(s) / v).real();
}

struct AnalogSection {
  SPoly num, den;
  bool full_degree = false;  // numerator degree == denominator degree (high-pass, upward step)
};

// Sections of the Annex A product, in the order the standard writes them.
std::vector<AnalogSection> analog_sections(const IsoWeightingParams& p) {
  std::vector<AnalogSection> out;
  const double w1 = two_pi * p.f1_hz;
  out.push_back({{1.0 / (w1 * w1), 0.0, 0.0}, {1.0 / (w1 * w1), 1.0 / (p.q1 * w1), 1.0}, true});
  const double w2 = two_pi * p.f2_hz;
  out.push_back({{0.0, 0.0, 1.0}, {1.0 / (w2 * w2), 1.0 / (p.q2 * w2), 1.0}, false});
  if (std::isfinite(p.f4_hz)) {
    const double w4 = two_pi * p.f4_hz;
    const double n1 = std::isfinite(p.f3_hz) ? 1.0 / (two_pi * p.f3_hz) : 0.0;
    out.push_back({{0.0, n1, 1.0}, {1.0 / (w4 * w4), 1.0 / (p.q4 * w4), 1.0}, false});
  }
  if (std::isfinite(p.f5_hz) && std::isfinite(p.f6_hz)) {
    const double w5 = two_pi * p.f5_hz;
    const double w6 = two_pi * p.f6_hz;
    const double g = (w5 / w6) * (w5 / w6);
    out.push_back({{g / (w5 * w5), g / (p.q5 * w5), g}, {1.0 / (w6 * w6), 1.0 / (p.q6 * w6), 1.0}, true});
  }
  return out;
}

bool params_valid(const IsoWeightingParams& p) {
  const auto pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  const auto pos_or_inf = [](double v) { return v > 0.0 && !std::isnan(v); };
  return pos(p.f1_hz) && pos(p.q1) && pos(p.f2_hz) && pos(p.q2) && pos_or_inf(p.f3_hz) && pos_or_inf(p.f4_hz) &&
         pos(p.q4) && pos_or_inf(p.f5_hz) && pos(p.q5) && pos_or_inf(p.f6_hz) && pos(p.q6) && std::isfinite(p.gain);
}

// Bilinear transform prewarped at the denominator's natural frequency.
std::optional<Biquad> bilinear_section(const AnalogSection& s, double fs) {
  const double w0 = std::sqrt(s.den.c0 / s.den.c2);
  if (!(w0 / (2.0 * fs) < std::numbers::pi / 2.0)) return std::nullopt;
  const double k = w0 / std::tan(w0 / (2.0 * fs));
  const auto sub = [k](const SPoly& c) {
    return std::array<double, 3>{c.c2 * k * k + c.c1 * k + c.c0, 2.0 * (c.c0 - c.c2 * k * k),
                                 c.c2 * k * k - c.c1 * k + c.c0};
  };
  const auto b = sub(s.num);
  const auto a = sub(s.den);
  return Biquad{b[0] / a[0], b[1] / a[0], b[2] / a[0], a[1] / a[0], a[2] / a[0]};
}

// Poles mapped exactly (z = e^{sT}); numerator fitted to the analogue magnitude (see header).
std::optional<Biquad> matched_section(const AnalogSection& s, double fs) {
  const cplx disc = std::sqrt(cplx(s.den.c1 * s.den.c1 - 4.0 * s.den.c2 * s.den.c0, 0.0));
  const cplx z1 = std::exp((-s.den.c1 + disc) / (2.0 * s.den.c2) / fs);
  const cplx z2 = std::exp((-s.den.c1 - disc) / (2.0 * s.den.c2) / fs);
  const double a1 = -(z1 + z2).real();
  const double a2 = (z1 * z2).real();

  const double f_max = std::min(fit_max_hz, fit_max_fraction_of_rate * fs);
  std::vector<double> grid;
  for (int i = 0; i < fit_points; ++i) {
    grid.push_back(std::pow(10.0, -3.0 + (std::log10(f_max) + 3.0) * i / (fit_points - 1)));
    grid.push_back(f_max * (i + 1) / fit_points);
  }
  Eigen::MatrixXd m(static_cast<Eigen::Index>(grid.size()), 3);
  const Eigen::VectorXd rhs = Eigen::VectorXd::Ones(static_cast<Eigen::Index>(grid.size()));
  for (std::size_t i = 0; i < grid.size(); ++i) {
    const double w = two_pi * grid[i] / fs;
    const cplx jw(0.0, two_pi * grid[i]);
    const cplx e1 = std::polar(1.0, -w);
    const double target = std::norm(s.num.at(jw) / s.den.at(jw)) * std::norm(1.0 + a1 * e1 + a2 * e1 * e1);
    // |B|^2 = B0 phi0 + B1 phi1 + B2 phi2; each row is divided by the target: relative error.
    const double phi0 = std::pow(std::cos(w / 2.0), 2);
    const double phi1 = std::pow(std::sin(w / 2.0), 2);
    const auto r = static_cast<Eigen::Index>(i);
    m(r, 0) = phi0 / target;
    m(r, 1) = phi1 / target;
    m(r, 2) = 4.0 * phi0 * phi1 / target;
  }
  const Eigen::Vector3d big_b = m.colPivHouseholderQr().solve(rhs);
  const double b_dc = big_b(0);
  const double b_nyq = big_b(1);
  const double b_mix = big_b(2);
  const double w_sum = (std::sqrt(b_dc) + std::sqrt(b_nyq)) / 2.0;
  const double root = w_sum * w_sum + b_mix;
  if (!(b_dc > 0.0 && b_nyq > 0.0 && root >= 0.0)) return std::nullopt;
  const double b0 = (w_sum + std::sqrt(root)) / 2.0;
  const double b1 = (std::sqrt(b_dc) - std::sqrt(b_nyq)) / 2.0;
  const double b2 = -b_mix / (4.0 * b0);
  return Biquad{b0, b1, b2, a1, a2};
}

// Appends `samples` of delay: whole samples as z^-1 / z^-2 sections and the rest (up to 1.5
// samples) as a first-order Thiran all-pass (d + z^-1) / (1 + d z^-1), d = (1 - D) / (1 + D),
// whose magnitude is exactly 1 and whose delay is D at DC, flat to within a few percent of a
// sample over the weightings' band.
bool append_delay(SosCoefficients& sos, double samples) {
  if (!(samples > 0.05)) return true;
  auto whole = std::max(0L, static_cast<long>(std::floor(samples - 0.5)));
  const double frac = samples - static_cast<double>(whole);
  for (; whole >= 2; whole -= 2) {
    if (!sos.push(Biquad{0.0, 0.0, 1.0, 0.0, 0.0})) return false;
  }
  if (whole == 1 && !sos.push(Biquad{0.0, 1.0, 0.0, 0.0, 0.0})) return false;
  const double d = (1.0 - frac) / (1.0 + frac);
  return sos.push(Biquad{d, 1.0, 0.0, d, 0.0});
}

}  // namespace

std::string_view to_string(IsoWeighting w) noexcept {
  switch (w) {
    case IsoWeighting::wk:
      return "Wk";
    case IsoWeighting::wd:
      return "Wd";
    case IsoWeighting::wf:
      return "Wf";
    case IsoWeighting::wc:
      return "Wc";
    case IsoWeighting::we:
      return "We";
    case IsoWeighting::wj:
      return "Wj";
  }
  return "?";
}

std::optional<IsoWeighting> iso_weighting_from_name(std::string_view name) noexcept {
  if (name.size() == 2 && (name[0] == 'W' || name[0] == 'w')) name.remove_prefix(1);
  if (name.size() != 1) return std::nullopt;
  switch (name[0]) {
    case 'k':
    case 'K':
      return IsoWeighting::wk;
    case 'd':
    case 'D':
      return IsoWeighting::wd;
    case 'f':
    case 'F':
      return IsoWeighting::wf;
    case 'c':
    case 'C':
      return IsoWeighting::wc;
    case 'e':
    case 'E':
      return IsoWeighting::we;
    case 'j':
    case 'J':
      return IsoWeighting::wj;
    default:
      return std::nullopt;
  }
}

IsoWeightingParams iso2631_params(IsoWeighting w) noexcept {
  // ISO 2631-1:1997 Table A.2 (= ISO 8041:2005 Table 3.1); Q1 = Q2 = 1/sqrt2 for all.
  const double q = q_butter;
  switch (w) {
    case IsoWeighting::wk:
      return {0.4, q, 100.0, q, 12.5, 12.5, 0.63, 2.37, 0.91, 3.35, 0.91};
    case IsoWeighting::wd:
      return {0.4, q, 100.0, q, 2.0, 2.0, 0.63, inf, 1.0, inf, 1.0};
    case IsoWeighting::wf:
      return {0.08, q, 0.63, q, inf, 0.25, 0.86, 0.0625, 0.80, 0.10, 0.80};
    case IsoWeighting::wc:
      return {0.4, q, 100.0, q, 8.0, 8.0, 0.63, inf, 1.0, inf, 1.0};
    case IsoWeighting::we:
      return {0.4, q, 100.0, q, 1.0, 1.0, 0.63, inf, 1.0, inf, 1.0};
    case IsoWeighting::wj:
      return {0.4, q, 100.0, q, inf, inf, 1.0, 3.75, 0.91, 5.32, 0.91};
  }
  return {0.4, q, 100.0, q, 12.5, 12.5, 0.63, 2.37, 0.91, 3.35, 0.91};
}

cplx iso2631_analog_response(const IsoWeightingParams& p, double f_hz) noexcept {
  if (!params_valid(p)) return 0.0;
  const cplx s(0.0, two_pi * f_hz);
  cplx h = p.gain;
  for (const AnalogSection& sec : analog_sections(p)) h *= sec.num.at(s) / sec.den.at(s);
  return h;
}

double iso2631_analog_group_delay_s(const IsoWeightingParams& p, double f_hz) noexcept {
  if (!params_valid(p)) return 0.0;
  const double w = two_pi * f_hz;
  double tau = 0.0;
  for (const AnalogSection& sec : analog_sections(p)) tau += phase_slope(sec.num, w) - phase_slope(sec.den, w);
  return tau;
}

double iso2631_reference_hz(const IsoWeightingParams& p) noexcept { return std::sqrt(p.f1_hz * p.f2_hz); }

IsoDesign design_iso2631(const IsoWeightingParams& p, double sample_rate_hz) {
  IsoDesign out;
  if (!params_valid(p) || !std::isfinite(sample_rate_hz) || sample_rate_hz <= 0.0) return out;
  for (const AnalogSection& sec : analog_sections(p)) {
    const auto bq = sec.full_degree ? bilinear_section(sec, sample_rate_hz) : matched_section(sec, sample_rate_hz);
    if (!bq || !out.sos.push(*bq)) return IsoDesign{};
  }
  Biquad& first = out.sos.sections[0];
  first.b0 *= p.gain;
  first.b1 *= p.gain;
  first.b2 *= p.gain;
  // The matched sections' minimum-phase numerators lead the analogue phase by about half a sample
  // each (phase the analogue response accumulates beyond Nyquist has no digital counterpart).
  // Delay sections cancel the measured lead, so the weighted waveform, not only its spectrum,
  // follows the analogue filter: a VDV is a fourth power and not phase-blind.
  const double f_ref = iso2631_reference_hz(p);
  const double lead =
      iso2631_analog_group_delay_s(p, f_ref) * sample_rate_hz - sos_group_delay_samples(out.sos, f_ref, sample_rate_hz);
  if (!append_delay(out.sos, lead)) return IsoDesign{};
  out.ok = sos_is_stable(out.sos);
  if (!out.ok) out.sos = SosCoefficients{};
  return out;
}

IsoDesign design_iso2631(IsoWeighting w, double sample_rate_hz) {
  return design_iso2631(iso2631_params(w), sample_rate_hz);
}

bool configure_weighting(SosFilter& filter, IsoWeighting w, double sample_rate_hz) {
  const IsoDesign d = design_iso2631(w, sample_rate_hz);
  return filter.configure(d.sos, sample_rate_hz) && d.ok;
}

}  // namespace dl::dsp
