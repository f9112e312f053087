// test_explain_cli.cpp — `driveline explain`: the replay's residual table, the location of the
// mismatch and the search for missing physics, run as a person runs it on the bundled recordings.
#include <catch2/catch.hpp>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "can/candump.hpp"
#include "foreign_dbc.hpp"
#include "report_page.hpp"
#include "run_tool.hpp"

namespace {

using nlohmann::json;
using run_tool::driveline;
using run_tool::read_file;
using run_tool::replace_all;
using run_tool::Run;
using run_tool::temp_path;

const std::string source_dir = DRIVELINE_SOURCE_DIR;
const std::string common_args = "explain --vehicle " + source_dir + "/config/vehicle.yaml --analyzer " + source_dir +
                                "/config/analyzer.yaml --log " + source_dir + "/data/recordings/";

json explain(const std::string& recording, const std::string& extra = "") {
  const std::string out = temp_path(recording + ".explain.json");
  const Run r = driveline(common_args + recording + ".log.xz --json " + out + extra);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("ROM comparison") != std::string::npos);
  CHECK((r.out.find("verdict: ") != std::string::npos) == extra.empty());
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

TEST_CASE("explain cli: help names the search and the verdict", "[cli][explain]") {
  const Run r = driveline("explain --help");
  CHECK(r.exit_code == 0);
  CHECK(r.out.find("verdict") != std::string::npos);
  CHECK(r.out.find("--replay-only") != std::string::npos);
  CHECK(r.out.find("PARTIAL") == std::string::npos);
}

TEST_CASE("explain cli: the twin's own recording through its own vehicle file: nothing missing", "[cli][explain]") {
  const json j = explain("road_g4_73");
  CHECK(j["verdict"] == "no_significant_mismatch");
  REQUIRE(j["findings"].is_array());
  CHECK(j["findings"].empty());
  CHECK(std::isfinite(j["final_nrmse"].get<double>()));
  CHECK(j["final_nrmse"].get<double>() == Approx(j["base_nrmse"].get<double>()));
  REQUIRE(j["rounds"].size() >= 1);
  for (const auto& c : j["rounds"][0]["candidates"]) CHECK_FALSE(c["passes"].get<bool>());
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

TEST_CASE("explain cli: without the stiffness asymmetry in the vehicle file it is found", "[cli][explain]") {
  std::string yaml = read_file(source_dir + "/config/vehicle.yaml");
  const std::string on = "  stiffness_asymmetry: true";
  REQUIRE(yaml.find(on) != std::string::npos);
  yaml.replace(yaml.find(on), on.size(), "  stiffness_asymmetry: false");
  const std::string path = temp_path("no_asymmetry.yaml");
  run_tool::write_file(path, yaml);
  const std::string out = temp_path("no_asymmetry.explain.json");
  const Run r = driveline("explain --vehicle " + path + " --analyzer " + source_dir + "/config/analyzer.yaml --log " +
                          source_dir + "/data/recordings/road_g4_73.log.xz -q --json " + out);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const json j = json::parse(read_file(out));
  // The evidence is drawn: one PNG per worst held-out event (tools/explain/plot_explain.py).
  const std::string prefix = temp_path("no_asymmetry_plot");
  const Run plot =
      run_tool::tool_at("/usr/bin/python3", source_dir + "/tools/explain/plot_explain.py " + out + " " + prefix);
  INFO(plot.err);
  CHECK(plot.exit_code == 0);
  REQUIRE(j["evidence"].size() == 3);
  for (const auto& e : j["evidence"]) {
    const std::string png = prefix + "_event" + std::to_string(e["event"].get<int>()) + ".png";
    CHECK(plot.out.find(png) != std::string::npos);
    REQUIRE(std::filesystem::exists(png));
    CHECK(std::filesystem::file_size(png) > 20000);
    CHECK(read_file(png).substr(1, 3) == "PNG");
    std::filesystem::remove(png);
    CHECK(e["score_after"].get<double>() < e["score_before"].get<double>());
  }
  std::filesystem::remove(out);
  std::filesystem::remove(path);
  CHECK(j["verdict"] == "missing_physics");
  REQUIRE(j["findings"].size() == 1);
  const json& f = j["findings"][0];
  CHECK(f["effect"] == "stiffness_asymmetry");
  CHECK(f["params"]["coast_stiffness_ratio"].get<double>() == Approx(0.63).epsilon(0.1));
  CHECK(f["explanation"].get<std::string>().find("coast") != std::string::npos);
  CHECK(f["validation_gain"].get<double>() > 0.2);
  CHECK(f["nrmse_after"].get<double>() < f["nrmse_before"].get<double>());
}

TEST_CASE("explain cli: a recording on a hill shows the replay's level road in its speed residual", "[cli][explain]") {
  // mixed_drive climbs a 2.5 % grade the replay does not know (the road is not measured): the
  // speeds drift off within each window while the torque, which the request drives, still fits.
  const json j = explain("mixed_drive", " --replay-only");
  CHECK(nrmse(j, "tis_rpm", "all") > 0.05);
  CHECK(nrmse(j, "prop_torque_nm", "all") < 0.06);
}

// Isolability before any data: every candidate the file leaves out, each seen by the mapped
// channels; dropping the seat accelerometer (and the DAQ's diff, wheel and prop channels) must
// blind the body mode far more than the driveline effects.
TEST_CASE("explain cli: --isolability rates the candidates by the channels the analyzer maps", "[cli][explain]") {
  std::string vehicle = read_file(source_dir + "/config/vehicle.yaml");
  for (const char* e : {"stiffness_asymmetry", "lash", "torque_delay", "body_coupling"})
    vehicle = replace_all(vehicle, std::string("  ") + e + ": true", std::string("  ") + e + ": false");
  const std::string vpath = temp_path("iso_vehicle.yaml");
  run_tool::write_file(vpath, vehicle);
  std::string analyzer = replace_all(read_file(source_dir + "/config/analyzer.yaml"), "../dbc/", source_dir + "/dbc/");
  const std::string full_path = temp_path("iso_full.yaml");
  run_tool::write_file(full_path, analyzer);
  std::string lean;
  std::istringstream lines(analyzer);
  for (std::string line; std::getline(lines, line);) {
    if (line.find("seat_accel_x_g:") == std::string::npos && line.find("diff_speed_rpm:") == std::string::npos &&
        line.find("wheel_r") == std::string::npos && line.find("prop_torque_nm:") == std::string::npos)
      lean += line + "\n";
  }
  const std::string lean_path = temp_path("iso_lean.yaml");
  run_tool::write_file(lean_path, lean);
  const auto rate = [&](const std::string& analyzer_path) {
    const std::string out = temp_path("iso.json");
    const Run r =
        driveline("explain --isolability -q --vehicle " + vpath + " --analyzer " + analyzer_path + " --json " + out);
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    const json j = json::parse(read_file(out))["isolability"];
    std::filesystem::remove(out);
    std::map<std::string, double> v;
    for (const auto& e : j["effects"]) {
      v[e["effect"]] = e["visibility"].get<double>();
      CHECK(e["cosine"][e["effect"].get<std::string>()].get<double>() == Approx(1.0));
    }
    return std::make_pair(v, j["channels"].size());
  };
  const auto [full, full_channels] = rate(full_path);
  const auto [few, few_channels] = rate(lean_path);
  CHECK(full_channels == 7);
  CHECK(few_channels == 3);
  for (const char* e : {"stiffness_asymmetry", "lash", "torque_delay", "body_coupling", "road_grade", "payload_mass"}) {
    INFO(e);
    REQUIRE(full.count(e) == 1);
    CHECK(full.at(e) > 25.0);
  }
  CHECK(full.count("tire_slip") == 0);  // on in the file: not a candidate
  CHECK(full.at("body_coupling") / few.at("body_coupling") > 10.0);
  CHECK(full.at("body_coupling") / few.at("body_coupling") > 3.0 * full.at("lash") / few.at("lash"));
  for (const auto& p : {vpath, full_path, lean_path}) std::filesystem::remove(p);
}

TEST_CASE("explain cli: an unreadable log is a usage error naming it", "[cli][explain]") {
  const Run r = driveline("explain --vehicle " + source_dir + "/config/vehicle.yaml --analyzer " + source_dir +
                          "/config/analyzer.yaml --log /nonexistent/rec.log");
  CHECK(r.exit_code == 2);
  CHECK(r.err.find("/nonexistent/rec.log") != std::string::npos);
}

// The explain report's data blob (the page's own drawing is explain_browser_test.mjs): the
// --json document whole, the recording's channels before and after, the events. --replay-only
// keeps it short (no search: the replay is both "before" and "after", no event held out).
TEST_CASE("explain cli: --report writes one page carrying the --json document and the whole recording",
          "[cli][explain]") {
  const std::string out = temp_path("report.explain.json");
  const std::string html = temp_path("report.explain.html");
  const Run r = driveline(common_args + "road_g4_73.log.xz --replay-only -q --json " + out + " --report " + html);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const json blob = report_page::data<json>(read_file(html));
  const json doc = json::parse(read_file(out));
  CHECK(blob["format"] == "driveline-explain-report");
  CHECK(blob["explain"] == doc);
  CHECK(blob["source"]["log"].get<std::string>().find("road_g4_73.log.xz") != std::string::npos);
  CHECK(blob["source"]["dbc"].get<std::string>().find("vehicle.dbc") != std::string::npos);
  REQUIRE(blob["events"].size() == doc["replay"]["events"].get<std::size_t>());
  for (const auto& e : blob["events"]) CHECK_FALSE(e["heldout"].get<bool>());
  // Every channel the analyzer maps, recorded and both residuals; replay-only: before = after.
  const json& ov = blob["overview"];
  REQUIRE(ov["names"].size() == 21);
  CHECK(ov["names"][0] == "tis_rpm/recorded");
  const std::size_t buckets = ov["min"][0].size();
  CHECK(buckets > 1000);  // 40 s at 500 Hz: 20000 rows into at most 4096 buckets
  CHECK(ov["width_s"].get<double>() * static_cast<double>(buckets) == Approx(40.0).epsilon(0.02));
  CHECK(ov["min"][1] == ov["min"][2]);
  // The TIS residual is small against the TIS signal (the twin replaying its own recording).
  double res = 0.0, sig = 0.0;
  for (std::size_t k = 0; k < buckets; ++k) {
    if (ov["max"][1][k].is_null()) continue;
    res = std::max(res, std::fabs(ov["max"][1][k].get<double>()));
    sig = std::max(sig, ov["max"][0][k].get<double>());
  }
  CHECK(res > 0.0);
  CHECK(res < 0.01 * sig);
  std::filesystem::remove(out);
  std::filesystem::remove(html);
}

TEST_CASE("explain cli: a report path that cannot be written is an error naming it", "[cli][explain]") {
  const Run r = driveline(common_args + "road_g4_73.log.xz --replay-only -q --report /nonexistent/dir/x.html");
  CHECK(r.exit_code == 2);
  CHECK(r.err.find("/nonexistent/dir/x.html") != std::string::npos);
}

// A recording in a DBC that is not the twin's, read with its own analyzer file: the bundled
// road_g4_73 re-encoded into foreign_logger.dbc (other ids, names, byte orders, units). The
// simulation is written in the twin's own DBC (--twin-dbc) and the search must come to the same
// finding as through the twin's DBC (the case above).
TEST_CASE("explain cli: a recording in another DBC: the missing asymmetry found as through the twin's",
          "[cli][explain]") {
  const dl::can::Database twin_db = foreign::parse(source_dir + "/dbc/vehicle.dbc");
  std::vector<dl::can::CanFrame> frames;
  dl::can::CandumpReader reader(source_dir + "/data/recordings/road_g4_73.log.xz");
  for (dl::can::CanFrame f; reader.next(f);) frames.push_back(f);
  const std::vector<dl::can::CanFrame> other = foreign::reencode(frames, twin_db);
  REQUIRE(other.size() > 40000);  // the eight routed messages of 66840 frames
  const std::string log = temp_path("foreign_road_g4_73.log");
  {
    dl::can::CandumpWriter w(log);
    for (const auto& f : other) w.write(f, "can0");
    w.close();
  }
  std::string yaml = read_file(source_dir + "/config/vehicle.yaml");
  yaml = replace_all(yaml, "  stiffness_asymmetry: true", "  stiffness_asymmetry: false");
  const std::string vpath = temp_path("foreign_no_asymmetry.yaml");
  run_tool::write_file(vpath, yaml);
  const std::string out = temp_path("foreign.explain.json");
  const Run r = driveline("explain --vehicle " + vpath + " --analyzer " + foreign::analyzer_path() + " --log " + log +
                          " --twin-dbc " + source_dir + "/dbc/vehicle.dbc -q --json " + out);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const json j = json::parse(read_file(out));
  CHECK(j["replay"]["simulation_dbc"].get<std::string>().find("vehicle.dbc") != std::string::npos);
  CHECK(j["replay"]["recording_dbc"].get<std::string>().find("foreign_logger.dbc") != std::string::npos);
  CHECK(j["verdict"] == "missing_physics");
  REQUIRE(j["findings"].size() == 1);
  CHECK(j["findings"][0]["effect"] == "stiffness_asymmetry");
  CHECK(j["findings"][0]["params"]["coast_stiffness_ratio"].get<double>() == Approx(0.63).epsilon(0.1));
  CHECK(j["findings"][0]["validation_gain"].get<double>() > 0.2);
  // Without a twin DBC to write in (none given, none found would be the same): refused, saying why.
  const Run bad = driveline("explain --vehicle " + vpath + " --analyzer " + foreign::analyzer_path() + " --log " + log +
                            " --twin-dbc " + foreign::dbc_path() + " -q --replay-only");
  CHECK(bad.exit_code != 0);
  CHECK(bad.err.find("not the twin's DBC") != std::string::npos);
  for (const auto& p : {log, vpath, out}) std::filesystem::remove(p);
}
