// lag.cpp — the cross-correlation of relative speed and torque derivative where the lash is closed,
// and the per-recording median of the per-event lags.
#include "estimate/lag.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "dsp/iir_design.hpp"
#include "dsp/sos.hpp"

namespace dl::estimate {

std::string_view to_string(LagStatus s) noexcept {
  switch (s) {
    case LagStatus::ok:
      return "ok";
    case LagStatus::not_configured:
      return "not_configured";
    case LagStatus::size_mismatch:
      return "size_mismatch";
    case LagStatus::too_long:
      return "too_long";
    case LagStatus::nonfinite_input:
      return "nonfinite_input";
    case LagStatus::too_little_contact:
      return "too_little_contact";
    case LagStatus::no_motion:
      return "no_motion";
    case LagStatus::weak_correlation:
      return "weak_correlation";
    case LagStatus::at_search_edge:
      return "at_search_edge";
  }
  return "?";
}

struct LagEstimator::Workspace {
  dsp::SosCoefficients lowpass{};
  std::vector<double> bridged, speed, torque, deriv, scratch;
  std::vector<std::uint8_t> contact;
  std::size_t n_max = 0, n = 0, padlen = 0;
  long max_lag = 1;
  std::size_t guard = 0, min_contact = 0;
  std::size_t span_begin = 0, span_end = 0;  // the analysed span, clamped
  std::vector<double> c;                     // correlation by lag, -max_lag - 1 .. max_lag + 1
};

LagEstimator::LagEstimator() = default;
LagEstimator::~LagEstimator() = default;
LagEstimator::LagEstimator(LagEstimator&&) noexcept = default;
LagEstimator& LagEstimator::operator=(LagEstimator&&) noexcept = default;

namespace {

std::string_view check(const LagConfig& c) {
  if (!(c.sample_rate_hz > 0.0 && c.sample_rate_hz <= 20000.0)) return "sample_rate_hz must be in (0, 20000]";
  if (!(c.max_window_s > 0.0 && c.max_window_s <= 30.0)) return "max_window_s must be in (0, 30]";
  if (!(c.max_lag_s > 0.0 && c.max_lag_s <= 0.5)) return "max_lag_s must be in (0, 0.5]";
  if (!(c.max_lag_s * c.sample_rate_hz >= 2.0)) return "max_lag_s must span at least two samples";
  if (!(c.lowpass_hz > 0.0 && c.lowpass_hz < c.sample_rate_hz / 2.0)) return "lowpass_hz must be in (0, fs/2)";
  if (c.lowpass_order < 1 || c.lowpass_order > 8) return "lowpass_order must be in [1, 8]";
  if (!(c.guard_s >= 0.0 && c.guard_s <= 1.0)) return "guard_s must be in [0, 1]";
  if (!(c.min_contact_s > 0.0 && c.min_contact_s < c.max_window_s)) return "min_contact_s must be in (0, max_window_s)";
  if (!(c.min_correlation >= 0.0 && c.min_correlation <= 1.0)) return "min_correlation must be in [0, 1]";
  return {};
}

std::size_t samples(double s, double fs) noexcept { return static_cast<std::size_t>(std::lround(s * fs)); }

}  // namespace

bool LagEstimator::configure(const LagConfig& config, std::string_view* error) {
  configured_ = false;
  std::string_view why = check(config);
  auto ws = std::make_unique<Workspace>();
  if (why.empty()) {
    const dsp::FilterSpec spec{dsp::FilterFamily::butterworth, dsp::FilterBand::lowpass, config.lowpass_order,
                               config.sample_rate_hz, config.lowpass_hz};
    const dsp::DesignResult d = dsp::design_iir(spec);
    if (d.ok()) {
      ws->lowpass = d.sos;
    } else {
      why = "low-pass design failed";
    }
  }
  if (!why.empty()) {
    if (error != nullptr) *error = why;
    ws_.reset();
    return false;
  }
  const double fs = config.sample_rate_hz;
  ws->n_max = samples(config.max_window_s, fs);
  for (auto* v : {&ws->bridged, &ws->speed, &ws->torque, &ws->deriv}) v->assign(ws->n_max, 0.0);
  ws->contact.assign(ws->n_max, 0);
  ws->padlen = dsp::sosfiltfilt_default_padlen(ws->lowpass);
  ws->scratch.assign(dsp::sosfiltfilt_scratch_size(ws->n_max, ws->padlen), 0.0);
  ws->max_lag = static_cast<long>(samples(config.max_lag_s, fs));
  ws->c.assign(static_cast<std::size_t>(2 * ws->max_lag + 3), 0.0);
  ws->guard = samples(config.guard_s, fs);
  ws->min_contact = std::max<std::size_t>(3, samples(config.min_contact_s, fs));
  config_ = config;
  ws_ = std::move(ws);
  configured_ = true;
  return true;
}

// Marks the samples in contact on the torque's time base: the analysed span less the guarded
// traverse and the two end samples, which have no central difference.
std::size_t LagEstimator::build_mask(const LagWindow& w, std::size_t n) noexcept {
  Workspace& ws = *ws_;
  ws.span_begin = std::max<std::size_t>(w.begin, 1);
  ws.span_end = std::min(w.end == 0 ? n : w.end, n - 1);
  const bool traverse = w.traverse_end > w.traverse_begin;
  const std::size_t cut_begin = traverse ? w.traverse_begin - std::min(w.traverse_begin, ws.guard) : 0;
  const std::size_t cut_end = traverse ? w.traverse_end + ws.guard : 0;
  std::size_t count = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const bool in = i >= ws.span_begin && i < ws.span_end && (i < cut_begin || i >= cut_end);
    ws.contact[i] = in ? 1 : 0;
    count += in ? 1 : 0;
  }
  return count;
}

