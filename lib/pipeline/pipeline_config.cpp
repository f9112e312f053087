#include "pipeline/pipeline_config.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <numbers>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>
#include "detect/text_format.hpp"

#include "config/gears.hpp"
#include "config/text.hpp"
#include "config/yaml_node.hpp"

namespace dl::pipeline {

using detect::text_format;
namespace {

using dsp::Channel;

constexpr std::array<std::string_view, 3> gear_source_names{"channel", "ratio", "auto"};
constexpr std::array<std::string_view, 2> method_names{"peaks", "pencil"};
constexpr std::array<std::string_view, 6> shuffle_signal_names{"tis", "tos", "diff", "prop_torque", "engine", "auto"};
constexpr std::array<std::string_view, 2> downstream_names{"wheel", "diff"};
constexpr std::array<std::string_view, 2> form_names{"product_eq22", "geometric_mean_code"};
constexpr std::array<std::string_view, 2> difference_names{"per_sample", "per_second"};
constexpr std::array<std::string_view, 6> weighting_names{"Wk", "Wd", "Wf", "Wc", "We", "Wj"};

#define DL_REAL(key, member, lo, hi, unit, help)                               \
  Tunable {                                                                    \
    {key, unit, lo, hi, help}, TunableKind::real, {},                          \
        [](const PipelineConfig& c) { return static_cast<double>(c.member); }, \
        [](PipelineConfig& c, double v) { c.member = v; }                      \
  }
#define DL_INT(key, member, lo, hi, unit, help)                                                          \
  Tunable {                                                                                              \
    {key, unit, lo, hi, help}, TunableKind::integer, {},                                                 \
        [](const PipelineConfig& c) { return static_cast<double>(c.member); },                           \
        [](PipelineConfig& c, double v) { c.member = static_cast<decltype(c.member)>(std::llround(v)); } \
  }
#define DL_FLAG(key, member, help)                                                                              \
  Tunable {                                                                                                     \
    {key, "", 0, 1, help}, TunableKind::flag, {}, [](const PipelineConfig& c) { return c.member ? 1.0 : 0.0; }, \
        [](PipelineConfig& c, double v) { c.member = v != 0.0; }                                                \
  }
#define DL_CHOICE(key, member, names, help)                                                                  \
  Tunable {                                                                                                  \
    {key, "", 0, static_cast<double>(names.size() - 1), help}, TunableKind::choice, names,                   \
        [](const PipelineConfig& c) { return static_cast<double>(static_cast<int>(c.member)); },             \
        [](PipelineConfig& c, double v) { c.member = static_cast<decltype(c.member)>(static_cast<int>(v)); } \
  }

// Applies to every channel's resampler.
double get_stale(const PipelineConfig& c) { return c.bank.channel[0].stale_cycles; }
void set_stale(PipelineConfig& c, double v) {
  for (auto& ch : c.bank.channel) ch.stale_cycles = v;
}
double get_gap(const PipelineConfig& c) { return c.bank.channel[0].gap_cycles; }
void set_gap(PipelineConfig& c, double v) {
  for (auto& ch : c.bank.channel) ch.gap_cycles = v;
}

const std::array registry{
    DL_REAL("grid.rate_hz", bank.grid_rate_hz, 50.0, 5000.0, "Hz", "analysis grid every channel is resampled onto"),
    DL_REAL("grid.max_latency_s", bank.max_latency_s, 0.01, 5.0, "s", "longest a grid row waits for a slow channel"),
    Tunable{{"grid.stale_cycles", "cycles", 1.0, 100.0, "a value older than this many input cycles is invalid"},
            TunableKind::real,
            {},
            get_stale,
            set_stale},
    Tunable{{"grid.gap_cycles", "cycles", 1.0, 100.0, "an input interval above this many cycles counts as a gap"},
            TunableKind::real,
            {},
            get_gap,
            set_gap},
    DL_REAL("detector.pedal_on_pct", detector.pedal_on_pct, 0.1, 90.0, "%",
            "Eq. 8 threshold: a TI when the pedal rises above it"),
    DL_REAL("detector.pedal_off_pct", detector.pedal_off_pct, 0.0, 90.0, "%",
            "a TO when the pedal falls below it (hysteresis, <= on)"),
    DL_REAL("detector.sb_max_s", detector.sb_max_s, 0.05, 5.0, "s",
            "a TI followed by a TO within this is one throttle stab (SB)"),
    DL_REAL("detector.torque_on_nm", detector.torque_on_nm, -500.0, 2000.0, "Nm",
            "torque trigger (no pedal): TI above this boxcar mean"),
    DL_REAL("detector.torque_off_nm", detector.torque_off_nm, -500.0, 2000.0, "Nm",
            "torque trigger: TO below this (<= on)"),
    DL_REAL("detector.torque_mean_s", detector.torque_mean_s, 0.0, 1.0, "s",
            "boxcar of the torque trigger (torqtrigz: 50 samples)"),
    DL_CHOICE("detector.gear_source", detector.gear_source, gear_source_names,
              "gear from the gear channel, from TIS/TOS, or channel else ratio"),
    DL_REAL("detector.shift_guard_s", detector.shift_guard_s, 0.0, 10.0, "s",
            "reject a trigger this soon after a gear change"),
    DL_REAL("detector.ratio_tolerance", detector.ratio_tolerance, 0.001, 0.5, "1",
            "TIS/TOS may differ from the gear ratio by this (relative)"),
    DL_REAL("detector.ratio_mismatch_s", detector.ratio_mismatch_s, 0.0, 5.0, "s",
            "a longer ratio mismatch inside a window rejects the event"),
    DL_REAL("detector.min_tos_rpm", detector.min_tos_rpm, 0.0, 10000.0, "rpm",
            "the ratio is not checked below this output speed"),
    DL_REAL("detector.pre_s", detector.pre_s, 0.0, 5.0, "s",
            "window before the trigger (raised to what the lash estimator needs)"),
    DL_REAL("detector.post_s", detector.post_s, 0.2, 10.0, "s",
            "window after the trigger (raised to what the shuffle estimator needs)"),
    DL_REAL("detector.metric_window_s", detector.metric_window_s, 0.1, 10.0, "s",
            "per-event metrics span after the trigger (the 1.5 s truncation)"),
    DL_INT("detector.max_captures", detector.max_captures, 1.0, 32.0, "windows",
           "events captured at the same time; more are rejected (counted)"),
    DL_INT("detector.max_invalid_samples", detector.max_invalid_samples, 0.0, 100000.0, "samples",
           "invalid samples a signal may have in a window and still be used"),
    DL_REAL("detector.shuffle_band_low_hz", detector.shuffle_band_low_hz, 0.01, 100.0, "Hz",
            "band-pass for peak-to-peak metrics, lower edge"),
    DL_REAL("detector.shuffle_band_high_hz", detector.shuffle_band_high_hz, 0.1, 200.0, "Hz",
            "band-pass for peak-to-peak metrics, upper edge"),
    DL_INT("detector.shuffle_band_order", detector.shuffle_band_order, 1.0, 8.0, "1",
           "Butterworth band-pass order (zero-phase)"),
    DL_REAL("detector.torque_lowpass_hz", detector.torque_lowpass_hz, 0.1, 200.0, "Hz",
            "zero-phase low-pass of the torques before ramp, peak and lash metrics"),
    DL_REAL("detector.ramp_base_s", detector.ramp_base_s, 0.0, 5.0, "s",
            "pre-trigger torque level: mean over this span"),
    DL_REAL("detector.min_ramp_delta_nm", detector.min_ramp_delta_nm, 0.0, 5000.0, "Nm",
            "smaller torque changes give no ramp rate"),
    DL_REAL("detector.slip_locked_rpm_s", detector.slip_locked_rpm_s, 0.0, 1000.0, "rpm s",
            "slip factor (Eq. 10) up to this: lock-up clutch locked"),
    DL_REAL("detector.flare_open_fraction", detector.flare_open_fraction, 0.0, 1.0, "1",
            "engine flare (Eq. 16) above this fraction of TIS: open"),
    DL_REAL("detector.settle_fraction", detector.settle_fraction, 0.5, 1.0, "1",
            "the torque has settled once this fraction of its change is done"),
    DL_REAL("detector.lock_flare_rpm", detector.lock_flare_rpm, 0.0, 1000.0, "rpm",
            "|engine - TIS| below this (for lock_hold_s): clutch locked again"),
    DL_REAL("detector.lock_hold_s", detector.lock_hold_s, 0.0, 2.0, "s", "how long the flare must stay small"),
    DL_REAL("detector.onset_delay_s", detector.onset_delay_s, 0.0, 2.0, "s",
            "added to the free-decay onset handed to the shuffle estimator"),
    DL_REAL("detector.lash_band_nm", detector.lash_band_nm, 0.0, 1000.0, "Nm",
            "|prop torque| below this is a flat lash region (Fig. 12)"),
    DL_REAL("detector.lash_exit_nm", detector.lash_exit_nm, 0.0, 1000.0, "Nm",
            "|prop torque| above this is contact on one side (>= band)"),
    DL_REAL("detector.lash_min_flat_s", detector.lash_min_flat_s, 0.0, 1.0, "s",
            "shortest flat region counted as a lash entry"),
    DL_CHOICE("shuffle.method", shuffle.method, method_names,
              "peaks: the dissertation's decfit; pencil: matrix pencil + refinement"),
    DL_CHOICE("shuffle.signal", shuffle_signal, shuffle_signal_names,
              "signal the shuffle is estimated from; auto: per event the best fit of tis, "
              "prop_torque and (lock-up locked) engine"),
    DL_FLAG("shuffle.onset_from_detector", shuffle_onset_from_detector,
            "fit from where torque settled and the clutch re-locked (else search)"),
    DL_REAL("shuffle.band_low_hz", shuffle.band_low_hz, 0.5, 50.0, "Hz", "accepted damped frequency band, lower edge"),
    DL_REAL("shuffle.band_high_hz", shuffle.band_high_hz, 0.5, 50.0, "Hz",
            "accepted damped frequency band, upper edge"),
    DL_REAL("shuffle.search_s", shuffle.search_s, 0.0, 5.0, "s",
            "the free decay's onset is searched this long after the trigger"),
    DL_REAL("shuffle.fit_s", shuffle.fit_s, 0.2, 10.0, "s", "pencil: analysed span of the free decay"),
    DL_INT("shuffle.model_order", shuffle.model_order, 2.0, 16.0, "1", "pencil: model order (even)"),
    DL_REAL("shuffle.min_quality", shuffle.min_quality, 0.0, 1.0, "1",
            "pencil: r^2 of the model below this rejects the estimate"),
    DL_REAL("shuffle.min_r2", shuffle.min_r2, 0.0, 1.0, "1",
            "peaks: an envelope counts when its log-decrement line has r^2 above this"),
    DL_FLAG("lash.enabled", lash_enabled, "estimate lash on TI events"),
    DL_CHOICE("lash.downstream", lash_downstream, downstream_names,
              "speed downstream of the lash elements: rear wheels or ring gear"),
    DL_REAL("lash.lowpass_hz", lash.lowpass_hz, 1.0, 200.0, "Hz",
            "zero-phase low-pass of speeds and torque (lashest: 32 Hz)"),
    DL_REAL("lash.bias_s", lash.bias_s, 0.01, 2.0, "s", "relative-speed bias averaged over this before the range"),
    DL_REAL("lash.range_pre_s", lash.range_pre_s, 0.0, 2.0, "s",
            "range starts this long before the trigger (lashestimator: 0.25 s)"),
    DL_REAL("lash.range_max_s", lash.range_max_s, 0.05, 5.0, "s", "first displacement maximum looked for within this"),
    DL_REAL("lash.r2_accept", lash.r2_accept, 0.0, 1.0, "1", "both contact lines need r^2 at least this"),
    DL_REAL("lash.max_count_deg", lash_max_count_deg, 0.0, 1000.0, "deg",
            "warn when one count of a counted downstream speed exceeds this at the TIS plane"),
    DL_REAL("lash.sigma_scale_floor_deg", lash.sigma_scale_floor_deg, 0.0, 30.0, "deg",
            "an event's sigma is judged against max(|lash|, this): a lash near zero is a value too"),
    DL_REAL("lash.zero_sigmas", lash.zero_sigmas, 0.0, 10.0, "sigma",
            "a negative lash within this many sigmas of zero is kept (unbiased mean), else bad_order"),
    DL_REAL("lash.max_rel_sigma", lash.max_rel_sigma, 0.01, 10.0, "1",
            "an event whose lash uncertainty exceeds this fraction of its lash is too_uncertain"),
    DL_FLAG("alignment.estimate_lag", alignment.estimate_lag,
            "check the declared latencies: the speeds' lag behind the prop torque's derivative at TI events "
            "(reported only, never applied)"),
    DL_REAL("alignment.max_lag_s", alignment.lag.max_lag_s, 0.005, 0.5, "s", "lag searched within +- this"),
    DL_REAL("alignment.lowpass_hz", alignment.lag.lowpass_hz, 1.0, 200.0, "Hz",
            "zero-phase low-pass of relative speed and torque before the correlation"),
    DL_REAL("alignment.guard_s", alignment.lag.guard_s, 0.0, 1.0, "s",
            "excluded either side of the lash traverse besides the traverse itself"),
    DL_REAL("alignment.min_contact_s", alignment.lag.min_contact_s, 0.05, 10.0, "s",
            "an event needs this much in-contact signal"),
    DL_REAL("alignment.min_correlation", alignment.lag.min_correlation, 0.0, 1.0, "1",
            "an event's correlation peak must reach this"),
    DL_INT("alignment.min_events", alignment.min_events, 2.0, 64.0, "events",
           "usable tip-ins before a 95 % interval (and a warning) is given"),
    DL_REAL("alignment.warn_margin_s", alignment.warn_margin_s, 0.0, 0.1, "s",
            "warn when the 95 % interval clears 0 by more than this"),
    DL_REAL("stats.reject_sigma", stats.reject_sigma, 1.0, 10.0, "sigma",
            "per-gear outlier rejection (the 2-sigma rule)"),
    DL_REAL("stats.min_gate_rel", stats.min_gate_rel, 0.0, 0.1, "1",
            "the outlier gate's sigma is at least this fraction of the mean"),
    DL_INT("stats.min_count", stats.min_count, 3.0, 16.0, "events", "warm-up size screened by median/MAD"),
    DL_REAL("stats.lash_ci95_floor_deg", stats.lash_ci95_floor_deg, 0.0, 30.0, "deg",
            "a lash interval this narrow is converged whatever the value (a lash near zero)"),
    DL_REAL("stats.max_lash_ci95_rel", stats.max_lash_ci95_rel, 0.001, 10.0, "1",
            "a gear's lash is not converged while its 95 % half-width exceeds this fraction of it"),
    DL_REAL("stats.max_freq_ci95_rel", stats.max_freq_ci95_rel, 0.001, 10.0, "1",
            "a shuffle bucket is not converged while its 95 % half-width exceeds this fraction of it"),
    DL_REAL("vdv.window_s", twvdv.vdv.window_s, 0.1, 60.0, "s", "VDV window (Eq. 20; the dissertation's 1.5 s)"),
    DL_REAL("vdv.overlap", twvdv.vdv.overlap, 0.0, 0.99, "1", "fraction of a window shared with the next"),
    DL_CHOICE("vdv.weighting", twvdv.weighting, weighting_names,
              "ISO 2631-1 weighting of acceleration and torque difference"),
    DL_CHOICE("vdv.form", twvdv.form, form_names,
              "TWVDV = VDV_a * VDV_tq (Eq. 22) or sqrt of it (the dissertation's code)"),
    DL_CHOICE("vdv.torque_difference", twvdv.torque_difference, difference_names,
              "torque difference per sample (code) or per second"),
    DL_REAL("time.max_forward_jump_s", clock.max_forward_jump_s, 0.01, 3600.0, "s",
            "a frame this much newer than the newest is out of line: a glitch or a new segment"),
    DL_REAL("time.max_backward_jump_s", clock.max_backward_jump_s, 0.001, 3600.0, "s",
            "a frame this much older than the newest is out of line (less: late, dropped)"),
    DL_INT("pipeline.event_queue", event_queue, 1.0, 100000.0, "events", "output ring of analysed events"),
    DL_INT("pipeline.window_queue", window_queue, 1.0, 1000000.0, "windows", "output ring of VDV windows"),
};

#undef DL_REAL
#undef DL_INT
#undef DL_FLAG
#undef DL_CHOICE

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& ch : out) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return out;
}

