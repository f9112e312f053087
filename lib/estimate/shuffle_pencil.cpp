// shuffle_pencil.cpp — matrix pencil on the block-averaged window, then Levenberg–Marquardt on
// a damped sinusoid plus a quadratic trend at the full rate.
#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>

#include "estimate/shuffle_detail.hpp"

namespace dl::estimate::detail {

PencilWorkspace::PencilWorkspace()
    : gram(max_gram, max_gram),
      gram_eig(max_gram),
      v1(max_gram, max_order),
      v2(max_gram, max_order),
      normal(max_order, max_order),
      phi(max_order, max_order),
      qr(max_order, max_order),
      phi_eig(max_order),
      amp_normal(max_order, max_order),
      amp_rhs(max_order),
      amp_coef(max_order),
      amp_qr(max_order, max_order),
      jtj(max_lm, max_lm),
      trial_a(max_lm, max_lm),
      jtr(max_lm),
      p(max_lm),
      trial(max_lm),
      step(max_lm),
      jrow(max_lm),
      lm_ldlt(max_lm) {}

namespace {

using cd = std::complex<double>;

// Gram matrix Y^T Y of the Hankel matrix Y (rows z[r .. r + L]): its eigenvectors are Y's right
// singular vectors, which is all the pencil needs, at (L + 1)² memory instead of rows × (L + 1).
void hankel_gram(std::span<const double> z, int g, GramMatrix& gram) noexcept {
  gram.setZero(g, g);
  const std::size_t rows = z.size() - static_cast<std::size_t>(g - 1);
  for (int i = 0; i < g; ++i) {
    for (int j = i; j < g; ++j) {
      double s = 0.0;
      for (std::size_t r = 0; r < rows; ++r)
        s += z[r + static_cast<std::size_t>(i)] * z[r + static_cast<std::size_t>(j)];
      gram(i, j) = s;
      gram(j, i) = s;
    }
  }
}

// Least-squares amplitudes of every pole on z (real basis: a real pole gives mu^k, a complex pair
// Re and Im of mu^k); the oscillatory ones are returned, the largest in-band one marked.
PencilPoles collect_poles(const ShuffleConfig& c, PencilWorkspace& pw, std::span<const double> z, double rate_hz,
                          int order) noexcept {
  PencilPoles out;
  const auto& mu = pw.phi_eig.eigenvalues();
  const std::size_t n = z.size();
  const auto m = static_cast<std::size_t>(order);
  std::size_t col = 0;
  for (int j = 0; j < order; ++j) {
    if (mu(j).imag() < 0.0) continue;
    cd p(1.0, 0.0);
    const bool pair = mu(j).imag() > 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      pw.basis[k * m + col] = p.real();
      if (pair) pw.basis[k * m + col + 1] = p.imag();
      p *= mu(j);
    }
    col += pair ? 2 : 1;
  }
  if (col != m) return out;  // an unpaired complex eigenvalue: numerically broken
  pw.amp_normal.setZero(order, order);
  pw.amp_rhs.setZero(order);
  for (std::size_t k = 0; k < n; ++k) {
    const double* b = &pw.basis[k * m];
    for (std::size_t i = 0; i < m; ++i) {
      pw.amp_rhs(static_cast<int>(i)) += b[i] * z[k];
      for (std::size_t j = 0; j < m; ++j) pw.amp_normal(static_cast<int>(i), static_cast<int>(j)) += b[i] * b[j];
    }
  }
  pw.amp_qr.compute(pw.amp_normal);
  pw.amp_coef = pw.amp_qr.solve(pw.amp_rhs);
  col = 0;
  for (int j = 0; j < order; ++j) {
    if (mu(j).imag() < 0.0) continue;
    if (mu(j).imag() == 0.0) {
      ++col;
      continue;
    }
    const cd s = std::log(mu(j)) * rate_hz;
    const double amp = std::hypot(pw.amp_coef(static_cast<int>(col)), pw.amp_coef(static_cast<int>(col + 1)));
    col += 2;
    if (!std::isfinite(amp) || !std::isfinite(s.real())) continue;
    const Pole pole{-s.real(), s.imag(), amp};
    const double f = pole.omega_rad_s / (2.0 * std::numbers::pi);
    const bool in_band = f >= c.band_low_hz && f <= c.band_high_hz;
    if (in_band && (out.shuffle < 0 || amp > out.best().amplitude)) out.shuffle = out.count;
    out.pole[static_cast<std::size_t>(out.count++)] = pole;
  }
  return out;
}

}  // namespace

