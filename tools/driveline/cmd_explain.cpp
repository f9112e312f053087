// cmd_explain.cpp — `driveline explain` (issue 10): the replay and its residual table
// (explain/replay.hpp), where the residual concentrates by channel x event class x band and the
// ROM figures side by side (explain/locate.hpp), then the search for the missing physics, its
// rounds, findings and verdict (explain/select.hpp). --json carries all of it.
#include <malloc.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "args.hpp"
#include "commands.hpp"
#include "detect/event.hpp"
#include "explain/evidence.hpp"
#include "explain/locate.hpp"
#include "explain/replay.hpp"
#include "explain/select.hpp"
#include "explain/twin_side.hpp"
#include "pipeline/pipeline_config.hpp"
#include "report/explain_report.hpp"
#include "twin/params.hpp"
#include "twin/recorder.hpp"
#include "twin/scenario.hpp"

namespace dl::cli {
namespace {

struct ExplainOptions {
  std::string vehicle_path, analyzer_path, log_path, json_path, report_path, twin_dbc_path;
  bool quiet = false;
  unsigned threads = 0;
  std::size_t max_effects = 5;
  bool replay_only = false;
  bool isolability = false;
  std::string scenario_path;
};

struct EventClass {
  const char* name;
  std::optional<detect::EventType> type;
};
constexpr EventClass event_classes[] = {
    {"all", std::nullopt}, {"TI", detect::EventType::ti}, {"TO", detect::EventType::to}, {"SB", detect::EventType::sb}};

using Fits = std::array<explain::TraceFit, explain::trace_count>;

void print_table(const explain::Replay& r, const std::array<Fits, 4>& fits) {
  std::printf(
      "replay: %s input, read %.1f ms ahead (%s); from %.1f km/h in gear %d, %zu gear changes, %zu lock-up "
      "changes; %zu events; %llu frames recorded, %llu simulated\n",
      r.torque_input ? "engine-torque request" : "pedal", r.input_advance_s * 1e3,
      r.input_advance_fitted ? "fitted" : "given", r.input.scenario.start_speed_kph, r.input.scenario.gear,
      r.input.scenario.gear_schedule.size(), r.input.scenario.lockup_schedule.size(), r.events.size(),
      static_cast<unsigned long long>(r.recorded_frames), static_cast<unsigned long long>(r.simulated_frames));
  std::printf("residual NRMSE over the event windows (-0.5 s .. +3 s; each window less its mean), speeds at TIS\n");
  std::printf("%-16s %8s %8s %8s %8s   %12s\n", "channel", "all", "TI", "TO", "SB", "rms residual");
  for (std::size_t t = 0; t < explain::trace_count; ++t) {
    if (fits[0][t].samples == 0) continue;  // not bound
    std::printf("%-16s", explain::trace_name(static_cast<explain::Trace>(t)).data());
    for (const Fits& f : fits) {
      if (f[t].samples > 0) {
        std::printf(" %8.4f", f[t].nrmse);
      } else {
        std::printf(" %8s", "-");
      }
    }
    std::printf("   %12.4g\n", fits[0][t].rms_residual);
  }
}

void print_located(const explain::Location& loc, std::size_t top) {
  const std::size_t floor_windows = loc.channels[0].floor_windows;
  std::printf(
      "\nlocated: residual energy per window class and band as a fraction of the channel's signal energy; "
      "excess: less the noise floor (%s); the slow band < 0.8 Hz is the open-loop replay's drift\n",
      floor_windows > 0 ? ("median of " + std::to_string(floor_windows) + " steady segments").c_str()
                        : "none: no steady segment outside the events, sensor noise included");
  std::printf("%-16s %-6s %-8s %10s %10s %7s %4s\n", "channel", "event", "band", "value", "excess", "share", "win");
  std::size_t shown = 0;
  for (const explain::Cell& c : loc.cells) {
    if (!c.pooled()) continue;
    if (shown++ == top) break;
    std::printf("%-16s %-6s %-8s %10.3e %10.3e %6.1f%% %4zu\n", explain::trace_name(c.channel).data(),
                explain::event_class_name(c.event).data(), explain::band_name(c.band).data(), c.value, c.excess,
                100.0 * c.share, c.windows);
  }
  std::printf("\nROM comparison (medians of accepted estimates; lock-up pooled)\n");
  std::printf("%-3s %4s %22s %22s %22s\n", "", "gear", "shuffle Hz rec/sim (n)", "zeta rec/sim", "lash deg rec/sim");
  for (const explain::RomCompare& c : loc.rom) {
    if (c.lockup) continue;
    std::printf("%-3s %4d %8.3f/%-7.3f(%zu) %9.3f/%-9.3f %10.2f/%-8.2f  shuffle %+.1f %%\n",
                detect::to_string(c.type).data(), c.gear, c.shuffle_hz.recorded, c.shuffle_hz.simulated,
                c.shuffle_hz.recorded_count, c.shuffle_zeta.recorded, c.shuffle_zeta.simulated, c.lash_deg.recorded,
                c.lash_deg.simulated, 100.0 * c.shuffle_hz.rel_diff);
  }
  std::printf("\n%s\n", loc.summary.c_str());
}

nlohmann::ordered_json explain_json(const explain::Replay& r, const std::array<Fits, 4>& fits,
                                    const explain::Location& loc) {
  nlohmann::ordered_json residual = nlohmann::ordered_json::array();
  for (std::size_t t = 0; t < explain::trace_count; ++t) {
    for (std::size_t c = 0; c < fits.size(); ++c) {
      const explain::TraceFit& f = fits[c][t];
      if (f.samples == 0) continue;
      residual.push_back({{"channel", explain::trace_name(static_cast<explain::Trace>(t))},
                          {"event", event_classes[c].name},
                          {"nrmse", f.nrmse},
                          {"rms_residual", f.rms_residual},
                          {"rms_signal", f.rms_signal},
                          {"samples", f.samples}});
    }
  }
  return {{"located", explain::located_json(loc)},
          {"rom_compare", explain::rom_compare_json(loc.rom)},
          {"located_detail", explain::located_detail_json(loc)},
          {"replay",
           {{"input", r.torque_input ? "torque_request" : "pedal"},
            {"input_advance_s", r.input_advance_s},
            {"input_advance_fitted", r.input_advance_fitted},
            {"events", r.events.size()},
            {"recorded_frames", r.recorded_frames},
            {"simulated_frames", r.simulated_frames}}},
          {"residual", residual}};
}

struct Finding {
  std::string effect;
  std::vector<explain::FittedParam> params;
  double nrmse_before = 0.0, nrmse_after = 0.0, validation_gain = 0.0;
  std::string rival;
};

// One finding per added effect, in the order added: its parameters as finally fitted, the
// held-out NRMSE before and after the round that added it.
std::vector<Finding> findings(const explain::Replayer& rp, const explain::Selection& sel) {
  std::vector<Finding> out;
  double before = explain::pooled_nrmse(sel.heldout_before);
  std::size_t param = 0;
  for (std::size_t r = 0; r < sel.rounds.size() && r < sel.after_round.size(); ++r) {
    const double after = explain::pooled_nrmse(explain::heldout_fit(rp, sel.heldout_event, sel.after_round[r].traces));
    for (const std::string& name : sel.rounds[r].added) {
      Finding f{name, {}, before, after, 0.0, sel.rounds[r].rival};
      for (const auto& c : sel.rounds[r].candidates) {
        if (c.effect == name) f.validation_gain = c.validation_gain;
      }
      const explain::Effect* e = explain::find_effect(name);
      for (std::size_t k = 0; e != nullptr && k < e->param_count; ++k)
        f.params.push_back(sel.final_model.params[param++]);
      out.push_back(f);
    }
    before = after;
  }
  return out;
}

void print_selection(const explain::Selection& sel, const std::vector<Finding>& found) {
  std::printf("\nbase (the vehicle file, nuisances fitted):");
  for (const auto& p : sel.base.nuisance) std::printf(" %s %.4g", p.name.c_str(), p.value);
  std::printf("; held-out NRMSE %.4f\n", explain::pooled_nrmse(sel.heldout_before));
  for (std::size_t r = 0; r < sel.rounds.size(); ++r) {
    std::printf("round %zu: %-20s %9s %10s %8s %6s  %s\n", r + 1, "candidate", "dBIC", "held-out d", "gain", "pass",
                "fitted");
    for (const auto& c : sel.rounds[r].candidates) {
      std::printf("         %-20s %9.1f %10.1f %7.1f%% %6s ", c.effect.c_str(), c.delta_bic, c.heldout_delta,
                  100.0 * c.validation_gain, c.passes ? "yes" : (c.above_floor ? "no" : "floor"));
      for (std::size_t k = c.fit.params.size() - std::min<std::size_t>(c.fit.params.size(), 2); k < c.fit.params.size();
           ++k)
        std::printf(" %s %.4g +- %.2g", c.fit.params[k].name.c_str(), c.fit.params[k].value, c.fit.params[k].sigma);
      std::printf("\n");
    }
  }
  for (const Finding& f : found) {
    std::printf("finding: %s:", f.effect.c_str());
    for (const auto& p : f.params)
      std::printf(" %s = %.4g +- %.2g%s", p.name.c_str(), p.value, p.sigma, p.at_bound ? " (at its bound)" : "");
    std::printf("; held-out NRMSE %.4f -> %.4f (gain %.1f %%)%s%s\n", f.nrmse_before, f.nrmse_after,
                100.0 * f.validation_gain, f.rival.empty() ? "" : "; nearly as good: ", f.rival.c_str());
    if (const explain::Effect* e = explain::find_effect(f.effect)) std::printf("  %s\n", e->explanation.data());
  }
  for (const std::string& d : sel.drifting)
    std::printf(
        "warning: %s differs between event classes or gears beyond its uncertainty: it may be compensating for "
        "something else\n",
        d.c_str());
  const explain::Selection::Cell& w = sel.worst_cell;
  if (w.found)
    std::printf(
        "where the file missed most (held-out %s events, %s band, %s): NRMSE above the noise floor %.4f -> %.4f\n",
        w.event.c_str(), w.band.c_str(), explain::trace_name(w.channel).data(), w.nrmse_before, w.nrmse_after);
  if (sel.capped)
    std::printf("note: the search stopped at %zu effects (--max-effects); more may be missing\n",
                sel.final_model.effects.size());
  std::printf("verdict: %s; final held-out NRMSE %.4f (%d replays, %.1f s)\n",
              found.empty() ? "no_significant_mismatch" : "missing_physics", explain::pooled_nrmse(sel.heldout_after),
              sel.evaluations, sel.wall_s);
}

// The worst held-out events, recorded against before and after, and their residual spectra:
// what tools/explain/plot_explain.py draws (the fit improving, shown).
nlohmann::ordered_json evidence_json(const explain::Replayer& rp, const explain::Selection& sel) {
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  for (const explain::EventEvidence& e : explain::worst_heldout_events(rp, sel)) {
    nlohmann::ordered_json traces = nlohmann::ordered_json::array();
    for (const auto& t : e.traces)
      traces.push_back({{"channel", t.channel}, {"recorded", t.recorded}, {"before", t.before}, {"after", t.after}});
    nlohmann::ordered_json spectra = nlohmann::ordered_json::array();
    for (const auto& sp : e.spectra)
      spectra.push_back({{"channel", sp.channel}, {"freq_hz", sp.freq_hz}, {"before", sp.before}, {"after", sp.after}});
    out.push_back({{"event", e.event},
                   {"type", detect::to_string(e.type)},
                   {"gear", e.gear},
                   {"t_event_s", e.t_event_s},
                   {"score_before", e.score_before},
                   {"score_after", e.score_after},
                   {"t_s", e.t_s},
                   {"traces", traces},
                   {"spectra", spectra}});
  }
  return out;
}

// The held-out events' fit per channel and event class, the believed vehicle against the final
// model: what the findings' pooled NRMSE is made of.
nlohmann::ordered_json heldout_json(const explain::Replayer& rp, const explain::Selection& sel) {
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  std::array<Fits, 4> before{sel.heldout_before}, after{sel.heldout_after};  // class "all": the selection's own
  for (std::size_t c = 1; c < before.size(); ++c) {
    before[c] = explain::heldout_fit(rp, sel.heldout_event, sel.before.traces, event_classes[c].type);
    after[c] = explain::heldout_fit(rp, sel.heldout_event, sel.after.traces, event_classes[c].type);
  }
  for (std::size_t t = 0; t < explain::trace_count; ++t) {
    for (std::size_t c = 0; c < before.size(); ++c) {
      if (before[c][t].samples == 0 || sel.channel_weight[t] == 0.0) continue;  // not bound, or not compared
      out.push_back({{"channel", explain::trace_name(static_cast<explain::Trace>(t))},
                     {"event", event_classes[c].name},
                     {"nrmse_before", before[c][t].nrmse},
                     {"nrmse_after", after[c][t].nrmse},
                     {"samples", before[c][t].samples}});
    }
  }
  return out;
}

nlohmann::ordered_json selection_json(const explain::Selection& sel, const std::vector<Finding>& found) {
  nlohmann::ordered_json f = nlohmann::ordered_json::array();
  for (const Finding& x : found) {
    nlohmann::ordered_json params = nlohmann::ordered_json::object();
    nlohmann::ordered_json sigma = nlohmann::ordered_json::object();
    for (const auto& p : x.params) {
      params[p.name] = p.value;
      sigma[p.name] = p.sigma;
    }
    const explain::Effect* e = explain::find_effect(x.effect);
    f.push_back({{"effect", x.effect},
                 {"params", params},
                 {"params_sigma", sigma},
                 {"explanation", e != nullptr ? std::string(e->explanation) : ""},
                 {"nrmse_before", x.nrmse_before},
                 {"nrmse_after", x.nrmse_after},
                 {"validation_gain", x.validation_gain}});
  }
  nlohmann::ordered_json rounds = nlohmann::ordered_json::array();
  for (const auto& r : sel.rounds) {
    nlohmann::ordered_json c = nlohmann::ordered_json::array();
    for (const auto& k : r.candidates) {
      nlohmann::ordered_json params = nlohmann::ordered_json::object();
      for (const auto& p : k.fit.params) params[p.name] = p.value;
      for (const auto& p : k.fit.nuisance) params[p.name] = p.value;
      c.push_back({{"effect", k.effect},
                   {"delta_bic", k.delta_bic},
                   {"validation_gain", k.validation_gain},
                   {"above_floor", k.above_floor},
                   {"passes", k.passes},
                   {"params", params}});
    }
    rounds.push_back({{"candidates", c}, {"added", r.added}, {"rival", r.rival}});
  }
  nlohmann::ordered_json drift = nlohmann::ordered_json::array();
  for (const auto& d : sel.drift)
    drift.push_back(
        {{"effect", d.effect}, {"param", d.param}, {"subset", d.subset}, {"value", d.value}, {"sigma", d.sigma}});
  return {{"findings", f},
          {"verdict", found.empty() ? "no_significant_mismatch" : "missing_physics"},
          {"final_nrmse", explain::pooled_nrmse(sel.heldout_after)},
          {"base_nrmse", explain::pooled_nrmse(sel.heldout_before)},
          {"worst_cell",
           {{"channel", explain::trace_name(sel.worst_cell.channel)},
            {"event", sel.worst_cell.event},
            {"band", sel.worst_cell.band},
            {"found", sel.worst_cell.found},
            {"nrmse_before", sel.worst_cell.nrmse_before},
            {"nrmse_after", sel.worst_cell.nrmse_after}}},
          {"rounds", rounds},
          {"consistency", drift},
          {"drifting", sel.drifting},
          {"capped", sel.capped},
          {"replays", sel.evaluations},
          {"wall_s", sel.wall_s}};
}

// The report's blob: the --json document, the whole recording before and after (without a search:
// the replay as both), and the events with their half.
nlohmann::ordered_json report_data(const explain::Replayer& rp, const explain::Replay& r, const explain::Selection& sel,
                                   bool searched, const nlohmann::ordered_json& doc,
                                   const report::ExplainSource& source) {
  const explain::GridTraces& rec = rp.recorded();
  const explain::GridTraces& bef = searched ? sel.before.traces : r.simulated;
  const explain::GridTraces& aft = searched ? sel.after.traces : r.simulated;
  std::vector<report::OverviewChannel> channels;
  for (std::size_t t = 0; t < explain::trace_count; ++t) {
    channels.push_back(
        {std::string(explain::trace_name(static_cast<explain::Trace>(t))), rec.value[t], bef.value[t], aft.value[t]});
  }
  std::vector<report::OverviewEvent> events;
  for (std::size_t i = 0; i < rp.events().size(); ++i) {
    const explain::ReplayEvent& e = rp.events()[i];
    events.push_back({static_cast<double>(e.t_ns - rec.t0_ns) * 1e-9, std::string(detect::to_string(e.type)), e.gear,
                      i < sel.heldout_event.size() && sel.heldout_event[i]});
  }
  return report::explain_report_data(doc, source, report::explain_overview_json(rec.rate_hz, channels), events);
}

// The twin's own DBC, for a recording in another: as given, else the source tree's or the
// installed one; empty when none is found (the replay then says what it needs).
std::string twin_dbc(const ExplainOptions& o) {
  if (!o.twin_dbc_path.empty()) return o.twin_dbc_path;
  for (const char* p : {DRIVELINE_TWIN_DBC_SOURCE, DRIVELINE_TWIN_DBC_INSTALLED}) {
    if (std::filesystem::exists(p)) return p;
  }
  return {};
}

explain::ReplayOptions replay_options(const ExplainOptions& o, const twin::VehicleParams& vehicle) {
  explain::ReplayOptions ro;
  ro.twin_dbc_path = twin_dbc(o);
  ro.twin_sensors = vehicle.sensors;
  return ro;
}

// The drive the isolability is judged on: the dissertation's road procedure (Table 2) in 4th.
constexpr const char* isolability_drive =
    "name: isolability\nduration_s: 40\ngear: 4\nstart_speed_kph: 73\nseed: 7\ncalibration: normal\n"
    "procedure: {centre_speed_kph: 73, band_kph: 6, tip_in_pedal: 0.35, stab_pedal: 0.5, stab_s: 0.5}\n";

int run_isolability(const ExplainOptions& o, const twin::VehicleParams& vehicle,
                    const pipeline::AnalyzerConfig& analyzer) {
  const twin::ScenarioRun run = o.scenario_path.empty()
                                    ? twin::load_scenario_text(isolability_drive, "isolability drive", vehicle)
                                    : twin::load_scenario(o.scenario_path, vehicle);
  // The drive is written in the analyzer's DBC when the twin can write it, else in the twin's own
  // and read with the twin's bindings of the channels the analyzer maps (twin_side.hpp).
  const bool foreign = !explain::missing_twin_signals(analyzer.dbc, vehicle.sensors).empty();
  const std::string twin_dbc_path = twin_dbc(o);
  if (foreign && twin_dbc_path.empty())
    throw std::runtime_error(analyzer.dbc_path +
                             " is not the twin's DBC and the twin's (dbc/vehicle.dbc) is not found: "
                             "give --twin-dbc");
  const pipeline::AnalyzerConfig side =
      foreign ? explain::twin_side_config(analyzer, twin_dbc_path, vehicle.sensors) : analyzer;
  twin::Recorder rec(run, side.dbc);
  std::vector<can::CanFrame> frames;
  (void)rec.run([&](const can::CanFrame& f) { frames.push_back(f); });
  const explain::Replayer rp = explain::Replayer::from_frames(frames, run.scenario.name, side);
  explain::SelectOptions so;
  so.threads = o.threads;
  const explain::Isolability iso = explain::isolability(rp, vehicle, so);
  constexpr double visible = 25.0, alike = 0.9;
  if (!o.quiet) {
    std::printf("isolability on a %s drive of the vehicle file (%zu events), channels:", run.scenario.name.c_str(),
                rp.events().size());
    for (const auto& c : iso.channels) std::printf(" %s", c.c_str());
    std::printf("\n%-20s %10s %12s  %-24s %s\n", "candidate", "at", "visibility", "most alike (|cos|)",
                "cannot be told apart from");
    for (std::size_t k = 0; k < iso.effects.size(); ++k) {
      std::string twins;
      std::size_t near = k;
      for (std::size_t j = 0; j < iso.effects.size(); ++j) {
        if (j == k) continue;
        if (near == k || iso.cosine[k][j] > iso.cosine[k][near]) near = j;
        if (iso.cosine[k][j] > alike && iso.visibility[j] >= visible) twins += iso.effects[j] + " ";
      }
      const std::string alike_text =
          near == k ? "-" : iso.effects[near] + " (" + std::to_string(iso.cosine[k][near]).substr(0, 4) + ")";
      std::printf("%-20s %10.4g %12.1f  %-24s %s%s\n", iso.effects[k].c_str(), iso.typical[k], iso.visibility[k],
                  alike_text.c_str(), iso.visibility[k] < visible ? "(not visible in these channels) " : "",
                  twins.empty() ? (iso.visibility[k] < visible ? "" : "none") : twins.c_str());
    }
  }
  nlohmann::ordered_json j = {{"channels", iso.channels}, {"effects", nlohmann::ordered_json::array()}};
  for (std::size_t k = 0; k < iso.effects.size(); ++k) {
    nlohmann::ordered_json cos = nlohmann::ordered_json::object();
    for (std::size_t m = 0; m < iso.effects.size(); ++m) cos[iso.effects[m]] = iso.cosine[k][m];
    j["effects"].push_back({{"effect", iso.effects[k]},
                            {"typical", iso.typical[k]},
                            {"visibility", iso.visibility[k]},
                            {"visible", iso.visibility[k] >= visible},
                            {"cosine", cos}});
  }
  if (!o.json_path.empty() && !write_output(o.json_path, nlohmann::ordered_json{{"isolability", j}}.dump(2) + "\n")) {
    std::fprintf(stderr, "%s: cannot write\n", o.json_path.c_str());
    return exit_usage;
  }
  return exit_ok;
}

int run_explain(const ExplainOptions& o) {
  const twin::VehicleParams vehicle = twin::load_vehicle_yaml(o.vehicle_path);
  const pipeline::AnalyzerConfig analyzer = pipeline::load_analyzer_config(o.analyzer_path);
  if (o.isolability) return run_isolability(o, vehicle, analyzer);
  if (o.log_path.empty()) {
    std::fprintf(stderr, "explain: --log is required (unless --isolability)\n");
    return exit_usage;
  }
  // A search is a thousand replays, each building and freeing a few MB of buffers. glibc hands
  // blocks that large back to the kernel by default (mmap/munmap, heap trim), so every replay
  // faulted its pages in afresh: 640 000 page faults and about a tenth of the run on road60.
  // Keeping them in the heap is the same arithmetic without the faults. 32 MiB is the largest
  // mmap threshold glibc takes on 64-bit (a larger one is refused, and a trim threshold alone
  // would freeze the dynamic one at its 128 KiB start).
  if (mallopt(M_MMAP_THRESHOLD, 32 << 20) == 0 || mallopt(M_TRIM_THRESHOLD, 512 << 20) == 0)
    std::fprintf(stderr, "explain: warning: mallopt refused; the search runs, with more page faults\n");
  const auto start = std::chrono::steady_clock::now();
  const explain::Replayer rp = explain::Replayer::from_log(o.log_path, analyzer, replay_options(o, vehicle));
  const explain::Replay r = rp.replay(vehicle);
  std::array<Fits, 4> fits{};
  for (std::size_t c = 0; c < fits.size(); ++c) fits[c] = explain::fit_over_events(r, event_classes[c].type);
  const explain::Location loc = explain::locate(r);
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!o.quiet) {
    print_table(r, fits);
    if (rp.foreign_dbc())
      std::printf(
          "the recording's DBC (%s) is not the twin's: the simulation is written in %s and read with the "
          "twin's bindings, each channel placed in time by the vehicle file's sensors\n",
          analyzer.dbc_path.c_str(), rp.simulation_side().dbc_path.c_str());
    print_located(loc, 8);
  }
  explain::SelectOptions so;
  so.threads = o.threads;
  so.max_effects = o.max_effects;
  explain::Selection sel;
  std::vector<Finding> found;
  if (!o.replay_only) {
    sel = explain::select_effects(rp, vehicle, so);
    found = findings(rp, sel);
    if (!o.quiet) print_selection(sel, found);
  }
  std::fprintf(stderr, "%s: %.1f s of recording replayed in %.2f s wall time\n", o.log_path.c_str(),
               static_cast<double>(r.recorded.size()) / r.recorded.rate_hz, wall_s);
  nlohmann::ordered_json j = explain_json(r, fits, loc);
  j["replay"]["recording_dbc"] = analyzer.dbc_path;
  j["replay"]["simulation_dbc"] = rp.simulation_side().dbc_path;
  if (!o.replay_only) {
    j.update(selection_json(sel, found));
    j["heldout"] = heldout_json(rp, sel);
    j["evidence"] = evidence_json(rp, sel);
  }
  if (!o.json_path.empty() && !write_output(o.json_path, j.dump(2) + "\n")) {
    std::fprintf(stderr, "%s: cannot write\n", o.json_path.c_str());
    return exit_usage;
  }
  if (!o.report_path.empty()) {
    const double total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const report::ExplainSource source{o.vehicle_path, o.analyzer_path, analyzer.dbc_path, o.log_path, total_s};
    if (!write_output(o.report_path,
                      report::render_explain_report(report_data(rp, r, sel, !o.replay_only, j, source)))) {
      std::fprintf(stderr, "%s: cannot write\n", o.report_path.c_str());
      return exit_usage;
    }
  }
  return exit_ok;
}

}  // namespace