const Tunable* find_tunable(std::string_view key) noexcept {
  for (const Tunable& t : registry) {
    if (t.row.key == key) return &t;
  }
  return nullptr;
}

struct Loader {
  std::string origin;
  std::string base_dir;
  std::vector<std::string> problems;
  AnalyzerConfig out;
  std::array<YAML::Node, dsp::channel_count> channel_nodes{};

  void problem(const YAML::Node& n, std::string_view key, std::string_view what) {
    problems.push_back(text_format("{}: {}: {}", config::where(origin, n), key, what));
  }
  std::string resolve(const std::string& p) const {
    const std::filesystem::path path(p);
    return path.is_absolute() || base_dir.empty()
               ? p
               : (std::filesystem::path(base_dir) / path).lexically_normal().string();
  }

  void tunable(const Tunable& t, const YAML::Node& v) {
    double value = 0.0;
    try {
      if (t.kind == TunableKind::flag) {
        value = v.as<bool>() ? 1.0 : 0.0;
      } else if (t.kind == TunableKind::choice) {
        const std::string name = v.as<std::string>();
        std::size_t k = 0;
        while (k < t.choices.size() && lower(t.choices[k]) != lower(name)) ++k;
        if (k == t.choices.size()) {
          std::string list;
          for (const auto c : t.choices) list += (list.empty() ? "" : "|") + std::string(c);
          return problem(v, t.row.key, text_format("'{}' is not one of {}", name, list));
        }
        value = static_cast<double>(k);
      } else {
        value = v.as<double>();
      }
    } catch (const YAML::Exception&) {
      return problem(v, t.row.key, "not a value of the right type");
    }
    if (!(std::isfinite(value) && t.row.in_range(value)))
      return problem(v, t.row.key,
                     text_format("{} is outside {}", config::format_number(value), config::range_text(t.row)));
    if (t.kind == TunableKind::integer && value != std::round(value))
      return problem(v, t.row.key, "must be an integer");
    t.set(out.pipeline, value);
  }