PencilPoles pencil_poles(const ShuffleConfig& c, PencilWorkspace& pw, std::span<const double> z, double rate_hz,
                         int order, int gram_size) noexcept {
  const int g = gram_size;
  const int l = g - 1;
  if (z.size() < static_cast<std::size_t>(g + order) || order >= l) return {};
  hankel_gram(z, g, pw.gram);
  pw.gram_eig.compute(pw.gram);
  if (pw.gram_eig.info() != Eigen::Success) return {};
  // Signal subspace: eigenvectors of the `order` largest eigenvalues (ascending order).
  const auto& v = pw.gram_eig.eigenvectors();
  pw.v1 = v.block(0, g - order, l, order);
  pw.v2 = v.block(1, g - order, l, order);
  // Shift invariance V1 Phi = V2 in least squares; Phi's eigenvalues are the poles.
  pw.normal.noalias() = pw.v1.transpose() * pw.v1;
  pw.phi.noalias() = pw.v1.transpose() * pw.v2;
  pw.qr.compute(pw.normal);
  pw.phi = pw.qr.solve(pw.phi);
  pw.phi_eig.compute(pw.phi, false);
  if (pw.phi_eig.info() != Eigen::Success) return {};
  return collect_poles(c, pw, z, rate_hz, order);
}

namespace {

using ModePoles = std::array<Pole, 1 + max_nuisance>;  // [0] the shuffle, then nuisance modes

struct Refined {
  bool ok = false;
  double sigma = 0.0, omega = 0.0, amplitude = 0.0, r2 = 0.0, residual_ratio = 0.0;
  int iterations = 0;
  ModePoles poles{};  // every mode's fitted pole
};

// y(t) = c0 + c1 u + c2 u² + sum over modes e^{-sigma t} (a cos(omega t) + b sin(omega t)),
// u in [-1, 1] over the span; mode 0 is the shuffle, the others are nuisance modes the pencil
// found (the body-on-frame mode near 1 Hz shows in every speed). Each mode's e^{(-sigma+j omega)t}
// comes by recurrence, one complex multiply per sample.
class Lm {
 public:
  Lm(std::span<const double> y, double fs, int modes) noexcept : y_(y), fs_(fs), modes_(modes), np_(3 + 4 * modes) {}
  [[nodiscard]] int params() const noexcept { return np_; }

