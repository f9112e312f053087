// test_explain_cli.cpp — `driveline explain` (partial: the replay's residual table and the location
// of the mismatch, issue 10 steps 1-2) run as a person runs it on the bundled twin recordings.
#include <catch2/catch.hpp>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "run_tool.hpp"

namespace {

using nlohmann::json;
using run_tool::driveline;
using run_tool::read_file;
using run_tool::Run;
using run_tool::temp_path;

const std::string source_dir = DRIVELINE_SOURCE_DIR;
const std::string common_args = "explain --vehicle " + source_dir + "/config/vehicle.yaml --analyzer " + source_dir +
                                "/config/analyzer.yaml --log " + source_dir + "/data/recordings/";

json explain(const std::string& recording) {
  const std::string out = temp_path(recording + ".explain.json");
  const Run r = driveline(common_args + recording + ".log.xz --json " + out);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("partial: no candidate effects") != std::string::npos);
  CHECK(r.out.find("ROM comparison") != std::string::npos);
  CHECK(r.err.find("replayed in") != std::string::npos);
  const json j = json::parse(read_file(out));
  std::filesystem::remove(out);
  return j;
}

double nrmse(const json& j, const std::string& channel, const std::string& event) {
  for (const auto& row : j["residual"]) {
    if (row["channel"] == channel && row["event"] == event) return row["nrmse"].get<double>();
  }
  FAIL("no residual row for " << channel << " / " << event);
  return 0.0;
}

}  // namespace

TEST_CASE("explain cli: help says it is partial", "[cli][explain]") {
  const Run r = driveline("explain --help");
  CHECK(r.exit_code == 0);
  CHECK(r.out.find("PARTIAL") != std::string::npos);
  CHECK(r.out.find("not") != std::string::npos);
}

TEST_CASE("explain cli: the twin's own recording replays and is located, nothing beyond is claimed", "[cli][explain]") {
  const json j = explain("road_g4_73");
  CHECK(j.contains("partial"));
  CHECK_FALSE(j.contains("verdict"));
  CHECK_FALSE(j.contains("findings"));
  REQUIRE(j["located"].is_array());
  REQUIRE(j["located"].size() > 0);
  double share = 0.0;
  for (const auto& cell : j["located"]) {
    CHECK(cell.size() == 4);  // the form: channel, event, band, share
    share += cell["share"].get<double>();
  }
  CHECK(share == Approx(1.0).epsilon(1e-9));
  REQUIRE(j["rom_compare"].is_array());
  CHECK(j["rom_compare"].size() > 0);
  CHECK(j["located_detail"]["summary"].is_string());
  CHECK(j["replay"]["input"] == "torque_request");
  CHECK(j["replay"]["events"].get<int>() >= 6);
  CHECK(nrmse(j, "tis_rpm", "all") < 0.01);
  CHECK(nrmse(j, "tos_rpm", "TO") < 0.01);
  CHECK(nrmse(j, "prop_torque_nm", "all") < 0.05);
}

TEST_CASE("explain cli: a recording on a hill shows the replay's level road in its speed residual", "[cli][explain]") {
  // mixed_drive climbs a 2.5 % grade the replay does not know (the road is not measured): the
  // speeds drift off within each window while the torque, which the request drives, still fits.
  const json j = explain("mixed_drive");
  CHECK(nrmse(j, "tis_rpm", "all") > 0.05);
  CHECK(nrmse(j, "prop_torque_nm", "all") < 0.06);
}

TEST_CASE("explain cli: an unreadable log is a usage error naming it", "[cli][explain]") {
  const Run r = driveline("explain --vehicle " + source_dir + "/config/vehicle.yaml --analyzer " + source_dir +
                          "/config/analyzer.yaml --log /nonexistent/rec.log");
  CHECK(r.exit_code == 2);
  CHECK(r.err.find("/nonexistent/rec.log") != std::string::npos);
}
