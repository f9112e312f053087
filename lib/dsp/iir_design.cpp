// iir_design.cpp — scipy's iirfilter / zpk2sos pipeline for Butterworth and Chebyshev II.
#include "dsp/iir_design.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <numeric>
#include <vector>

namespace dl::dsp {

namespace {

using cplx = std::complex<double>;
using cvec = std::vector<cplx>;
constexpr double pi = std::numbers::pi;

struct Zpk {
  cvec z, p;
  double k = 1.0;
};

// ---- analogue prototypes (scipy buttap, cheb2ap) ----

Zpk buttap(int n) {
  Zpk out;
  for (int m = -n + 1; m < n; m += 2) out.p.push_back(-std::exp(cplx(0.0, pi * m / (2.0 * n))));
  return out;
}

Zpk cheb2ap(int n, double rs_db) {
  Zpk out;
  const double de = 1.0 / std::sqrt(std::pow(10.0, 0.1 * rs_db) - 1.0);
  const double mu = std::asinh(1.0 / de) / n;
  std::vector<int> m;
  if (n % 2 != 0) {
    for (int i = -n + 1; i < 0; i += 2) m.push_back(i);
    for (int i = 2; i < n; i += 2) m.push_back(i);
  } else {
    for (int i = -n + 1; i < n; i += 2) m.push_back(i);
  }
  for (int mi : m) out.z.push_back(-std::conj(cplx(0.0, 1.0) / std::sin(mi * pi / (2.0 * n))));
  for (int i = -n + 1; i < n; i += 2) {
    const cplx q = -std::exp(cplx(0.0, pi * i / (2.0 * n)));
    out.p.push_back(1.0 / cplx(std::sinh(mu) * q.real(), std::cosh(mu) * q.imag()));
  }
  cplx num = 1.0;
  cplx den = 1.0;
  for (const cplx& p : out.p) num *= -p;
  for (const cplx& z : out.z) den *= -z;
  out.k = (num / den).real();
  return out;
}

// ---- frequency transforms (scipy lp2lp_zpk, lp2hp_zpk, lp2bp_zpk, bilinear_zpk) ----

std::size_t degree(const Zpk& s) { return s.p.size() - s.z.size(); }

Zpk lp2lp(const Zpk& s, double wo) {
  Zpk out{s.z, s.p, s.k * std::pow(wo, static_cast<double>(degree(s)))};
  for (cplx& z : out.z) z *= wo;
  for (cplx& p : out.p) p *= wo;
  return out;
}

Zpk lp2hp(const Zpk& s, double wo) {
  Zpk out;
  cplx pz = 1.0;
  cplx pp = 1.0;
  for (const cplx& z : s.z) {
    out.z.push_back(wo / z);
    pz *= -z;
  }
  for (const cplx& p : s.p) {
    out.p.push_back(wo / p);
    pp *= -p;
  }
  out.z.insert(out.z.end(), degree(s), cplx(0.0, 0.0));
  out.k = s.k * (pz / pp).real();
  return out;
}

void lp2bp_roots(const cvec& in, double wo, double bw, cvec& out) {
  cvec minus;
  for (const cplx& r : in) {
    const cplx lp = r * (bw / 2.0);
    const cplx root = std::sqrt(lp * lp - wo * wo);
    out.push_back(lp + root);
    minus.push_back(lp - root);
  }
  out.insert(out.end(), minus.begin(), minus.end());
}

Zpk lp2bp(const Zpk& s, double wo, double bw) {
  Zpk out;
  lp2bp_roots(s.z, wo, bw, out.z);
  lp2bp_roots(s.p, wo, bw, out.p);
  out.z.insert(out.z.end(), degree(s), cplx(0.0, 0.0));
  out.k = s.k * std::pow(bw, static_cast<double>(degree(s)));
  return out;
}

Zpk bilinear(const Zpk& s, double fs) {
  const double fs2 = 2.0 * fs;
  Zpk out;
  cplx num = 1.0;
  cplx den = 1.0;
  for (const cplx& z : s.z) {
    out.z.push_back((fs2 + z) / (fs2 - z));
    num *= fs2 - z;
  }
  for (const cplx& p : s.p) {
    out.p.push_back((fs2 + p) / (fs2 - p));
    den *= fs2 - p;
  }
  out.z.insert(out.z.end(), degree(s), cplx(-1.0, 0.0));
  out.k = s.k * (num / den).real();
  return out;
}

// ---- zpk2sos with 'nearest' pairing ----

bool is_real(const cplx& c) { return c.imag() == 0.0; }

// scipy _cplxreal: one member (imag > 0) of each conjugate pair followed by the real roots, both
// in scipy's order (sorted by real part, then |imag|; runs of equal real part by |imag|).
cvec cplxreal(cvec z) {
  const double tol = 100.0 * std::numeric_limits<double>::epsilon();
  std::stable_sort(z.begin(), z.end(), [](const cplx& a, const cplx& b) {
    if (a.real() != b.real()) return a.real() < b.real();
    return std::abs(a.imag()) < std::abs(b.imag());
  });
  cvec zp, zn, out;
  std::vector<double> zr;
  for (const cplx& c : z) {
    if (std::abs(c.imag()) <= tol * std::abs(c)) {
      zr.push_back(c.real());
    } else if (c.imag() > 0) {
      zp.push_back(c);
    } else {
      zn.push_back(c);
    }
  }
  // Runs of (nearly) equal real part are ordered by |imag| in both halves.
  const auto by_imag = [](const cplx& a, const cplx& b) { return std::abs(a.imag()) < std::abs(b.imag()); };
  std::size_t start = 0;
  while (start < zp.size()) {
    std::size_t stop = start;
    while (stop + 1 < zp.size() && zp[stop + 1].real() - zp[stop].real() <= tol * std::abs(zp[stop])) ++stop;
    if (stop > start) {
      const auto b = static_cast<std::ptrdiff_t>(start);
      const auto e = static_cast<std::ptrdiff_t>(stop + 1);
      std::stable_sort(zp.begin() + b, zp.begin() + e, by_imag);
      if (zn.size() == zp.size()) std::stable_sort(zn.begin() + b, zn.begin() + e, by_imag);
    }
    start = stop + 1;
  }
  for (std::size_t i = 0; i < zp.size() && i < zn.size(); ++i) out.push_back((zp[i] + std::conj(zn[i])) / 2.0);
  for (double r : zr) out.emplace_back(r, 0.0);
  return out;
}

std::size_t idx_worst(const cvec& p) {
  std::size_t best = 0;
  for (std::size_t i = 1; i < p.size(); ++i) {
    if (std::abs(1.0 - std::abs(p[i])) < std::abs(1.0 - std::abs(p[best]))) best = i;
  }
  return best;
}

enum class Which { real, complex, any };

std::size_t nearest_idx(const cvec& from, const cplx& to, Which which) {
  std::vector<std::size_t> order(from.size());
  std::iota(order.begin(), order.end(), 0U);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return std::abs(from[a] - to) < std::abs(from[b] - to); });
  for (std::size_t i : order) {
    if (which == Which::any || (which == Which::real) == is_real(from[i])) return i;
  }
  return order.front();
}

