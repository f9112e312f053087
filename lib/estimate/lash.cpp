// lash.cpp — reset integration of the relative speed, the lashleadlag contact-line search and the
// lashestimator lash and stiffness figures.
#include "estimate/lash.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "dsp/iir_design.hpp"
#include "dsp/sos.hpp"

namespace dl::estimate {

std::string_view to_string(LashStatus s) noexcept {
  switch (s) {
    case LashStatus::ok:
      return "ok";
    case LashStatus::not_configured:
      return "not_configured";
    case LashStatus::size_mismatch:
      return "size_mismatch";
    case LashStatus::too_short:
      return "too_short";
    case LashStatus::nonfinite_input:
      return "nonfinite_input";
    case LashStatus::no_reversal:
      return "no_reversal";
    case LashStatus::no_overshoot:
      return "no_overshoot";
    case LashStatus::no_coast_contact:
      return "no_coast_contact";
    case LashStatus::no_drive_contact:
      return "no_drive_contact";
    case LashStatus::poor_fit:
      return "poor_fit";
    case LashStatus::stiffness_out_of_range:
      return "stiffness_out_of_range";
    case LashStatus::bad_order:
      return "bad_order";
    case LashStatus::too_uncertain:
      return "too_uncertain";
  }
  return "?";
}

struct LashEstimator::Workspace {
  dsp::SosCoefficients lowpass{};
  std::vector<double> up, down, torque, theta, scratch;
  std::size_t n_max = 0;
  std::size_t n = 0;  // samples of the last estimate's traces (0: none)
  std::size_t bias_n = 0, pre_n = 0, range_max_n = 0, min_region = 0;
  double residual_gain = 1.0;  // white-noise power of x - filtfilt(x) per unit input power
  double dof_ratio = 1.0;      // independent samples per sample after the low-pass
};

LashEstimator::LashEstimator() = default;
LashEstimator::~LashEstimator() = default;
LashEstimator::LashEstimator(LashEstimator&&) noexcept = default;
LashEstimator& LashEstimator::operator=(LashEstimator&&) noexcept = default;

namespace {

std::string_view check(const LashConfig& c) {
  if (!(c.sample_rate_hz > 0.0 && c.sample_rate_hz <= 20000.0)) return "sample_rate_hz must be in (0, 20000]";
  if (!(c.max_window_s > 0.0 && c.max_window_s <= 30.0)) return "max_window_s must be in (0, 30]";
  if (!(c.lowpass_hz > 0.0 && c.lowpass_hz < c.sample_rate_hz / 2.0)) return "lowpass_hz must be in (0, fs/2)";
  if (c.lowpass_order < 1 || c.lowpass_order > 16) return "lowpass_order must be in [1, 16]";
  if (!(c.lowpass_atten_db > 0.0)) return "lowpass_atten_db must be > 0";
  if (!(c.bias_s >= 0.0 && c.range_pre_s > 0.0 && c.range_max_s > 0.0))
    return "bias_s >= 0, range_pre_s > 0, range_max_s > 0";
  if (!(c.bias_s + c.range_pre_s + c.range_max_s < c.max_window_s))
    return "bias_s + range_pre_s + range_max_s must be < max_window_s";
  if (!(c.coast_from > c.coast_to && c.coast_to > 0.0 && c.coast_from <= 1.0)) return "0 < coast_to < coast_from <= 1";
  if (!(c.drive_from > 0.0 && c.drive_from < 1.0)) return "drive_from must be in (0, 1)";
  if (c.min_region_samples < 3) return "min_region_samples must be >= 3";
  if (!std::isfinite(c.crossing_torque_nm)) return "crossing_torque_nm must be finite";
  if (!(c.k_min_nm_per_deg > 0.0 && c.k_min_nm_per_deg < c.k_max_nm_per_deg))
    return "0 < k_min_nm_per_deg < k_max_nm_per_deg";
  if (!(c.r2_accept >= 0.0 && c.r2_accept <= 1.0)) return "r2_accept must be in [0, 1]";
  if (!(c.max_rel_sigma > 0.0 && c.max_rel_sigma <= 10.0)) return "max_rel_sigma must be in (0, 10]";
  if (!(c.sigma_scale_floor_deg >= 0.0 && c.sigma_scale_floor_deg <= 30.0))
    return "sigma_scale_floor_deg must be in [0, 30]";
  if (!(c.zero_sigmas >= 0.0 && c.zero_sigmas <= 10.0)) return "zero_sigmas must be in [0, 10]";
  return {};
}

std::size_t samples(double s, double fs) noexcept { return static_cast<std::size_t>(std::lround(s * fs)); }

// sum (delta - h)^2 of the zero-phase filter's impulse response h, from an impulse mid-buffer:
// the fraction of white-noise power left in x - filtfilt(x), to scale the residual back up.
double residual_gain(const dsp::SosCoefficients& sos, std::size_t n, std::vector<double>& scratch) {
  std::vector<double> x(n, 0.0), y(n, 0.0);
  x[n / 2] = 1.0;
  if (dsp::sosfiltfilt(sos, x, y, scratch) != dsp::FiltfiltStatus::ok) return 1.0;
  double g = 0.0;
  for (std::size_t i = 0; i < n; ++i) g += (x[i] - y[i]) * (x[i] - y[i]);
  return g > 1e-6 ? g : 1.0;
}

}  // namespace

bool LashEstimator::configure(const LashConfig& config, std::string_view* error) {
  configured_ = false;
  std::string_view why = check(config);
  auto ws = std::make_unique<Workspace>();
  if (why.empty()) {
    const dsp::FilterSpec spec{dsp::FilterFamily::chebyshev2, dsp::FilterBand::lowpass, config.lowpass_order,
                               config.sample_rate_hz,         config.lowpass_hz,        0.0,
                               config.lowpass_atten_db};
    const dsp::DesignResult d = dsp::design_iir(spec);
    if (!d.ok()) {
      why = "low-pass design failed";
    } else {
      ws->lowpass = d.sos;
    }
  }
  if (!why.empty()) {
    if (error != nullptr) *error = why;
    ws_.reset();
    return false;
  }
  const double fs = config.sample_rate_hz;
  ws->n_max = samples(config.max_window_s, fs);
  for (auto* v : {&ws->up, &ws->down, &ws->torque, &ws->theta}) v->assign(ws->n_max, 0.0);
  ws->scratch.assign(dsp::sosfiltfilt_scratch_size(ws->n_max, dsp::sosfiltfilt_default_padlen(ws->lowpass)), 0.0);
  ws->bias_n = samples(config.bias_s, fs);
  ws->pre_n = samples(config.range_pre_s, fs);
  ws->range_max_n = samples(config.range_max_s, fs);
  ws->min_region = static_cast<std::size_t>(config.min_region_samples);
  ws->residual_gain = residual_gain(ws->lowpass, ws->n_max, ws->scratch);
  ws->dof_ratio = std::min(1.0, 2.0 * config.lowpass_hz / fs);
  config_ = config;
  ws_ = std::move(ws);
  configured_ = true;
  return true;
}

std::size_t LashEstimator::pre_trigger_samples() const noexcept { return configured_ ? ws_->bias_n + ws_->pre_n : 0; }

std::span<const double> LashEstimator::displacement_deg() const noexcept {
  return configured_ ? std::span<const double>(ws_->theta.data(), ws_->n) : std::span<const double>{};
}

std::span<const double> LashEstimator::filtered_torque_nm() const noexcept {
  return configured_ ? std::span<const double>(ws_->torque.data(), ws_->n) : std::span<const double>{};
}

namespace {

struct Line {
  double slope = 0.0, intercept = 0.0, r2 = 0.0, intercept_se = 0.0;
  bool valid = false;
};

// polyfit(x, y, 1) and corrcoef(x, y)² over [begin, end), with x shifted by `x_offset`; the
// intercept's standard error counts dof_ratio * n independent samples (residuals of filtered
// signals are correlated over about 1 / (2 f_c)).
Line fit(std::span<const double> x, std::span<const double> y, std::size_t begin, std::size_t end, double x_offset,
         double dof_ratio) noexcept {
  Line l;
  if (end <= begin + 1) return l;
  const auto n = static_cast<double>(end - begin);
  double mx = 0.0, my = 0.0;
  for (std::size_t i = begin; i < end; ++i) {
    mx += x[i] - x_offset;
    my += y[i];
  }
  mx /= n;
  my /= n;
  double sxx = 0.0, syy = 0.0, sxy = 0.0;
  for (std::size_t i = begin; i < end; ++i) {
    const double dx = x[i] - x_offset - mx, dy = y[i] - my;
    sxx += dx * dx;
    syy += dy * dy;
    sxy += dx * dy;
  }
  if (!(sxx > 0.0) || !(syy > 0.0)) return l;
  l.slope = sxy / sxx;
  l.intercept = my - l.slope * mx;
  l.r2 = sxy * sxy / (sxx * syy);
  const double n_eff = std::max(3.0, dof_ratio * n);
  const double s2 = std::max(0.0, syy - l.slope * sxy) / n * n_eff / (n_eff - 2.0);  // per sample
  l.intercept_se = std::sqrt(s2 * (1.0 / n_eff + mx * mx / (sxx / n * n_eff)));
  l.valid = true;
  return l;
}

}  // namespace

LashEstimate LashEstimator::estimate(const LashWindow& w) noexcept {
  LashEstimate e;
  if (!configured_) return e;
  Workspace& ws = *ws_;
  ws.n = 0;
  const std::size_t n = w.upstream_rpm.size();
  if (w.downstream_rpm.size() != n || w.torque_nm.size() != n) {
    e.status = LashStatus::size_mismatch;
    return e;
  }
  if (n > ws.n_max || w.trigger >= n) {
    e.status = LashStatus::too_short;
    return e;
  }
  const auto finite = [](std::span<const double> s) {
    return std::all_of(s.begin(), s.end(), [](double v) { return std::isfinite(v); });
  };
  if (!finite(w.upstream_rpm) || !finite(w.downstream_rpm) || !finite(w.torque_nm)) {
    e.status = LashStatus::nonfinite_input;
    return e;
  }
  const std::span<double> up(ws.up.data(), n), down(ws.down.data(), n), tq(ws.torque.data(), n),
      theta(ws.theta.data(), n);
  if (dsp::sosfiltfilt(ws.lowpass, w.upstream_rpm, up, ws.scratch) != dsp::FiltfiltStatus::ok ||
      dsp::sosfiltfilt(ws.lowpass, w.downstream_rpm, down, ws.scratch) != dsp::FiltfiltStatus::ok ||
      dsp::sosfiltfilt(ws.lowpass, w.torque_nm, tq, ws.scratch) != dsp::FiltfiltStatus::ok) {
    e.status = LashStatus::too_short;
    return e;
  }
  // The torque reversal (torqtrig): the first upward crossing of the threshold after the trigger.
  const std::size_t last = std::min(n - 1, w.trigger + ws.range_max_n);
  std::size_t rev = 0;
  for (std::size_t i = std::max<std::size_t>(w.trigger, 1); i <= last && rev == 0; ++i) {
    if (tq[i - 1] < config_.crossing_torque_nm && tq[i] >= config_.crossing_torque_nm) rev = i;
  }
  if (rev == 0) {
    e.status = LashStatus::no_reversal;
    return e;
  }
  e.reversal = rev;
  if (rev < ws.bias_n + ws.pre_n || rev + ws.min_region >= n) {
    e.status = LashStatus::too_short;
    return e;
  }
  const std::size_t begin = rev - ws.pre_n;
  e.range_begin = begin;
  ws.n = n;
  integrate(begin);
  // The loading branch ends at the first overshoot of the displacement (lashestimator) or of the
  // torque, whichever comes first: past either, unloading (hysteresis) would join the drive line.
  const std::size_t stop = std::min(n - 1, rev + ws.range_max_n);
  const std::size_t end_theta = overshoot(theta, rev, stop);
  // The torque's own peak is looked for once half the displacement is travelled: in the free play
  // the torque carries small inertial bumps that are no peak of the loading.
  std::size_t half = rev;
  if (end_theta > 0) {
    while (half < end_theta && theta[half] < theta[rev] + 0.5 * (theta[end_theta] - theta[rev])) ++half;
  }
  const std::size_t end_torque = end_theta > 0 ? overshoot(tq, half, stop) : 0;
  const std::size_t end = end_theta == 0 ? 0 : (end_torque == 0 ? end_theta : std::min(end_theta, end_torque));
  if (end == 0) {
    e.status = LashStatus::no_overshoot;
    return e;
  }
  e.range_end = end + 1;
  fit_regions(e);
  if (e.coast.size() > 0 && e.drive.size() > 0) {
    uncertainty(w, e);
    if (e.status == LashStatus::bad_order && e.lash_deg >= -config_.zero_sigmas * e.lash_sigma_deg)
      e.status = LashStatus::ok;  // consistent with no lash at all
    const double scale = std::max(std::abs(e.lash_deg), config_.sigma_scale_floor_deg);
    if (e.ok() && e.lash_sigma_deg > config_.max_rel_sigma * scale) e.status = LashStatus::too_uncertain;
  }
  return e;
}

// Relative speed in deg/s less its pre-event mean (a sensor or slip bias that would wind up),
// integrated (trapezoidal) with zero at `begin`, both ways from there.
void LashEstimator::integrate(std::size_t begin) noexcept {
  Workspace& ws = *ws_;
  const double rpm_to_deg_s = 6.0;
  double bias = 0.0;
  for (std::size_t i = begin - ws.bias_n; i < begin; ++i) bias += ws.up[i] - ws.down[i];
  bias = ws.bias_n > 0 ? bias / static_cast<double>(ws.bias_n) : 0.0;
  const double half_dt = 0.5 / config_.sample_rate_hz;
  const auto rate = [&](std::size_t i) { return (ws.up[i] - ws.down[i] - bias) * rpm_to_deg_s; };
  std::vector<double>& theta = ws.theta;
  theta[begin] = 0.0;
  for (std::size_t i = begin + 1; i < ws.n; ++i) theta[i] = theta[i - 1] + half_dt * (rate(i - 1) + rate(i));
  for (std::size_t i = begin; i-- > 0;) theta[i] = theta[i + 1] - half_dt * (rate(i) + rate(i + 1));
}

// The first maximum of `x` after the reversal: the running maximum once x has fallen back by 3 %
// of its rise; failing that, the largest value up to `last`. 0 when x never rises.
std::size_t LashEstimator::overshoot(std::span<const double> x, std::size_t rev, std::size_t last) noexcept {
  std::size_t peak = rev;
  for (std::size_t i = rev + 1; i <= last; ++i) {
    if (x[i] > x[peak]) peak = i;
    const double rise = x[peak] - x[rev];
    if (rise > 0.0 && x[i] < x[peak] - 0.03 * rise) return peak;
  }
  return x[peak] > x[rev] ? peak : 0;
}

// Coast and drive regions by torque level, the free-play offset, the two lines and the checks.
void LashEstimator::fit_regions(LashEstimate& e) const noexcept {
  const Workspace& ws = *ws_;
  const std::span<const double> tq(ws.torque.data(), ws.n), theta(ws.theta.data(), ws.n);
  double t0 = 0.0;
  for (std::size_t i = e.range_begin - ws.bias_n; i < e.range_begin; ++i) t0 += tq[i];
  t0 = ws.bias_n > 0 ? t0 / static_cast<double>(ws.bias_n) : tq[e.range_begin];
  const std::size_t peak = e.range_end - 1;
  const double tp = tq[peak];
  e.pre_torque_nm = t0;
  e.peak_torque_nm = tp;
  // Coast: walking back from the reversal, past the near-zero torque, through the coast band.
  std::size_t cb = e.reversal, ce = e.reversal;
  if (t0 < 0.0) {
    while (ce > e.range_begin && tq[ce - 1] > config_.coast_to * t0) --ce;
    cb = ce;
    while (cb > e.range_begin && tq[cb - 1] >= config_.coast_from * t0 && tq[cb - 1] <= config_.coast_to * t0) --cb;
  }
  if (ce - cb < ws.min_region) {
    e.status = LashStatus::no_coast_contact;
    return;
  }
  // Drive: walking back from the overshoot while the torque stays above drive_from * Tp.
  std::size_t db = peak + 1;
  if (tp > 0.0) {
    while (db > e.reversal && tq[db - 1] >= config_.drive_from * tp) --db;
  }
  if (peak + 1 - db < ws.min_region) {
    e.status = LashStatus::no_drive_contact;
    return;
  }
  // Free play: the middle half of the displacement travelled between the two regions.
  const double ta = theta[ce], span = theta[db] - theta[ce];
  double offset = 0.0;
  std::size_t count = 0;
  for (std::size_t i = ce; i < db; ++i) {
    if (theta[i] >= ta + 0.25 * span && theta[i] <= ta + 0.75 * span) {
      offset += tq[i];
      ++count;
    }
  }
  e.torque_offset_nm = count > 0 ? offset / static_cast<double>(count) : 0.0;
  const Line lc = fit(tq, theta, cb, ce, e.torque_offset_nm, ws.dof_ratio),
             ld = fit(tq, theta, db, peak + 1, e.torque_offset_nm, ws.dof_ratio);
  e.coast = {cb, ce, lc.slope, lc.intercept, lc.r2, lc.intercept_se};
  e.drive = {db, peak + 1, ld.slope, ld.intercept, ld.r2, ld.intercept_se};
  e.k_coast_nm_per_deg = lc.slope != 0.0 ? 1.0 / lc.slope : 0.0;
  e.k_drive_nm_per_deg = ld.slope != 0.0 ? 1.0 / ld.slope : 0.0;
  e.lash_deg = ld.intercept - lc.intercept;
  const auto k_ok = [this](double k) { return k >= config_.k_min_nm_per_deg && k <= config_.k_max_nm_per_deg; };
  if (!lc.valid || !ld.valid || lc.r2 < config_.r2_accept || ld.r2 < config_.r2_accept) {
    e.status = LashStatus::poor_fit;
  } else if (!k_ok(e.k_coast_nm_per_deg) || !k_ok(e.k_drive_nm_per_deg)) {
    e.status = LashStatus::stiffness_out_of_range;
  } else if (!(e.lash_deg > 0.0)) {
    e.status = LashStatus::bad_order;
  } else {
    e.status = LashStatus::ok;
  }
}

// Design note step 9: the walk of the integrated speed noise over the traverse and the bias, and
// the two intercepts' standard errors, in quadrature.
void LashEstimator::uncertainty(const LashWindow& w, LashEstimate& e) const noexcept {
  const Workspace& ws = *ws_;
  double ss = 0.0;
  const std::size_t from = e.range_begin - ws.bias_n;
  for (std::size_t i = from; i < e.range_end; ++i) {
    const double r = (w.upstream_rpm[i] - w.downstream_rpm[i]) - (ws.up[i] - ws.down[i]);
    ss += r * r;
  }
  const double sigma_v = std::sqrt(ss / static_cast<double>(e.range_end - from) / ws.residual_gain);
  // lash = sum_k c_k theta_k with c the drive intercept's least-squares weights less the coast's
  // (sum c = 0). With theta a random walk of steps e_m, lash noise = sum_m e_m C_m, C_m the tail
  // sum of c from m: the walk's variance is step^2 sum C_m^2, exact for any region shapes. A bias
  // error b tilts theta by b (k - begin): it adds step^2 / B (sum_k c_k k)^2; sum c_k k is the
  // traverse N between the two intercepts' effective positions.
  const std::span<const double> tq(ws.torque.data(), ws.n);
  const auto weight = [&](const LashRegion& r, std::size_t k) {
    double mx = 0.0, sxx = 0.0;
    for (std::size_t i = r.begin; i < r.end; ++i) mx += tq[i] - e.torque_offset_nm;
    mx /= static_cast<double>(r.size());
    for (std::size_t i = r.begin; i < r.end; ++i)
      sxx += (tq[i] - e.torque_offset_nm - mx) * (tq[i] - e.torque_offset_nm - mx);
    return 1.0 / static_cast<double>(r.size()) - mx * (tq[k] - e.torque_offset_nm - mx) / sxx;
  };
  double tail = 0.0, walk = 0.0, traverse = 0.0;
  for (std::size_t k = e.drive.end; k-- > e.coast.begin;) {
    double c = 0.0;
    if (k >= e.drive.begin && k < e.drive.end) c += weight(e.drive, k);
    if (k >= e.coast.begin && k < e.coast.end) c -= weight(e.coast, k);
    tail += c;
    walk += tail * tail;
    traverse += c * static_cast<double>(k - e.coast.begin);
  }
  walk -= tail * tail;  // C at the first coast sample is sum c = 0 up to rounding: no step before it
  const double step_deg = 6.0 * sigma_v / config_.sample_rate_hz;  // one sample's angle noise
  const double bias_term = ws.bias_n > 0 ? traverse * traverse / static_cast<double>(ws.bias_n) : 0.0;
  e.speed_noise_rpm = sigma_v;
  e.traverse_samples = traverse;
  e.walk_sigma_deg = step_deg * std::sqrt(std::max(0.0, walk) + bias_term);
  e.fit_sigma_deg = std::hypot(e.coast.intercept_se_deg, e.drive.intercept_se_deg);
  // A counted speed integrates to the true angle within one count: each intercept carries an
  // error uniform over one count, independent of the other's (design note step 9 (c)).
  e.count_sigma_deg = w.downstream_count_deg > 0.0 ? w.downstream_count_deg / std::sqrt(6.0) : 0.0;
  e.lash_sigma_deg = std::hypot(std::hypot(e.walk_sigma_deg, e.fit_sigma_deg), e.count_sigma_deg);
}

}  // namespace dl::estimate
