// cmd_explain.cpp — `driveline explain` (issue 10), PARTIAL: the replay, its residual table and the
// location of the mismatch (steps 1-2). It replays a recording's measured inputs through the twin
// (explain/replay.hpp), prints per channel and event class how far the simulation is from the
// recording, then where the residual concentrates by channel x event class x band and the ROM
// figures side by side (explain/locate.hpp). The later steps (candidate effects, findings, a
// verdict) are not built; this command states so instead of printing anything like them.
#include <chrono>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "args.hpp"
#include "commands.hpp"
#include "detect/event.hpp"
#include "explain/locate.hpp"
#include "explain/replay.hpp"
#include "pipeline/pipeline_config.hpp"
#include "twin/params.hpp"

namespace dl::cli {
namespace {

struct ExplainOptions {
  std::string vehicle_path, analyzer_path, log_path, json_path;
  bool quiet = false;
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
  std::printf("partial: no candidate effects, no findings or verdict yet (issue 10 steps 3-4)\n");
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
  return {{"partial", "replay and location only (issue 10 steps 1-2); no findings/verdict yet (steps 3-4)"},
          {"located", explain::located_json(loc)},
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

int run_explain(const ExplainOptions& o) {
  const twin::VehicleParams vehicle = twin::load_vehicle_yaml(o.vehicle_path);
  const pipeline::AnalyzerConfig analyzer = pipeline::load_analyzer_config(o.analyzer_path);
  const auto start = std::chrono::steady_clock::now();
  const explain::Replay r = explain::replay_log(o.log_path, analyzer, vehicle);
  std::array<Fits, 4> fits{};
  for (std::size_t c = 0; c < fits.size(); ++c) fits[c] = explain::fit_over_events(r, event_classes[c].type);
  const explain::Location loc = explain::locate(r);
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!o.quiet) {
    print_table(r, fits);
    print_located(loc, 8);
  }
  std::fprintf(stderr, "%s: %.1f s of recording replayed in %.2f s wall time\n", o.log_path.c_str(),
               static_cast<double>(r.recorded.size()) / r.recorded.rate_hz, wall_s);
  if (!o.json_path.empty() && !write_output(o.json_path, explain_json(r, fits, loc).dump(2) + "\n")) {
    std::fprintf(stderr, "%s: cannot write\n", o.json_path.c_str());
    return exit_usage;
  }
  return exit_ok;
}

}  // namespace

void register_explain_commands(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "explain",
      "PARTIAL (issue 10, replay and locate): replay a log's measured inputs through the twin, print the residual "
      "NRMSE per channel and event class, where the residual concentrates (channel x event class x band) and the "
      "ROM figures recorded vs simulated. Candidate effects, findings and a verdict are not built yet");
  static ExplainOptions opt;
  cmd->add_option("--vehicle", opt.vehicle_path, "twin vehicle YAML: the vehicle as you believe it to be")
      ->check(input_file(false))
      ->required();
  cmd->add_option("--analyzer", opt.analyzer_path, "analyzer YAML: how to read the recording (DBC, channels)")
      ->check(input_file(false))
      ->required();
  cmd->add_option("--log", opt.log_path, "candump -l log (xz or gzip accepted)")->check(input_file(false))->required();
  cmd->add_option("--json", opt.json_path,
                  "write the replay residuals and the location as JSON here ('-' for standard output)")
      ->check(output_file());
  cmd->add_flag("-q,--quiet", opt.quiet, "no table on standard output");
  cmd->callback([] {
    const int rc = run_explain(opt);
    if (rc != exit_ok) throw CLI::RuntimeError(rc);
  });
}

}  // namespace dl::cli