// The relative speed for a trial lag, low-passed: its own traverse lies `lag` after the torque's,
// and that stretch is first replaced by a straight line between its ends. The free travel is a
// pulse several times the contact signal; left in, the low-pass would spread it into the contact
// on either side (by about 1 / lowpass_hz), where the mask keeps what it touches.
bool LagEstimator::filter_speed(const LagWindow& w, long lag) noexcept {
  Workspace& ws = *ws_;
  const auto n = static_cast<long>(ws.n);
  std::copy(w.relative_rpm.begin(), w.relative_rpm.end(), ws.bridged.begin());
  const long b = std::max(1L, static_cast<long>(w.traverse_begin) + lag);
  const long e = std::min(n - 1, static_cast<long>(w.traverse_end) + lag);
  if (w.traverse_end > w.traverse_begin && e > b) {
    const auto ub = static_cast<std::size_t>(b), ue = static_cast<std::size_t>(e);
    const double from = w.relative_rpm[ub - 1], to = w.relative_rpm[ue];
    const auto span = static_cast<double>(ue - ub + 1);
    for (std::size_t i = ub; i < ue; ++i) ws.bridged[i] = from + (to - from) * static_cast<double>(i - ub + 1) / span;
  }
  const std::span<const double> x(ws.bridged.data(), ws.n);
  return dsp::sosfiltfilt(ws.lowpass, x, std::span<double>(ws.speed.data(), ws.n), ws.scratch) ==
         dsp::FiltfiltStatus::ok;
}

// Both signals vary where in contact (the speed as filtered last), beyond the filter's rounding
// of a constant.
bool LagEstimator::moving() const noexcept {
  const Workspace& ws = *ws_;
  Welford v, d;
  double mv = 0.0, md = 0.0;
  for (std::size_t i = 0; i < ws.n; ++i) {
    if (ws.contact[i] == 0) continue;
    v.add(ws.speed[i]);
    d.add(ws.deriv[i]);
    mv = std::max(mv, std::abs(ws.speed[i]));
    md = std::max(md, std::abs(ws.deriv[i]));
  }
  const double floor = 1e-9;  // relative: a constant comes out of the filter equal to ~1e-15
  return v.stddev() > floor * (1.0 + mv) && d.stddev() > floor * (1.0 + md);
}

// Pearson's correlation of speed[i + lag] with deriv[i] over the i in contact whose partner lies in
// the analysed span (the partner is then outside the speed's traverse too).
double LagEstimator::correlation(const LagWindow& w, long lag) noexcept {
  if (!filter_speed(w, lag)) return 0.0;
  const Workspace& ws = *ws_;
  const auto lo = static_cast<long>(ws.span_begin), hi = static_cast<long>(ws.span_end);
  double n = 0.0, sx = 0.0, sy = 0.0, sxy = 0.0, sxx = 0.0, syy = 0.0;
  for (long i = std::max(lo, lo - lag); i < std::min(hi, hi - lag); ++i) {
    const auto b = static_cast<std::size_t>(i);
    if (ws.contact[b] == 0) continue;
    const double x = ws.speed[static_cast<std::size_t>(i + lag)], y = ws.deriv[b];
    n += 1.0;
    sx += x;
    sy += y;
    sxy += x * y;
    sxx += x * x;
    syy += y * y;
  }
  if (n < 3.0) return 0.0;
  const double cxy = sxy - sx * sy / n, cxx = sxx - sx * sx / n, cyy = syy - sy * sy / n;
  return cxx > 0.0 && cyy > 0.0 ? cxy / std::sqrt(cxx * cyy) : 0.0;
}

