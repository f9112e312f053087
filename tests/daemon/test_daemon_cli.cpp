// test_daemon_cli.cpp — drivelined run as an engineer runs it: its configuration checks, a
// lossless replay giving `driveline analyze`'s events and ROM byte for byte, a paced replay
// stopped by SIGTERM, a malformed log. Needs the drivelined and driveline_cli targets.
#include <catch2/catch.hpp>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "daemon/state_file.hpp"
#include "daemon/state_keeper.hpp"
#include "pipeline/pipeline_config.hpp"
#include "run_tool.hpp"

extern char** environ;

namespace {

using json = nlohmann::ordered_json;
using run_tool::read_file;
using run_tool::Run;
using run_tool::temp_path;

const std::string source_dir = DRIVELINE_SOURCE_DIR;
const std::string daemon_config = source_dir + "/config/drivelined.yaml";

void write(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
}

// A daemon file in a temporary folder naming the bundled analyzer file.
std::string config_with(const std::string& body) {
  const std::string path = temp_path("drivelined.yaml");
  // The ROM DBC's default path is relative to the file: name it, unless the body has a publish section.
  const std::string rom_dbc =
      body.find("publish:") == std::string::npos ? "publish: {dbc: " + source_dir + "/dbc/drivelined_rom.dbc}\n" : "";
  write(path, "analyzer: " + source_dir + "/config/analyzer.yaml\n" + rom_dbc + body);
  return path;
}

json events_and_rom(const std::string& path) {
  const json j = json::parse(read_file(path));
  return json{{"events", j["events"]}, {"rom", j["rom"]}};
}

// Starts args[0] with args, its standard error into err_path; the caller waits for it.
pid_t spawn(std::vector<std::string> args, const std::string& err_path) {
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, args[0].c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  REQUIRE(rc == 0);
  return pid;
}

}  // namespace

TEST_CASE("the bundled daemon configuration is valid") {
  const Run r = run_tool::drivelined("--config " + daemon_config + " --check-config");
  INFO(r.err);
  CHECK(r.exit_code == 0);
  CHECK(r.out.find("configuration valid") != std::string::npos);
}

TEST_CASE("configuration errors exit 2 naming the file, line and key") {
  struct Case {
    std::string body;
    std::string says;
  };
  const std::vector<Case> cases{
      {"publish:\n  bogus: 1\n", "drivelined.yaml:3: publish.bogus: unknown key"},
      {"publish:\n  max_freq_hz: 500\n", "drivelined.yaml:3: publish.max_freq_hz: 500 is outside [0, 100] Hz"},
      {"log:\n  level: loud\n", "log.level: 'loud' is not one of trace|debug|info|warn|error"},
      {"state:\n  period_s: abc\n", "state.period_s: must be a number"},
      {"publish:\n  dbc: nowhere.dbc\n", "nowhere.dbc"},
      {"publish:\n  dbc: " + source_dir + "/dbc/vehicle.dbc\n", "drivelined"},
      {"input:\n  ring_frames: 1000.5\n", "input.ring_frames: "},
      {"publish:\n  ids: {DL_RomShuffle: 0x200000000}\n", "publish.ids.DL_RomShuffle: must be an integer id"},
      {"publish:\n  min_freq_hz: 9\n  max_freq_hz: 8\n", "publish.min_freq_hz: must be below publish.max_freq_hz"},
      {"telemetry: {}\n", "drivelined.yaml:3: telemetry: unknown section"},
      {"log:\n  level: info\n  level: warn\n", "duplicate key 'log.level'"},
  };
  for (const Case& c : cases) {
    const std::string path = config_with(c.body);
    const Run r = run_tool::drivelined("--config " + path + " --check-config");
    INFO(c.body << r.err);
    CHECK(r.exit_code == 2);
    CHECK(r.err.find(c.says) != std::string::npos);
  }
  // The analyzer file's own problems name that file.
  const std::string bad_analyzer = temp_path("analyzer_bad.yaml");
  write(bad_analyzer, "dbc: nowhere.dbc\n");
  const std::string path = temp_path("drivelined.yaml");
  write(path, "analyzer: " + bad_analyzer + "\n");
  const Run r = run_tool::drivelined("--config " + path + " --check-config");
  CHECK(r.exit_code == 2);
  CHECK(r.err.find("analyzer_bad.yaml") != std::string::npos);
  write(path, "input: {}\n");
  CHECK(run_tool::drivelined("--config " + path + " --check-config").err.find("analyzer: missing") !=
        std::string::npos);
  CHECK(run_tool::drivelined("--config " + daemon_config + " --replay x --rate fast").exit_code != 0);
  CHECK(run_tool::drivelined("--config " + daemon_config + " --rate 0 --check-config").exit_code == 2);
}

