// The daemon's processing thread allocates nothing after start-up (issue 9): every frame of a
// whole replay through ring -> pipeline (deferred fits) -> event lines -> publish gate -> ROM
// frames -> state snapshots, counted by the counting operator new armed on that thread only
// (the reader, fit, output, state-writer and logger threads allocate as they like).
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "counting_new.hpp"
#include "daemon/daemon_config.hpp"
#include "daemon/daemon_log.hpp"
#include "daemon/daemon_run.hpp"
#include "run_tool.hpp"

TEST_CASE("the processing thread allocates nothing per frame after start-up") {
  const std::string source_dir = DRIVELINE_SOURCE_DIR;
  const std::string dir = run_tool::temp_path("allocdir");
  std::filesystem::create_directories(dir);
  const std::string config_path = dir + "/drivelined.yaml";
  {
    std::ofstream f(config_path);
    f << "analyzer: " << source_dir << "/config/analyzer.yaml\n"
      << "publish: {dbc: " << source_dir << "/dbc/drivelined_rom.dbc, min_events: 1, max_std_rel: 10, "
      << "max_ci95_rel: 10, require_converged: false, refresh_s: 0.1}\n"
      << "state: {path: " << dir << "/rom.state, period_s: 0.05}\n";
  }
  const dl::daemon::DaemonConfig config = dl::daemon::load_daemon_config(config_path);
  dl::daemon::LogSettings log = config.log;
  dl::daemon::setup_log(log, dir + "/log.jsonl", false);  // info lines are formatted, not printed
  dl::daemon::RunOptions opt;
  opt.config_path = config_path;
  opt.replay = {source_dir + "/data/recordings/mixed_drive.log.xz", source_dir + "/data/recordings/road_g4_73.log.xz"};
  opt.rate_x = 0.0;
  opt.output_log = dir + "/rom.log";
  std::size_t allocations = 0;
  opt.loop_started = [] { counting_new::arm_this_thread(true); };
  opt.loop_ended = [&] {
    allocations = counting_new::count();
    counting_new::arm_this_thread(false);
  };
  REQUIRE(dl::daemon::run_daemon(config, opt) == 0);
  dl::daemon::flush_log();
  // It did the work: events logged, ROM frames published, the state written.
  const std::string lines = run_tool::read_file(dir + "/log.jsonl");
  CHECK(lines.find("event #12 ") != std::string::npos);
  CHECK(lines.find("publish gear") != std::string::npos);
  // The JSON-lines log: every line one object with its time, level and message.
  std::size_t objects = 0;
  for (std::size_t at = 0, end = 0; at < lines.size(); at = end + 1) {
    end = lines.find('\n', at);
    if (end == std::string::npos) end = lines.size();
    if (end == at) continue;
    const nlohmann::json j = nlohmann::json::parse(lines.substr(at, end - at));
    CHECK(j["t"].is_string());
    CHECK(j["level"].is_string());
    CHECK(j["msg"].is_string());
    ++objects;
  }
  CHECK(objects > 20);
  CHECK(std::filesystem::file_size(dir + "/rom.log") > 1000);
  CHECK(std::filesystem::exists(dir + "/rom.state"));
  CHECK(allocations == 0);
  std::filesystem::remove_all(dir);
}
