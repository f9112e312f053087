// A repeated key in the vehicle file or a scenario is an error naming both lines and the key
// path, at any depth (sections, curves, flow mappings, sequence items, scenario overrides); every
// repeat is reported, nothing is read from a document that has one, and aliases are walked once.
#include <catch2/catch.hpp>

#include <string>
#include <vector>

#include "twin/scenario.hpp"
#include "twin_helpers.hpp"

using dl::config::ConfigError;
using namespace dl::twin;

namespace {

std::vector<std::string> vehicle_problems(const std::string& text) {
  try {
    (void)load_vehicle_yaml_text(text, "vehicle.yaml");
  } catch (const ConfigError& e) {
    return e.problems();
  }
  return {};
}

std::vector<std::string> scenario_problems(const std::string& text) {
  try {
    (void)load_scenario_text(text, "sc.yaml", twin_test::vehicle());
  } catch (const ConfigError& e) {
    return e.problems();
  }
  return {};
}

const std::string procedure = "procedure: {centre_speed_kph: 56}\n";

}  // namespace

TEST_CASE("vehicle file: a top-level duplicate section names both lines", "[twin][params]") {
  const auto p =
      vehicle_problems("engine:\n  inertia_kgm2: 0.3\nbody:\n  mass_kg: 800\nengine:\n  inertia_kgm2: 0.4\n");
  REQUIRE(p.size() == 1);
  CHECK(p[0] == "vehicle.yaml:5: duplicate key 'engine' (first at line 1)");
}

TEST_CASE("vehicle file: nested duplicates are each reported with their key path", "[twin][params]") {
  const auto p = vehicle_problems(
      "engine:\n"
      "  inertia_kgm2: 0.3\n"
      "  max_torque: {rpm: [1000, 2000], nm: [300, 400], rpm: [1000, 3000]}\n"
      "  inertia_kgm2: 0.4\n"
      "  inertia_kgm2: 0.5\n");
  REQUIRE(p.size() == 3);
  CHECK(p[0] == "vehicle.yaml:3: duplicate key 'engine.max_torque.rpm' (first at line 3)");
  CHECK(p[1] == "vehicle.yaml:4: duplicate key 'engine.inertia_kgm2' (first at line 2)");
  CHECK(p[2] == "vehicle.yaml:5: duplicate key 'engine.inertia_kgm2' (first at line 2)");
}

TEST_CASE("vehicle file: aliases are walked once, cycles end", "[twin][params]") {
  // The anchored mapping is reached twice; its repeat is one problem, not two.
  const auto p = vehicle_problems("engine: &e {inertia_kgm2: 0.3, inertia_kgm2: 0.4}\nbody: *e\n");
  REQUIRE(p.size() == 1);
  CHECK(p[0] == "vehicle.yaml:1: duplicate key 'engine.inertia_kgm2' (first at line 1)");
  // A mapping that contains itself has no duplicate; the loader then names the unknown key.
  const auto q = vehicle_problems("engine: &e {inertia_kgm2: 0.3, self: *e}\n");
  REQUIRE(q.size() == 1);
  CHECK(q[0] == "vehicle.yaml:1: engine.self: unknown key");
}

TEST_CASE("vehicle file: the same key in different sections is no duplicate and loads", "[twin][params]") {
  // mass_kg in vehicle and body, rpm in two curves.
  const VehicleParams v = load_vehicle_yaml_text(
      "vehicle:\n  mass_kg: 2500\nbody:\n  mass_kg: 800\n"
      "engine:\n  max_torque: {rpm: [1000, 2000], nm: [300, 400]}\n  drag_torque: {rpm: [1000, 2000], nm: [-20, "
      "-30]}\n",
      "vehicle.yaml");
  CHECK(v.vehicle.mass_kg == 2500.0);
  CHECK(v.body.mass_kg == 800.0);
  CHECK(v.engine.max_torque.n == 2);
  CHECK_NOTHROW(load_vehicle_yaml(std::string(DRIVELINE_SOURCE_DIR) + "/config/vehicle.yaml"));
}

TEST_CASE("scenario: a top-level duplicate key names both lines", "[twin][scenario]") {
  const auto p = scenario_problems("gear: 3\n" + procedure + "gear: 4\n");
  REQUIRE(p.size() == 1);
  CHECK(p[0] == "sc.yaml:3: duplicate key 'gear' (first at line 1)");
}

TEST_CASE("scenario: duplicates in a list item, a flow mapping and the overrides", "[twin][scenario]") {
  const auto p = scenario_problems("gear: 3\n" + procedure +
                                   "gear_schedule:\n"
                                   "  - {t_s: 10, gear: 4}\n"
                                   "  - {t_s: 20, gear: 5, gear: 6}\n"
                                   "overrides:\n"
                                   "  engine:\n"
                                   "    inertia_kgm2: 0.3\n"
                                   "    inertia_kgm2: 0.4\n");
  REQUIRE(p.size() == 2);
  CHECK(p[0] == "sc.yaml:5: duplicate key 'gear_schedule[1].gear' (first at line 5)");
  CHECK(p[1] == "sc.yaml:9: duplicate key 'overrides.engine.inertia_kgm2' (first at line 8)");
}

TEST_CASE("scenario: the same key at different levels is no duplicate and loads", "[twin][scenario]") {
  // gear at the top and in every schedule item; t_s in the schedule and the profile.
  const ScenarioRun r = load_scenario_text(
      "gear: 3\ngear_schedule:\n  - {t_s: 10, gear: 4}\n  - {t_s: 20, gear: 5}\n"
      "profile: {type: pedal, t_s: [0, 30], value: [0.2, 0.2]}\n",
      "sc.yaml", twin_test::vehicle());
  CHECK(r.scenario.gear == 3);
  REQUIRE(r.scenario.gear_schedule.size() == 2);
  CHECK(r.scenario.gear_schedule[1].gear == 5);
}

TEST_CASE("vehicle file: a curve key that is a sequence is an error, not an uncaught exception", "[twin][params]") {
  // fuzz_vehicle_config: load_curve read keys with as<std::string>(), which throws on a sequence.
  const auto p = vehicle_problems("engine:\n  max_torque: {rpm: [1000, 2000], nm: [300, 400], [4, 350]: 1}\n");
  REQUIRE(p.size() == 1);
  CHECK(p[0] == "vehicle.yaml:2: engine.max_torque: a key must be a plain name, not a sequence");
}

TEST_CASE("scenario: a key that is a mapping is an error naming where", "[twin][scenario]") {
  const auto p = scenario_problems("gear: 3\n" + procedure + "overrides:\n  {a: 1}: 2\n");
  REQUIRE(p.size() == 1);
  CHECK(p[0] == "sc.yaml:4: overrides: a key must be a plain name, not a mapping");
}