LagEstimate LagEstimator::estimate(const LagWindow& w) noexcept {
  LagEstimate e;
  if (!configured_) return e;
  Workspace& ws = *ws_;
  const std::size_t n = w.relative_rpm.size();
  if (w.torque_nm.size() != n) {
    e.status = LagStatus::size_mismatch;
    return e;
  }
  if (n > ws.n_max || n <= ws.padlen + 2) {
    e.status = LagStatus::too_long;
    return e;
  }
  const auto finite = [](std::span<const double> s) {
    return std::all_of(s.begin(), s.end(), [](double v) { return std::isfinite(v); });
  };
  if (!finite(w.relative_rpm) || !finite(w.torque_nm)) {
    e.status = LagStatus::nonfinite_input;
    return e;
  }
  ws.n = n;
  const std::span<double> tq(ws.torque.data(), n);
  if (dsp::sosfiltfilt(ws.lowpass, w.torque_nm, tq, ws.scratch) != dsp::FiltfiltStatus::ok || !filter_speed(w, 0)) {
    e.status = LagStatus::too_long;
    return e;
  }
  const double half_fs = 0.5 * config_.sample_rate_hz;
  ws.deriv[0] = ws.deriv[n - 1] = 0.0;
  for (std::size_t i = 1; i + 1 < n; ++i) ws.deriv[i] = (tq[i + 1] - tq[i - 1]) * half_fs;
  e.contact_samples = build_mask(w, n);
  if (e.contact_samples < ws.min_contact) {
    e.status = LagStatus::too_little_contact;
    return e;
  }
  if (!moving()) {
    e.status = LagStatus::no_motion;
    return e;
  }
  peak(w, e);
  return e;
}

// The largest correlation within the search range, refined by a parabola through it and its
// neighbours (the correlation of band-limited signals is smooth over a sample, so this resolves a
// fraction of one), and the verdict.
void LagEstimator::peak(const LagWindow& w, LagEstimate& e) noexcept {
  Workspace& ws = *ws_;
  const long m = ws.max_lag;
  for (long lag = -m - 1; lag <= m + 1; ++lag) ws.c[static_cast<std::size_t>(lag + m + 1)] = correlation(w, lag);
  const auto c = [&](long lag) { return ws.c[static_cast<std::size_t>(lag + m + 1)]; };
  long best = -m;
  for (long lag = -m; lag <= m; ++lag) {
    if (c(lag) > c(best)) best = lag;
  }
  const double cm = c(best - 1), c0 = c(best), cp = c(best + 1);
  const double curvature = cm - 2.0 * c0 + cp;
  const double delta = curvature < 0.0 ? std::clamp(0.5 * (cm - cp) / curvature, -0.5, 0.5) : 0.0;
  e.lag_s = (static_cast<double>(best) + delta) / config_.sample_rate_hz;
  e.correlation = c0 - 0.25 * (cm - cp) * delta;
  if (e.correlation < config_.min_correlation) {
    e.status = LagStatus::weak_correlation;
  } else if (best == -m || best == m) {
    e.status = LagStatus::at_search_edge;
  } else {
    e.status = LagStatus::ok;
  }
}

// ---- per recording ----

bool LagStats::add(double lag_s) noexcept {
  if (!std::isfinite(lag_s)) return false;
  v_[next_] = lag_s;
  next_ = (next_ + 1) % capacity;
  n_ = std::min(n_ + 1, capacity);
  return true;
}

LagSummary LagStats::summary(std::size_t min_events) const noexcept {
  LagSummary out;
  out.stored = n_;
  std::array<bool, capacity> keep{};
  std::array<double, capacity> scratch{};
  const std::size_t kept = mad_screen(v_.data(), n_, 5.0, keep.data(), scratch.data());  // its floor: 5, or 8 below 8
  out.used = kept;
  if (kept == 0) return out;
  std::array<double, capacity> sorted{};
  std::size_t m = 0;
  Welford spread;
  for (std::size_t i = 0; i < n_; ++i) {
    if (!keep[i]) continue;
    sorted[m++] = v_[i];
    spread.add(v_[i]);
  }
  std::sort(sorted.begin(), sorted.begin() + static_cast<long>(m));
  out.median_s = m % 2 == 1 ? sorted[m / 2] : 0.5 * (sorted[m / 2 - 1] + sorted[m / 2]);
  out.std_s = spread.stddev();
  if (kept < std::max<std::size_t>(2, min_events)) return out;
  const double half =
      t975(kept - 1) * std::sqrt(std::numbers::pi / 2.0) * out.std_s / std::sqrt(static_cast<double>(kept));
  out.ci95_s = {true, out.median_s - half, out.median_s + half};
  return out;
}

}  // namespace dl::estimate
