// test_bad_args.cpp — every `driveline` verb refuses a bad argument with exit code 2 (usage) or
// 1 (a file that failed the check) and a message naming the argument and what is wrong with it:
// numbers not finite or outside their range, a directory given as a file, a file that is not
// there, an interface name a candump log cannot carry. One row per case; in the arguments
// {src} is the source tree, {tmp} a temporary directory, {log} a one-frame candump log, {dbc} the
// project's DBC and {cal}/{sim} the fixed part of a calibrate/sim command line.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "run_tool.hpp"

using run_tool::driveline;
using run_tool::Run;

namespace {

const std::string source_dir = DRIVELINE_SOURCE_DIR;

struct BadArg {
  const char* args;
  int exit_code;
  const char* token;  // must appear on standard error
};

// clang-format off
const std::vector<BadArg> cases = {
    // modes: the linearisation speed (once silently replaced by 72 km/h)
    {"modes --speed-kph 0", 2, "--speed-kph: '0' is out of range"},
    {"modes --speed-kph -5", 2, "--speed-kph: '-5' is out of range"},
    {"modes --speed-kph nan", 2, "--speed-kph: 'nan' is not finite"},
    {"modes --speed-kph inf", 2, "--speed-kph: 'inf' is not finite"},
    {"modes --speed-kph 1e9", 2, "--speed-kph: '1e9' is out of range"},
    {"modes --speed-kph fast", 2, "--speed-kph: 'fast' is not a number"},
    {"modes --config {src}/config", 2, "/config: is a directory, not a file"},
    {"modes --config {tmp}/absent.yaml", 2, "--config: {tmp}/absent.yaml: no such file"},
    // calibrate: each part of a --target, the prior weight, the output path
    {"{cal} --target 3:ti:abc", 2, "--target 3:ti:abc: frequency 'abc' is not a number"},
    {"{cal} --target 3:ti:", 2, "--target 3:ti:: frequency '' is not a number"},
    {"{cal} --target 3:ti:nan", 2, "--target 3:ti:nan: frequency 'nan' is out of range"},
    {"{cal} --target 3:ti:-1", 2, "--target 3:ti:-1: frequency '-1' is out of range"},
    {"{cal} --target x:ti:3.4", 2, "--target x:ti:3.4: gear 'x' is not a number"},
    {"{cal} --target 11:ti:3.4", 2, "--target 11:ti:3.4: gear '11' is out of range"},
    {"{cal} --target 3.5:ti:3.4", 2, "gear '3.5' is not a whole number"},
    {"{cal} --target body:inf", 2, "--target body:inf: frequency 'inf' is out of range"},
    {"{cal} --target 3:ti:3.4 --prior-weight nan", 2, "--prior-weight: 'nan' is not finite"},
    {"{cal} --target 3:ti:3.4 --prior-weight -1", 2, "--prior-weight: '-1' is out of range"},
    {"calibrate --fit transmission.stiffness_nm_per_deg[3] --target 3:ti:3.4 --out {tmp}", 2, "is a directory, not a file"},
    // sim: duration, seed, interface name, paths
    {"{sim} --duration-s -1", 2, "--duration-s: '-1' is out of range"},
    {"{sim} --duration-s 0", 2, "--duration-s: '0' is out of range"},
    {"{sim} --duration-s nan", 2, "--duration-s: 'nan' is not finite"},
    {"{sim} --duration-s inf", 2, "--duration-s: 'inf' is not finite"},
    {"{sim} --iface ''", 2, "--iface: empty interface name"},
    {"{sim} --iface 'can 0'", 2, "holds character 0x20, not allowed in an interface name"},
    {"{sim} --iface \"$(printf 'can\\001')\"", 2, "holds character 0x01, not allowed in an interface name"},
    {"{sim} --iface can0:1", 2, "holds character 0x3A"},
    {"{sim} --iface abcdefghijklmnop", 2, "--iface: 'abcdefghijklmnop' is longer than 15 characters"},
    {"{sim} --seed -5", 2, "--seed: '-5' is out of range"},
    {"{sim} --seed abc", 2, "--seed: 'abc' is not an integer"},
    {"{sim} --truth ''", 2, "--truth: empty file name"},
    {"{sim} --truth {tmp}", 2, "--truth: {tmp}: is a directory, not a file"},
    {"{sim} --dbc {src}/dbc", 2, "--dbc: {src}/dbc: is a directory, not a file"},
    {"sim --scenario {src}/config/scenarios --out {tmp}/x.log", 2, "--scenario: {src}/config/scenarios: is a directory"},
    // sweep: the built-in maneuver's numbers (once echoed -50 and ran 50), the outputs
    {"sweep --param engine.inertia_kgm2 --speed-kph -50", 2, "--speed-kph: '-50' is out of range"},
    {"sweep --param engine.inertia_kgm2 --speed-kph nan", 2, "--speed-kph: 'nan' is not finite"},
    {"sweep --param engine.inertia_kgm2 --pedal 1.5", 2, "--pedal: '1.5' is out of range [0, 1]"},
    {"sweep --param engine.inertia_kgm2 --pedal nan", 2, "--pedal: 'nan' is not finite"},
    {"sweep --param engine.inertia_kgm2 --gear 0", 2, "--gear: '0' is out of range [1, 10]"},
    {"sweep --param engine.inertia_kgm2 --gear 3.5", 2, "--gear: '3.5' is not an integer"},
    {"sweep --param engine.inertia_kgm2 --json {tmp}", 2, "--json: {tmp}: is a directory, not a file"},
    {"sweep --trace ''", 2, "--trace: empty file name"},
    // analyze: paths in and out, integer options
    {"analyze --config {src}/config --log {log}", 2, "--config: {src}/config: is a directory, not a file"},
    {"analyze --config {src}/config/analyzer.yaml --log {tmp}", 2, "--log: {tmp}: is a directory, not a file"},
    {"analyze --config {src}/config/analyzer.yaml --log {tmp}/absent.log", 2, "--log: {tmp}/absent.log: no such file"},
    {"analyze --config {src}/config/analyzer.yaml --log {log} --frf {tmp}/f.csv --frf-segment -1", 2, "--frf-segment: '-1' is out of range"},
    {"analyze --config {src}/config/analyzer.yaml --log {log} --max-errors -1", 2, "--max-errors: '-1' is out of range"},
    {"analyze --config {src}/config/analyzer.yaml --log {log} --print-config {tmp}", 2, "--print-config: {tmp}: is a directory"},
    {"analyze --config {src}/config/analyzer.yaml --log {log} --json ''", 2, "--json: empty file name"},
    {"analyze --config {src}/config/analyzer.yaml --log {log} --windows-csv {tmp}", 2, "--windows-csv: {tmp}: is a directory"},
    // decode
    {"decode --dbc {src}/dbc {log}", 2, "--dbc: {src}/dbc: is a directory, not a file"},
    {"decode --dbc {dbc} {tmp}", 2, "{tmp}: is a directory, not a file"},
    {"decode --dbc {dbc} --max-errors -3 {log}", 2, "--max-errors: '-3' is out of range"},
    {"decode --dbc {dbc} --max-errors nan {log}", 2, "--max-errors: 'nan' is not an integer"},
    // dbc check and log check/cat: a file that fails is reported, the others still checked
    {"dbc check {src}/dbc", 1, "{src}/dbc: is a directory, not a file"},
    {"dbc check {src}/dbc/vehicle.dbc --max-warnings -1", 2, "--max-warnings: '-1' is out of range"},
    {"log check {log} {tmp}/absent.log {log}", 1, "{tmp}/absent.log: no such file"},
    {"log check {tmp}", 1, "{tmp}: is a directory, not a file"},
    {"log check --max-errors -1 {log}", 2, "--max-errors: '-1' is out of range"},
    {"log cat {tmp}", 2, "{tmp}: is a directory, not a file"},
    {"log cat {log} -o {tmp}", 2, "--out: {tmp}: is a directory, not a file"},
};
// clang-format on

std::string expand(std::string text, const std::string& tmp, const std::string& log) {
  const std::vector<std::pair<std::string, std::string>> subst = {
      {"{cal}", "calibrate --fit transmission.stiffness_nm_per_deg[3] --out {tmp}/cal.yaml"},
      {"{sim}",
       "sim --scenario {src}/config/scenarios/road_g3_56.yaml --dbc {src}/dbc/vehicle.dbc --out {tmp}/sim.log"},
      {"{src}", source_dir},
      {"{tmp}", tmp},
      {"{log}", log},
      {"{dbc}", source_dir + "/dbc/vehicle.dbc"}};
  for (const auto& [key, value] : subst) {
    for (auto at = text.find(key); at != std::string::npos; at = text.find(key, at + value.size())) {
      text.replace(at, key.size(), value);
    }
  }
  return text;
}

struct Scratch {
  std::string dir = run_tool::temp_path("bad_args");
  std::string log = dir + "/one.log";
  Scratch() {
    std::filesystem::create_directories(dir);
    std::ofstream(log) << "(1700000000.000000) can0 123#DEADBEEF\n";
  }
  ~Scratch() { std::filesystem::remove_all(dir); }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;
};

}  // namespace

