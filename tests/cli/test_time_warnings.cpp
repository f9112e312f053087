// driveline analyze on logs with broken time: a glitched stamp and a jump are warnings naming
// the file and line, the analysis goes on, and the JSON counts them (issue 12's time model).
#include <catch2/catch.hpp>

#include <fstream>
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
