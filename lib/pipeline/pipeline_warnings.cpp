#include "pipeline/pipeline_warnings.hpp"

#include <cmath>

#include <fmt/format.h>

#include "config/gears.hpp"
#include "config/text.hpp"

namespace dl::pipeline {

using dsp::Channel;

namespace {

// Of all data frames, this share with unknown ids says "wrong DBC for this log" (a log usually
// carries other ECUs' traffic too, so a minority of unknown ids is normal).
constexpr double unknown_share_limit = 0.5;
constexpr std::uint64_t unknown_min_frames = 20;

std::string id_text(std::uint32_t id, bool extended) {
  return extended ? fmt::format("0x{:08X} (extended)", id) : fmt::format("0x{:03X}", id);
}

std::string binding_text(const Pipeline& p, Channel c) {
  const auto& b = p.config().channels[dsp::index(c)];
  if (!b) return std::string(dsp::channel_name(c));
  std::string s = fmt::format("channels.{} ({}.{}", dsp::channel_name(c), b->message, b->signal);
  if (const can::MessageCodec* m = p.codec().find(b->message)) s += ", id " + id_text(m->id(), m->extended());
  return s + ")";
}

// What a channel's absence costs, in the terms of the configuration actually built.
std::string_view consequence(const Pipeline& p, Channel c) {
  const PipelineConfig& cfg = p.config();
  switch (c) {
    case Channel::tiss_rpm:
      return "no shuffle, lash or event can be analysed without the input speed";
    case Channel::pedal_pct:
      return "no tip-in or tip-out can be triggered (the trigger is the pedal)";
    case Channel::engine_torque_nm:
      return cfg.detector.use_pedal ? "the features that need the engine torque are off"
                                    : "no tip-in or tip-out can be triggered (the trigger is the engine torque)";
    case Channel::seat_accel_x_g:
      return "no VDV or TWVDV is computed (the basis is the seat)";
    case Channel::prop_torque_nm:
      return "no lash estimate, and no TWVDV weighting by prop torque";
    case Channel::gear:
      return "the gear is taken from TIS/TOS where they match a ratio";
    default:
      return "the features that need it are off";
  }
}

void add(std::vector<Warning>& out, WarningKind kind, std::string text, std::uint64_t frame = 0) {
  out.push_back({kind, frame, std::move(text)});
}

void message_warnings(const Pipeline& p, std::vector<Warning>& out) {
  const std::span<const MessageHealth> health = p.message_health();
  const auto& messages = p.codec().messages();
  for (std::size_t m = 0; m < health.size(); ++m) {
    const MessageHealth& h = health[m];
    if (h.first_problem_frame == 0) continue;
    const can::MessageCodec& mc = messages[m];
    const std::string name = fmt::format("message {} ({})", mc.name(), id_text(mc.id(), mc.extended()));
    if (h.dlc_mismatches > 0) {
      const std::string effect = h.decode_failures == 0
                                     ? std::string("the bound signals still fit")
                                     : fmt::format("{} of them did not carry every bound signal", h.decode_failures);
      add(out, WarningKind::dlc_mismatch,
          fmt::format("{}: {} of {} frames have another data length than the DBC's {} bytes; {} (first such frame "
                      "here)",
                      name, h.dlc_mismatches, h.frames, mc.length(), effect),
          h.first_problem_frame);
    } else {
      add(out, WarningKind::decode_failure,
          fmt::format("{}: {} of {} frames did not carry every bound signal (first such frame here)", name,
                      h.decode_failures, h.frames),
          h.first_problem_frame);
    }
  }
}

void channel_warnings(const Pipeline& p, const PipelineDiagnostics& d, std::vector<Warning>& out) {
  std::vector<Channel> never;
  std::size_t bound = 0;
  for (std::size_t c = 0; c < dsp::channel_count; ++c) {
    if (!d.present[c]) continue;
    ++bound;
    const dsp::ResamplerCounters& k = d.channel[c];
    // Values dropped as unexpected have their own warning (value_warnings), which says more.
    if (k.accepted + k.nonfinite + k.duplicates + k.backwards == 0 && d.unexpected[c].count == 0)
      never.push_back(static_cast<Channel>(c));
  }
  if (d.frames == 0 || never.empty()) return;
  if (never.size() == bound) {
    std::string names;
    for (const Channel c : never) names += (names.empty() ? "" : ", ") + std::string(dsp::channel_name(c));
    add(out, WarningKind::no_bound_channel,
        fmt::format("not one of the {} bound channels ({}) had a sample in {} frames: does the analyzer's DBC "
                    "describe this input?",
                    bound, names, d.frames));
    return;
  }
  for (const Channel c : never) {
    const auto& b = p.config().channels[dsp::index(c)];
    const can::MessageCodec* m = p.codec().find(b->message);
    const std::uint64_t frames =
        m == nullptr ? 0 : p.message_health()[static_cast<std::size_t>(m - p.codec().messages().data())].frames;
    const std::string why = frames == 0 ? std::string("no frame of the message in the input")
                                        : fmt::format("{} frames of the message, none carried the signal", frames);
    add(out, WarningKind::channel_never_seen,
        fmt::format("{} never had a sample ({}): {}", binding_text(p, c), why, consequence(p, c)));
  }
}

// A channel seen but not throughout: its gaps and the grid values they left invalid, its
// NaN/inf samples (dropped by the resampler).
void partial_channel_warnings(const Pipeline& p, const PipelineDiagnostics& d, std::vector<Warning>& out) {
  for (std::size_t c = 0; c < dsp::channel_count; ++c) {
    const dsp::ResamplerCounters& k = d.channel[c];
    if (!d.present[c] || k.accepted == 0) continue;
    const auto ch = static_cast<Channel>(c);
    if (k.gaps > 0 || k.stale_outputs > 0)
      add(out, WarningKind::channel_gaps,
          fmt::format("{}: {} gaps in its samples; {} grid values were too old and left invalid", binding_text(p, ch),
                      k.gaps, k.stale_outputs));
    if (k.nonfinite > 0)
      add(out, WarningKind::channel_nonfinite,
          fmt::format("{}: {} samples were NaN or infinite (dropped)", binding_text(p, ch), k.nonfinite));
  }
}

void gear_warnings(const Pipeline& p, const PipelineDiagnostics& d, std::vector<Warning>& out) {
  if (!d.present[dsp::index(Channel::gear)] || d.channel[dsp::index(Channel::gear)].accepted == 0) return;
  const detect::DetectorCounters& k = d.detector;
  if (k.rows > 0 && k.gear_reported_rows == 0) {
    add(out, WarningKind::gear_never_reported,
        k.gear_inferred_rows > 0
            ? fmt::format("{} never reported a driving gear (1..{}): the gear was inferred from TIS/TOS on {} of {} "
                          "rows",
                          binding_text(p, Channel::gear), config::max_gears, k.gear_inferred_rows, k.rows)
            : fmt::format("{} never reported a driving gear (1..{}), and TIS/TOS matched no ratio: no event has a "
                          "gear",
                          binding_text(p, Channel::gear), config::max_gears));
  }
}

// An enumerated channel's values outside its map; the map in force says what was expected.
void value_warnings(const Pipeline& p, const PipelineDiagnostics& d, std::vector<Warning>& out) {
  for (std::size_t c = 0; c < dsp::channel_count; ++c) {
    const UnexpectedValues& u = d.unexpected[c];
    if (u.count == 0) continue;
    const auto ch = static_cast<Channel>(c);
    std::string seen;
    for (std::size_t i = 0; i < u.distinct; ++i)
      seen += (seen.empty() ? "" : ", ") + config::format_number(u.sample[i]);
    const auto& b = p.config().channels[c];
    std::string expected;
    for (const ValueCode& v : b->values.empty() ? identity_values(ch) : b->values)
      expected +=
          (expected.empty() ? "" : ", ") + fmt::format("{} {}", config::format_number(v.value), code_name(ch, v.code));
    add(out, WarningKind::unexpected_value,
        fmt::format("{} said {} on {} frames (first here), outside its values ({}): dropped, not reinterpreted; give "
                    "the binding a values: map if the DBC encodes it otherwise",
                    binding_text(p, ch), seen, u.count, expected),
        u.first_frame);
  }
}

// The TCM's state against the speeds: a clutch read as slipping that never flares is locked in
// the vehicle's encoding (0 unlocked / 1 locked read as 0/1/2), one read as locked that always
// flares is not locked.
void tcc_warnings(const Pipeline& p, const PipelineDiagnostics& d, std::vector<Warning>& out) {
  const double min_rows = p.config().detector.sample_rate_hz;  // a second of evidence
  const double flare = p.config().detector.lock_flare_rpm;
  const auto share = [&](std::size_t k) {
    return static_cast<double>(d.tcc_rows_no_flare[k]) / static_cast<double>(d.tcc_rows[k]);
  };
  const std::string who = binding_text(p, Channel::tcc_locked);
  if (static_cast<double>(d.tcc_rows[1]) >= min_rows && share(1) > 0.9) {
    add(out, WarningKind::tcc_encoding,
        fmt::format("{} reads 1 (slipping) on {} rows, {:.0f} % of them with engine and TIS within {} rpm (no slip): "
                    "is 1 'locked' in this vehicle's encoding? give the binding values: {{0: open, 1: locked}}",
                    who, d.tcc_rows[1], 100.0 * share(1), config::format_number(flare)));
  }
  if (static_cast<double>(d.tcc_rows[2]) >= min_rows && share(2) < 0.1) {
    add(out, WarningKind::tcc_encoding,
        fmt::format("{} reads 2 (locked) on {} rows, but engine and TIS differ by more than {} rpm on {:.0f} % of "
                    "them: is 2 'locked' in this vehicle's encoding?",
                    who, d.tcc_rows[2], config::format_number(flare), 100.0 * (1.0 - share(2))));
  }
}

void unknown_warnings(const Pipeline& p, const PipelineDiagnostics& d, std::vector<Warning>& out) {
  const std::uint64_t data = d.frames - d.error_frames - d.remote_frames - d.time_glitches;
  if (data < unknown_min_frames ||
      static_cast<double>(d.unknown_ids) <= unknown_share_limit * static_cast<double>(data))
    return;
  std::string ids;
  for (const std::uint32_t key : p.unknown_id_sample())
    ids += (ids.empty() ? "" : ", ") + id_text(key & 0x1FFFFFFFU, (key & 0x80000000U) != 0);
  add(out, WarningKind::unknown_ids,
      fmt::format("{} of {} frames ({:.1f} %) have ids the DBC does not know (first: {}): is it this input's DBC?",
                  d.unknown_ids, data, 100.0 * static_cast<double>(d.unknown_ids) / static_cast<double>(data), ids));
}

}  // namespace

std::string_view to_string(WarningKind kind) noexcept {
  switch (kind) {
    case WarningKind::time_glitch:
      return "time_glitch";
    case WarningKind::time_jump:
      return "time_jump";
    case WarningKind::dlc_mismatch:
      return "dlc_mismatch";
    case WarningKind::decode_failure:
      return "decode_failure";
    case WarningKind::fallback:
      return "fallback";
    case WarningKind::channel_never_seen:
      return "channel_never_seen";
    case WarningKind::no_bound_channel:
      return "no_bound_channel";
    case WarningKind::channel_gaps:
      return "channel_gaps";
    case WarningKind::channel_nonfinite:
      return "channel_nonfinite";
    case WarningKind::unknown_ids:
      return "unknown_ids";
    case WarningKind::gear_never_reported:
      return "gear_never_reported";
    case WarningKind::unexpected_value:
      return "unexpected_value";
    case WarningKind::tcc_encoding:
      return "tcc_encoding";
    case WarningKind::coarse_speed:
      return "coarse_speed";
    case WarningKind::misaligned_channels:
      return "misaligned_channels";
    case WarningKind::notices_dropped:
      return "notices_dropped";
    case WarningKind::log:
      break;
  }
  return "log";
}

WarningKind warning_kind(NoticeKind kind) noexcept {
  switch (kind) {
    case NoticeKind::time_glitch:
      return WarningKind::time_glitch;
    case NoticeKind::time_jump:
      return WarningKind::time_jump;
    case NoticeKind::dlc_mismatch:
      return WarningKind::dlc_mismatch;
    case NoticeKind::unexpected_value:
      return WarningKind::unexpected_value;
    case NoticeKind::decode_failure:
      break;
  }
  return WarningKind::decode_failure;
}

std::string describe(const FrameNotice& n, const can::Codec& codec) {
  const double jump_s = (static_cast<double>(n.t_ns) - static_cast<double>(n.previous_ns)) * 1e-9;
  if (n.kind == NoticeKind::time_glitch)
    return fmt::format("timestamp {:+.6f} s off the log's time, alone: dropped as a glitch", jump_s);
  if (n.kind == NoticeKind::time_jump)
    return fmt::format("the log's time jumps by {:+.6f} s here: a new segment starts", jump_s);
  if (n.kind == NoticeKind::unexpected_value)
    return fmt::format("channels.{} said {}, not one of its values (dropped)", dsp::channel_name(n.channel),
                       config::format_number(n.value));
  const auto& messages = codec.messages();
  if (n.message < 0 || static_cast<std::size_t>(n.message) >= messages.size()) return "a bound message's frame";
  const can::MessageCodec& m = messages[static_cast<std::size_t>(n.message)];
  const std::string name = fmt::format("message {} ({})", m.name(), id_text(m.id(), m.extended()));
  if (n.kind == NoticeKind::dlc_mismatch)
    return fmt::format("{}: {} data bytes, the DBC says {}; {} bound signals not decoded", name, n.len, m.length(),
                       n.missing);
  return fmt::format("{}: {} bound signals not decoded", name, n.missing);
}

std::vector<Warning> fallback_warnings(const Pipeline& p) {
  std::vector<Warning> out;
  const auto has = [&](Channel c) { return p.present(c); };
  if (!has(Channel::pedal_pct))
    add(out, WarningKind::fallback,
        "channels.pedal_pct is not bound: tip-ins and tip-outs are triggered on the engine torque "
        "(engine_torque_nm) instead of the pedal");
  if (!has(Channel::seat_accel_x_g))
    add(out, WarningKind::fallback,
        has(Channel::toss_rpm) ? "channels.seat_accel_x_g is not bound: VDV and TWVDV are computed from TOSSd (Eq. "
                                 "21, the output-shaft speed's derivative), not comparable with seat-based values"
                               : "channels.seat_accel_x_g and toss_rpm are not bound: no VDV or TWVDV");
  if (!has(Channel::gear))
    add(out, WarningKind::fallback, "channels.gear is not bound: the gear is inferred from TIS/TOS and the ratios");
  if (!has(Channel::prop_torque_nm))
    add(out, WarningKind::fallback,
        "channels.prop_torque_nm is not bound: no lash estimate; ramp rate, peak torque and TWVDV use the engine "
        "torque");
  else if (p.config().lash_enabled && p.config().lash_downstream == LashDownstream::diff &&
           !has(Channel::diff_speed_rpm))
    add(out, WarningKind::fallback,
        "channels.diff_speed_rpm is not bound and lash.downstream is diff: no lash estimate");
  else if (p.config().lash_enabled && p.config().lash_downstream == LashDownstream::wheel &&
           !has(Channel::wheel_rl_rpm) && !has(Channel::wheel_rr_rpm))
    add(out, WarningKind::fallback,
        "channels.wheel_rl_rpm/wheel_rr_rpm are not bound and lash.downstream is wheel: no lash estimate");
  return out;
}

namespace {

// A counted speed integrates to within one count of the angle; the lash is the difference of two
// such angles, so a count near the lash's size leaves nothing to estimate (lash.hpp, step 9 (c)).
void coarse_speed_warning(const Pipeline& p, const PipelineDiagnostics& d, std::vector<Warning>& out) {
  const PipelineConfig& c = p.config();
  if (!(d.lash_count_deg > c.lash_max_count_deg)) return;
  const bool diff = c.lash_downstream == LashDownstream::diff;
  const Channel ch = diff ? Channel::diff_speed_rpm : Channel::wheel_rl_rpm;
  const double cycle_s = p.channel_cycle_s(ch);
  add(out, WarningKind::coarse_speed,
      fmt::format("lash: {} moves in steps of {:.4g} rpm every {:.0f} ms (a count of tone-wheel edges): one "
                  "count is {:.1f} deg at the TIS plane in gear {}, so a tip-in's lash carries at least {:.1f} deg "
                  "(1 sigma) of count error; bind an edge-timed or finer downstream speed for lash (lash.downstream)",
                  dsp::channel_name(ch), p.channel_step(ch), cycle_s * 1e3, d.lash_count_deg, d.lash_count_gear,
                  d.lash_count_deg / std::sqrt(6.0)));
}

// The lag estimate's interval clear of zero by more than the margin: the declared latencies are
// off by about that much. It only reports; the analysis used the declared ones.
void alignment_warning(const Pipeline& p, const PipelineDiagnostics& d, std::vector<Warning>& out) {
  const AlignmentDiagnostics& a = d.alignment;
  const estimate::Interval& ci = a.residual.ci95_s;
  const double margin = p.config().alignment.warn_margin_s;
  if (!a.enabled || !ci.valid || (ci.lo <= margin && ci.hi >= -margin)) return;
  const bool late = ci.lo > margin;
  const std::string speeds = fmt::format(
      "tiss_rpm/{}", a.downstream == Channel::diff_speed_rpm ? "diff_speed_rpm" : "wheel_rl_rpm/wheel_rr_rpm");
  const std::string advice =
      late ? fmt::format("declare latency_s on {} (now {:.1f} and {:.1f} ms) or less on the torque (now {:.1f} ms)",
                         speeds, a.tiss_latency_s * 1e3, a.downstream_latency_s * 1e3, a.torque_latency_s * 1e3)
           : fmt::format("declare latency_s on prop_torque_nm (now {:.1f} ms; a bridge filter's delay?) or less on {}",
                         a.torque_latency_s * 1e3, speeds);
  add(out, WarningKind::misaligned_channels,
      fmt::format("alignment: the speeds look {:.1f} ms {} relative to prop_torque_nm after the declared latencies "
                  "(95 % interval [{:.1f}, {:.1f}] ms over {} tip-ins): {}; the analysis used the declared ones",
                  std::abs(a.residual.median_s) * 1e3, late ? "late" : "early", ci.lo * 1e3, ci.hi * 1e3,
                  a.residual.used, advice));
}

}  // namespace

std::vector<Warning> run_warnings(const Pipeline& p) {
  std::vector<Warning> out;
  const PipelineDiagnostics d = p.diagnostics();
  message_warnings(p, out);
  channel_warnings(p, d, out);
  partial_channel_warnings(p, d, out);
  gear_warnings(p, d, out);
  value_warnings(p, d, out);
  tcc_warnings(p, d, out);
  unknown_warnings(p, d, out);
  coarse_speed_warning(p, d, out);
  alignment_warning(p, d, out);
  if (d.notices_dropped > 0)
    add(out, WarningKind::notices_dropped,
        fmt::format("{} frame notices were dropped (not drained in time); the counters still hold them",
                    d.notices_dropped));
  return out;
}

}  // namespace dl::pipeline