TEST_CASE("bad arguments: exit code and a message naming the argument, for every verb", "[cli][args]") {
  REQUIRE(cases.size() >= 40);
  const Scratch scratch;
  for (const BadArg& c : cases) {
    const std::string args = expand(c.args, scratch.dir, scratch.log);
    const std::string token = expand(c.token, scratch.dir, scratch.log);
    const Run r = driveline(args);
    INFO("driveline " << args << "\nstderr: " << r.err);
    CHECK(r.exit_code == c.exit_code);
    CHECK(r.err.find(token) != std::string::npos);
  }
}

TEST_CASE("log check: a missing file is reported and the files after it are still checked", "[cli][args]") {
  const Scratch scratch;
  const Run r = driveline("log check " + scratch.log + " " + scratch.dir + "/absent.log " + scratch.log);
  CHECK(r.exit_code == 1);
  std::size_t summaries = 0;
  for (auto at = r.out.find(scratch.log + ": "); at != std::string::npos; at = r.out.find(scratch.log + ": ", at + 1))
    ++summaries;
  CHECK(summaries == 2);
}

TEST_CASE("'-' as an output path is standard output, never a file named '-'", "[cli][args]") {
  const Scratch scratch;
  std::filesystem::remove("-");
  const Run r = driveline("analyze --config " + source_dir + "/config/analyzer.yaml --log " + scratch.log +
                          " -q --print-config -");
  CHECK(r.out.find("# driveline analyze configuration (written by --print-config)") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists("-"));
  const Run json =
      driveline("analyze --config " + source_dir + "/config/analyzer.yaml --log " + scratch.log + " -q --json -");
  CHECK(json.out.find("\"diagnostics\"") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists("-"));
}