cplx take(cvec& v, std::size_t i) {
  const cplx c = v[i];
  v.erase(v.begin() + static_cast<std::ptrdiff_t>(i));
  return c;
}

// poly() of up to two roots, right-aligned into a 3-term polynomial like scipy's _single_zpksos.
std::array<double, 3> poly3(const cvec& roots) {
  cvec c{1.0};
  for (const cplx& r : roots) {
    cvec next(c.size() + 1, 0.0);
    for (std::size_t i = 0; i < c.size(); ++i) {
      next[i] += c[i];
      next[i + 1] -= c[i] * r;
    }
    c = next;
  }
  std::array<double, 3> out{0.0, 0.0, 0.0};
  const std::size_t off = 3 - c.size();
  for (std::size_t i = 0; i < c.size(); ++i) out[off + i] = c[i].real();
  return out;
}

Biquad single_section(const cvec& z, const cvec& p) {
  const auto b = poly3(z);
  const auto a = poly3(p);
  // Poles and zeros come in equal numbers, so a[0] is 1 whenever b is right-aligned alike.
  return Biquad{b[0] / a[0], b[1] / a[0], b[2] / a[0], a[1] / a[0], a[2] / a[0]};
}

std::size_t count_real(const cvec& v) {
  return static_cast<std::size_t>(std::count_if(v.begin(), v.end(), [](const cplx& c) { return is_real(c); }));
}

Biquad next_section(cvec& z, cvec& p) {
  const cplx p1 = take(p, idx_worst(p));
  if (is_real(p1) && count_real(p) == 0) {
    // Last remaining real pole (paired with the padding pole at the origin).
    const cplx z1 = take(z, nearest_idx(z, p1, Which::real));
    return single_section({z1, 0.0}, {p1, 0.0});
  }
  if (p.size() + 1 == z.size() && !is_real(p1) && count_real(p) == 1 && count_real(z) == 1) {
    // One real pole and one real zero left: this complex pole must take a complex zero pair.
    const cplx z1 = take(z, nearest_idx(z, p1, Which::complex));
    return single_section({z1, std::conj(z1)}, {p1, std::conj(p1)});
  }
  cplx p2 = std::conj(p1);
  if (is_real(p1)) {
    cvec reals;
    std::vector<std::size_t> where;
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (is_real(p[i])) {
        reals.push_back(p[i]);
        where.push_back(i);
      }
    }
    p2 = take(p, where[idx_worst(reals)]);
  }
  if (z.empty()) return single_section({}, {p1, p2});
  const cplx z1 = take(z, nearest_idx(z, p1, Which::any));
  if (!is_real(z1)) return single_section({z1, std::conj(z1)}, {p1, p2});
  if (z.empty()) return single_section({z1}, {p1, p2});
  const cplx z2 = take(z, nearest_idx(z, p1, Which::real));
  return single_section({z1, z2}, {p1, p2});
}

