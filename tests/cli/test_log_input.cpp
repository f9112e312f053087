// test_log_input.cpp — what the log-reading verbs (log check, log cat, decode, analyze) say about
// unusual input, run as a person runs them. Needs the driveline binary (target driveline_cli).
#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "run_tool.hpp"

namespace {

const std::string source_dir = DRIVELINE_SOURCE_DIR;
const std::string config = source_dir + "/config/analyzer.yaml";
const std::string dbc = source_dir + "/dbc/vehicle.dbc";

using run_tool::driveline;
using run_tool::Run;
using run_tool::temp_path;

bool has(const std::string& text, const std::string& token) { return text.find(token) != std::string::npos; }

}  // namespace

TEST_CASE("a log without frames is a warning in every verb, and log check fails on it", "[cli][log]") {
  const std::string empty = temp_path("empty.log");
  const std::string blank = temp_path("blank.log");
  std::ofstream(empty).close();
  std::ofstream(blank) << "\n\r\n\n";
  for (const auto& log : {empty, blank}) {
    INFO(log);
    const std::string warning = "warning: " + log + ": no frames";
    const Run check = driveline("log check " + log);
    CHECK(check.exit_code == 1);
    CHECK(has(check.err, warning));
    const Run cat = driveline("log cat " + log);
    CHECK(has(cat.err, warning));
    const Run decode = driveline("decode --dbc " + dbc + " " + log);
    CHECK(has(decode.err, warning));
    const Run analyze = driveline("analyze --config " + config + " --log " + log + " -q");
    CHECK(has(analyze.err, warning));
  }
  const Run piped = driveline("log check -", "printf ''");
  CHECK(piped.exit_code == 1);
  CHECK(has(piped.err, "warning: <stdin>: no frames"));
  std::filesystem::remove(empty);
  std::filesystem::remove(blank);
}

TEST_CASE("log check names every kind of lost line with file:line and fails", "[cli][log]") {
  const std::string log = temp_path("lossy.log");
  std::ofstream(log, std::ios::binary) << "(1.000000) can0 123#01\n"
                                       << std::string(2000, 'A') << "\n"
                                       << std::string("(2.000000) can0 123#02\0\n", 24) << "(3.000000) can0 123#03\n"
                                       << std::string(600, '\0');
  const Run r = driveline("log check " + log);
  CHECK(r.exit_code == 1);
  CHECK(has(r.err, log + ":2: line of 2000 characters is longer than 512 characters"));
  CHECK(has(r.err, log + ":3: NUL byte at column 23 (binary data)"));
  CHECK(has(r.err, log + ":5: line of 600 characters is longer than 512 characters (NUL bytes: binary data)"));
  CHECK(has(r.out, "5 lines, 2 frames"));
  CHECK(has(r.out, "3 malformed lines"));
  std::filesystem::remove(log);
}

TEST_CASE("log check, decode and analyze read the bundled .xz recording directly, as the plain log", "[cli][log]") {
  const std::string xz = source_dir + "/data/recordings/road_g3_56.log.xz";
  const std::string plain = temp_path("road_g3_56.log");
  REQUIRE(std::system(("xz -dc " + xz + " > " + plain).c_str()) == 0);

  const Run check_xz = driveline("log check " + xz);
  const Run check_plain = driveline("log check " + plain);
  CHECK(check_xz.exit_code == 0);
  CHECK(check_xz.err.empty());
  REQUIRE(check_plain.exit_code == 0);
  CHECK(check_xz.out.substr(xz.size()) == check_plain.out.substr(plain.size()));  // all but the name
  const Run check_gz = driveline("log check -", "gzip -c " + plain);
  CHECK(check_gz.exit_code == 0);
  CHECK(check_gz.out.substr(std::string("<stdin>").size()) == check_plain.out.substr(plain.size()));

  const std::string json_xz = temp_path("xz.json");
  const std::string json_plain = temp_path("plain.json");
  const Run analyze_xz = driveline("analyze --config " + config + " --log " + xz + " -q --json " + json_xz);
  const Run analyze_plain = driveline("analyze --config " + config + " --log " + plain + " -q --json " + json_plain);
  CHECK(analyze_xz.exit_code == 0);
  REQUIRE(analyze_plain.exit_code == 0);
  auto a = nlohmann::ordered_json::parse(run_tool::read_file(json_xz));
  auto b = nlohmann::ordered_json::parse(run_tool::read_file(json_plain));
  CHECK(a["diagnostics"]["log"]["file"] == xz);
  a["diagnostics"]["log"].erase("file");
  b["diagnostics"]["log"].erase("file");
  REQUIRE(!a["events"].empty());
  CHECK(a == b);

  const std::string head_gz = temp_path("head.log.gz");
  REQUIRE(std::system(("head -2000 " + plain + " | gzip -c > " + head_gz).c_str()) == 0);
  const Run decode_gz = driveline("decode --dbc " + dbc + " " + head_gz);
  const Run decode_plain = driveline("decode --dbc " + dbc + " -", "head -2000 " + plain);
  CHECK(decode_gz.exit_code == 0);
  CHECK(decode_gz.out == decode_plain.out);
  for (const auto& f : {plain, json_xz, json_plain, head_gz}) std::filesystem::remove(f);
}

TEST_CASE("a truncated .xz: the frames before the cut, then file:line: the error and its byte, exit 1", "[cli][log]") {
  const std::string xz = source_dir + "/data/recordings/road_g3_56.log.xz";
  const std::string cut = temp_path("cut.log.xz");
  const auto half = std::filesystem::file_size(xz) / 2;
  REQUIRE(std::system(("head -c " + std::to_string(half) + " " + xz + " > " + cut).c_str()) == 0);
  const std::string error = ": xz: the file ends inside the compressed stream (truncated) at compressed byte " +
                            std::to_string(half) + "; nothing after this point is read";
  const Run check = driveline("log check " + cut);
  CHECK(check.exit_code == 1);
  CHECK(has(check.err, cut + ":"));
  CHECK(has(check.err, error));
  CHECK(has(check.out, "1 malformed lines"));
  const Run analyze = driveline("analyze --config " + config + " --log " + cut + " -q");
  CHECK(analyze.exit_code == 1);
  CHECK(has(analyze.err, error));
  const Run decode = driveline("decode --dbc " + dbc + " " + cut);
  CHECK(decode.exit_code == 1);
  CHECK(has(decode.err, error));
  CHECK(!decode.out.empty());  // the frames before the cut
  std::filesystem::remove(cut);
}