TEST_CASE("a lossless replay gives analyze's events and ROM byte for byte") {
  for (const std::string name : {"mixed_drive", "rough_g4_73"}) {
    const std::string log = source_dir + "/data/recordings/" + name + ".log.xz";
    const std::string a = temp_path(name + ".analyze.json");
    const std::string d = temp_path(name + ".daemon.json");
    REQUIRE(run_tool::driveline("analyze --config " + source_dir + "/config/analyzer.yaml --log " + log + " --json " +
                                a + " -q")
                .exit_code == 0);
    const Run r =
        run_tool::drivelined("--config " + daemon_config + " --no-state --replay " + log + " --rate max --json " + d);
    INFO(name << "\n" << r.err.substr(0, 2000));
    REQUIRE(r.exit_code == 0);
    const json ja = events_and_rom(a);
    const json jd = events_and_rom(d);
    CHECK(ja["events"].size() >= 10);
    CHECK(jd.dump(2) == ja.dump(2));
    // One log line per event, and the closing count.
    std::size_t event_lines = 0;
    for (std::size_t at = r.err.find(" event #"); at != std::string::npos; at = r.err.find(" event #", at + 1))
      ++event_lines;
    CHECK(event_lines == ja["events"].size());
    CHECK(r.err.find("stopped after") != std::string::npos);
    std::filesystem::remove(a);
    std::filesystem::remove(d);
  }
}

TEST_CASE("SIGTERM during a paced replay drains, and exits 0 within 2 s") {
  const std::string bin = std::string(DRIVELINE_BIN_DIR) + "/drivelined";
  const std::string log = source_dir + "/data/recordings/mixed_drive.log.xz";
  const std::string err = temp_path("sigterm.err");
  const std::string json_out = temp_path("sigterm.json");
  std::vector<std::string> args{bin, "--config", daemon_config, "--no-state", "--replay",
                                log, "--rate",   "1.0",         "--json",     json_out};
  const pid_t pid = spawn(args, err);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  REQUIRE(kill(pid, SIGTERM) == 0);
  const auto t0 = std::chrono::steady_clock::now();
  int status = 0;
  pid_t done = 0;
  while ((done = waitpid(pid, &status, WNOHANG)) == 0 &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(5))
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const double took_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (done == 0) {
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
  }
  const std::string text = read_file(err);
  INFO(text.substr(0, 2000) << "\nstopped in " << took_s << " s");
  REQUIRE(done == pid);
  CHECK(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);
  CHECK(took_s < 2.0);
  CHECK(text.find("stopped after") != std::string::npos);
  // It stopped early (the recording is 150 s long) and still wrote what it had.
  const json j = json::parse(read_file(json_out));
  CHECK(j["diagnostics"]["frames"].get<std::uint64_t>() < 150000);
  std::filesystem::remove(err);
  std::filesystem::remove(json_out);
}

TEST_CASE("a malformed replay log is reported by line and the rest is analysed") {
  const std::string plain = temp_path("malformed.log");
  REQUIRE(std::system(("xz -dc " + source_dir + "/data/recordings/mixed_drive.log.xz | head -60000 > " + plain +
                       " && echo 'garbage line' >> " + plain + " && xz -dc " + source_dir +
                       "/data/recordings/mixed_drive.log.xz | tail -n +60001 >> " + plain)
                          .c_str()) == 0);
  const std::string out = temp_path("malformed.json");
  const Run r =
      run_tool::drivelined("--config " + daemon_config + " --no-state --replay " + plain + " --rate max --json " + out);
  INFO(r.err.substr(0, 3000));
  CHECK(r.exit_code == 0);
  CHECK(r.err.find("malformed.log:60001:") != std::string::npos);
  CHECK(json::parse(read_file(out))["events"].size() >= 10);
  std::filesystem::remove(plain);
  std::filesystem::remove(out);
}

