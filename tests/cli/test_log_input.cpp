// test_log_input.cpp — what the log-reading verbs (log check, log cat, decode, analyze) say about
// unusual input, run as a person runs them. Needs the driveline binary (target driveline_cli).
#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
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
