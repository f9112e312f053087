// test_sweep.cpp — `driveline sweep` run as a person runs it: the table and JSON, a scenario
// maneuver, the trace CSV, and errors naming the key or the argument. Needs the driveline binary
// (target driveline_cli).
#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "run_tool.hpp"

namespace {

using run_tool::driveline;
using run_tool::Run;
using run_tool::temp_path;

const std::string source_dir = DRIVELINE_SOURCE_DIR;
const std::string vehicle = source_dir + "/config/vehicle.yaml";
const std::string damper_k = "torque_converter.damper.stage1_stiffness_nm_per_deg";

}  // namespace

TEST_CASE("driveline sweep: table and JSON of a damper stiffness sweep", "[cli][sweep]") {
  const std::string json_path = temp_path("sweep.json");
  const Run r =
      driveline("sweep --config " + vehicle + " --gear 3 --param " + damper_k + ":-10%,+10% --json " + json_path);
  INFO(r.out << r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("parameter") != std::string::npos);
  CHECK(r.out.find("dTWVDV%") != std::string::npos);
  CHECK(r.out.find(damper_k + " ") != std::string::npos);
  const auto j = nlohmann::json::parse(run_tool::read_file(json_path));
  std::filesystem::remove(json_path);
  CHECK(j["baseline"]["to_events"] == 1);
  CHECK(j["baseline"]["twvdv"].get<double>() > 0.0);
  REQUIRE(j["rows"].size() == 2);
  CHECK(j["rows"][0]["changes"][0]["key"] == damper_k);
  CHECK(j["rows"][0]["changes"][0]["change_pct"].get<double>() == Approx(-10.0));
  CHECK(j["rows"][1]["changes"][0]["change_pct"].get<double>() == Approx(10.0));
  // A softer damper lowers the TO shuffle frequency, a stiffer one raises it.
  CHECK(j["rows"][0]["d_modal_to_hz_pct"].get<double>() < 0.0);
  CHECK(j["rows"][1]["d_modal_to_hz_pct"].get<double>() > 0.0);
  // The table prints what the JSON holds.
  const double d = j["rows"][1]["d_twvdv_pct"].get<double>();
  char text[32];
  std::snprintf(text, sizeof text, "%+9.2f", d);
  CHECK(r.out.find(text) != std::string::npos);
}

TEST_CASE("driveline sweep: a scenario maneuver averages its tip-outs", "[cli][sweep]") {
  const std::string scen = temp_path("two_tips.yaml");
  std::ofstream(scen) << "name: two_tips\nduration_s: 12\ngear: 4\nstart_speed_kph: 55\n"
                         "profile: {type: pedal, t_s: [0, 1, 4, 6, 9, 12], value: [0, 0.3, 0.3, 0, 0.3, 0]}\n";
  const std::string json_path = temp_path("scen.json");
  const Run r = driveline("sweep --config " + vehicle + " --scenario " + scen + " --combo " + damper_k +
                          "=-10%,transmission.stiffness_nm_per_deg[4]=+10% --json " + json_path);
  INFO(r.out << r.err);
  std::filesystem::remove(scen);
  REQUIRE(r.exit_code == 0);
  const auto j = nlohmann::json::parse(run_tool::read_file(json_path));
  std::filesystem::remove(json_path);
  CHECK(j["baseline"]["to_events"] == 2);
  REQUIRE(j["rows"].size() == 1);
  CHECK(j["rows"][0]["changes"].size() == 2);
}

TEST_CASE("driveline sweep: errors name the key or the argument", "[cli][sweep]") {
  const Run unknown = driveline("sweep --config " + vehicle + " --param transmission.stifness_nm_per_deg[3]");
  CHECK(unknown.exit_code == 2);
  CHECK(unknown.err.find("transmission.stifness_nm_per_deg[3]") != std::string::npos);
  const Run pct = driveline("sweep --config " + vehicle + " --param " + damper_k + ":-10%,tenpercent");
  CHECK(pct.exit_code == 2);
  CHECK(pct.err.find(damper_k + ":-10%,tenpercent") != std::string::npos);
  CHECK(pct.err.find("tenpercent") != std::string::npos);
  const Run none = driveline("sweep --config " + vehicle);
  CHECK(none.exit_code == 2);
  CHECK(none.err.find("--param") != std::string::npos);
}

TEST_CASE("driveline sweep --trace: a 1 ms CSV of the baseline TITO run", "[cli][sweep]") {
  const std::string csv = temp_path("trace.csv");
  const Run r = driveline("sweep --config " + vehicle + " --gear 3 --trace " + csv);
  INFO(r.out << r.err);
  REQUIRE(r.exit_code == 0);
  std::ifstream in(csv);
  std::string header;
  std::getline(in, header);
  CHECK(header.rfind("t_s,gear,pedal,engine_rpm,tis_rpm", 0) == 0);
  CHECK(header.find("lash_transmission_contact") != std::string::npos);
  CHECK(header.find("lash_differential_contact") != std::string::npos);
  std::size_t rows = 0;
  for (std::string line; std::getline(in, line);) ++rows;
  std::filesystem::remove(csv);
  CHECK(rows == 8001);  // 0 .. 8 s at 1 ms
}