TEST_CASE("decode prints physical values rounded to the signal's resolution", "[cli][decode]") {
  const Scratch scratch;
  const std::string dbc = scratch.dir + "/res.dbc";
  std::ofstream(dbc) << "VERSION \"\"\nBU_: ECU\nBO_ 256 Demo: 8 ECU\n"
                        " SG_ Speed : 0|16@1+ (0.1,0) [0|6553.5] \"km/h\" ECU\n"
                        " SG_ Temp : 16|12@1- (0.05,-40) [-200|200] \"degC\" ECU\n"
                        " SG_ Torque : 32|16@1+ (0.0625,0) [0|4096] \"Nm\" ECU\n"
                        " SG_ Third : 48|8@1+ (0.333333333333333333,0) [0|100] \"\" ECU\n"
                        " SG_ Count : 56|8@1+ (1,0) [0|255] \"\" ECU\n";
  const std::string log = scratch.dir + "/res.log";
  // Speed 5238 (523.8), Temp 1001 (10.05), Torque 291 (18.1875), Third 1 (1/3: no short decimal), Count 7.
  std::ofstream(log) << "(1700000000.000000) can0 100#7614E90323010107\n";
  const Run r = driveline("decode --dbc " + dbc + " " + log);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("\"Speed\":523.8,") != std::string::npos);
  CHECK(r.out.find("\"Temp\":10.05,") != std::string::npos);
  CHECK(r.out.find("\"Torque\":18.1875,") != std::string::npos);
  CHECK(r.out.find("\"Third\":0.3333333333333333,") != std::string::npos);  // the shortest round-trip form
  CHECK(r.out.find("\"Count\":7}") != std::string::npos);
}

TEST_CASE("modes --json carries the table's linearisation point and each gear's ratio", "[cli][modes]") {
  const Run r = driveline("modes --config " + source_dir + "/config/vehicle.yaml --json --speed-kph 56");
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("\"speed_kph\": 56.0") != std::string::npos);
  CHECK(r.out.find("\"lockup\": \"locked\"") != std::string::npos);
  CHECK(r.out.find("\"ti_engine_torque_nm\"") != std::string::npos);
  CHECK(r.out.find("\"to_engine_torque_nm\"") != std::string::npos);
  CHECK(r.out.find("\"ratio\"") != std::string::npos);
  CHECK(r.out.find("\"damped_freq_hz\"") != std::string::npos);
}
