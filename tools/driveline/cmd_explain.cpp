// cmd_explain.cpp — `driveline explain` (issue 10), PARTIAL: the replay and its residual table only.
// It replays a recording's measured inputs through the twin (explain/replay.hpp) and prints, per
// channel and event class, how far the simulation is from the recording. The later steps of the
// issue (locating by band, candidate effects, findings, a verdict) are not built; this command
// states so instead of printing anything that would look like them.
#include <chrono>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "args.hpp"
#include "commands.hpp"
#include "detect/event.hpp"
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
  std::printf("partial: no location by band, no candidate effects, no findings or verdict yet (issue 10 steps 2-4)\n");
}

nlohmann::ordered_json explain_json(const explain::Replay& r, const std::array<Fits, 4>& fits) {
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
  return {{"partial", "replay residuals only (issue 10 step 1); no located/findings/verdict yet"},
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
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!o.quiet) print_table(r, fits);
  std::fprintf(stderr, "%s: %.1f s of recording replayed in %.2f s wall time\n", o.log_path.c_str(),
               static_cast<double>(r.recorded.size()) / r.recorded.rate_hz, wall_s);
  if (!o.json_path.empty() && !write_output(o.json_path, explain_json(r, fits).dump(2) + "\n")) {
    std::fprintf(stderr, "%s: cannot write\n", o.json_path.c_str());
    return exit_usage;
  }
  return exit_ok;
}

}  // namespace

void register_explain_commands(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "explain",
      "PARTIAL (issue 10, replay only): replay a log's measured inputs through the twin and print the residual "
      "NRMSE per channel and event class. Locating by band, candidate effects, findings and a verdict are not "
      "built yet");
  static ExplainOptions opt;
  cmd->add_option("--vehicle", opt.vehicle_path, "twin vehicle YAML: the vehicle as you believe it to be")
      ->check(input_file(false))
      ->required();
  cmd->add_option("--analyzer", opt.analyzer_path, "analyzer YAML: how to read the recording (DBC, channels)")
      ->check(input_file(false))
      ->required();
  cmd->add_option("--log", opt.log_path, "candump -l log (xz or gzip accepted)")->check(input_file(false))->required();
  cmd->add_option("--json", opt.json_path, "write the replay residuals as JSON here ('-' for standard output)")
      ->check(output_file());
  cmd->add_flag("-q,--quiet", opt.quiet, "no table on standard output");
  cmd->callback([] {
    const int rc = run_explain(opt);
    if (rc != exit_ok) throw CLI::RuntimeError(rc);
  });
}

}  // namespace dl::cli