  void section(const std::string& name, const YAML::Node& node) {
    if (!node.IsMap()) return problem(node, name, "must be a mapping");
    for (const auto& kv : node) {
      const std::string key = name + "." + kv.first.as<std::string>();
      const Tunable* t = find_tunable(key);
      if (t == nullptr) {
        problem(kv.first, key, "unknown tunable");
        continue;
      }
      tunable(*t, kv.second);
    }
  }

  void channels(const YAML::Node& node) {
    if (!node.IsMap()) return problem(node, "channels", "must be a mapping of channel: {message, signal}");
    for (const auto& kv : node) {
      const std::string name = kv.first.as<std::string>();
      const auto c = dsp::channel_from_name(name);
      const std::string key = "channels." + name;
      if (!c) {
        problem(kv.first, key, "unknown channel");
        continue;
      }
      const YAML::Node& b = kv.second;
      if (!b.IsMap() || !b["message"] || !b["signal"]) {
        problem(b, key, "needs {message: <BO_ name>, signal: <SG_ name>}");
        continue;
      }
      ChannelBinding binding;
      bool ok = true;
      // A tone-wheel speed, edge-timed or counted, describes the cycle before its frame: half a
      // cycle late unless the binding says otherwise (default_half_cycle: no cycle time, no shift).
      if (is_tone_wheel_speed(*c) && !b["latency_s"]) default_half_cycle[dsp::index(*c)] = true;
      for (const auto& f : b) {
        const std::string field = f.first.as<std::string>();
        try {
          if (field == "message") {
            binding.message = f.second.as<std::string>();
          } else if (field == "signal") {
            binding.signal = f.second.as<std::string>();
          } else if (field == "scale") {
            binding.scale = f.second.as<double>();
            out.explicit_scale[dsp::index(*c)] = true;
          } else if (field == "offset") {
            binding.offset = f.second.as<double>();
          } else if (field == "latency_s") {
            if (f.second.IsScalar() && f.second.Scalar() == "half_cycle") {
              half_cycle[dsp::index(*c)] = true;
            } else if (!config::parse_number(f.second, binding.latency_s) || !(binding.latency_s >= 0.0) ||
                       binding.latency_s > 0.2) {
              problem(f.second, key + ".latency_s", "a number of seconds in [0, 0.2], or half_cycle");
              ok = false;
            }
          } else if (field == "values") {
            ok = value_map(*c, f.second, key + ".values", binding) && ok;
          } else {
            problem(f.first, key + "." + field, "unknown field (message, signal, scale, offset, latency_s, values)");
            ok = false;
          }
        } catch (const YAML::Exception&) {
          problem(f.second, key + "." + field, "not a value of the right type");
          ok = false;
        }
      }
      if (!ok) continue;
      out.pipeline.channels[dsp::index(*c)] = binding;
      channel_nodes[dsp::index(*c)] = b;
    }
  }

