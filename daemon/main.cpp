// main.cpp — drivelined's command line; everything it runs lives in drivelined_core.
#include <cstdio>
#include <string>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "can/socketcan.hpp"
#include "daemon/daemon_config.hpp"
#include "daemon/daemon_log.hpp"
#include "daemon/daemon_run.hpp"

namespace {

constexpr int exit_config = 2;

// "1.0", "2", "max": the replay pace as a multiple of the recorded one (0: as fast as possible).
bool parse_rate(const std::string& s, double& out) {
  if (s == "max") {
    out = 0.0;
    return true;
  }
  try {
    std::size_t used = 0;
    out = std::stod(s, &used);
    return used == s.size() && out > 0.0 && out <= 1000.0;
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"drivelined: real-time driveline shuffle and clunk analysis on a CAN bus, publishing ROM parameters"};
  app.set_version_flag("--version", "drivelined " DRIVELINED_VERSION);
  dl::daemon::RunOptions opt;
  std::string rate = "1.0";
  bool check_only = false;
  bool no_state = false;
  app.add_option("--config", opt.config_path, "daemon YAML (names the analyzer file; input, publish, state, log)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--replay", opt.replay,
                 "read these candump logs (.xz/.gz too), back to back, instead of the bus (repeatable)")
      ->check(CLI::ExistingFile);
  app.add_option("--rate", rate, "replay pace: a multiple of the recorded one (1.0), or max (lossless, full speed)")
      ->capture_default_str();
  app.add_option("--output-log", opt.output_log, "also write the published frames into this candump log");
  app.add_option("--json", opt.json_path, "at exit write events, ROM and diagnostics as `driveline analyze --json`");
  app.add_option("--report", opt.report_path,
                 "at exit write the run report of `driveline analyze --report` (one self-contained HTML file); "
                 "the processing thread then fits and stores each event's plots (a few ms and some allocation "
                 "per event, only with this option)");
  app.add_flag("--no-state", no_state, "neither load nor write the state file");
  std::string state_path;
  app.add_option("--state", state_path, "the state file (instead of the configuration's state.path)");
  app.add_option("--slow-consumer-us", opt.slow_consumer_us,
                 "test aid: sleep this long after every batch the processing thread takes (forces ring drops)")
      ->check(CLI::Range(0, 1000000))
      ->group("Testing");
  app.add_flag("--check-config", check_only, "validate the configuration and exit (0 good, 2 bad)");
  CLI11_PARSE(app, argc, argv);
  if (!parse_rate(rate, opt.rate_x)) {
    std::fprintf(stderr, "--rate %s: a number in (0, 1000] or max\n", rate.c_str());
    return exit_config;
  }
  opt.persist = !no_state;
  // Before the configuration loads (a DBC and an analyzer file take a while on a slow logger): a
  // SIGTERM from then on is a drained stop, never a kill mid-start.
  dl::daemon::install_signal_handlers();

  dl::daemon::DaemonConfig config;
  try {
    config = dl::daemon::load_daemon_config(opt.config_path);
  } catch (const dl::config::ConfigError& e) {
    for (const auto& p : e.problems()) std::fprintf(stderr, "%s\n", p.c_str());
    return exit_config;
  }
  if (!state_path.empty()) config.state.path = state_path;
  if (check_only) {
    std::printf("%s: configuration valid (analyzer %s)\n", opt.config_path.c_str(), config.analyzer_path.c_str());
    return 0;
  }
  dl::daemon::setup_log(config.log, config.log.json_file);
  for (const auto& n : config.analyzer.notes) spdlog::info("config: {}", n);
  int rc = 0;
  try {
    rc = dl::daemon::run_daemon(config, opt);
  } catch (const dl::can::SocketCanError& e) {
    spdlog::critical("{}", e.what());
    rc = exit_config;
  } catch (const std::invalid_argument& e) {
    spdlog::critical("{}: {}", config.analyzer_path, e.what());
    rc = exit_config;
  } catch (const std::exception& e) {
    spdlog::critical("{}", e.what());
    rc = 1;
  }
  dl::daemon::flush_log();
  spdlog::shutdown();
  return rc;
}
