#include "detect/event_detector.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "detect/text_format.hpp"

#include "dsp/iir_design.hpp"

namespace dl::detect {
namespace {

constexpr std::int64_t no_time = std::numeric_limits<std::int64_t>::min() / 4;

std::size_t samples(double seconds, double rate_hz) noexcept {
  return static_cast<std::size_t>(std::llround(seconds * rate_hz));
}

// Time at which the segment (t0, v0) -> (t1, v1) crosses `level` (v0 and v1 on either side).
std::int64_t crossing_ns(std::int64_t t0, double v0, std::int64_t t1, double v1, double level) noexcept {
  const double dv = v1 - v0;
  const double w = dv != 0.0 ? std::clamp((level - v0) / dv, 0.0, 1.0) : 1.0;
  return t0 + static_cast<std::int64_t>(std::llround(w * static_cast<double>(t1 - t0)));
}

dsp::SosCoefficients design_or_throw(const dsp::FilterSpec& spec, const char* what) {
  const dsp::DesignResult r = dsp::design_iir(spec);
  if (!r.ok()) throw std::invalid_argument(text_format("detector: {} filter: {}", what, dsp::to_string(r.error)));
  return r.sos;
}

}  // namespace

void EventDetector::configure(const DetectorConfig& config, const std::array<bool, window_signal_count>& present) {
  const std::vector<std::string> problems = validate(config);
  if (!problems.empty()) {
    std::string all = "detector configuration:";
    for (const auto& s : problems) all += " " + s + ";";
    throw std::invalid_argument(all);
  }
  config_ = config;
  present_ = present;
  const double fs = config.sample_rate_hz;
  pre_n_ = samples(config.pre_s, fs);
  post_n_ = samples(config.post_s, fs);
  period_ns_ = std::llround(1e9 / fs);
  band_ = design_or_throw({dsp::FilterFamily::butterworth, dsp::FilterBand::bandpass, config.shuffle_band_order, fs,
                           config.shuffle_band_low_hz, config.shuffle_band_high_hz, 40.0},
                          "shuffle band-pass");
  lowpass_ = design_or_throw({dsp::FilterFamily::butterworth, dsp::FilterBand::lowpass, 2, fs, config.torque_lowpass_hz, 0.0, 40.0},
                             "torque low-pass");
  const std::size_t n = window_samples();
  const std::size_t pad = std::max(dsp::sosfiltfilt_default_padlen(band_), dsp::sosfiltfilt_default_padlen(lowpass_));
  scratch_.assign(dsp::sosfiltfilt_scratch_size(n, pad), 0.0);
  filtered_.assign(n, 0.0);
  for (std::size_t s = 0; s < window_signal_count; ++s) {
    history_[s].assign(std::max<std::size_t>(pre_n_, 1), 0.0);
    history_valid_[s].assign(std::max<std::size_t>(pre_n_, 1), 0);
  }
  boxcar_.assign(std::max<std::size_t>(samples(config.torque_mean_s, fs), 1), 0.0);
  captures_.assign(config.max_captures, Capture{});
  for (Capture& c : captures_) {
    for (auto& d : c.data) d.assign(n, 0.0);
  }
  history_head_ = history_size_ = 0;
  last_valid_.fill(0.0);
  above_ = have_previous_ = pending_ = gear_ever_ = false;
  boxcar_head_ = boxcar_size_ = 0;
  boxcar_sum_ = 0.0;
  next_id_ = 1;
  gear_ = 0;
  gear_changed_ns_ = no_time;
  completed_capture_ = nullptr;
  counters_ = {};
}

// ---- per row ----

bool EventDetector::process(const DetectorRow& row) noexcept {
  if (completed_capture_ != nullptr) {
    completed_capture_->active = false;
    completed_capture_ = nullptr;
  }
  ++counters_.rows;
  now_ns_ = row.t_ns;
  for (std::size_t s = 0; s < window_signal_count; ++s) {
    if (row.valid[s]) last_valid_[s] = row.value[s];
  }
  track_gear(row);
  trigger(row);
  for (Capture& c : captures_) {
    if (c.active && c.size < window_samples()) append(c, row);
  }
  remember(row);
  settle_pending(row.t_ns);
  return emit_ready();
}

void EventDetector::track_gear(const DetectorRow& row) noexcept {
  // A gear reported (including 0, neutral) is taken; with no valid source at all the last gear is
  // held: a data gap is not a shift (a shift across the gap shows as a different gear after it,
  // or as a ratio mismatch).
  int g = gear_;
  const bool channel_ok = row.gear_channel_valid && row.gear_channel >= 0 && row.gear_channel <= max_gears;
  const bool speeds_ok = row.tos_raw_valid && row.valid[index(WindowSignal::tis_rpm)];
  if (config_.gear_source != GearSource::ratio && channel_ok && (row.gear_channel > 0 || config_.gear_source == GearSource::channel || !speeds_ok)) {
    g = row.gear_channel;
  } else if (config_.gear_source != GearSource::channel && speeds_ok) {
    g = gear_from_speeds(config_.ratios, row.value[index(WindowSignal::tis_rpm)], row.tos_raw_rpm, config_.ratio_tolerance,
                         config_.min_tos_rpm);
  } else {
    ++counters_.gear_unknown_rows;
  }
  if (g != gear_) {
    if (gear_ever_) {
      ++counters_.gear_changes;
      gear_changed_ns_ = row.t_ns;
    }
    gear_ = g;
  }
  gear_ever_ = true;
}

void EventDetector::remember(const DetectorRow& row) noexcept {
  if (pre_n_ == 0) return;
  for (std::size_t s = 0; s < window_signal_count; ++s) {
    history_[s][history_head_] = last_valid_[s];
    history_valid_[s][history_head_] = row.valid[s] ? 1 : 0;
  }
  history_head_ = (history_head_ + 1) % pre_n_;
  history_size_ = std::min(history_size_ + 1, pre_n_);
}

// ---- trigger (Eq. 8 / torqtrigz) ----

void EventDetector::trigger(const DetectorRow& row) noexcept {
  int edge = 0;
  std::int64_t t_ns = 0;
  const bool ok = config_.use_pedal ? pedal_edge(row, edge, t_ns) : torque_edge(row, edge, t_ns);
  if (!ok) {
    ++counters_.rows_without_trigger;
    return;
  }
  if (edge > 0) on_rise(t_ns);
  if (edge < 0) on_fall(t_ns);
}

bool EventDetector::pedal_edge(const DetectorRow& row, int& edge, std::int64_t& t_ns) noexcept {
  const std::size_t p = index(WindowSignal::pedal_pct);
  if (!row.valid[p]) {
    have_previous_ = false;  // never interpolate across a gap
    return false;
  }
  const double v = row.value[p];
  if (have_previous_) {
    if (!above_ && v > config_.pedal_on_pct) {
      edge = 1;
      t_ns = crossing_ns(previous_ns_, previous_value_, row.t_ns, v, config_.pedal_on_pct);
    } else if (above_ && v < config_.pedal_off_pct) {
      edge = -1;
      t_ns = crossing_ns(previous_ns_, previous_value_, row.t_ns, v, config_.pedal_off_pct);
    }
  }
  if (edge > 0 || (!have_previous_ && v > config_.pedal_on_pct)) above_ = true;
  if (edge < 0 || (!have_previous_ && v < config_.pedal_off_pct)) above_ = false;
  have_previous_ = true;
  previous_value_ = v;
  previous_ns_ = row.t_ns;
  return true;
}

bool EventDetector::torque_edge(const DetectorRow& row, int& edge, std::int64_t& t_ns) noexcept {
  const std::size_t q = index(WindowSignal::engine_torque_nm);
  if (!row.valid[q]) {
    have_previous_ = false;
    boxcar_size_ = 0;
    boxcar_sum_ = 0.0;
    return false;
  }
  const std::size_t m = boxcar_.size();
  if (boxcar_size_ == m) boxcar_sum_ -= boxcar_[boxcar_head_];
  boxcar_[boxcar_head_] = row.value[q];
  boxcar_sum_ += row.value[q];
  boxcar_head_ = (boxcar_head_ + 1) % m;
  boxcar_size_ = std::min(boxcar_size_ + 1, m);
  if (boxcar_size_ < m) return true;
  const double mean = boxcar_sum_ / static_cast<double>(m);
  // The boxcar mean lags the torque by (m - 1) / 2 samples.
  const std::int64_t lag_ns = static_cast<std::int64_t>(m - 1) * period_ns_ / 2;
  if (have_previous_) {
    if (!above_ && mean > config_.torque_on_nm) {
      edge = 1;
      t_ns = crossing_ns(previous_ns_, previous_value_, row.t_ns, mean, config_.torque_on_nm) - lag_ns;
    } else if (above_ && mean < config_.torque_off_nm) {
      edge = -1;
      t_ns = crossing_ns(previous_ns_, previous_value_, row.t_ns, mean, config_.torque_off_nm) - lag_ns;
    }
  }
  if (edge > 0 || (!have_previous_ && mean > config_.torque_on_nm)) above_ = true;
  if (edge < 0 || (!have_previous_ && mean < config_.torque_off_nm)) above_ = false;
  have_previous_ = true;
  previous_value_ = mean;
  previous_ns_ = row.t_ns;
  return true;
}

void EventDetector::on_rise(std::int64_t t_ns) noexcept {
  settle_pending(t_ns);
  pending_ = true;
  pending_ns_ = t_ns;
  pending_id_ = next_id_++;
  start_capture(EventType::ti, t_ns, pending_id_);
}

void EventDetector::on_fall(std::int64_t t_ns) noexcept {
  if (pending_ && t_ns - pending_ns_ < std::llround(config_.sb_max_s * 1e9)) {
    ++counters_.triggers_sb;
    pending_ = false;
    if (Capture* c = find_capture(pending_id_)) {
      c->event.type = EventType::sb;
      c->event.release_ns = t_ns;
      c->release = c->size;  // the current row, appended next, is the first after the crossing
      c->settled = true;
    }
    return;
  }
  settle_pending(t_ns);
  ++counters_.triggers_to;
  start_capture(EventType::to, t_ns, next_id_++);
}

void EventDetector::settle_pending(std::int64_t now_ns) noexcept {
  if (!pending_ || now_ns - pending_ns_ < std::llround(config_.sb_max_s * 1e9)) return;
  pending_ = false;
  ++counters_.triggers_ti;
  if (Capture* c = find_capture(pending_id_)) c->settled = true;
}

EventDetector::Capture* EventDetector::find_capture(std::uint64_t id) noexcept {
  for (Capture& c : captures_) {
    if (c.active && c.event.id == id) return &c;
  }
  return nullptr;
}

void EventDetector::start_capture(EventType type, std::int64_t t_ns, std::uint64_t id) noexcept {
  if (gear_ == 0) {
    ++counters_.rejected_no_gear;
    return;
  }
  if (gear_changed_ns_ != no_time && t_ns - gear_changed_ns_ < std::llround(config_.shift_guard_s * 1e9)) {
    ++counters_.rejected_shift;
    return;
  }
  Capture* slot = nullptr;
  for (Capture& c : captures_) {
    if (!c.active) {
      slot = &c;
      break;
    }
  }
  if (slot == nullptr) {
    ++counters_.rejected_busy;
    return;
  }
  Capture& c = *slot;
  c.active = true;
  c.settled = type == EventType::to;
  c.event = Event{};
  c.event.id = id;
  c.event.type = type;
  c.event.source = config_.use_pedal ? TriggerSource::pedal : TriggerSource::torque;
  c.event.t_ns = t_ns;
  c.event.gear = gear_;
  c.invalid.fill(0);
  c.mismatch_run = 0;
  c.tcc_min = -1;
  // The pre-trigger part, oldest first, from the history ring.
  const std::size_t oldest = (history_head_ + pre_n_ - history_size_) % std::max<std::size_t>(pre_n_, 1);
  for (std::size_t s = 0; s < window_signal_count; ++s) {
    for (std::size_t i = 0; i < history_size_; ++i) {
      const std::size_t h = (oldest + i) % pre_n_;
      c.data[s][i] = history_[s][h];
      if (history_valid_[s][h] == 0) ++c.invalid[s];
    }
  }
  c.size = history_size_;
  c.trigger = history_size_;
  c.release = 0;
  c.t0_ns = now_ns_ - static_cast<std::int64_t>(history_size_) * period_ns_;
}

void EventDetector::append(Capture& c, const DetectorRow& row) noexcept {
  if (gear_ != c.event.gear) {
    ++counters_.rejected_shift;
    c.active = false;
    return;
  }
  const double ratio = config_.ratios.gear_ratio(c.event.gear);
  const std::size_t tis = index(WindowSignal::tis_rpm);
  if (ratio > 0.0 && row.tos_raw_valid && row.valid[tis] && row.tos_raw_rpm >= config_.min_tos_rpm) {
    const bool mismatch = std::fabs(row.value[tis] / (row.tos_raw_rpm * ratio) - 1.0) > config_.ratio_tolerance;
    c.mismatch_run = mismatch ? c.mismatch_run + 1 : 0;
    if (static_cast<double>(c.mismatch_run) / config_.sample_rate_hz > config_.ratio_mismatch_s) {
      ++counters_.rejected_ratio;
      c.active = false;
      return;
    }
  }
  for (std::size_t s = 0; s < window_signal_count; ++s) {
    c.data[s][c.size] = last_valid_[s];
    if (!row.valid[s]) ++c.invalid[s];
  }
  if (row.tcc_state >= 0) c.tcc_min = c.tcc_min < 0 ? row.tcc_state : std::min(c.tcc_min, row.tcc_state);
  ++c.size;
}

bool EventDetector::emit_ready(bool partial) noexcept {
  for (Capture& c : captures_) {
    if (!c.active || !c.settled || (c.size < window_samples() && !partial) || c.size <= c.trigger) continue;
    c.event.truncated = c.size < window_samples();
    if (c.event.truncated) ++counters_.truncated_events;
    compute_metrics(c);
    completed_ = c.event;
    EventWindow& w = completed_window_;
    w.sample_rate_hz = config_.sample_rate_hz;
    w.t0_ns = c.t0_ns;
    w.size = c.size;
    w.trigger = c.trigger;
    w.sb_release = c.release;
    w.onset = c.onset;
    for (std::size_t s = 0; s < window_signal_count; ++s) {
      w.signal[s] = std::span<const double>(c.data[s].data(), c.size);
      w.invalid[s] = c.invalid[s];
      w.present[s] = present_[s];
    }
    bool any_invalid = false;
    for (std::size_t s = 0; s < window_signal_count; ++s) any_invalid = any_invalid || (present_[s] && c.invalid[s] > 0);
    if (any_invalid) ++counters_.windows_with_invalid;
    ++counters_.events;
    completed_capture_ = &c;
    return true;
  }
  return false;
}

bool EventDetector::finish() noexcept {
  if (completed_capture_ != nullptr) {
    completed_capture_->active = false;
    completed_capture_ = nullptr;
  }
  if (pending_) {
    if (now_ns_ - pending_ns_ >= std::llround(config_.sb_max_s * 1e9)) {
      settle_pending(now_ns_);
    } else {
      // The input ended before the stab rule could tell TI from SB: the type is unknown.
      pending_ = false;
      if (Capture* c = find_capture(pending_id_)) {
        ++counters_.rejected_truncated;
        c->active = false;
      }
    }
  }
  // Windows the input cut short are still events: they go out with what they hold (metrics
  // over the shorter span, estimators may refuse them as too short), flagged truncated.
  return emit_ready(true);
}

// ---- metrics ----

bool EventDetector::usable(const Capture& c, WindowSignal s) const noexcept {
  return present_[index(s)] && c.invalid[index(s)] <= config_.max_invalid_samples;
}

std::size_t EventDetector::metric_end(const Capture& c) const noexcept {
  return std::min(c.size, c.trigger + samples(config_.metric_window_s, config_.sample_rate_hz));
}

bool EventDetector::zero_phase(const dsp::SosCoefficients& sos, const Capture& c, WindowSignal s) noexcept {
  const std::span<const double> x(c.data[index(s)].data(), c.size);
  const std::span<double> y(filtered_.data(), c.size);
  if (dsp::sosfiltfilt(sos, x, y, scratch_) != dsp::FiltfiltStatus::ok) {
    ++counters_.filter_failures;
    return false;
  }
  return true;
}

void EventDetector::compute_metrics(Capture& c) noexcept {
  Event& e = c.event;
  shuffle_metrics(c, e);
  torque_metrics(c, e);
  slip_metrics(c, e);
  lash_metrics(c, e);
  onset_metric(c);
}

void EventDetector::onset_metric(Capture& c) noexcept {
  Event& e = c.event;
  const bool stab = e.type == EventType::sb && c.release > c.trigger;
  const std::size_t start = stab ? c.release : c.trigger;
  const bool falling = e.type != EventType::ti;  // a TO, or an SB after its release
  std::size_t settle = start;
  const WindowSignal q = usable(c, WindowSignal::engine_torque_nm) ? WindowSignal::engine_torque_nm : WindowSignal::prop_torque_nm;
  if (usable(c, q) && zero_phase(lowpass_, c, q)) {
    const double base = filtered_[start];
    std::size_t k = start;
    for (std::size_t i = start; i < c.size; ++i) {
      if (falling ? filtered_[i] < filtered_[k] : filtered_[i] > filtered_[k]) k = i;
    }
    const double delta = filtered_[k] - base;
    if (std::fabs(delta) >= config_.min_ramp_delta_nm) {
      settle = k;
      for (std::size_t i = start; i <= k; ++i) {
        if ((filtered_[i] - base) / delta >= config_.settle_fraction) {
          settle = i;
          break;
        }
      }
    }
  }
  // The lash crossing ends the forced part (Ch. 2.3: a TO's second transient is the impact).
  std::size_t onset = std::max(settle, c.contact);
  e.relocked = false;
  if (usable(c, WindowSignal::engine_rpm) && usable(c, WindowSignal::tis_rpm)) {
    const auto& eng = c.data[index(WindowSignal::engine_rpm)];
    const auto& tis = c.data[index(WindowSignal::tis_rpm)];
    const std::size_t hold = std::max<std::size_t>(samples(config_.lock_hold_s, config_.sample_rate_hz), 1);
    std::size_t run = 0;
    for (std::size_t i = onset; i < c.size; ++i) {
      run = std::fabs(eng[i] - tis[i]) < config_.lock_flare_rpm ? run + 1 : 0;
      if (run >= hold) {
        onset = i + 1 - hold;
        e.relocked = true;
        break;
      }
    }
  }
  c.onset = std::min(onset + samples(config_.onset_delay_s, config_.sample_rate_hz), c.size);
  e.onset_ns = c.t0_ns + static_cast<std::int64_t>(c.onset) * period_ns_;
}

void EventDetector::shuffle_metrics(const Capture& c, Event& e) noexcept {
  constexpr std::array<WindowSignal, speed_channel_count> speeds{WindowSignal::engine_rpm, WindowSignal::tis_rpm,
                                                                 WindowSignal::tos_rpm, WindowSignal::diff_rpm};
  const std::size_t end = metric_end(c);
  const auto pp = [&](WindowSignal s, Metric& out) {
    out = {};
    if (!usable(c, s) || end <= c.trigger || !zero_phase(band_, c, s)) return;
    const auto [lo, hi] = std::minmax_element(filtered_.begin() + static_cast<std::ptrdiff_t>(c.trigger),
                                              filtered_.begin() + static_cast<std::ptrdiff_t>(end));
    out = {*hi - *lo, true};
  };
  for (std::size_t k = 0; k < speed_channel_count; ++k) pp(speeds[k], e.pp_rpm[k]);
  pp(WindowSignal::seat_g, e.pp_seat_g);
}

namespace {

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

}  // namespace

void EventDetector::torque_metrics(const Capture& c, Event& e) noexcept {
  const std::size_t end = metric_end(c);
  const bool falling = e.type == EventType::to;
  const std::size_t base_n = samples(config_.ramp_base_s, config_.sample_rate_hz);
  const std::size_t base_begin = c.trigger > base_n ? c.trigger - base_n : 0;
  const auto one = [&](WindowSignal s, Metric& ramp, Metric& peak) {
    ramp = peak = {};
    if (!usable(c, s) || end <= c.trigger || !zero_phase(lowpass_, c, s)) return;
    const std::span<const double> y(filtered_.data(), c.size);
    ramp = ramp_rate(y, base_begin, c.trigger, end, falling, config_.min_ramp_delta_nm, config_.sample_rate_hz);
    const auto first = y.begin() + static_cast<std::ptrdiff_t>(c.trigger);
    const auto last = y.begin() + static_cast<std::ptrdiff_t>(end);
    peak = {falling ? *std::min_element(first, last) : *std::max_element(first, last), true};
  };
  one(WindowSignal::engine_torque_nm, e.requested_ramp_nm_s, e.peak_engine_torque_nm);
  one(WindowSignal::prop_torque_nm, e.measured_ramp_nm_s, e.peak_torque_nm);
}

void EventDetector::slip_metrics(const Capture& c, Event& e) noexcept {
  e.slip_factor_rpm_s = e.peak_flare_rpm = {};
  e.tcc = TccClass::unknown;
  const std::size_t end = metric_end(c);
  if (usable(c, WindowSignal::engine_rpm) && usable(c, WindowSignal::tis_rpm) && end > c.trigger) {
    const auto& eng = c.data[index(WindowSignal::engine_rpm)];
    const auto& tis = c.data[index(WindowSignal::tis_rpm)];
    double integral = 0.0;
    double peak = -std::numeric_limits<double>::infinity();
    double tis_mean = 0.0;
    for (std::size_t i = c.trigger; i < end; ++i) {
      const double flare = eng[i] - tis[i];  // Eq. 16
      integral += flare;
      peak = std::max(peak, flare);
      tis_mean += tis[i];
    }
    const double n = static_cast<double>(end - c.trigger);
    e.slip_factor_rpm_s = {integral / config_.sample_rate_hz, true};  // Eq. 10, rectangle rule
    e.peak_flare_rpm = {peak, true};
    tis_mean /= n;
    // Damper wind-up makes the flare oscillate even when locked; it integrates to a few rpm s at
    // most, while a slipping clutch accumulates tens.
    if (tis_mean > 0.0 && peak > config_.flare_open_fraction * tis_mean) {
      e.tcc = TccClass::open;
    } else if (e.slip_factor_rpm_s.value > config_.slip_locked_rpm_s) {
      e.tcc = TccClass::controlled_slip;
    } else {
      e.tcc = TccClass::locked;
    }
    return;
  }
  // Without engine speed, the TCM's own state (the least locked seen in the window).
  if (c.tcc_min == 0) e.tcc = TccClass::open;
  if (c.tcc_min == 1) e.tcc = TccClass::controlled_slip;
  if (c.tcc_min == 2) e.tcc = TccClass::locked;
}

void EventDetector::lash_metrics(Capture& c, Event& e) noexcept {
  e.lash_crossings = e.lash_entries = -1;
  e.impact_side = ImpactSide::unknown;
  if (!usable(c, WindowSignal::prop_torque_nm) || !zero_phase(lowpass_, c, WindowSignal::prop_torque_nm)) return;
  const std::size_t min_flat = samples(config_.lash_min_flat_s, config_.sample_rate_hz);
  int side = 0;  // sign of the contact last seen outside the exit band
  std::size_t flat = 0;
  int crossings = 0;
  int entries = 0;
  ImpactSide first = ImpactSide::none;
  const std::size_t contact_from = e.type == EventType::sb && c.release > c.trigger ? c.release : c.trigger;
  c.contact = 0;
  for (std::size_t i = 0; i < c.size; ++i) {
    const double q = filtered_[i];
    if (std::fabs(q) < config_.lash_band_nm) ++flat;
    if (std::fabs(q) <= config_.lash_exit_nm) continue;
    const int now = q > 0.0 ? 1 : -1;
    const bool counts = i >= c.trigger;  // only what happens after the trigger belongs to the event
    if (side != 0 && now != side && counts) {
      ++crossings;
      // Fig. 15: coast-to-drive (positive) crossings impact at the differential, drive-to-coast
      // (negative) ones at the transmission.
      if (first == ImpactSide::none) first = now > 0 ? ImpactSide::differential : ImpactSide::transmission;
      if (c.contact == 0 && i >= contact_from) c.contact = i;
    } else if (side != 0 && now == side && flat >= std::max<std::size_t>(min_flat, 1) && counts) {
      ++entries;  // Fig. 12's fifth region: lash entered, not crossed
    }
    side = now;
    flat = 0;
  }
  e.lash_crossings = crossings;
  e.lash_entries = entries;
  e.impact_side = first;
}

}  // namespace dl::detect