  // Cost; with `pw` the normal equations J^T J (pw.jtj) and J^T r (pw.jtr) as well. The upper
  // triangle is accumulated in plain arrays: at <= 15 parameters a hand loop beats Eigen's
  // rank-one update by a wide margin.
  double evaluate(const LmVector& p, PencilWorkspace* pw) const noexcept {
    std::array<cd, 1 + max_nuisance> w{}, q{};
    for (int m = 0; m < modes_; ++m) {
      w[idx(m)] = cd(1.0, 0.0);
      q[idx(m)] = std::exp(cd(-p(sig(m)), p(sig(m) + 1)) / fs_);
    }
    const std::size_t n = y_.size();
    const auto np = static_cast<std::size_t>(np_);
    const double du = n > 1 ? 2.0 / static_cast<double>(n - 1) : 0.0;
    std::array<double, max_lm * max_lm> a{};
    std::array<double, max_lm> g{}, j{};
    double cost = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double u = -1.0 + du * static_cast<double>(i);
      const double t = static_cast<double>(i) / fs_;
      double model = p(0) + p(1) * u + p(2) * u * u;
      j[0] = 1.0;
      j[1] = u;
      j[2] = u * u;
      for (int m = 0; m < modes_; ++m) {
        const cd& e = w[idx(m)];
        const double am = p(sig(m) - 2), bm = p(sig(m) - 1);
        const double osc = am * e.real() + bm * e.imag();
        model += osc;
        const auto k = static_cast<std::size_t>(sig(m) - 2);
        j[k] = e.real();
        j[k + 1] = e.imag();
        j[k + 2] = -t * osc;
        j[k + 3] = t * (-am * e.imag() + bm * e.real());
        w[idx(m)] *= q[idx(m)];
      }
      const double r = y_[i] - model;
      cost += r * r;
      if (pw == nullptr) continue;
      for (std::size_t rr = 0; rr < np; ++rr) {
        const double jr = j[rr];
        g[rr] += jr * r;
        double* row = &a[rr * np];
        for (std::size_t cc = rr; cc < np; ++cc) row[cc] += jr * j[cc];
      }
    }
    if (pw != nullptr) {
      pw->jtj.resize(np_, np_);
      pw->jtr.resize(np_);
      for (std::size_t rr = 0; rr < np; ++rr) {
        pw->jtr(static_cast<int>(rr)) = g[rr];
        for (std::size_t cc = rr; cc < np; ++cc) {
          pw->jtj(static_cast<int>(rr), static_cast<int>(cc)) = pw->jtj(static_cast<int>(cc), static_cast<int>(rr)) =
              a[rr * np + cc];
        }
      }
    }
    return cost;
  }

  // Sums of squares for the quality figures: y minus trend minus nuisance modes (the shuffle's
  // own signal), the residual, and the shuffle component itself.
  void sums(const LmVector& p, double& ss_signal, double& ss_res, double& ss_osc) const noexcept {
    std::array<cd, 1 + max_nuisance> w{}, q{};
    for (int m = 0; m < modes_; ++m) {
      w[idx(m)] = cd(1.0, 0.0);
      q[idx(m)] = std::exp(cd(-p(sig(m)), p(sig(m) + 1)) / fs_);
    }
    const std::size_t n = y_.size();
    const double du = n > 1 ? 2.0 / static_cast<double>(n - 1) : 0.0;
    ss_signal = ss_res = ss_osc = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double u = -1.0 + du * static_cast<double>(i);
      double rest = y_[i] - (p(0) + p(1) * u + p(2) * u * u), shuffle = 0.0;
      for (int m = 0; m < modes_; ++m) {
        const double osc = p(sig(m) - 2) * w[idx(m)].real() + p(sig(m) - 1) * w[idx(m)].imag();
        if (m == 0) {
          shuffle = osc;
        } else {
          rest -= osc;
        }
        w[idx(m)] *= q[idx(m)];
      }
      ss_signal += rest * rest;
      ss_res += (rest - shuffle) * (rest - shuffle);
      ss_osc += shuffle * shuffle;
    }
  }

  static int sig(int mode) noexcept { return 3 + 4 * mode + 2; }

 private:
  static std::size_t idx(int m) noexcept { return static_cast<std::size_t>(m); }
  std::span<const double> y_;
  double fs_;
  int modes_;
  int np_;
};

// The linear parameters (trend, a and b of every mode) at fixed poles: the normal equations of
// the full problem restricted to those rows and columns.
bool solve_linear(const Lm& lm, PencilWorkspace& pw) noexcept {
  const int np = lm.params();
  pw.trial = pw.p;
  for (int i = 0; i < np; ++i) {
    if (i < 3 || (i - 3) % 4 < 2) pw.trial(i) = 0.0;
  }
  (void)lm.evaluate(pw.trial, &pw);
  // Freeze the pole rows: identity there, zero right-hand side.
  for (int i = 3; i < np; ++i) {
    if ((i - 3) % 4 < 2) continue;
    pw.jtj.row(i).setZero();
    pw.jtj.col(i).setZero();
    pw.jtj(i, i) = 1.0;
    pw.jtr(i) = 0.0;
  }
  pw.lm_ldlt.compute(pw.jtj);
  if (pw.lm_ldlt.info() != Eigen::Success) return false;
  pw.step = pw.lm_ldlt.solve(pw.jtr);
  pw.p = pw.trial + pw.step;
  return pw.p.allFinite();
}

