// `driveline analyze --frf`: the per-gear H1 FRF (seat acceleration / prop-shaft torque) over the
// TI windows of a bundled twin recording, checked against the twin's physics: a rigid-vehicle
// mass line at low frequency, the |H1| peak at the body-on-frame mode, and no peak in the shuffle
// band (the shuffle poles are common to torque and acceleration, so they cancel in the ratio).
// Needs the driveline binary (target driveline_cli).
#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "run_tool.hpp"

namespace {

using run_tool::driveline;
using run_tool::Run;
using run_tool::temp_path;

const std::string source_dir = DRIVELINE_SOURCE_DIR;

struct Row {
  int gear;
  double f_hz, mag, phase_deg, coherence;
  std::uint64_t windows, segments;
};

struct FrfRun {
  std::string header;
  std::map<int, std::vector<Row>> gears;
  nlohmann::json events;
};

FrfRun analyse(const std::string& recording) {
  const std::string csv = temp_path(recording + ".frf.csv"), json = temp_path(recording + ".json");
  const Run r =
      driveline("analyze --config " + source_dir + "/config/analyzer.yaml --log - -q --json " + json + " --frf " + csv,
                "xz -dc " + source_dir + "/data/recordings/" + recording + ".log.xz");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  FrfRun out;
  std::ifstream in(csv);
  std::getline(in, out.header);
  std::string line;
  while (std::getline(in, line)) {
    Row row{};
    std::stringstream s(line);
    char comma = 0;
    s >> row.gear >> comma >> row.f_hz >> comma >> row.mag >> comma >> row.phase_deg >> comma >> row.coherence >>
        comma >> row.windows >> comma >> row.segments;
    INFO(line);
    REQUIRE(!s.fail());
    out.gears[row.gear].push_back(row);
  }
  out.events = nlohmann::json::parse(run_tool::read_file(json))["events"];
  std::filesystem::remove(csv);
  std::filesystem::remove(json);
  return out;
}

// The twin's body-on-frame mode per gear, from its modal analysis of the recordings' vehicle.
std::map<int, double> body_modes_hz() {
  const Run r = driveline("modes --config " + source_dir + "/config/vehicle.yaml --json");
  REQUIRE(r.exit_code == 0);
  const nlohmann::json modes = nlohmann::json::parse(r.out);  // named: a temporary would die before the loop (C++20)
  std::map<int, double> m;
  for (const auto& [gear, g] : modes["gears"].items()) m[std::stoi(gear)] = g["body_hz"].get<double>();
  return m;
}

}  // namespace

TEST_CASE("analyze --frf: per-gear H1 over the TI windows, with the twin's body mode and mass line",
          "[analyze][cli][frf]") {
  const YAML::Node v = YAML::LoadFile(source_dir + "/config/vehicle.yaml");
  // Rigid vehicle: a = T_prop i_fd / (r m); in g per Nm. Wheel inertia adds 4 J / r^2 to m.
  const double r_m = v["tire"]["rolling_radius_m"].as<double>();
  const double mass_kg =
      v["vehicle"]["mass_kg"].as<double>() + 4.0 * v["wheel"]["inertia_kgm2"].as<double>() / (r_m * r_m);
  const double mass_line = v["differential"]["ratio"].as<double>() / (r_m * mass_kg * 9.80665);
  const std::map<int, double> body_hz = body_modes_hz();

  for (const std::string recording : {"road_g3_56", "road_g6_88"}) {
    const FrfRun run = analyse(recording);
    CHECK(run.header == "gear,f_hz,h1_mag_g_per_nm,h1_phase_deg,coherence,windows,segments");
    REQUIRE(!run.gears.empty());
    for (const auto& [gear, rows] : run.gears) {
      INFO(recording << " gear " << gear);
      std::uint64_t ti = 0;
      for (const auto& e : run.events) {
        if (e["type"] == "TI" && e["gear"] == gear) ++ti;
      }
      REQUIRE(rows.size() == 1024 / 2 + 1);  // the default segment, one row per bin
      CHECK(rows.front().f_hz == 0.0);
      CHECK(rows.back().f_hz == Approx(250.0));
      CHECK(rows.front().windows == ti);  // every TI window of these recordings is clean
      CHECK(rows.front().segments >= ti);
      std::size_t peak = 1;
      double band_max = 0.0;
      for (std::size_t k = 0; k < rows.size(); ++k) {
        const Row& row = rows[k];
        CHECK(row.gear == gear);
        CHECK(row.f_hz == Approx(static_cast<double>(k) * 500.0 / 1024.0));
        CHECK((row.coherence >= 0.0 && row.coherence <= 1.0));
        CHECK((std::isfinite(row.mag) && std::abs(row.phase_deg) <= 180.0));
        if (row.f_hz > 0.3 && row.f_hz <= 10.0 && row.mag > rows[peak].mag) peak = k;
        if (row.f_hz >= 2.0 && row.f_hz <= 10.0) band_max = std::max(band_max, row.mag);
      }
      // Below the body mode the seat moves with the vehicle: forward torque, forward acceleration
      // (phase 0) at the mass line, raised by the body mode's amplification 1 / (1 - (f / fb)^2)
      // over the DC bin's Hann width (1.25 at 0.49 Hz).
      INFO("DC |H1| " << rows[0].mag << " g/Nm, mass line " << mass_line << "; peak " << rows[peak].mag << " at "
                      << rows[peak].f_hz << " Hz, body mode " << body_hz.at(gear) << " Hz; 2-10 Hz max " << band_max);
      CHECK(rows[0].phase_deg == 0.0);
      CHECK(rows[0].mag / mass_line >= 0.9);
      CHECK(rows[0].mag / mass_line <= 1.5);
      // The peak sits at the body-on-frame mode (within one bin), not at the shuffle frequency:
      // torque and seat acceleration share the shuffle poles, which cancel in H1.
      CHECK(std::abs(rows[peak].f_hz - body_hz.at(gear)) <= 500.0 / 1024.0);
      CHECK(band_max < 0.5 * rows[peak].mag);
      CHECK(rows[peak].coherence > 0.9);
    }
  }
}

TEST_CASE("analyze --frf: a bad segment length or an unwritable file is an error, exit 2", "[analyze][cli][frf]") {
  const std::string log = source_dir + "/data/recordings/road_g3_56.log.xz";
  const Run bad = driveline("analyze --config " + source_dir + "/config/analyzer.yaml --log /dev/null -q --frf " +
                            temp_path("x.csv") + " --frf-segment 4");
  CHECK(bad.exit_code == 2);
  CHECK(bad.err.find("--frf-segment 4: frf: segment length must be at least 8 samples") != std::string::npos);
  const Run unwritable =
      driveline("analyze --config " + source_dir + "/config/analyzer.yaml --log - -q --frf /nonexistent/frf.csv",
                "xz -dc " + log + " | head -2000");
  CHECK(unwritable.exit_code == 2);
  CHECK(unwritable.err.find("/nonexistent/frf.csv: cannot write") != std::string::npos);
  std::filesystem::remove(temp_path("x.csv"));
}
