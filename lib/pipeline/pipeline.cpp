#include "pipeline/pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "detect/text_format.hpp"

namespace dl::pipeline {

using detect::text_format;
namespace {

using detect::WindowSignal;
using dsp::Channel;

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

std::size_t wi(WindowSignal s) noexcept { return detect::index(s); }

}  // namespace

detect::WindowSignal shuffle_window_signal(ShuffleSignal s) noexcept {
  switch (s) {
    case ShuffleSignal::tos:
      return WindowSignal::tos_rpm;
    case ShuffleSignal::diff:
      return WindowSignal::diff_rpm;
    case ShuffleSignal::prop_torque:
      return WindowSignal::prop_torque_nm;
    case ShuffleSignal::engine:
      return WindowSignal::engine_rpm;
    case ShuffleSignal::tis:
    case ShuffleSignal::automatic:
      break;
  }
  return WindowSignal::tis_rpm;
}

bool lash_window(const PipelineConfig& config, const detect::EventWindow& w, const EventResult& r,
                 std::span<double> torque_scratch, estimate::LashWindow& out) noexcept {
  const int gear = r.event.gear;
  const WindowSignal down =
      config.lash_downstream == LashDownstream::wheel ? WindowSignal::wheel_rpm : WindowSignal::diff_rpm;
  const double ratio = config.detector.ratios.gear_ratio(gear);
  if (!w.clean(WindowSignal::tis_rpm) || !w.clean(down) || !w.clean(WindowSignal::prop_torque_nm) || !(ratio > 0.0) ||
      torque_scratch.size() < w.size)
    return false;
  // The prop-shaft torque reflected to the TIS plane, so the stiffness is TIS-plane too.
  const std::span<const double> prop = w[WindowSignal::prop_torque_nm];
  for (std::size_t i = 0; i < w.size; ++i) torque_scratch[i] = prop[i] / ratio;
  out.upstream_rpm = w[WindowSignal::tis_rpm];
  out.downstream_rpm = w[down];
  out.torque_nm = torque_scratch.first(w.size);
  out.trigger = w.trigger;
  out.downstream_count_deg = r.downstream_count_deg;
  return true;
}

namespace {

// Accepted beats rejected; between two accepted, the larger r² (the quieter signal).
bool better(const estimate::ShuffleEstimate& a, const estimate::ShuffleEstimate& b) noexcept {
  if (a.ok() != b.ok()) return a.ok();
  return a.r2 > b.r2;
}

}  // namespace

std::string_view to_string(ShuffleSignal s) noexcept {
  switch (s) {
    case ShuffleSignal::tis:
      return "tis";
    case ShuffleSignal::tos:
      return "tos";
    case ShuffleSignal::diff:
      return "diff";
    case ShuffleSignal::prop_torque:
      return "prop_torque";
    case ShuffleSignal::engine:
      return "engine";
    case ShuffleSignal::automatic:
      break;
  }
  return "auto";
}

Pipeline::Pipeline(const can::Codec& codec, const PipelineConfig& config) : config_(config), codec_(&codec) {
  for (std::size_t c = 0; c < dsp::channel_count; ++c) config_.bank.present[c] = config_.channels[c].has_value();
  bind(codec);
  if (!bank_.configure(config_.bank)) throw std::invalid_argument("pipeline: invalid grid rate or latency");
  const double fs = bank_.grid_rate_hz();
  const auto has = [&](Channel c) { return present(c); };
  if (!has(Channel::tiss_rpm))
    throw std::invalid_argument("channels: tiss_rpm must be bound (the shuffle and lash signal)");
  if (!has(Channel::pedal_pct) && !has(Channel::engine_torque_nm))
    throw std::invalid_argument("channels: bind pedal_pct, or engine_torque_nm for the torque trigger");
  const bool ratios = config_.detector.ratios.valid();
  if (!has(Channel::gear) && !(has(Channel::toss_rpm) && ratios))
    throw std::invalid_argument("channels: bind gear, or toss_rpm together with the gear ratios");

  detect::DetectorConfig& d = config_.detector;
  d.sample_rate_hz = fs;
  d.use_pedal = has(Channel::pedal_pct);
  if (!has(Channel::gear)) d.gear_source = detect::GearSource::ratio;

  config_.shuffle.sample_rate_hz = fs;
  std::string_view error;
  if (!shuffle_.configure(config_.shuffle, &error)) throw std::invalid_argument(text_format("shuffle: {}", error));
  d.post_s = std::max(d.post_s, static_cast<double>(shuffle_.min_window_samples() + 1) / fs + 0.5);
  config_.shuffle.max_window_s = std::max(config_.shuffle.max_window_s, d.post_s + d.pre_s);
  if (!shuffle_.configure(config_.shuffle, &error)) throw std::invalid_argument(text_format("shuffle: {}", error));
  config_.lash.sample_rate_hz = fs;
  config_.lash.max_window_s = std::max(config_.lash.max_window_s, d.pre_s + d.post_s + 0.1);
  if (config_.lash_enabled) {
    if (!lash_.configure(config_.lash, &error)) throw std::invalid_argument(text_format("lash: {}", error));
    d.pre_s = std::max(d.pre_s, static_cast<double>(lash_.pre_trigger_samples() + 1) / fs);
    config_.lash.max_window_s = std::max(config_.lash.max_window_s, d.pre_s + d.post_s + 0.1);
    if (!lash_.configure(config_.lash, &error)) throw std::invalid_argument(text_format("lash: {}", error));
  }
  // The lag estimate reads the lash fit's traverse: without the lash it has nothing to mask.
  config_.alignment.estimate_lag = config_.alignment.estimate_lag && config_.lash_enabled;
  config_.alignment.lag.sample_rate_hz = fs;
  config_.alignment.lag.max_window_s = config_.lash.max_window_s;
  if (config_.alignment.estimate_lag && !lag_.configure(config_.alignment.lag, &error))
    throw std::invalid_argument(text_format("alignment: {}", error));

  std::array<bool, detect::window_signal_count> wp{};
  wp[wi(WindowSignal::pedal_pct)] = has(Channel::pedal_pct);
  wp[wi(WindowSignal::engine_torque_nm)] = has(Channel::engine_torque_nm);
  wp[wi(WindowSignal::prop_torque_nm)] = has(Channel::prop_torque_nm);
  wp[wi(WindowSignal::engine_rpm)] = has(Channel::engine_speed_rpm);
  wp[wi(WindowSignal::tis_rpm)] = true;
  wp[wi(WindowSignal::tos_rpm)] = has(Channel::toss_rpm) && ratios;
  wp[wi(WindowSignal::diff_rpm)] = has(Channel::diff_speed_rpm) && ratios;
  wp[wi(WindowSignal::wheel_rpm)] = (has(Channel::wheel_rl_rpm) || has(Channel::wheel_rr_rpm)) && ratios;
  wp[wi(WindowSignal::seat_g)] = has(Channel::seat_accel_x_g);
  wp[wi(WindowSignal::tcc_state)] = has(Channel::tcc_locked);
  detector_.configure(d, wp);

  config_.twvdv.vdv.sample_rate_hz = fs;
  if (!twvdv_.configure(config_.twvdv)) throw std::invalid_argument("vdv: invalid window, overlap or weighting");
  seat_for_vdv_ = has(Channel::seat_accel_x_g);
  dsp::TossdConfig tc;
  tc.sample_rate_hz = fs;
  tc.tire_radius_m = config_.tire_radius_m;
  tc.final_drive_ratio = ratios ? d.ratios.final_drive : 1.0;
  if (!tossd_.configure(tc)) throw std::invalid_argument("vdv: invalid tire radius or final drive for TOSSd");

  rom_.configure(config_.stats);
  if (!clock_.configure(config_.clock))
    throw std::invalid_argument("time: the jump limits must be finite and positive");
  lash_torque_.assign(detector_.window_samples(), 0.0);
  lag_relative_.assign(detector_.window_samples(), 0.0);
  message_health_.assign(codec.messages().size(), MessageHealth{});
  notices_.reserve(64);
  events_.reserve(config_.event_queue);
  windows_.reserve(config_.window_queue);
  if (config_.deferred_fits > 0) {
    slots_.resize(config_.deferred_fits);
    for (FitSlot& slot : slots_) slot.samples.assign(detect::window_signal_count * detector_.window_samples(), 0.0);
    jobs_ = std::make_unique<rt::SpscRing<std::uint32_t>>(config_.deferred_fits);
    done_ = std::make_unique<rt::SpscRing<std::uint32_t>>(config_.deferred_fits);
  }
}

void Pipeline::bind(const can::Codec& codec) {
  std::vector<can::SignalRef> refs;
  for (std::size_t c = 0; c < dsp::channel_count; ++c) {
    const auto& b = config_.channels[c];
    if (!b) continue;
    const std::string_view name = dsp::channel_name(static_cast<Channel>(c));
    const can::MessageCodec* m = codec.find(b->message);
    if (m == nullptr)
      throw std::invalid_argument(text_format("channels.{}: message '{}' is not in the DBC", name, b->message));
    if (m->signal_index(b->signal) == can::no_signal)
      throw std::invalid_argument(
          text_format("channels.{}: message '{}' has no signal '{}'", name, b->message, b->signal));
    if (!(std::isfinite(b->scale) && std::isfinite(b->offset) && b->scale != 0.0))
      throw std::invalid_argument(text_format("channels.{}: scale must be finite and non-zero, offset finite", name));
    refs.push_back({b->message, b->signal});
    slot_channel_.push_back(static_cast<Channel>(c));
    slot_scale_.push_back(b->scale);
    slot_offset_.push_back(b->offset);
    SlotMap map;
    if (is_enumerated(static_cast<Channel>(c))) {
      const std::vector<ValueCode> values = b->values.empty() ? identity_values(static_cast<Channel>(c)) : b->values;
      if (values.size() > map.entries.size())
        throw std::invalid_argument(text_format("channels.{}: at most {} values", name, map.entries.size()));
      std::copy(values.begin(), values.end(), map.entries.begin());
      map.n = static_cast<std::uint8_t>(values.size());
    }
    slot_map_.push_back(map);
    if (!(std::isfinite(b->latency_s) && b->latency_s >= 0.0 && b->latency_s < config_.bank.max_latency_s))
      throw std::invalid_argument(
          text_format("channels.{}: latency_s must be finite, >= 0 and below the grid's wait of {} s", name,
                      config_.bank.max_latency_s));
    slot_latency_ns_.push_back(std::llround(b->latency_s * 1e9));
  }
  selection_.emplace(codec, refs);
  slot_values_.assign(selection_->max_bound_per_message(), can::SlotValue{});
}

// ---- frames ----

void Pipeline::push(const can::CanFrame& frame) noexcept {
  if (done_) apply_done();
  ++diag_.frames;
  if (diag_.frames == 1) first_frame_ns_ = frame.timestamp_ns;
  switch (clock_.step(frame.timestamp_ns)) {
    case ClockStep::accept:
      return ingest(frame, diag_.frames);
    case ClockStep::hold:
      return hold(frame);
    case ClockStep::glitch_then_accept:
      drop_held_glitch();
      return ingest(frame, diag_.frames);
    case ClockStep::glitch_then_hold:
      drop_held_glitch();
      return hold(frame);
    case ClockStep::jump:
      restart_segment();
      ingest(held_, held_ordinal_);
      return ingest(frame, diag_.frames);
  }
}

void Pipeline::hold(const can::CanFrame& frame) noexcept {
  held_ = frame;
  held_ordinal_ = diag_.frames;
}

void Pipeline::drop_held_glitch() noexcept {
  ++diag_.time_glitches;
  note_time_event(NoticeKind::time_glitch);
}

void Pipeline::note_time_event(NoticeKind kind) noexcept {
  FrameNotice n;
  n.kind = kind;
  n.frame = held_ordinal_;
  n.t_ns = held_.timestamp_ns;
  n.previous_ns = clock_.reference_ns();
  if (!notices_.push(n)) ++diag_.notices_dropped;
}

// A bound message's frame with the wrong length or missing bound signals: counted always, told
// (a notice) for the first such frame of each message only, so a bad message cannot flood.
void Pipeline::note_message(std::int32_t message, const can::CanFrame& frame, std::size_t missing) noexcept {
  MessageHealth& h = message_health_[static_cast<std::size_t>(message)];
  const can::MessageCodec& mc = codec_->messages()[static_cast<std::size_t>(message)];
  const bool wrong_len = frame.len != mc.length();
  if (wrong_len) {
    ++h.dlc_mismatches;
    ++diag_.dlc_mismatches;
  }
  if (missing > 0) {
    ++h.decode_failures;
    diag_.decode_failures += missing;
  }
  // A multiplexed signal absent from a frame of the right length was multiplexed out: normal.
  if (h.first_problem_frame != 0 || !(wrong_len || !mc.is_multiplexed())) return;
  h.first_problem_frame = current_ordinal_;
  FrameNotice n;
  n.kind = wrong_len ? NoticeKind::dlc_mismatch : NoticeKind::decode_failure;
  n.frame = current_ordinal_;
  n.t_ns = frame.timestamp_ns;
  n.message = message;
  n.len = frame.len;
  n.missing = static_cast<std::uint8_t>(std::min<std::size_t>(missing, 255));
  if (!notices_.push(n)) ++diag_.notices_dropped;
}

// An enumerated value through the binding's map; one outside it is counted and dropped (the
// channel holds its last value or goes stale), never read as some other state.
bool Pipeline::map_value(std::size_t slot, double value, double& code) noexcept {
  const SlotMap& m = slot_map_[slot];
  for (std::size_t i = 0; i < m.n; ++i) {
    if (std::fabs(m.entries[i].value - value) <= 1e-9 * std::max(1.0, std::fabs(value))) {
      code = m.entries[i].code;
      return true;
    }
  }
  const Channel c = slot_channel_[slot];
  UnexpectedValues& u = diag_.unexpected[dsp::index(c)];
  ++u.count;
  bool known = false;
  for (std::size_t i = 0; i < u.distinct; ++i) known = known || u.sample[i] == value;
  if (!known && u.distinct < u.sample.size()) u.sample[u.distinct++] = value;
  if (u.first_frame == 0) {
    u.first_frame = current_ordinal_;
    FrameNotice n;
    n.kind = NoticeKind::unexpected_value;
    n.frame = current_ordinal_;
    n.channel = c;
    n.value = value;
    if (!notices_.push(n)) ++diag_.notices_dropped;
  }
  return false;
}

void Pipeline::note_unknown(const can::CanFrame& frame) noexcept {
  ++diag_.unknown_ids;
  if (unknown_id_count_ == unknown_ids_.size()) return;
  const std::uint32_t key = frame.id | (frame.is_extended() ? 0x80000000U : 0U);
  for (std::size_t i = 0; i < unknown_id_count_; ++i) {
    if (unknown_ids_[i] == key) return;
  }
  unknown_ids_[unknown_id_count_++] = key;
}

// The stream's clock jumped (frame_clock.hpp): what is pending is settled as the end of input
// would settle it (windows cut short are emitted, flagged), then every stage starts afresh at the
// held frame. The ROM, the counters and the output rings carry on.
void Pipeline::restart_segment() noexcept {
  ++diag_.time_jumps;
  note_time_event(NoticeKind::time_jump);
  while (detector_.finish()) handle_event();
  detector_.restart();
  bank_.restart();
  twvdv_.reset();
  tossd_.reset();
  recent_ = {};
  recent_head_ = 0;
  have_frame_ = false;
  have_row_ = false;  // the VDV meter counts its samples afresh: their times start at the next row
}

void Pipeline::ingest(const can::CanFrame& frame, std::uint64_t ordinal) noexcept {
  current_ordinal_ = ordinal;
  if (frame.is_error()) {
    ++diag_.error_frames;
    return;
  }
  if (frame.is_remote()) {
    ++diag_.remote_frames;
    return;
  }
  if (have_frame_ && frame.timestamp_ns < newest_frame_ns_) ++diag_.time_backwards;
  newest_frame_ns_ = have_frame_ ? std::max(newest_frame_ns_, frame.timestamp_ns) : frame.timestamp_ns;
  have_frame_ = true;
  const std::int32_t m = codec_->find_index(frame.id, frame.is_extended());
  if (m < 0) {
    note_unknown(frame);
    return;
  }
  const std::size_t expected = selection_->bound_count(m);
  if (expected == 0) {
    ++diag_.unbound_frames;
    return;
  }
  const std::size_t written = selection_->decode(m, frame, slot_values_);
  ++message_health_[static_cast<std::size_t>(m)].frames;
  if (written < expected || frame.len != codec_->messages()[static_cast<std::size_t>(m)].length())
    note_message(m, frame, expected - written);
  for (std::size_t k = 0; k < written; ++k) {
    const can::SlotValue& v = slot_values_[k];
    double x = slot_scale_[v.slot] * v.value + slot_offset_[v.slot];
    if (slot_map_[v.slot].n > 0 && !map_value(v.slot, v.value, x)) continue;
    track_step(slot_channel_[v.slot], x);
    bank_.push(slot_channel_[v.slot], measured_at_ns(frame.timestamp_ns, slot_latency_ns_[v.slot]), x);
  }
  dsp::GridRow row;
  while (bank_.next_row(row)) process_row(row);
}

// The latency is in [0, 0.2 s]; a frame stamped near the lowest int64 saturates there instead of
// wrapping to the far future (the clock then treats it as the glitch it is).
std::int64_t Pipeline::measured_at_ns(std::int64_t frame_ns, std::int64_t latency_ns) noexcept {
  std::int64_t t = 0;
  return __builtin_sub_overflow(frame_ns, latency_ns, &t) ? std::numeric_limits<std::int64_t>::min() : t;
}

void Pipeline::track_step(dsp::Channel c, double x) noexcept {
  StepTracker& t = steps_[dsp::index(c)];
  const double d = std::abs(x - t.last);
  t.last = x;
  const bool first = !t.any;
  t.any = true;
  if (first || !(d > 0.0) || !std::isfinite(d)) return;
  std::size_t least = 0;
  for (std::size_t k = 0; k < StepTracker::slots; ++k) {
    if (t.seen[k] > 0 && std::abs(t.step[k] - d) <= 1e-6 * d) {
      ++t.seen[k];
      return;
    }
    if (t.seen[k] < t.seen[least]) least = k;
  }
  t.step[least] = d;
  t.seen[least] = 1;
}

double Pipeline::channel_step(dsp::Channel c) const noexcept {
  const StepTracker& t = steps_[dsp::index(c)];
  const std::uint32_t most = *std::max_element(t.seen.begin(), t.seen.end());
  double best = 0.0;
  for (std::size_t k = 0; k < StepTracker::slots; ++k) {
    const bool frequent = t.seen[k] >= 3 && 20ULL * t.seen[k] >= most;
    if (frequent && (best == 0.0 || t.step[k] < best)) best = t.step[k];
  }
  return best;
}

double Pipeline::channel_cycle_s(dsp::Channel c) const noexcept { return bank_.resampler(c).cycle_s(); }

double Pipeline::downstream_count_deg(int gear) const noexcept {
  const double road = config_.detector.ratios.gear_ratio(gear) * config_.detector.ratios.final_drive;
  // A count of edges per cycle steps by speed / edges-per-cycle; a step under 0.2 % of the speed
  // (500 edges a cycle) is a DBC factor or a timer's resolution, not a count: no count term.
  const auto count = [&](Channel c) {
    const double step = channel_step(c);
    const bool counted = config_.bank.present[dsp::index(c)] && step > 0.002 * std::abs(steps_[dsp::index(c)].last);
    return counted ? 6.0 * step * channel_cycle_s(c) * road : 0.0;
  };
  if (config_.lash_downstream == LashDownstream::diff) return count(Channel::diff_speed_rpm);
  const double rl = count(Channel::wheel_rl_rpm), rr = count(Channel::wheel_rr_rpm);
  // Both wheels averaged: the mean's error is uniform-like with the rms of the two counts over 2.
  return rl > 0.0 && rr > 0.0 ? std::hypot(rl, rr) / 2.0 : std::max(rl, rr);
}

void Pipeline::finish() noexcept {
  if (clock_.drop_held()) drop_held_glitch();  // nothing followed it: it was out of line alone
  // The bank keeps the last max_latency_s of input back (a row waits for every channel); those
  // rows are not released, so an event must end that long before the log does to complete.
  while (detector_.finish()) handle_event();
}

// ---- rows ----

void Pipeline::process_row(const dsp::GridRow& row) noexcept {
  ++diag_.rows;
  if (!have_row_) {
    first_row_ns_ = row.t_ns;
    have_row_ = true;
  }
  if (grid_row_observer_ != nullptr) grid_row_observer_(grid_row_observer_context_, row);
  fill_detector_row(row);
  check_tcc(row);
  run_vdv(row);
  const bool completed = detector_.process(drow_);
  if (row_observer_ != nullptr) row_observer_(row_observer_context_, drow_, detector_.gear());
  if (completed) handle_event();
}

void Pipeline::fill_detector_row(const dsp::GridRow& row) noexcept {
  detect::DetectorRow& d = drow_;
  d.t_ns = row.t_ns;
  const auto put = [&](WindowSignal s, Channel c) {
    d.valid[wi(s)] = row.valid(c);
    if (row.valid(c)) d.value[wi(s)] = row[c];
  };
  d.gear_channel_valid = row.valid(Channel::gear);
  d.gear_channel = d.gear_channel_valid ? static_cast<int>(std::lround(row[Channel::gear])) : 0;
  put(WindowSignal::pedal_pct, Channel::pedal_pct);
  put(WindowSignal::engine_torque_nm, Channel::engine_torque_nm);
  put(WindowSignal::prop_torque_nm, Channel::prop_torque_nm);
  put(WindowSignal::engine_rpm, Channel::engine_speed_rpm);
  put(WindowSignal::tis_rpm, Channel::tiss_rpm);
  put(WindowSignal::tos_rpm, Channel::toss_rpm);  // the detector projects the speeds onto TIS
  put(WindowSignal::diff_rpm, Channel::diff_speed_rpm);
  put(WindowSignal::seat_g, Channel::seat_accel_x_g);
  put(WindowSignal::tcc_state, Channel::tcc_locked);
  // Rear wheels: their mean (the differential's output), or the one that is valid.
  const bool rl = row.valid(Channel::wheel_rl_rpm);
  const bool rr = row.valid(Channel::wheel_rr_rpm);
  d.valid[wi(WindowSignal::wheel_rpm)] = rl || rr;
  if (rl || rr) {
    d.value[wi(WindowSignal::wheel_rpm)] = rl && rr ? 0.5 * (row[Channel::wheel_rl_rpm] + row[Channel::wheel_rr_rpm])
                                                    : (rl ? row[Channel::wheel_rl_rpm] : row[Channel::wheel_rr_rpm]);
  }
  d.tcc_state = row.valid(Channel::tcc_locked) ? static_cast<int>(std::lround(row[Channel::tcc_locked])) : -1;
}

void Pipeline::check_tcc(const dsp::GridRow& row) noexcept {
  if (!row.valid(Channel::tcc_locked) || !row.valid(Channel::engine_speed_rpm) || !row.valid(Channel::tiss_rpm)) return;
  const long k = std::lround(row[Channel::tcc_locked]);
  if (k < 0 || k > 2) return;
  const auto i = static_cast<std::size_t>(k);
  ++diag_.tcc_rows[i];
  if (std::fabs(row[Channel::engine_speed_rpm] - row[Channel::tiss_rpm]) < config_.detector.lock_flare_rpm)
    ++diag_.tcc_rows_no_flare[i];
}

void Pipeline::run_vdv(const dsp::GridRow& row) noexcept {
  double accel = nan;
  if (seat_for_vdv_) {
    if (row.valid(Channel::seat_accel_x_g)) accel = row[Channel::seat_accel_x_g] * dsp::standard_gravity_mps2;
  } else if (present(Channel::toss_rpm)) {
    if (row.valid(Channel::toss_rpm)) {
      accel = tossd_.process_mps2(row[Channel::toss_rpm]);
    } else {
      tossd_.reset();
    }
  } else {
    return;
  }
  const Channel tq = present(Channel::prop_torque_nm) ? Channel::prop_torque_nm : Channel::engine_torque_nm;
  const double torque = row.valid(tq) ? row[tq] : nan;
  if (!twvdv_.process(accel, torque)) return;
  const dsp::TwvdvWindow& w = twvdv_.last();
  const double period_ns = 1e9 / bank_.grid_rate_hz();
  VdvWindowResult out;
  out.window = w;
  out.seat = seat_for_vdv_;
  out.t_start_ns = first_row_ns_ + std::llround(static_cast<double>(w.first_sample) * period_ns);
  out.t_end_ns = out.t_start_ns + std::llround(static_cast<double>(w.samples > 0 ? w.samples - 1 : 0) * period_ns);
  ++diag_.vdv_windows;
  if (!w.valid) ++diag_.vdv_invalid_windows;
  recent_[recent_head_] = {out.t_start_ns, out.t_end_ns, w.vdv_accel, w.twvdv, w.valid};
  recent_head_ = (recent_head_ + 1) % recent_.size();
  if (!windows_.push(out)) ++diag_.windows_dropped;
}

// ---- events ----

std::size_t Pipeline::restore_rom(std::span<const rom::RomEntry> entries) noexcept {
  if (diag_.frames != 0) return 0;
  std::size_t taken = 0;
  for (const rom::RomEntry& e : entries) {
    const estimate::AddResult r = rom_.add(e);
    if (r == estimate::AddResult::accepted || r == estimate::AddResult::pending) ++taken;
  }
  return taken;
}

void Pipeline::handle_event() noexcept {
  EventResult r;
  r.event = detector_.event();
  const detect::EventWindow& w = detector_.window();
  r.downstream_count_deg = downstream_count_deg(r.event.gear);  // read here: the fit may run elsewhere
  peak_hold(r);  // now: the recent VDV windows move on while a deferred fit runs
  if (slots_.empty()) {
    const FitFlags f = fit(w, r);
    apply(r, w, f);
    return;
  }
  defer(r, w);
}

// Copies the window into the next slot and queues it. Results must be applied in event order,
// so when every slot is busy the frame path waits for the oldest (counted: a fit thread that
// cannot keep up with events seconds apart is a fault worth seeing, losing the event is not).
void Pipeline::defer(const EventResult& r, const detect::EventWindow& w) noexcept {
  apply_done();
  if (submitted_ - applied_ == slots_.size()) {
    ++diag_.fit_waits;
    while (submitted_ - applied_ == slots_.size()) apply_done();
  }
  const auto index = static_cast<std::uint32_t>(submitted_ % slots_.size());
  FitSlot& slot = slots_[index];
  slot.result = r;
  slot.window = w;
  const std::size_t capacity = detector_.window_samples();
  for (std::size_t k = 0; k < detect::window_signal_count; ++k) {
    const std::span<const double> src = w.signal[k];
    const std::size_t n = std::min(src.size(), capacity);
    double* dst = slot.samples.data() + k * capacity;
    std::copy_n(src.data(), n, dst);
    slot.window.signal[k] = std::span<const double>(dst, n);
  }
  ++submitted_;
  ++diag_.fits_deferred;
  jobs_->try_push(index);  // cannot be full: at most slots_.size() are in flight
}

bool Pipeline::run_deferred_fit() noexcept {
  std::uint32_t index = 0;
  if (!jobs_ || !jobs_->try_pop(index)) return false;
  FitSlot& slot = slots_[index];
  slot.flags = fit(slot.window, slot.result);
  done_->try_push(index);
  return true;
}

void Pipeline::apply_done() noexcept {
  std::uint32_t index = 0;
  while (done_ && done_->try_pop(index)) {
    FitSlot& slot = slots_[index];
    apply(slot.result, slot.window, slot.flags);
    ++applied_;
  }
}

void Pipeline::poll() noexcept { apply_done(); }

Pipeline::FitFlags Pipeline::fit(const detect::EventWindow& w, EventResult& r) noexcept {
  FitFlags f;
  run_shuffle(w, r, f);
  run_lash(w, r, f);
  return f;
}

// The owner's side of an event: counters, the ROM store, the observer, the output ring.
void Pipeline::apply(EventResult& r, const detect::EventWindow& w, const FitFlags& f) noexcept {
  if (f.shuffle_skipped) ++diag_.shuffle_skipped;
  if (f.lash_skipped) ++diag_.lash_skipped;
  if (f.lag_skipped) ++diag_.alignment.skipped;
  if (r.lag_run) {
    ++diag_.alignment.status[std::min<std::size_t>(static_cast<std::size_t>(r.lag.status), 15)];
    if (r.lag.ok()) lag_stats_.add(r.lag.lag_s);
  }
  if (r.shuffle_run) ++diag_.shuffle_status[std::min<std::size_t>(static_cast<std::size_t>(r.shuffle.status), 15)];
  if (r.lash_run) ++diag_.lash_status[std::min<std::size_t>(static_cast<std::size_t>(r.lash.status), 15)];
  if (r.lash_run && r.downstream_count_deg > diag_.lash_count_deg) {
    diag_.lash_count_deg = r.downstream_count_deg;
    diag_.lash_count_gear = r.event.gear;
  }
  const int gear = r.event.gear;
  if (r.event.type == detect::EventType::sb) {
    if (r.shuffle.ok()) ++diag_.sb_not_in_rom;
  } else if (r.shuffle.ok()) {
    const estimate::EventKind kind =
        r.event.type == detect::EventType::ti ? estimate::EventKind::tip_in : estimate::EventKind::tip_out;
    const estimate::Lockup lockup =
        r.event.decay_lockup == detect::LockupState::open ? estimate::Lockup::open : estimate::Lockup::locked;
    r.in_rom_shuffle = true;
    r.rom_shuffle_entry =
        rom::shuffle_entry(gear, kind, lockup, r.shuffle.freq_hz, r.shuffle.zeta, r.shuffle.amplitude);
    r.rom_shuffle = rom_.add(r.rom_shuffle_entry);
    if (r.rom_shuffle == estimate::AddResult::accepted) ++diag_.rom_shuffle_accepted;
    if (r.rom_shuffle == estimate::AddResult::rejected) ++diag_.rom_shuffle_rejected;
    if (r.rom_shuffle == estimate::AddResult::pending) ++diag_.rom_shuffle_pending;
  }
  if (r.lash.ok()) {
    r.in_rom_lash = true;
    r.rom_lash_entry = rom::lash_entry(gear, r.lash.lash_deg, r.lash.lash_sigma_deg, r.lash.k_drive_nm_per_deg,
                                       r.lash.k_coast_nm_per_deg);
    r.rom_lash = rom_.add(r.rom_lash_entry);
    if (r.rom_lash == estimate::AddResult::accepted) ++diag_.rom_lash_accepted;
    if (r.rom_lash == estimate::AddResult::rejected) ++diag_.rom_lash_rejected;
    if (r.rom_lash == estimate::AddResult::pending) ++diag_.rom_lash_pending;
  }
  if (observer_ != nullptr) observer_(observer_context_, r, w);
  if (!events_.push(r)) ++diag_.events_dropped;
}

void Pipeline::run_shuffle(const detect::EventWindow& w, EventResult& r, FitFlags& f) noexcept {
  if (w.trigger >= w.size) {
    f.shuffle_skipped = true;
    return;
  }
  if (config_.shuffle_signal != ShuffleSignal::automatic) {
    if (!w.clean(shuffle_window_signal(config_.shuffle_signal))) {
      f.shuffle_skipped = true;
      return;
    }
    r.shuffle = estimate_shuffle(w, config_.shuffle_signal);
    r.shuffle_signal = config_.shuffle_signal;
    r.shuffle_run = true;
    return;
  }
  constexpr std::array<ShuffleSignal, 3> candidates{ShuffleSignal::tis, ShuffleSignal::prop_torque,
                                                    ShuffleSignal::engine};
  for (const ShuffleSignal s : candidates) {
    if (!w.clean(shuffle_window_signal(s))) continue;
    if (s == ShuffleSignal::engine && r.event.decay_lockup != detect::LockupState::locked) continue;
    const estimate::ShuffleEstimate e = estimate_shuffle(w, s);
    if (!r.shuffle_run || better(e, r.shuffle)) {
      r.shuffle = e;
      r.shuffle_signal = s;
    }
    r.shuffle_run = true;
  }
  if (!r.shuffle_run) f.shuffle_skipped = true;
}

// The free decay starts once the torque has settled and the lock-up clutch closed again (a
// stab's after its release); the detector found that point, so no onset search is needed.
estimate::ShuffleEstimate Pipeline::estimate_shuffle(const detect::EventWindow& w, ShuffleSignal s) noexcept {
  const std::span<const double> x = w[shuffle_window_signal(s)].subspan(w.trigger);
  return config_.shuffle_onset_from_detector && w.onset >= w.trigger ? shuffle_.estimate(x, w.onset - w.trigger)
                                                                     : shuffle_.estimate(x);
}

void Pipeline::run_lash(const detect::EventWindow& w, EventResult& r, FitFlags& f) noexcept {
  if (!config_.lash_enabled || r.event.type != detect::EventType::ti) return;
  estimate::LashWindow lw;
  if (!lash_window(config_, w, r, lash_torque_, lw)) {
    f.lash_skipped = true;
    return;
  }
  r.lash = lash_.estimate(lw);
  r.lash_run = true;
  run_lag(lw, r, f);
}

// The lash fit's traverse, from the coast contact's end to the drive contact's start, is where
// the free play is crossed: the lag estimate masks it (with its guard) and reads the rest of the
// very window the lash fit read.
void Pipeline::run_lag(const estimate::LashWindow& lw, EventResult& r, FitFlags& f) noexcept {
  if (!config_.alignment.estimate_lag) return;
  const estimate::LashEstimate& l = r.lash;
  if (l.coast.size() == 0 || l.drive.size() == 0) {
    f.lag_skipped = true;
    return;
  }
  const std::size_t n = std::min(lw.upstream_rpm.size(), lw.downstream_rpm.size());
  const std::span<double> rel(lag_relative_.data(), std::min(n, lag_relative_.size()));
  for (std::size_t i = 0; i < rel.size(); ++i) rel[i] = lw.upstream_rpm[i] - lw.downstream_rpm[i];
  estimate::LagWindow g;
  g.relative_rpm = rel;
  g.torque_nm = lw.torque_nm;
  g.traverse_begin = l.coast.end;
  g.traverse_end = l.drive.begin;
  r.lag = lag_.estimate(g);
  r.lag_run = true;
}

AlignmentDiagnostics Pipeline::alignment() const noexcept {
  AlignmentDiagnostics a = diag_.alignment;
  a.enabled = config_.alignment.estimate_lag;
  a.residual = lag_stats_.summary(config_.alignment.min_events);
  const auto latency = [this](Channel c) {
    const auto& b = config_.channels[dsp::index(c)];
    return b ? b->latency_s : 0.0;
  };
  a.tiss_latency_s = latency(Channel::tiss_rpm);
  a.torque_latency_s = latency(Channel::prop_torque_nm);
  if (config_.lash_downstream == LashDownstream::diff) {
    a.downstream = Channel::diff_speed_rpm;
    a.downstream_latency_s = latency(Channel::diff_speed_rpm);
  } else {
    a.downstream = Channel::wheel_rl_rpm;
    a.downstream_latency_s = 0.5 * (latency(Channel::wheel_rl_rpm) + latency(Channel::wheel_rr_rpm));
  }
  return a;
}

void Pipeline::peak_hold(EventResult& r) const noexcept {
  const std::int64_t t0 = r.event.t_ns;
  const std::int64_t t1 = t0 + std::llround(config_.detector.metric_window_s * 1e9);
  for (const RecentWindow& w : recent_) {
    if (!w.valid || w.end_ns <= t0 || w.start_ns >= t1) continue;
    if (!r.vdv_valid || w.vdv > r.vdv) r.vdv = w.vdv;
    if (!r.vdv_valid || w.twvdv > r.twvdv) r.twvdv = w.twvdv;
    r.vdv_valid = true;
  }
}

PipelineDiagnostics Pipeline::diagnostics() const noexcept {
  PipelineDiagnostics d = diag_;
  for (std::size_t c = 0; c < dsp::channel_count; ++c) {
    d.channel[c] = bank_.counters(static_cast<Channel>(c));
    d.present[c] = config_.bank.present[c];
  }
  d.detector = detector_.counters();
  d.alignment = alignment();
  return d;
}

}  // namespace dl::pipeline