TEST_CASE("a processing thread that falls behind drops frames, counted and logged, and runs on") {
  const std::string path = config_with("input:\n  ring_frames: 1024\n");
  const std::string out = temp_path("slow.json");
  // 20x the recorded pace is ~30 000 frames/s; 256 frames a batch and 20 ms a batch is 12 800/s.
  const Run r =
      run_tool::drivelined("--config " + path + " --no-state --replay " + source_dir +
                           "/data/recordings/road_g4_73.log.xz --rate 20 --slow-consumer-us 20000 --json " + out);
  INFO(r.err.substr(0, 3000));
  CHECK(r.exit_code == 0);
  CHECK(r.err.find("frames dropped since the last report") != std::string::npos);
  CHECK(r.err.find("stopped after") != std::string::npos);
  const json j = json::parse(read_file(out));
  const auto drops = j["diagnostics"]["ring_drops"].get<std::uint64_t>();
  const auto frames = j["diagnostics"]["frames"].get<std::uint64_t>();
  CHECK(drops > 1000);
  CHECK(frames > 1000);
  // Every frame of the log is either processed or counted as dropped.
  const std::string count = temp_path("slow.count");
  REQUIRE(std::system(("xz -dc " + source_dir + "/data/recordings/road_g4_73.log.xz | wc -l > " + count).c_str()) == 0);
  CHECK(frames + drops == std::stoull(read_file(count)));
  std::filesystem::remove(count);
  std::filesystem::remove(out);
}

TEST_CASE("SIGKILL at random moments, restarted 50 times: the state always loads, never torn") {
  const std::string dir = temp_path("killdir");
  std::filesystem::create_directories(dir);
  const std::string state = dir + "/rom.state";
  const std::string path = config_with("state:\n  path: " + state + "\n  period_s: 0.05\n");
  const std::string bin = std::string(DRIVELINE_BIN_DIR) + "/drivelined";
  const std::string log = source_dir + "/data/recordings/road_g4_73.log.xz";
  const std::string err = dir + "/err.txt";
  // Kill within the time a whole run takes on this machine now (it varies with load).
  const auto t0 = std::chrono::steady_clock::now();
  REQUIRE(run_tool::drivelined("--config " + path + " --no-state --replay " + log + " --rate max").exit_code == 0);
  const auto run_ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - t0).count();
  const std::string fingerprint = dl::daemon::vehicle_fingerprint(
      dl::pipeline::load_analyzer_config(source_dir + "/config/analyzer.yaml").pipeline.detector.ratios);
  std::srand(12345);
  std::size_t last_entries = 0;
  int loads = 0;
  int killed_mid_run = 0;
  for (int run = 0; run < 50; ++run) {
    std::vector<std::string> args{bin, "--config", path, "--replay", log, "--rate", "max"};
    const pid_t pid = spawn(args, err);
    std::this_thread::sleep_for(std::chrono::milliseconds(10 + std::rand() % std::max<long>(1, run_ms)));
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    const std::string text = read_file(err);
    INFO("run " << run << "\n" << text.substr(0, 1500));
    CHECK(text.find("moved aside") == std::string::npos);
    CHECK(text.find(" error ") == std::string::npos);  // no unreadable state, no failed write
    if (text.find("stopped after") == std::string::npos) ++killed_mid_run;
    // The file on disk: absent before the first save, else whole and valid, as the daemon loads it.
    const dl::daemon::StateLoad loaded = dl::daemon::load_state_file(state, fingerprint);
    CHECK((loaded.status == dl::daemon::StateLoadStatus::loaded ||
           loaded.status == dl::daemon::StateLoadStatus::missing));
    if (loaded.status == dl::daemon::StateLoadStatus::loaded) ++loads;
    if (!std::filesystem::exists(state)) continue;
    const std::string content = read_file(state);
    const std::size_t at = content.find("\nentries ");
    REQUIRE(at != std::string::npos);
    CHECK(content.find("\ncrc32 ") != std::string::npos);
    CHECK(content.back() == '\n');
    const std::size_t entries = std::stoul(content.substr(at + 9));
    CHECK(entries >= last_entries);  // what was learned is never lost, only the last period
    last_entries = entries;
  }
  // The kills exercised saved states, not only empty starts: a state was on disk after many runs
  // (how many depends on the machine's load: under ctest -j2 runs start slower and more kills land
  // before the first save; 28 of 50 seen there, 50 of 50 alone). The safety checks above hold
  // after every run whatever the count.
  CHECK(loads >= 10);
  std::printf("SIGKILL test: %d of 50 runs killed before their clean exit\n", killed_mid_run);
  CHECK(killed_mid_run >= 25);
  CHECK(last_entries > 0);
  // A final clean run loads it, and writes it at exit.
  const Run r = run_tool::drivelined("--config " + path + " --replay " + log + " --rate max");
  CHECK(r.exit_code == 0);
  CHECK(r.err.find("state: loaded") != std::string::npos);
  CHECK(r.err.find("written") != std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("a corrupt state file is set aside with a log line and never trusted") {
  const std::string dir = temp_path("corruptdir");
  std::filesystem::create_directories(dir);
  const std::string state = dir + "/rom.state";
  const std::string path = config_with("state:\n  path: " + state + "\n");
  const std::string log = source_dir + "/data/recordings/road_g4_73.log.xz";
  REQUIRE(run_tool::drivelined("--config " + path + " --replay " + log + " --rate max").exit_code == 0);
  std::string content = read_file(state);
  REQUIRE(content.size() > 100);
  content[content.size() / 2] ^= 0x01;  // one flipped bit in an entry
  write(state, content);
  const Run r = run_tool::drivelined("--config " + path + " --replay " + log + " --rate max");
  INFO(r.err.substr(0, 2000));
  CHECK(r.exit_code == 0);
  CHECK(r.err.find("checksum mismatch") != std::string::npos);
  CHECK(r.err.find("moved aside") != std::string::npos);
  CHECK(r.err.find("starting with an empty ROM") != std::string::npos);
  CHECK(r.err.find("state: loaded") == std::string::npos);
  std::size_t aside = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().filename().string().find("rom.state.bad-") == 0) ++aside;
  CHECK(aside == 1);
  std::filesystem::remove_all(dir);
}

