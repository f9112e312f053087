// The daemon's processing thread allocates nothing after start-up (issue 9): every frame of a
// whole replay through ring -> pipeline (deferred fits) -> event lines -> publish gate -> ROM
// frames -> state snapshots, counted by the counting operator new armed on that thread only
// (the reader, fit, output, state-writer and logger threads allocate as they like).
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "counting_new.hpp"
#include "daemon/daemon_config.hpp"
#include "daemon/daemon_log.hpp"
#include "daemon/daemon_run.hpp"
#include "run_tool.hpp"

namespace {

struct CountedRun {
  std::string dir;
  std::size_t allocations = 0;
};

// One daemon run over `replay` at `rate_x` with the counting operator new armed on the
// processing thread for the whole loop.
CountedRun run_counted(const std::string& name, std::vector<std::string> replay, double rate_x) {
  const std::string source_dir = DRIVELINE_SOURCE_DIR;
  CountedRun r{run_tool::temp_path(name)};
  std::filesystem::create_directories(r.dir);
  const std::string config_path = r.dir + "/drivelined.yaml";
  {
    std::ofstream f(config_path);
    f << "analyzer: " << source_dir << "/config/analyzer.yaml\n"
      << "publish: {dbc: " << source_dir << "/dbc/drivelined_rom.dbc, min_events: 1, max_std_rel: 10, "
      << "max_ci95_rel: 10, require_converged: false, refresh_s: 0.1}\n"
      << "state: {path: " << r.dir << "/rom.state, period_s: 0.05}\n";
  }
  const dl::daemon::DaemonConfig config = dl::daemon::load_daemon_config(config_path);
  dl::daemon::LogSettings log = config.log;
  dl::daemon::setup_log(log, r.dir + "/log.jsonl", false);  // info lines are formatted, not printed
  dl::daemon::RunOptions opt;
  opt.config_path = config_path;
  opt.replay = std::move(replay);
  opt.rate_x = rate_x;
  opt.output_log = r.dir + "/rom.log";
  opt.loop_started = [] { counting_new::arm_this_thread(true); };
  opt.loop_ended = [&] {
    r.allocations = counting_new::count();
    counting_new::arm_this_thread(false);
  };
  REQUIRE(dl::daemon::run_daemon(config, opt) == 0);
  dl::daemon::flush_log();
  return r;
}

}  // namespace

TEST_CASE("the processing thread allocates nothing per frame after start-up") {
  const std::string source_dir = DRIVELINE_SOURCE_DIR;
  const CountedRun r = run_counted(
      "allocdir",
      {source_dir + "/data/recordings/mixed_drive.log.xz", source_dir + "/data/recordings/road_g4_73.log.xz"}, 0.0);
  // It did the work: events logged, ROM frames published, the state written.
  const std::string lines = run_tool::read_file(r.dir + "/log.jsonl");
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
  CHECK(std::filesystem::file_size(r.dir + "/rom.log") > 1000);
  CHECK(std::filesystem::exists(r.dir + "/rom.state"));
  CHECK(r.allocations == 0);
  std::filesystem::remove_all(r.dir);
}

TEST_CASE("the processing thread allocates nothing while it parks on an empty ring (a paced replay)") {
  // At 10x the recorded pace the ring is empty between almost every two frames, so the loop parks
  // on the reader's doorbell about once a frame: 40 s of road_g4_73 in 4 s.
  const CountedRun r =
      run_counted("allocpaced", {std::string(DRIVELINE_SOURCE_DIR) + "/data/recordings/road_g4_73.log.xz"}, 10.0);
  const std::string lines = run_tool::read_file(r.dir + "/log.jsonl");
  CHECK(lines.find("event #3 ") != std::string::npos);
  CHECK(lines.find("publish gear") != std::string::npos);
  // It did park (the path this case is about): the count from the daemon's stop line.
  const std::string key = "parked on an empty ring ";
  const std::size_t at = lines.find(key);
  REQUIRE(at != std::string::npos);
  CHECK(std::stoull(lines.substr(at + key.size())) >= 1000);
  CHECK(r.allocations == 0);
  std::filesystem::remove_all(r.dir);
}