void register_explain_commands(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "explain",
      "Replay a log's measured inputs through the twin as you believe the vehicle to be, locate where the "
      "simulation and the recording differ (channel x event class x band, ROM figures), then search the twin's "
      "effects for the missing physics: fit each candidate on half the events, keep it only if it improves the "
      "held-out half (dBIC, held-out gain, detection floor, margin over the runner-up), repeat; print the findings "
      "and a verdict");
  static ExplainOptions opt;
  cmd->add_option("--vehicle", opt.vehicle_path, "twin vehicle YAML: the vehicle as you believe it to be")
      ->check(input_file(false))
      ->required();
  cmd->add_option("--analyzer", opt.analyzer_path, "analyzer YAML: how to read the recording (DBC, channels)")
      ->check(input_file(false))
      ->required();
  cmd->add_option("--log", opt.log_path, "candump -l log (xz or gzip accepted); required unless --isolability")
      ->check(input_file(false));
  cmd->add_flag("--isolability", opt.isolability,
                "no log: state which candidate effects the mapped channels can see and tell apart, on a twin drive "
                "of the vehicle file");
  cmd->add_option("--scenario", opt.scenario_path, "with --isolability: the drive (default: the road procedure in 4th)")
      ->check(input_file(false));
  cmd->add_option("--json", opt.json_path,
                  "write the replay residuals and the location as JSON here ('-' for standard output)")
      ->check(output_file());
  cmd->add_option("--report", opt.report_path,
                  "write the explain report here: one self-contained HTML file (verdict, findings, where the "
                  "mismatch is as a heat map, the held-out fit before and after, the worst events overlaid, "
                  "residual spectra, the search rounds)")
      ->check(output_file());
  cmd->add_option("--twin-dbc", opt.twin_dbc_path,
                  "the twin's own DBC, for a recording in another DBC (default: dbc/vehicle.dbc of the source tree, "
                  "else the installed one)")
      ->check(CLI::ExistingFile);
  cmd->add_flag("-q,--quiet", opt.quiet, "no table on standard output");
  cmd->add_flag("--replay-only", opt.replay_only, "the replay's residual table only: no search for missing physics");
  cmd->add_option("--max-effects", opt.max_effects, "stop the search after adding this many effects")
      ->capture_default_str()
      ->check(CLI::Range(1, 10));
  cmd->add_option("--threads", opt.threads, "replays run at once (default: one per core)")->check(CLI::Range(1, 256));
  cmd->callback([] {
    const int rc = run_explain(opt);
    if (rc != exit_ok) throw CLI::RuntimeError(rc);
  });
}

}  // namespace dl::cli