  // `values: {0: open, 1: locked}` or `values: dbc` (resolved against the DBC in check_bindings).
  bool value_map(Channel c, const YAML::Node& n, const std::string& key, ChannelBinding& b) {
    if (!is_enumerated(c)) return problem(n, key, "only the enumerated channels (tcc_locked, gear) take values"), false;
    if (n.IsScalar() && n.as<std::string>() == "dbc") {
      values_from_dbc[dsp::index(c)] = true;
      return true;
    }
    if (!n.IsMap() || n.size() == 0)
      return problem(n, key, "a mapping {decoded value: label}, or dbc for the DBC's VAL_ table"), false;
    bool ok = true;
    for (const auto& kv : n) {
      double value = 0.0;
      if (!config::parse_number(kv.first, value)) {
        problem(kv.first, key, text_format("'{}' is not a number (the decoded value)", kv.first.Scalar()));
        ok = false;
        continue;
      }
      const std::optional<double> code = code_of(c, kv.second.Scalar());
      if (!code) {
        problem(kv.second, key,
                text_format("'{}' is not a label of {} ({})", kv.second.Scalar(), dsp::channel_name(c),
                            vocabulary_text(c)));
        ok = false;
        continue;
      }
      b.values.push_back({value, *code});
    }
    if (b.values.size() > max_values) problem(n, key, text_format("at most {} values", max_values)), ok = false;
    return ok;
  }
  static constexpr std::size_t max_values = 32;
  std::array<bool, dsp::channel_count> half_cycle{};
  std::array<bool, dsp::channel_count> default_half_cycle{};
  static bool is_tone_wheel_speed(Channel c) noexcept {
    return c == Channel::engine_speed_rpm || c == Channel::tiss_rpm || c == Channel::toss_rpm ||
           c == Channel::diff_speed_rpm || c == Channel::wheel_rl_rpm || c == Channel::wheel_rr_rpm;
  }
  std::array<bool, dsp::channel_count> values_from_dbc{};

