// test_dbc_cli.cpp — `driveline dbc check` and `driveline decode`, run as a person runs them.
// Needs the driveline binary (target driveline_cli) in DRIVELINE_BIN_DIR.
#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "run_tool.hpp"
#include "test_dbc_corpus.hpp"

namespace {

using run_tool::driveline;
using run_tool::read_file;
using run_tool::Run;
using run_tool::temp_path;

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream s(text);
  for (std::string line; std::getline(s, line);) lines.push_back(line);
  return lines;
}

}  // namespace

TEST_CASE("driveline dbc check: counts per file, exit 0 when all parse", "[dbc][cli]") {
  const std::string corpus = dl::can::test::corpus_dir();
  const Run r = driveline("dbc check " + corpus + "/opendbc/toyota_2017_ref_pt.dbc " + corpus +
                          "/cantools/multiplex_2.dbc " + corpus + "/cantools/abs.dbc");
  INFO(r.out << r.err);
  CHECK(r.exit_code == 0);
  const auto lines = lines_of(r.out);
  REQUIRE(lines.size() == 3);
  CHECK(lines[0].find("toyota_2017_ref_pt.dbc: ok, 143 messages, 1315 signals, 0 multiplexed messages") !=
        std::string::npos);
  CHECK(lines[1].find("multiplex_2.dbc: ok, 4 messages, 19 signals, 4 multiplexed messages") != std::string::npos);
  CHECK(lines[2].find("(CP1252 text converted to UTF-8)") != std::string::npos);
  CHECK(r.err.find("toyota_2017_ref_pt.dbc:") != std::string::npos);  // its warnings, with positions
}

TEST_CASE("driveline dbc check: a broken file names file:line:column and exits 1", "[dbc][cli]") {
  const std::string bad = temp_path("bad.dbc");
  std::ofstream(bad) << "VERSION \"\"\nBO_ 1 M 8 N\n";
  const Run r = driveline("dbc check " + bad + " " + dl::can::test::corpus_dir() + "/cantools/motohawk.dbc");
  std::filesystem::remove(bad);
  CHECK(r.exit_code == 1);
  CHECK(r.err.find(bad + ":2:9: error: expected ':' after the message name, found '8'") != std::string::npos);
  CHECK(r.out.find(bad + ": FAILED") != std::string::npos);
  CHECK(r.out.find("motohawk.dbc: ok") != std::string::npos);  // the other file is still checked
}

TEST_CASE("driveline decode: one valid JSON line per frame, unknown ids passed through", "[dbc][cli]") {
  const std::string log = temp_path("in.log");
  std::ofstream(log) << "(1700000000.123456) can0 1F0#C006E00000000000\n"
                        "(1700000000.223456) can0 1F0#0100200000000000\n"
                        "(1700000001.000000) vcan1 123#DEADBEEF\n"
                        "this is not a candump line\n"
                        "(1700000002.000001) can0 1F0#C006\n";
  const Run r = driveline("decode --dbc " + dl::can::test::corpus_dir() + "/cantools/motohawk.dbc --log " + log);
  INFO(r.out << r.err);
  CHECK(r.exit_code == 1);  // one malformed line
  CHECK(r.err.find(log + ":4: ") != std::string::npos);
  const auto lines = lines_of(r.out);
  REQUIRE(lines.size() == 4);
  std::vector<nlohmann::json> j;
  for (const auto& line : lines) j.push_back(nlohmann::json::parse(line));  // throws if not JSON
  CHECK(j[0]["t_s"].get<double>() == Approx(1700000000.123456));
  CHECK(j[0]["iface"] == "can0");
  CHECK(j[0]["id"] == 0x1F0);
  CHECK(j[0]["name"] == "ExampleMessage");
  CHECK(j[0]["signals"]["Temperature"].get<double>() == Approx(250.55));
  CHECK(j[0]["signals"]["AverageRadius"].get<double>() == Approx(3.2));
  CHECK(j[0]["signals"]["Enable"] == "Enabled");
  CHECK(j[1]["signals"]["Temperature"].get<double>() == Approx(229.53));
  CHECK(j[1]["signals"]["Enable"] == "Disabled");
  CHECK(j[2]["iface"] == "vcan1");
  CHECK(j[2]["id"] == 0x123);
  CHECK(j[2]["data"] == "DEADBEEF");
  CHECK_FALSE(j[2].contains("signals"));
  CHECK(j[3]["signals"].size() == 2);  // a 2-byte frame: Temperature does not fit
  CHECK(j[3]["absent"] == nlohmann::json::array({"Temperature"}));
  CHECK(lines[3].find("\"t_s\":1700000002.000001") != std::string::npos);

  const Run numeric =
      driveline("decode --numeric --dbc " + dl::can::test::corpus_dir() + "/cantools/motohawk.dbc " + log);
  const auto first = nlohmann::json::parse(lines_of(numeric.out).at(0));
  CHECK(first["signals"]["Enable"] == 1);
  std::filesystem::remove(log);
}

TEST_CASE("driveline decode keeps 64-bit raw values exact", "[dbc][cli]") {
  const std::string log = temp_path("big.log");
  std::ofstream(log) << "(1.000000) can0 004#0123456789ABCDEF\n";
  const Run r = driveline("decode --dbc " + dl::can::test::corpus_dir() + "/cantools/padding_bit_order.dbc " + log);
  std::filesystem::remove(log);
  CHECK(r.exit_code == 0);
  CHECK(r.out.find("\"L\":81985529216486895") != std::string::npos);  // 0x0123456789ABCDEF
}
