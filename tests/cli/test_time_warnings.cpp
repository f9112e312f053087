// driveline analyze on logs with broken time: a glitched stamp and a jump are warnings naming
// the file and line, the analysis goes on, and the JSON counts them (issue 12's time model).
#include <catch2/catch.hpp>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "run_tool.hpp"

using run_tool::driveline;

namespace {

const std::string source_dir = DRIVELINE_SOURCE_DIR;

// The bundled 3rd-gear road run as lines (decompressed by xz, as a user would).
std::vector<std::string> road_lines() {
  const run_tool::Run r = driveline("log cat - -o -", "xz -dc " + source_dir + "/data/recordings/road_g3_56.log.xz");
  REQUIRE(r.exit_code == 0);
  std::vector<std::string> lines;
  std::istringstream in(r.out);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  REQUIRE(lines.size() > 1000);
  return lines;
}

std::string stamped(const std::string& line, const std::string& stamp) {
  return "(" + stamp + line.substr(line.find(')'));
}

std::string write_log(const std::string& name, const std::vector<std::string>& lines) {
  const std::string path = run_tool::temp_path(name);
  std::ofstream out(path);
  for (const auto& l : lines) out << l << '\n';
  return path;
}

}  // namespace

TEST_CASE("analyze: a single frame stamped years ahead is one warning with file:line, the rest is analysed") {
  std::vector<std::string> lines = road_lines();
  const std::size_t k = lines.size() / 2;
  lines[k] = stamped(lines[k], "1800000000.000000");
  const std::string log = write_log("glitch.log", lines);
  const std::string json = run_tool::temp_path("glitch.json");
  const run_tool::Run r =
      driveline("analyze --config " + source_dir + "/config/analyzer.yaml -q --json " + json + " --log " + log);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.err, Catch::Contains("warning: " + log + ":" + std::to_string(k + 1) + ": timestamp") &&
                        Catch::Contains("dropped as a glitch"));
  const std::string out = run_tool::read_file(json);
  CHECK_THAT(out, Catch::Contains("\"time_glitches\": 1") && Catch::Contains("\"time_jumps\": 0"));
}

TEST_CASE("analyze: a log whose second half is a day later says where the new segment starts") {
  std::vector<std::string> lines = road_lines();
  const std::size_t k = lines.size() / 2;
  for (std::size_t i = k; i < lines.size(); ++i) {
    const std::string& l = lines[i];
    const double t = std::stod(l.substr(1, l.find(')') - 1)) + 86400.0;
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6f", t);
    lines[i] = stamped(l, buf);
  }
  const std::string log = write_log("jump.log", lines);
  const std::string json = run_tool::temp_path("jump.json");
  const run_tool::Run r =
      driveline("analyze --config " + source_dir + "/config/analyzer.yaml -q --json " + json + " --log " + log);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.err,
             Catch::Contains("warning: " + log + ":" + std::to_string(k + 1) + ": the log's time jumps by +864"));
  CHECK_THAT(run_tool::read_file(json), Catch::Contains("\"time_jumps\": 1"));
}

// After a jump the VDV meter counts afresh; its windows must be stamped in the new segment's time,
// or no window overlaps an event there and every later event's VDV is lost (it was so before the
// run report's timeline showed it). The same drive twice, 50 s apart with a 10 s gap: the second
// copy's events have the first copy's VDV (to 1e-3: the grid falls on other instants there).
TEST_CASE("analyze: the events after a time jump keep the VDV they had before it") {
  const std::vector<std::string> once = road_lines();
  std::vector<std::string> lines = once;
  const double t0 = std::stod(once.front().substr(1, once.front().find(')') - 1));
  const double t1 = std::stod(once.back().substr(1, once.back().find(')') - 1));
  for (const auto& l : once) {
    const double t = std::stod(l.substr(1, l.find(')') - 1)) + (t1 - t0) + 10.0;
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6f", t);
    lines.push_back(stamped(l, buf));
  }
  const std::string log = write_log("twice.log", lines);
  const std::string json = run_tool::temp_path("twice.json");
  const run_tool::Run r =
      driveline("analyze --config " + source_dir + "/config/analyzer.yaml -q --json " + json + " --log " + log);
  REQUIRE(r.exit_code == 0);
  const auto out = nlohmann::json::parse(run_tool::read_file(json));
  CHECK(out["diagnostics"]["time_jumps"] == 1);
  const auto& events = out["events"];
  REQUIRE(events.size() >= 4);
  REQUIRE(events.size() % 2 == 0);
  const std::size_t half = events.size() / 2;
  for (std::size_t i = 0; i < half; ++i) {
    INFO("event " << i << " at " << events[i]["t_s"] << " s and its copy at " << events[half + i]["t_s"] << " s");
    REQUIRE(events[i]["vdv"].is_number());
    REQUIRE(events[half + i]["vdv"].is_number());
    CHECK(events[half + i]["vdv"].get<double>() == Approx(events[i]["vdv"].get<double>()).epsilon(1e-3));
  }
}
