// One owner per physical switch (issue 10 step 0): the vehicle file owns the vehicle; a scenario
// changes it only through `overrides`, `payload:` / `drive:` being shorthands that act only when
// written. Checked on what the twin then does (a loaded vehicle accelerates less at equal torque)
// and on what the truth file states.
#include <catch2/catch.hpp>

#include <string>

#include "can/dbc.hpp"
#include "config/param_table.hpp"
#include "twin/modal.hpp"
#include "twin/recorder.hpp"
#include "twin/scenario.hpp"
#include "twin/simulator.hpp"
#include "twin_helpers.hpp"

using namespace dl::twin;

namespace {

const std::string profile_text =
    "name: owner\nduration_s: 3\ngear: 4\nstart_speed_kph: 60\nseed: 3\n"
    "profile: {type: torque, t_s: [0, 0.5, 0.51, 3], value: [20, 20, 250, 250]}\n";

VehicleParams loaded_vehicle() {
  VehicleParams p = twin_test::vehicle();
  p.effects.payload_mass = true;
  return p;
}

// Speed gained in 2 s at a 250 Nm torque demand: the test of what mass the twin actually drives.
double speed_gain_mps(const ScenarioRun& run) {
  Simulator sim(run.params, run.scenario.gear, run.scenario.calibration);
  sim.initialise(run.scenario.start_speed_mps(), 20.0);
  const double v0 = sim.observe().vehicle_speed_mps;
  sim.set_torque_demand(250.0);
  sim.advance(2.0);
  return sim.observe().vehicle_speed_mps - v0;
}

const dl::can::Database& dbc() {
  static const dl::can::Database db = [] {
    auto parsed = dl::can::parse_dbc_file(std::string(DRIVELINE_SOURCE_DIR) + "/dbc/vehicle.dbc");
    REQUIRE(parsed.ok());
    return std::move(*parsed.database);
  }();
  return db;
}

nlohmann::ordered_json truth_of(const ScenarioRun& run) {
  Recorder rec(run, dbc());
  (void)rec.run([](const dl::can::CanFrame&) {});
  return rec.truth();
}

std::string load_error(const std::string& text, const VehicleParams& vehicle) {
  try {
    (void)load_scenario_text(text, "sc.yaml", vehicle);
  } catch (const dl::config::ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("scenario: payload on in the vehicle file and no payload: key runs loaded", "[twin][scenario]") {
  const ScenarioRun loaded = load_scenario_text(profile_text, "sc.yaml", loaded_vehicle());
  const ScenarioRun unloaded = load_scenario_text(profile_text + "payload: false\n", "sc.yaml", loaded_vehicle());
  CHECK(loaded.params.effects.payload_mass);
  CHECK(loaded.overrides.empty());
  CHECK_FALSE(unloaded.params.effects.payload_mass);
  CHECK(unloaded.overrides == nlohmann::ordered_json{{"effects.payload_mass", false}});

  // The physics follows: 225 kg more in the bed takes measurably more speed off a 2 s pull.
  const double gain_loaded = speed_gain_mps(loaded);
  const double gain_unloaded = speed_gain_mps(unloaded);
  const VehicleParams& v = twin_test::vehicle();
  const double mass_ratio = (v.vehicle.mass_kg + v.payload.mass_kg) / v.vehicle.mass_kg;
  INFO("speed gain loaded " << gain_loaded << " m/s, unloaded " << gain_unloaded << " m/s");
  CHECK(gain_unloaded / gain_loaded > 1.0 + 0.5 * (mass_ratio - 1.0));

  // The truth states the effective vehicle: the effect as run, and what the scenario set.
  const auto t_loaded = truth_of(loaded);
  const auto t_unloaded = truth_of(unloaded);
  CHECK(t_loaded["effects"]["payload_mass"] == true);
  CHECK(t_loaded["overrides"].empty());
  CHECK(t_unloaded["effects"]["payload_mass"] == false);
  CHECK(t_unloaded["overrides"]["effects.payload_mass"] == false);
}

TEST_CASE("scenario: drive: and payload: write their effect only when present", "[twin][scenario]") {
  const VehicleParams plain = twin_test::vehicle();
  REQUIRE_FALSE(plain.effects.awd_split);
  CHECK_FALSE(load_scenario_text(profile_text, "sc.yaml", plain).params.effects.awd_split);
  const ScenarioRun awd = load_scenario_text(profile_text + "drive: 4wd\npayload: true\n", "sc.yaml", plain);
  CHECK(awd.params.effects.awd_split);
  CHECK(awd.params.effects.payload_mass);
  CHECK(awd.overrides["effects.awd_split"] == true);
  VehicleParams four = plain;
  four.effects.awd_split = true;
  CHECK(load_scenario_text(profile_text, "sc.yaml", four).params.effects.awd_split);
  CHECK_FALSE(load_scenario_text(profile_text + "drive: 2wd\n", "sc.yaml", four).params.effects.awd_split);
}

TEST_CASE("scenario: a shorthand beside its override is an error naming both", "[twin][scenario]") {
  const std::string both = profile_text + "payload: true\noverrides: {effects: {payload_mass: false}}\n";
  const std::string e = load_error(both, twin_test::vehicle());
  CHECK(e.find("sc.yaml:") != std::string::npos);
  CHECK(e.find("payload: also set by overrides.effects.payload_mass") != std::string::npos);
  const std::string drive =
      load_error(profile_text + "drive: 4wd\noverrides: {effects: {awd_split: true}}\n", twin_test::vehicle());
  CHECK(drive.find("drive: also set by overrides.effects.awd_split") != std::string::npos);
}

TEST_CASE("scenario: overrides are listed with their keys and values for the truth", "[twin][scenario]") {
  const ScenarioRun run =
      load_scenario_text(profile_text +
                             "overrides:\n  effects: {tc_slip: false}\n  engine: {torque_delay_s: 0.05}\n"
                             "  transmission: {lash_deg: [7, 4.6, 3.3, 2.7, 2.3, 1.95, 1.5, 1.3, 1.05, 0.9]}\n",
                         "sc.yaml", twin_test::vehicle());
  CHECK_FALSE(run.params.effects.tc_slip);
  CHECK(run.params.engine.torque_delay_s == 0.05);
  CHECK(run.overrides["effects.tc_slip"] == false);
  CHECK(run.overrides["engine.torque_delay_s"] == 0.05);
  REQUIRE(run.overrides["transmission.lash_deg"].size() == 10);
  CHECK(run.overrides["transmission.lash_deg"][9] == 0.9);
  CHECK(run.overrides.size() == 3);
}