Refined refine(std::span<const double> y, double fs, const ModePoles& init, int modes, int iterations,
               PencilWorkspace& pw) noexcept {
  Refined out;
  const Lm lm(y, fs, modes);
  const int np = lm.params();
  pw.p.setZero(np);
  for (int m = 0; m < modes; ++m) {
    pw.p(Lm::sig(m)) = init[static_cast<std::size_t>(m)].sigma_per_s;
    pw.p(Lm::sig(m) + 1) = init[static_cast<std::size_t>(m)].omega_rad_s;
  }
  if (!solve_linear(lm, pw)) return out;
  double lambda = 1e-3;
  double cost = lm.evaluate(pw.p, &pw);
  for (int it = 0; it < iterations; ++it) {
    out.iterations = it + 1;
    bool stepped = false, converged = false;
    while (lambda < 1e10) {
      pw.trial_a = pw.jtj;
      pw.trial_a.diagonal() += lambda * pw.jtj.diagonal().cwiseMax(1e-12);
      pw.lm_ldlt.compute(pw.trial_a);
      pw.step = pw.lm_ldlt.solve(pw.jtr);
      pw.trial = pw.p + pw.step;
      const double tc = pw.trial.allFinite() ? lm.evaluate(pw.trial, nullptr) : HUGE_VAL;
      if (tc < cost) {
        const int s0 = Lm::sig(0);
        converged = std::abs(pw.step(s0)) + std::abs(pw.step(s0 + 1)) <
                    1e-9 * (std::abs(pw.trial(s0)) + std::abs(pw.trial(s0 + 1)));
        pw.p = pw.trial;
        cost = tc;
        lambda = std::max(lambda * 0.3, 1e-12);
        stepped = true;
        break;
      }
      lambda *= 10.0;
    }
    if (!stepped || converged) break;
    cost = lm.evaluate(pw.p, &pw);
  }
  if (!pw.p.allFinite()) return out;
  double ss_signal = 0.0, ss_res = 0.0, ss_osc = 0.0;
  lm.sums(pw.p, ss_signal, ss_res, ss_osc);
  if (!(ss_signal > 0.0) || !(ss_osc > 0.0)) return out;
  for (int m = 0; m < modes; ++m) {
    out.poles[static_cast<std::size_t>(m)] = {pw.p(Lm::sig(m)), pw.p(Lm::sig(m) + 1),
                                              std::hypot(pw.p(Lm::sig(m) - 2), pw.p(Lm::sig(m) - 1))};
  }
  const int s0 = Lm::sig(0);
  out.ok = true;
  out.sigma = pw.p(s0);
  out.omega = pw.p(s0 + 1);
  out.amplitude = std::hypot(pw.p(s0 - 2), pw.p(s0 - 1));
  out.r2 = std::max(0.0, 1.0 - ss_res / ss_signal);
  out.residual_ratio = std::sqrt(ss_res / ss_osc);
  return out;
}

// Nuisance modes: the largest other decaying oscillatory poles, below 0.8 of the pencil's
// Nyquist (nearer, they are the boxcar's aliases) and at least a tenth of the shuffle's amplitude.
int pick_nuisance(const PencilPoles& poles, double rate_hz, std::array<int, max_nuisance>& out) noexcept {
  int n = 0;
  const double shuffle_amp = poles.best().amplitude;
  for (int k = 0; k < poles.count; ++k) {
    const Pole& p = poles.pole[static_cast<std::size_t>(k)];
    const bool usable = k != poles.shuffle && p.sigma_per_s > 0.0 && p.omega_rad_s < 0.8 * std::numbers::pi * rate_hz &&
                        p.amplitude >= 0.1 * shuffle_amp;
    if (!usable) continue;
    if (n < max_nuisance) {
      out[static_cast<std::size_t>(n++)] = k;
    } else {
      int weakest = 0;
      for (int j = 1; j < n; ++j) {
        if (poles.pole[static_cast<std::size_t>(out[static_cast<std::size_t>(j)])].amplitude <
            poles.pole[static_cast<std::size_t>(out[static_cast<std::size_t>(weakest)])].amplitude)
          weakest = j;
      }
      if (p.amplitude > poles.pole[static_cast<std::size_t>(out[static_cast<std::size_t>(weakest)])].amplitude)
        out[static_cast<std::size_t>(weakest)] = k;
    }
  }
  return n;
}

}  // namespace