  // The DBC's VAL_ labels of the signal as a value map: labelled values take the label's code,
  // a label outside the vocabulary makes its value unexpected, unlabelled codes stay themselves.
  // `required` (values: dbc): no usable label is an error; else the channel's codes are kept.
  void dbc_values(Channel c, const can::Signal& s, const std::string& key, bool required, ChannelBinding& b) {
    const YAML::Node& at = channel_nodes[dsp::index(c)];
    std::vector<ValueCode> map;
    std::vector<double> labelled;
    std::string unknown;
    for (const auto& l : s.value_labels) {
      const double value = static_cast<double>(l.value) * s.factor + s.offset;
      labelled.push_back(value);
      if (const auto code = code_of(c, l.label)) {
        map.push_back({value, *code});
      } else {
        unknown += (unknown.empty() ? "" : ", ") + text_format("{} '{}'", config::format_number(value), l.label);
      }
    }
    if (map.empty()) {
      if (required)
        problem(at, key + ".values",
                text_format("signal '{}' has no VAL_ label that names a state ({}){}", s.name, vocabulary_text(c),
                            unknown.empty() ? "" : ": " + unknown));
      return;
    }
    for (const ValueCode& v : identity_values(c)) {
      if (std::find(labelled.begin(), labelled.end(), v.value) == labelled.end()) map.push_back(v);
    }
    if (map.size() > max_values) return problem(at, key + ".values", text_format("at most {} values", max_values));
    b.values = map;
    const bool same =
        unknown.empty() && std::all_of(map.begin(), map.end(), [](const ValueCode& v) { return v.value == v.code; });
    if (same) return;  // the DBC says what the channel expects anyway
    out.notes.push_back(text_format("{}: {}: values from the DBC's VAL_ table of '{}'{}", config::where(origin, at),
                                    key, s.name,
                                    unknown.empty() ? "" : "; not a state, so unexpected if seen: " + unknown));
  }

