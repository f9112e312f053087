// test_daemon_e2e.cpp — what a controller receives: every bundled twin recording (the road set,
// the rough-sensor set, the mixed drive) replayed through drivelined with --output-log, the
// published frames decoded by `driveline rom decode` as a controller would, and held against
// the recording's truth with the analyzer's accuracy targets (shuffle frequency 2 %, damping
// 25 %, lash 10 %). Also: what the analyzer calls publishable (converged, >= min_events) is
// published, within the gate's step of the analyzer's final value, and nothing else is; every CRC
// and counter checks; one drivability frame per event. Needs drivelined and driveline_cli.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "run_tool.hpp"

namespace {

using json = nlohmann::json;
using run_tool::read_file;
using run_tool::temp_path;

const std::string source_dir = DRIVELINE_SOURCE_DIR;

struct Published {
  json decoded;   // driveline rom decode --json
  json analysis;  // drivelined --json (the analyzer's view at exit)
  json truth;
  std::string log;
};

Published replay(const std::string& name) {
  const std::string base = source_dir + "/data/recordings/" + name;
  Published p;
  p.log = temp_path(name + ".rom.log");
  const std::string analysis = temp_path(name + ".daemon.json");
  const std::string decoded = temp_path(name + ".decoded.json");
  const run_tool::Run d =
      run_tool::drivelined("--config " + source_dir + "/config/drivelined.yaml --no-state --replay " + base +
                           ".log.xz --rate max --output-log " + p.log + " --json " + analysis);
  INFO(d.err.substr(0, 2000));
  REQUIRE(d.exit_code == 0);
  const run_tool::Run r = run_tool::driveline("rom decode --dbc " + source_dir + "/dbc/drivelined_rom.dbc --log " +
                                              p.log + " --json " + decoded);
  INFO(r.out << r.err);
  REQUIRE(r.exit_code == 0);  // exit 1 on any CRC error
  p.decoded = json::parse(read_file(decoded));
  p.analysis = json::parse(read_file(analysis));
  p.truth = json::parse(read_file(base + ".truth.json"));
  std::filesystem::remove(analysis);
  std::filesystem::remove(decoded);
  return p;
}

bool publishable(const json& side) {
  return side["status"] == "ok" && side["n"].get<int>() >= 3 && side["freq_hz"].is_number();
}

// One recording: returns how many items were published (and checks each).
int check_recording(const std::string& name) {
  const Published p = replay(name);
  int published = 0;
  for (const auto& [m, counts] : p.decoded["messages"].items()) {
    INFO(name << " " << m);
    CHECK(counts["crc_errors"] == 0);
    CHECK(counts["sequence_errors"] == 0);
  }
  CHECK(p.decoded["events_received"].get<std::size_t>() == p.analysis["events"].size());
  for (const auto& [gear, t] : p.truth["gears"].items()) {
    const json& rom = p.analysis["rom"].contains(gear) ? p.analysis["rom"][gear] : json::object();
    const json& got = p.decoded["gears"][gear];
    for (const std::string side : {"ti", "to"}) {
      INFO(name << " gear " << gear << " " << side);
      const json& g = got[side];
      const bool analyzer_says = rom.contains(side) && publishable(rom[side]);
      const bool sent = g["received"].get<bool>() && g["freq_hz"].is_number();
      // The gate's other limits (std, interval) may still withhold: publishing implies plausible,
      // and the analyzer's publishable figure is published unless its interval is too wide.
      if (sent) {
        ++published;
        const double truth_hz = t[side + "_freq_hz"].get<double>();
        const double f = g["freq_hz"].get<double>();
        INFO("published " << f << " Hz, truth " << truth_hz);
        CHECK(std::abs(f - truth_hz) <= 0.02 * truth_hz);
        CHECK(std::abs(g["zeta"].get<double>() - t[side + "_zeta"].get<double>()) <=
              0.25 * t[side + "_zeta"].get<double>());
        REQUIRE(analyzer_says);
        // The gate resends a figure that moved by more than step_rel (1 %) or each refresh_s of
        // data time; the fits are applied on their own thread's schedule, so the last figure sent
        // is the final one to within that step (and the 0.001 Hz resolution), not always exactly.
        CHECK(std::abs(f - rom[side]["freq_hz"].get<double>()) <= 0.01 * f + 0.0005);
      } else if (analyzer_says) {
        const auto& ci = rom[side]["freq_ci95_hz"];
        const double rel = (ci[1].get<double>() - ci[0].get<double>()) / 2.0 / rom[side]["freq_hz"].get<double>();
        INFO("not published though the analyzer has " << rom[side]["freq_hz"] << " n " << rom[side]["n"]);
        CHECK(rel > 0.1);  // only the gate's interval limit may hold it back
      }
    }
    INFO(name << " gear " << gear << " lash");
    const json& lash = got["lash"];
    if (lash["received"].get<bool>() && lash["lash_deg"].is_number()) {
      ++published;
      const double truth_deg = t["lash_deg"].get<double>();
      INFO("published " << lash["lash_deg"] << " deg, truth " << truth_deg);
      CHECK(std::abs(lash["lash_deg"].get<double>() - truth_deg) <= 0.10 * truth_deg);
      REQUIRE(rom.contains("lash_deg"));
      CHECK(std::abs(lash["lash_deg"].get<double>() - rom["lash_deg"].get<double>()) <=
            0.01 * rom["lash_deg"].get<double>() + 0.005);
    }
  }
  std::filesystem::remove(p.log);
  return published;
}

}  // namespace

TEST_CASE("drivelined end to end on the road set: what is published is within the accuracy targets") {
  int published = 0;
  for (const std::string name : {"road_g3_56", "road_g4_73", "road_g5_73", "road_g6_88"})
    published += check_recording(name);
  // Three events a gear and kind: only what reached three accepted events with a tight interval.
  CHECK(published >= 4);
}

TEST_CASE("drivelined end to end on the rough-sensor set: what is published is within the accuracy targets") {
  int published = 0;
  for (const std::string name : {"rough_g3_56", "rough_g4_73", "rough_g5_73", "rough_g6_88"})
    published += check_recording(name);
  CHECK(published >= 2);
}

TEST_CASE(
    "drivelined end to end on the mixed drive: one event a gear and kind publishes no ROM, every event a "
    "drivability frame") {
  CHECK(check_recording("mixed_drive") == 0);
}