SosCoefficients zpk2sos(Zpk s) {
  SosCoefficients sos;
  if (s.z.empty() && s.p.empty()) {
    sos.push(Biquad{s.k, 0.0, 0.0, 0.0, 0.0});
    return sos;
  }
  while (s.p.size() < s.z.size()) s.p.emplace_back(0.0, 0.0);
  while (s.z.size() < s.p.size()) s.z.emplace_back(0.0, 0.0);
  if (s.p.size() % 2 == 1) {
    s.p.emplace_back(0.0, 0.0);
    s.z.emplace_back(0.0, 0.0);
  }
  const std::size_t n_sections = s.p.size() / 2;
  if (n_sections > max_sections) return sos;
  cvec z = cplxreal(s.z);
  cvec p = cplxreal(s.p);
  // Built from the last section backwards so the poles nearest the unit circle run last.
  std::vector<Biquad> rev;
  while (!p.empty() && rev.size() < n_sections) rev.push_back(next_section(z, p));
  for (auto it = rev.rbegin(); it != rev.rend(); ++it) sos.push(*it);
  if (sos.count > 0) {
    sos.sections[0].b0 *= s.k;
    sos.sections[0].b1 *= s.k;
    sos.sections[0].b2 *= s.k;
  }
  return sos;
}

DesignError validate(const FilterSpec& s) {
  const int max_order =
      s.band == FilterBand::bandpass ? static_cast<int>(max_sections) : static_cast<int>(2 * max_sections);
  if (s.order < 1 || s.order > max_order) return DesignError::bad_order;
  if (!std::isfinite(s.sample_rate_hz) || s.sample_rate_hz <= 0.0) return DesignError::bad_sample_rate;
  const double nyq = s.sample_rate_hz / 2.0;
  const auto inside = [nyq](double f) { return std::isfinite(f) && f > 0.0 && f < nyq; };
  if (!inside(s.edge_hz)) return DesignError::bad_edge;
  if (s.band == FilterBand::bandpass && (!inside(s.edge_high_hz) || s.edge_high_hz <= s.edge_hz)) {
    return DesignError::bad_edge;
  }
  if (s.family == FilterFamily::chebyshev2 && !(std::isfinite(s.stopband_atten_db) && s.stopband_atten_db > 0.0)) {
    return DesignError::bad_attenuation;
  }
  return DesignError::none;
}

}  // namespace

std::string_view to_string(DesignError e) noexcept {
  switch (e) {
    case DesignError::none:
      return "ok";
    case DesignError::bad_order:
      return "filter order out of range";
    case DesignError::bad_sample_rate:
      return "sample rate must be finite and > 0";
    case DesignError::bad_edge:
      return "edge frequency must lie in (0, fs/2) and band edges must increase";
    case DesignError::bad_attenuation:
      return "Chebyshev II stop-band attenuation must be > 0 dB";
    case DesignError::numerical:
      return "design produced a non-finite or unstable cascade";
  }
  return "unknown";
}

DesignResult design_iir(const FilterSpec& spec) {
  DesignResult out;
  out.error = validate(spec);
  if (!out.ok()) return out;
  Zpk proto =
      spec.family == FilterFamily::butterworth ? buttap(spec.order) : cheb2ap(spec.order, spec.stopband_atten_db);
  // scipy normalises to fs = 2 (Wn as a fraction of Nyquist) and prewarps there.
  constexpr double fs_norm = 2.0;
  const auto warp = [&](double f_hz) {
    const double wn = 2.0 * f_hz / spec.sample_rate_hz;
    return 2.0 * fs_norm * std::tan(pi * wn / fs_norm);
  };
  Zpk analog;
  switch (spec.band) {
    case FilterBand::lowpass:
      analog = lp2lp(proto, warp(spec.edge_hz));
      break;
    case FilterBand::highpass:
      analog = lp2hp(proto, warp(spec.edge_hz));
      break;
    case FilterBand::bandpass: {
      const double lo = warp(spec.edge_hz);
      const double hi = warp(spec.edge_high_hz);
      analog = lp2bp(proto, std::sqrt(lo * hi), hi - lo);
      break;
    }
  }
  out.sos = zpk2sos(bilinear(analog, fs_norm));
  if (!sos_is_stable(out.sos)) {
    out.sos = SosCoefficients{};
    out.error = DesignError::numerical;
  }
  return out;
}

double passband_centre_hz(const FilterSpec& spec) noexcept {
  switch (spec.band) {
    case FilterBand::lowpass:
      return 0.0;
    case FilterBand::highpass:
      return std::sqrt(spec.edge_hz * spec.sample_rate_hz / 2.0);
    case FilterBand::bandpass:
      return std::sqrt(spec.edge_hz * spec.edge_high_hz);
  }
  return 0.0;
}

DesignError configure_filter(SosFilter& filter, const FilterSpec& spec) {
  const DesignResult d = design_iir(spec);
  filter.configure(d.sos, spec.sample_rate_hz);
  return d.error;
}

}  // namespace dl::dsp