  // A ratio or a length: one finite number above zero.
  bool positive(const YAML::Node& n, const std::string& key, double& value) {
    double v = 0.0;
    if (config::parse_number(n, v)) {
      if (v > 0.0) return (value = v), true;
      return problem(n, key, text_format("must be positive, not {}", config::format_number(v))), false;
    }
    double special = 0.0;
    if (n.IsScalar() && YAML::convert<double>::decode(n, special)) {
      problem(n, key, "must be a finite number");
    } else {
      problem(n, key, "not a number");
    }
    return false;
  }

  void gear_ratios(const YAML::Node& n) {
    const std::string key = "vehicle.gear_ratios";
    if (!n.IsSequence() || n.size() < 1 || n.size() > static_cast<std::size_t>(config::max_gears)) {
      const std::string given = n.IsSequence() ? text_format("{} ratios", n.size()) : std::string("not a list");
      return problem(n, key, text_format("{}; list 1 to {} (TIS/TOS), first gear first", given, config::max_gears));
    }
    detect::DrivelineRatios& r = out.pipeline.detector.ratios;
    r.gear.fill(0.0);
    for (std::size_t g = 0; g < n.size(); ++g) (void)positive(n[g], text_format("{}[{}]", key, g + 1), r.gear[g]);
  }

  // The inline vehicle block: the analyzer owns its ratios; each field but reverse is required.
  void vehicle(const YAML::Node& key_node, const YAML::Node& node) {
    if (node.IsScalar())
      return problem(node, "vehicle",
                     "a vehicle file is no longer read: write the block inline "
                     "{gear_ratios, reverse_ratio (optional), final_drive, tire_rolling_radius_m}");
    if (!node.IsMap())
      return problem(node, "vehicle", "must be a mapping {gear_ratios, final_drive, tire_rolling_radius_m}");
    bool gears = false;
    bool final_drive = false;
    bool tire = false;
    for (const auto& kv : node) {
      const std::string field = kv.first.as<std::string>();
      const std::string key = "vehicle." + field;
      if (field == "gear_ratios") {
        gears = true;
        gear_ratios(kv.second);
      } else if (field == "reverse_ratio") {
        double v = 0.0;
        if (positive(kv.second, key, v)) out.reverse_ratio = v;
      } else if (field == "final_drive") {
        final_drive = true;
        (void)positive(kv.second, key, out.pipeline.detector.ratios.final_drive);
      } else if (field == "tire_rolling_radius_m") {
        tire = true;
        (void)positive(kv.second, key, out.pipeline.tire_radius_m);
      } else {
        problem(kv.first, key, "unknown key (gear_ratios, reverse_ratio, final_drive, tire_rolling_radius_m)");
      }
    }
    if (!gears) problem(key_node, "vehicle.gear_ratios", "missing (TIS/TOS of gears 1..N, first gear first)");
    if (!final_drive) problem(key_node, "vehicle.final_drive", "missing (ring gear / pinion)");
    if (!tire) problem(key_node, "vehicle.tire_rolling_radius_m", "missing (m, for TOSSd)");
  }

  void dbc(const YAML::Node& node) {
    out.dbc_given = node.as<std::string>();
    out.dbc_path = resolve(out.dbc_given);
    can::DbcParseResult parsed = can::parse_dbc_file(out.dbc_path);
    if (!parsed.ok()) {
      std::size_t shown = 0;
      for (const auto& d : parsed.diagnostics) {
        if (d.severity == can::Severity::error && shown++ < 5) problem(node, "dbc", d.to_string());
      }
      if (shown == 0) problem(node, "dbc", text_format("cannot parse {}", out.dbc_path));
      return;
    }
    out.dbc = std::move(*parsed.database);
    have_dbc = true;
  }
  bool have_dbc = false;

  // A DBC problem that leaves a bound signal undecodable is this file's error, not a silent
  // empty result: the message shares its frame id or its name with another one (the frames or
  // the binding cannot be told apart), or the signal needs more bytes than the message has.
  bool usable(const can::Message& m, const can::Signal& s, const std::string& key, std::size_t c) {
    const YAML::Node& at = channel_nodes[c];
    if (m.is_pseudo || m.invalid_id) {
      problem(at, key,
              text_format("message '{}' is never on the bus ({})", m.name,
                          m.is_pseudo ? "the DBC's holder of unassigned signals" : "its id is invalid"));
      return false;
    }
    for (const auto& other : out.dbc.messages) {
      if (&other == &m || other.is_pseudo) continue;
      if (other.id == m.id && other.extended == m.extended) {
        problem(at, key,
                fmt::format("message '{}' (line {}) has the same frame id 0x{:X} as '{}' (line {}) in {}: "
                            "their frames cannot be told apart",
                            m.name, m.pos.line, m.id, other.name, other.pos.line, out.dbc_given));
        return false;
      }
      if (other.name == m.name) {
        problem(
            at, key,
            text_format("{} defines two messages named '{}' (lines {} and {}): the binding is ambiguous", out.dbc_given,
                        m.name, std::min(m.pos.line, other.pos.line), std::max(m.pos.line, other.pos.line)));
        return false;
      }
    }
    const std::uint32_t end = can::signal_end_byte(s);
    if (end > m.length) {
      problem(at, key,
              text_format("signal '{}' (line {}) reaches byte {}, past the {}-byte length of message '{}' in "
                          "{}: it can never be decoded",
                          s.name, s.pos.line, end, m.length, m.name, out.dbc_given));
      return false;
    }
    return true;
  }

