#include "detect/metrics.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <span>

namespace dl::detect {
namespace {

bool usable(const EventWindow& w, const DetectorConfig& config, WindowSignal s) noexcept {
  return w.present[index(s)] && w.invalid[index(s)] <= config.max_invalid_samples;
}

// The end of the metric window after the trigger.
std::size_t metric_end(const EventWindow& w, const DetectorConfig& config) noexcept {
  return std::min(w.size, w.trigger + grid_samples(config.metric_window_s, config.sample_rate_hz));
}

// A filtered signal of the window, when it is usable and the filter accepts it.
std::optional<std::span<const double>> filtered(const EventWindow& w, MetricContext m, const dsp::SosCoefficients& sos,
                                                WindowSignal s) noexcept {
  if (!usable(w, m.config, s)) return std::nullopt;
  return m.filters.run(sos, w[s], m.filter_failures);
}

// 10-90 % slope from the pre-trigger level to the extreme after the trigger (signed, per second).
Metric ramp_rate(std::span<const double> x, std::size_t base_begin, std::size_t trigger, std::size_t end, bool falling,
                 double min_delta, double fs) noexcept {
  if (end <= trigger + 1 || trigger <= base_begin) return {};
  double base = 0.0;
  for (std::size_t i = base_begin; i < trigger; ++i) base += x[i];
  base /= static_cast<double>(trigger - base_begin);
  std::size_t k = trigger;
  for (std::size_t i = trigger; i < end; ++i) {
    if (falling ? x[i] < x[k] : x[i] > x[k]) k = i;
  }
  const double delta = x[k] - base;
  if (std::fabs(delta) < min_delta || (falling ? delta > 0.0 : delta < 0.0)) return {};
  // Fractional crossing index of `level` after `from` (linear between samples).
  const auto cross = [&](double fraction, std::size_t from) {
    for (std::size_t i = std::max(from, trigger); i <= k; ++i) {
      if ((x[i] - base) / delta >= fraction) {
        if (i == 0) return 0.0;
        const double a = (x[i - 1] - base) / delta;
        const double b = (x[i] - base) / delta;
        return static_cast<double>(i - 1) + (b != a ? std::clamp((fraction - a) / (b - a), 0.0, 1.0) : 1.0);
      }
    }
    return static_cast<double>(k);
  };
  const double i10 = cross(0.1, trigger);
  const double i90 = cross(0.9, static_cast<std::size_t>(i10));
  const double dt = std::max(i90 - i10, 1.0) / fs;
  return {0.8 * delta / dt, true};
}

// Where the low-passed CAN torque (prop-shaft torque without it) has done settle_fraction of its
// change after `start`; `start` when the change is too small to tell.
std::size_t torque_settled(const EventWindow& w, MetricContext m, std::size_t start, bool falling) noexcept {
  const WindowSignal q = usable(w, m.config, WindowSignal::engine_torque_nm) ? WindowSignal::engine_torque_nm
                                                                             : WindowSignal::prop_torque_nm;
  const auto y = filtered(w, m, m.filters.lowpass(), q);
  if (!y) return start;
  const std::span<const double> f = *y;
  const double base = f[start];
  std::size_t k = start;
  for (std::size_t i = start; i < w.size; ++i) {
    if (falling ? f[i] < f[k] : f[i] > f[k]) k = i;
  }
  const double delta = f[k] - base;
  if (std::fabs(delta) < m.config.min_ramp_delta_nm) return start;
  for (std::size_t i = start; i <= k; ++i) {
    if ((f[i] - base) / delta >= m.config.settle_fraction) return i;
  }
  return k;
}

}  // namespace

void shuffle_metrics(const EventWindow& w, MetricContext m, Event& e) noexcept {
  constexpr std::array<WindowSignal, speed_channel_count> speeds{WindowSignal::engine_rpm, WindowSignal::tis_rpm,
                                                                 WindowSignal::tos_rpm, WindowSignal::diff_rpm};
  const std::size_t end = metric_end(w, m.config);
  const auto pp = [&](WindowSignal s, Metric& out) {
    out = {};
    if (end <= w.trigger || !usable(w, m.config, s)) return;
    const auto y = m.filters.run(m.filters.band(), w[s], m.filter_failures);
    if (!y) return;
    const auto [lo, hi] = std::minmax_element(y->begin() + static_cast<std::ptrdiff_t>(w.trigger),
                                              y->begin() + static_cast<std::ptrdiff_t>(end));
    out = {*hi - *lo, true};
  };
  for (std::size_t k = 0; k < speed_channel_count; ++k) pp(speeds[k], e.pp_rpm[k]);
  pp(WindowSignal::seat_g, e.pp_seat_g);
}

void torque_metrics(const EventWindow& w, MetricContext m, Event& e) noexcept {
  const std::size_t end = metric_end(w, m.config);
  const bool falling = e.type == EventType::to;
  const double fs = m.config.sample_rate_hz;
  const std::size_t base_n = grid_samples(m.config.ramp_base_s, fs);
  const std::size_t base_begin = w.trigger > base_n ? w.trigger - base_n : 0;
  const auto one = [&](WindowSignal s, Metric& ramp, Metric& peak) {
    ramp = peak = {};
    if (end <= w.trigger || !usable(w, m.config, s)) return;
    const auto y = m.filters.run(m.filters.lowpass(), w[s], m.filter_failures);
    if (!y) return;
    ramp = ramp_rate(*y, base_begin, w.trigger, end, falling, m.config.min_ramp_delta_nm, fs);
    const auto first = y->begin() + static_cast<std::ptrdiff_t>(w.trigger);
    const auto last = y->begin() + static_cast<std::ptrdiff_t>(end);
    peak = {falling ? *std::min_element(first, last) : *std::max_element(first, last), true};
  };
  one(WindowSignal::engine_torque_nm, e.requested_ramp_nm_s, e.peak_engine_torque_nm);
  one(WindowSignal::prop_torque_nm, e.measured_ramp_nm_s, e.peak_torque_nm);
}

void slip_metrics(const EventWindow& w, MetricContext m, int tcc_min, Event& e) noexcept {
  e.slip_factor_rpm_s = e.peak_flare_rpm = {};
  e.tcc = TccClass::unknown;
  const std::size_t end = metric_end(w, m.config);
  if (usable(w, m.config, WindowSignal::engine_rpm) && usable(w, m.config, WindowSignal::tis_rpm) && end > w.trigger) {
    const auto eng = w[WindowSignal::engine_rpm];
    const auto tis = w[WindowSignal::tis_rpm];
    double integral = 0.0;
    double peak = -std::numeric_limits<double>::infinity();
    double tis_mean = 0.0;
    for (std::size_t i = w.trigger; i < end; ++i) {
      const double flare = eng[i] - tis[i];  // Eq. 16
      integral += flare;
      peak = std::max(peak, flare);
      tis_mean += tis[i];
    }
    const double n = static_cast<double>(end - w.trigger);
    e.slip_factor_rpm_s = {integral / m.config.sample_rate_hz, true};  // Eq. 10, rectangle rule
    e.peak_flare_rpm = {peak, true};
    tis_mean /= n;
    // Damper wind-up makes the flare oscillate even when locked; it integrates to a few rpm s at
    // most, while a slipping clutch accumulates tens.
    if (tis_mean > 0.0 && peak > m.config.flare_open_fraction * tis_mean) {
      e.tcc = TccClass::open;
    } else if (e.slip_factor_rpm_s.value > m.config.slip_locked_rpm_s) {
      e.tcc = TccClass::controlled_slip;
    } else {
      e.tcc = TccClass::locked;
    }
    return;
  }
  // Without engine speed, the TCM's own state (the least locked seen in the window).
  if (tcc_min == 0) e.tcc = TccClass::open;
  if (tcc_min == 1) e.tcc = TccClass::controlled_slip;
  if (tcc_min == 2) e.tcc = TccClass::locked;
}

bool lash_metrics(const EventWindow& w, MetricContext m, Event& e, std::size_t& contact) noexcept {
  e.lash_crossings = e.lash_entries = -1;
  e.impact_side = ImpactSide::unknown;
  const auto y = filtered(w, m, m.filters.lowpass(), WindowSignal::prop_torque_nm);
  if (!y) return false;
  const std::span<const double> f = *y;
  const std::size_t min_flat =
      std::max<std::size_t>(grid_samples(m.config.lash_min_flat_s, m.config.sample_rate_hz), 1);
  int side = 0;  // sign of the contact last seen outside the exit band
  std::size_t flat = 0;
  int crossings = 0;
  int entries = 0;
  ImpactSide first = ImpactSide::none;
  const std::size_t contact_from = e.type == EventType::sb && w.sb_release > w.trigger ? w.sb_release : w.trigger;
  contact = 0;
  for (std::size_t i = 0; i < w.size; ++i) {
    const double q = f[i];
    if (std::fabs(q) < m.config.lash_band_nm) ++flat;
    if (std::fabs(q) <= m.config.lash_exit_nm) continue;
    const int now = q > 0.0 ? 1 : -1;
    const bool counts = i >= w.trigger;  // only what happens after the trigger belongs to the event
    if (side != 0 && now != side && counts) {
      ++crossings;
      // Fig. 15: coast-to-drive (positive) crossings impact at the differential, drive-to-coast
      // (negative) ones at the transmission.
      if (first == ImpactSide::none) first = now > 0 ? ImpactSide::differential : ImpactSide::transmission;
      if (contact == 0 && i >= contact_from) contact = i;
    } else if (side != 0 && now == side && flat >= min_flat && counts) {
      ++entries;  // Fig. 12's fifth region: lash entered, not crossed
    }
    side = now;
    flat = 0;
  }
  e.lash_crossings = crossings;
  e.lash_entries = entries;
  e.impact_side = first;
  return true;
}

namespace {

// The TCM's state decides when it is bound and valid over the decay: locked when it reads
// locked on most of the decay (a TCM flags a brief controlled slip around the pedal change and
// in the decay's tail, which does not make the decay another mode); else the flare: a decay that
// starts relocked is a locked one.
LockupState decay_lockup(const EventWindow& w, std::size_t onset, bool relocked, bool flare_known) noexcept {
  const std::size_t s = index(WindowSignal::tcc_state);
  if (w.present[s] && w.invalid[s] == 0 && onset < w.size) {
    const auto tcc = w[WindowSignal::tcc_state];
    const auto locked = std::count_if(tcc.begin() + static_cast<std::ptrdiff_t>(onset), tcc.end(),
                                      [](double v) { return std::lround(v) >= 2; });
    return 2 * static_cast<std::size_t>(locked) >= w.size - onset ? LockupState::locked : LockupState::open;
  }
  if (!flare_known) return LockupState::unknown;
  return relocked ? LockupState::locked : LockupState::open;
}

}  // namespace

std::size_t onset_metric(const EventWindow& w, MetricContext m, std::size_t contact, Event& e) noexcept {
  const bool stab = e.type == EventType::sb && w.sb_release > w.trigger;
  const bool falling = e.type != EventType::ti;  // a TO, or an SB after its release
  const std::size_t settle = torque_settled(w, m, stab ? w.sb_release : w.trigger, falling);
  // The lash crossing ends the forced part (Ch. 2.3: a TO's second transient is the impact).
  std::size_t onset = std::max(settle, contact);
  e.relocked = false;
  const double fs = m.config.sample_rate_hz;
  if (usable(w, m.config, WindowSignal::engine_rpm) && usable(w, m.config, WindowSignal::tis_rpm)) {
    const auto eng = w[WindowSignal::engine_rpm];
    const auto tis = w[WindowSignal::tis_rpm];
    const std::size_t hold = std::max<std::size_t>(grid_samples(m.config.lock_hold_s, fs), 1);
    std::size_t run = 0;
    for (std::size_t i = onset; i < w.size; ++i) {
      run = std::fabs(eng[i] - tis[i]) < m.config.lock_flare_rpm ? run + 1 : 0;
      if (run >= hold) {
        onset = i + 1 - hold;
        e.relocked = true;
        break;
      }
    }
  }
  onset = std::min(onset + grid_samples(m.config.onset_delay_s, fs), w.size);
  e.onset_ns = w.t0_ns + static_cast<std::int64_t>(onset) * grid_period_ns(fs);
  e.decay_lockup =
      decay_lockup(w, onset, e.relocked,
                   usable(w, m.config, WindowSignal::engine_rpm) && usable(w, m.config, WindowSignal::tis_rpm));
  return onset;
}

}  // namespace dl::detect