namespace {

// One fit with the span starting at `start`. The scan (full == false) stops at the fit on the
// block averages, whose residual ratio scores the start; the final fit refines that solution at
// the full rate and adds the model-order consistency run.
ShuffleEstimate fit_at(const ShuffleConfig& c, ShuffleWorkspace& ws, std::span<const double> window, std::size_t start,
                       bool full) noexcept {
  ShuffleEstimate e;
  e.method = ShuffleMethod::pencil;
  const double fs = c.sample_rate_hz;
  const std::size_t n = window.size();
  const auto fit_n = static_cast<std::size_t>(std::lround(c.fit_s * fs));
  if (start >= n || n - start < fit_n / 2) {
    e.status = ShuffleStatus::too_short;
    return e;
  }
  const std::size_t span_n = std::min(fit_n, n - start);
  const std::span<const double> raw = window.subspan(start, span_n);
  e.start_s = static_cast<double>(start) / fs;
  e.span_s = static_cast<double>(span_n) / fs;
  // Normalise (conditioning only): zero mean, unit rms.
  double mean = 0.0;
  for (double v : raw) mean += v;
  mean /= static_cast<double>(span_n);
  double rms = 0.0;
  for (double v : raw) rms += (v - mean) * (v - mean);
  rms = std::sqrt(rms / static_cast<double>(span_n));
  if (!(rms > 0.0)) {
    e.status = ShuffleStatus::flat;
    return e;
  }
  std::span<double> y(ws.stage.data(), span_n);
  for (std::size_t i = 0; i < span_n; ++i) y[i] = (raw[i] - mean) / rms;
  // Block averages: a boxcar FIR, which moves no pole.
  const auto decim = static_cast<std::size_t>(std::max<long>(1, std::lround(fs / c.pencil_rate_hz)));
  const std::size_t n_dec = span_n / decim;
  for (std::size_t k = 0; k < n_dec; ++k) {
    double s = 0.0;
    for (std::size_t i = 0; i < decim; ++i) s += y[k * decim + i];
    ws.decimated[k] = s / static_cast<double>(decim);
  }
  const std::span<const double> z(ws.decimated.data(), n_dec);
  const double rate = fs / static_cast<double>(decim);
  // Pencil parameter L ~ N/3 of the nominal span, so the Gram size does not follow the window.
  const int gram = std::clamp(static_cast<int>(fit_n / decim / 3) + 1, c.model_order + 4, max_gram);
  const PencilPoles poles = pencil_poles(c, ws.pencil, z, rate, c.model_order, gram);
  if (!poles.found()) {
    e.status = ShuffleStatus::no_pole_in_band;
    return e;
  }
  std::array<int, max_nuisance> nuisance{};
  const int modes = 1 + pick_nuisance(poles, rate, nuisance);
  ModePoles init{};
  init[0] = poles.best();
  for (int m = 1; m < modes; ++m)
    init[static_cast<std::size_t>(m)] = poles.pole[static_cast<std::size_t>(nuisance[static_cast<std::size_t>(m - 1)])];
  // The scan only ranks starts: a few iterations suffice; the final fit converges fully.
  Refined r = refine(z, rate, init, modes, full ? c.refine_iterations : std::min(c.refine_iterations, 5), ws.pencil);
  if (full) {
    const PencilPoles check = pencil_poles(c, ws.pencil, z, rate, c.model_order + 2, std::max(gram, c.model_order + 6));
    // Consistency: the order M + 2 pole nearest the order M shuffle pole (a real mode survives a
    // change of order; a pole fitted to the forced response or to noise moves).
    e.order_spread = 1.0;
    for (int k = 0; k < check.count; ++k) {
      const double d =
          std::abs(check.pole[static_cast<std::size_t>(k)].omega_rad_s - init[0].omega_rad_s) / init[0].omega_rad_s;
      e.order_spread = std::min(e.order_spread, d);
    }
    const int iterations_dec = r.iterations;
    r = refine(y, fs, r.ok ? r.poles : init, modes, c.refine_iterations, ws.pencil);
    r.iterations += iterations_dec;
  }
  e.iterations = r.iterations;
  if (!r.ok) {
    e.status = ShuffleStatus::fit_diverged;
    return e;
  }
  e.freq_hz = r.omega / (2.0 * std::numbers::pi);
  e.zeta = r.sigma / std::hypot(r.sigma, r.omega);
  e.amplitude = r.amplitude * rms;
  e.r2 = r.r2;
  e.residual_ratio = r.residual_ratio;
  e.status = physical_status(c, e);
  if (e.status == ShuffleStatus::ok && e.r2 < c.min_quality) e.status = ShuffleStatus::poor_fit;
  if (e.status == ShuffleStatus::ok && full && e.order_spread > c.max_order_spread) {
    e.status = ShuffleStatus::inconsistent;
  }
  return e;
}

}  // namespace