  // Each bound message and signal must exist; units convert; cycles come from the DBC.
  void check_bindings() {
    for (std::size_t c = 0; c < dsp::channel_count; ++c) {
      auto& b = out.pipeline.channels[c];
      if (!b) continue;
      const auto ch = static_cast<Channel>(c);
      const std::string key = "channels." + std::string(dsp::channel_name(ch));
      const can::Message* m = out.dbc.find_message(b->message);
      if (m == nullptr) {
        problem(channel_nodes[c]["message"], key, text_format("message '{}' is not in {}", b->message, out.dbc_given));
        continue;
      }
      const can::Signal* s = nullptr;
      for (const auto& sig : m->signals) {
        if (sig.name == b->signal || sig.short_name == b->signal) s = &sig;
      }
      if (s == nullptr) {
        problem(channel_nodes[c]["signal"], key, text_format("message '{}' has no signal '{}'", b->message, b->signal));
        continue;
      }
      if (!usable(*m, *s, key, c)) continue;
      if (is_enumerated(ch) && b->values.empty()) dbc_values(ch, *s, key, values_from_dbc[c], *b);
      b->signal = s->name;
      b->message = m->name;
      double scale = 1.0;
      if (!out.explicit_scale[c]) {
        if (unit_scale(ch, s->unit, scale)) {
          b->scale = scale;
        } else {
          out.notes.push_back(text_format("{}: {}: DBC unit '{}' taken as the channel's unit",
                                          config::where(origin, channel_nodes[c]), key, s->unit));
        }
      }
      if (m->cycle_time_ms > 0) out.pipeline.bank.channel[c].nominal_cycle_s = m->cycle_time_ms * 1e-3;
      if (half_cycle[c]) {
        if (m->cycle_time_ms == 0)
          problem(channel_nodes[c]["latency_s"], key + ".latency_s",
                  text_format("half_cycle needs the message's cycle time, and '{}' has no GenMsgCycleTime in {}",
                              m->name, out.dbc_given));
        b->latency_s = 0.5e-3 * m->cycle_time_ms;
      } else if (default_half_cycle[c]) {
        b->latency_s = 0.5e-3 * m->cycle_time_ms;  // 0 without a cycle time
      }
    }
  }

  void load(const YAML::Node& root) {
    if (!root.IsMap()) {
      problems.push_back(text_format("{}: the file must be a mapping", origin));
      return;
    }
    for (const auto& kv : root) {
      const std::string key = kv.first.as<std::string>();
      try {
        if (key == "dbc") {
          dbc(kv.second);
        } else if (key == "vehicle") {
          vehicle(kv.first, kv.second);
        } else if (key == "channels") {
          channels(kv.second);
        } else if (key == "grid" || key == "detector" || key == "shuffle" || key == "lash" || key == "alignment" ||
                   key == "stats" || key == "vdv" || key == "time" || key == "pipeline") {
          section(key, kv.second);
        } else {
          problem(kv.first, key,
                  "unknown key (dbc, vehicle, channels, grid, detector, shuffle, lash, alignment, stats, vdv, time, "
                  "pipeline)");
        }
      } catch (const YAML::Exception& e) {
        problem(kv.second, key, e.what());
      }
    }
    if (!root["dbc"]) problems.push_back(text_format("{}: dbc: missing (the DBC the channels are bound in)", origin));
    if (!root["channels"]) problems.push_back(text_format("{}: channels: missing", origin));
    if (!root["vehicle"])
      problems.push_back(text_format("{}: vehicle: missing (gear_ratios, final_drive, tire_rolling_radius_m)", origin));
    if (have_dbc) check_bindings();
  }
};

// The vehicle block as load_analyzer_config reads it back: gears 1..N are the fitted ones.
std::string vehicle_yaml(const AnalyzerConfig& config) {
  const detect::DrivelineRatios& r = config.pipeline.detector.ratios;
  std::string gears;
  for (std::size_t g = 0; g < r.gear.size() && r.gear[g] > 0.0; ++g)
    gears += (g == 0 ? "" : ", ") + config::format_number(r.gear[g]);
  std::string s = "\nvehicle:  # the analysed vehicle (Eq. 2-5, Eq. 21); every field but reverse_ratio is required\n";
  s += text_format("  gear_ratios: [{}]  # 1, TIS/TOS of gears 1..N (N <= {}), first gear first\n", gears,
                   config::max_gears);
  if (config.reverse_ratio)
    s += text_format("  reverse_ratio: {}  # 1, TIS/TOS in reverse\n", config::format_number(*config.reverse_ratio));
  s += text_format("  final_drive: {}  # 1, ring gear / pinion\n", config::format_number(r.final_drive));
  s += text_format("  tire_rolling_radius_m: {}  # m, effective rolling radius (TOSSd, Eq. 21)\n",
                   config::format_number(config.pipeline.tire_radius_m));
  return s;
}

}  // namespace