TEST_CASE("SIGHUP reloads the log level and thresholds, refuses a bad file, and keeps what was learned") {
  const std::string path = config_with("log:\n  level: info\n");
  const std::string bin = std::string(DRIVELINE_BIN_DIR) + "/drivelined";
  const std::string err = temp_path("hup.err");
  const std::string json_out = temp_path("hup.json");
  std::vector<std::string> args{
      bin,      "--config", path,     "--no-state", "--replay", source_dir + "/data/recordings/road_g4_73.log.xz",
      "--rate", "10",       "--json", json_out};
  const pid_t pid = spawn(args, err);
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  const std::string good = read_file(path);
  std::string bad = good;
  bad.replace(bad.find("level: info"), 11, "level: loud");  // not a level: refused
  write(path, bad);
  kill(pid, SIGHUP);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  std::string fixed = good;
  fixed.replace(fixed.find("level: info"), 11, "level: warn");
  write(path, fixed);
  kill(pid, SIGHUP);
  int status = 0;
  waitpid(pid, &status, 0);
  const std::string text = read_file(err);
  INFO(text.substr(0, 3000));
  CHECK(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);
  CHECK(text.find("log.level: 'loud' is not one of") != std::string::npos);
  CHECK(text.find("refused; running on with the previous settings") != std::string::npos);
  const std::size_t reloaded = text.find("log level warn");
  REQUIRE(reloaded != std::string::npos);
  // After the reload at warn, no more event lines; before it there were some.
  CHECK(text.find(" event #") < reloaded);
  CHECK(text.find(" event #", reloaded) == std::string::npos);
  // Nothing was lost: every event of the recording is in the results.
  const json j = json::parse(read_file(json_out));
  CHECK(j["events"].size() >= 9);
  std::filesystem::remove(err);
  std::filesystem::remove(json_out);
}