namespace {

// Two neighbouring starts on the free decay give the same pole; a start inside the forced
// response gives a pole its neighbour does not reproduce.
bool agree(const ShuffleEstimate& a, const ShuffleEstimate& b) noexcept {
  return a.ok() && b.ok() && std::abs(a.freq_hz - b.freq_hz) <= 0.01 * a.freq_hz &&
         std::abs(a.zeta - b.zeta) <= 0.1 * a.zeta + 0.005;
}

}  // namespace

// Without an onset the span start is scanned over the search span in onset_step_s steps. While
// the torque still moves, the forced response breaks the free-decay model: the residual grows,
// and the pole found from one start is not found from the next. Once the decay has faded, noise
// dominates and the residual grows again. The start chosen is the one with the smallest residual
// ratio among those whose estimate its successor reproduces (the plateau); failing any such pair,
// the smallest residual ratio overall. The scan stops early once, 0.2 s past the best start, the
// ratio has doubled.
ShuffleEstimate run_pencil(const ShuffleConfig& c, ShuffleWorkspace& ws, std::span<const double> window) noexcept {
  const double fs = c.sample_rate_hz;
  const auto search_n = static_cast<std::size_t>(std::lround(c.search_s * fs));
  const auto step = static_cast<std::size_t>(std::max(1L, std::lround(c.onset_step_s * fs)));
  const auto settle = static_cast<std::size_t>(std::lround(0.2 * fs));
  std::size_t best_start = 0, any_start = 0;
  double best_rr = HUGE_VAL, any_rr = HUGE_VAL;
  bool have_best = false, have_any = false;
  ShuffleEstimate prev = fit_at(c, ws, window, 0, false);
  if (prev.ok()) {
    have_any = true;
    any_rr = prev.residual_ratio;
  }
  for (std::size_t start = step; start <= search_n; start += step) {
    const ShuffleEstimate e = fit_at(c, ws, window, start, false);
    if (e.status == ShuffleStatus::too_short) break;
    if (e.ok() && e.residual_ratio < any_rr) {
      have_any = true;
      any_rr = e.residual_ratio;
      any_start = start;
    }
    if (agree(prev, e) && prev.residual_ratio < best_rr) {
      have_best = true;
      best_rr = prev.residual_ratio;
      best_start = start - step;
    }
    if (have_best && start > best_start + settle && e.ok() && e.residual_ratio > 2.0 * best_rr) break;
    prev = e;
  }
  // No start gave an acceptable fit: report why at the first one.
  const std::size_t chosen = have_best ? best_start : (have_any ? any_start : 0);
  return fit_at(c, ws, window, chosen, true);
}

}  // namespace dl::estimate::detail