std::span<const Tunable> tunables() noexcept { return registry; }

bool unit_scale(Channel channel, std::string_view dbc_unit, double& scale) noexcept {
  std::string u;
  for (const char ch : dbc_unit) {
    if (ch != ' ') u.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(ch))));
  }
  const std::string_view name = dsp::channel_name(channel);
  const auto ends = [&](std::string_view suffix) {
    return name.size() >= suffix.size() && name.substr(name.size() - suffix.size()) == suffix;
  };
  scale = 1.0;
  if (dsp::channel_is_discrete(channel)) return true;
  if (ends("_rpm")) {
    if (u == "rpm" || u == "1/min" || u == "u/min" || u == "rev/min") return true;
    if (u == "rad/s") return (scale = 60.0 / (2.0 * std::numbers::pi)), true;
  } else if (ends("_nm")) {
    if (u == "nm" || u == "n.m" || u == "n*m" || u == "n m") return true;
  } else if (ends("_g")) {
    if (u == "g") return true;
    if (u == "m/s^2" || u == "m/s2" || u == "m/s\xc2\xb2" || u == "m/s/s")
      return (scale = 1.0 / dsp::standard_gravity_mps2), true;
  } else if (ends("_kph")) {
    if (u == "km/h" || u == "kph" || u == "kmh") return true;
    if (u == "m/s") return (scale = 3.6), true;
    if (u == "mph") return (scale = 1.609344), true;
  } else if (ends("_pct")) {
    if (u == "%" || u == "pct") return true;
  }
  return false;
}

AnalyzerConfig load_analyzer_config_text(std::string_view text, const std::string& origin,
                                         const std::string& base_dir) {
  Loader l;
  l.origin = origin;
  l.base_dir = base_dir;
  l.out.origin = origin;
  YAML::Node root;
  try {
    root = YAML::Load(std::string(text));
  } catch (const YAML::Exception& e) {
    throw config::ConfigError({text_format("{}:{}: {}", origin, e.mark.line + 1, e.msg)});
  }
  config::require_plain_unique_keys(root, origin);
  l.load(root);
  if (!l.problems.empty()) throw config::ConfigError(std::move(l.problems));
  return std::move(l.out);
}

AnalyzerConfig load_analyzer_config(const std::string& path) {
  const config::FileText file = config::read_file(path);
  if (!file.ok()) throw config::ConfigError({text_format("{}: {}", path, file.error)});
  const std::string dir = std::filesystem::path(path).parent_path().string();
  return load_analyzer_config_text(file.text, path, dir);
}

std::string analyzer_config_yaml(const AnalyzerConfig& config, std::string_view header) {
  std::string s(header);
  if (!s.empty() && s.back() != '\n') s += '\n';
  s += text_format("\ndbc: {}  # DBC the channels are bound in, relative to this file\n", config.dbc_given);
  s += vehicle_yaml(config);
  s += "\n# Logical channel -> DBC message / signal. Optional channels may be left out.\nchannels:\n";
  for (std::size_t c = 0; c < dsp::channel_count; ++c) {
    const auto& b = config.pipeline.channels[c];
    if (!b) continue;
    s += text_format("  {}: {{message: {}, signal: {}", dsp::channel_name(static_cast<Channel>(c)), b->message,
                     b->signal);
    if (config.explicit_scale[c]) s += text_format(", scale: {}", b->scale);
    if (b->offset != 0.0) s += text_format(", offset: {}", b->offset);
    if (b->latency_s != 0.0) s += text_format(", latency_s: {}", config::format_number(b->latency_s));
    const bool identity =
        std::all_of(b->values.begin(), b->values.end(), [](const ValueCode& v) { return v.value == v.code; });
    if (!identity) {
      std::string map;
      for (const ValueCode& v : b->values) {
        map += text_format("{}{}: {}", map.empty() ? "" : ", ", config::format_number(v.value),
                           code_name(static_cast<Channel>(c), v.code));
      }
      s += text_format(", values: {{{}}}", map);
    }
    s += "}\n";
  }
  std::string current;
  for (const Tunable& t : registry) {
    const std::string_view key = t.row.key;
    const std::string sec(key.substr(0, key.find('.')));
    if (sec != current) {
      s += text_format("\n{}:\n", sec);
      current = sec;
    }
    const double v = t.get(config.pipeline);
    std::string value;
    std::string range;
    if (t.kind == TunableKind::choice) {
      value = std::string(t.choices[static_cast<std::size_t>(v)]);
      for (const auto c : t.choices) range += (range.empty() ? "one of " : "|") + std::string(c);
    } else if (t.kind == TunableKind::flag) {
      value = v != 0.0 ? "true" : "false";
      range = "true|false";
    } else {
      value = config::format_number(v);
      range = config::declaration_comment(t.row);
    }
    if (t.kind == TunableKind::choice || t.kind == TunableKind::flag) range += " " + std::string(t.row.meaning);
    s += text_format("  {}: {}  # {}\n", key.substr(key.find('.') + 1), value, range);
  }
  return s;
}

}  // namespace dl::pipeline
