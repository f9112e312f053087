// Parameter registry and YAML loader: defaults, round trip, and errors that name file, line and key.
#include <catch2/catch.hpp>

#include <string>

#include "twin/params.hpp"

using namespace dl::twin;

namespace {

const std::string vehicle_yaml = std::string(DRIVELINE_SOURCE_DIR) + "/config/vehicle.yaml";

// The loader's message for `text`, or "" when it loads.
std::string load_error(const std::string& text) {
  try {
    (void)load_vehicle_yaml_text(text, "test.yaml");
  } catch (const dl::config::ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("defaults are valid and inside their declared ranges", "[twin][params]") {
  const VehicleParams p = default_params();
  CHECK(validate(p).empty());
  CHECK(p.engine.inertia_kgm2 >= 0.25);
  CHECK(p.engine.inertia_kgm2 <= 0.40);
  CHECK(p.transmission.ratios[2] == Approx(2.146));
  CHECK(p.transmission.ratios[9] == Approx(0.636));
  CHECK(p.half_shaft.stiffness_nm_per_rad == Approx(12000));
  for (const auto name : effect_names()) {
    CHECK_NOTHROW(effect_ref(const_cast<Effects&>(p.effects), name));
  }
}

TEST_CASE("to_yaml reads back to the same parameters", "[twin][params]") {
  VehicleParams p = default_params();
  set_param(p, "transmission.stiffness_nm_per_deg[4]", 123.456789012345);
  set_param(p, "effects.awd_split", 1.0);
  p.vehicle.name = "round trip";
  const VehicleParams q = load_vehicle_yaml_text(to_yaml(p, "header\nsecond line"), "round-trip");
  CHECK(to_yaml(q) == to_yaml(p));
  CHECK(q.transmission.stiffness_nm_per_deg[3] == 123.456789012345);
  CHECK(q.effects.awd_split);
  CHECK(q.vehicle.name == "round trip");
  // Names are quoted and escaped: quotes, comment marks, colons, backslashes and line breaks.
  p.vehicle.name = "a \"pickup\" # not a comment: x\\y\nsecond line";
  const VehicleParams r = load_vehicle_yaml_text(to_yaml(p), "round-trip");
  CHECK(r.vehicle.name == p.vehicle.name);
}

TEST_CASE("the committed vehicle loads and is the calibrated one", "[twin][params]") {
  const VehicleParams p = load_vehicle_yaml(vehicle_yaml);
  CHECK(validate(p).empty());
  // Calibration changes the gear 3-6 stiffnesses away from the registry's seed values.
  CHECK(p.transmission.stiffness_nm_per_deg[2] != default_params().transmission.stiffness_nm_per_deg[2]);
  CHECK(p.differential.coast_stiffness_ratio < 1.0);
}

TEST_CASE("YAML errors name the file, line and key", "[twin][params]") {
  SECTION("unknown key") {
    const auto e = load_error("engine:\n  inertia_kgm2: 0.3\n  inertai: 2\n");
    CHECK(e.find("test.yaml:3") != std::string::npos);
    CHECK(e.find("engine.inertai: unknown key") != std::string::npos);
  }
  SECTION("unknown section") {
    CHECK(load_error("engines:\n  inertia_kgm2: 0.3\n").find("test.yaml:1: engines: unknown key") != std::string::npos);
  }
  SECTION("out of range") {
    const auto e = load_error("vehicle:\n  mass_kg: 2500\nengine:\n  inertia_kgm2: 0.9\n");
    CHECK(e.find("test.yaml:4: engine.inertia_kgm2: 0.9 outside [0.25, 0.4] kg m^2") != std::string::npos);
  }
  SECTION("not a number") {
    CHECK(
        load_error("tire:\n  rolling_radius_m: big\n").find("test.yaml:2: tire.rolling_radius_m: expected a number") !=
        std::string::npos);
  }
  SECTION("per-gear list of the wrong length, and a bad element") {
    CHECK(load_error("transmission:\n  lash_deg: [1, 2, 3]\n")
              .find("test.yaml:2: transmission.lash_deg: expected a list of 10") != std::string::npos);
    const auto e = load_error("transmission:\n  lash_deg: [1, 2, 3, 4, 5, 6, 7, 8, 9, 99]\n");
    CHECK(e.find("transmission.lash_deg[10]: 99 outside") != std::string::npos);
  }
  SECTION("curve that does not increase") {
    const auto e = load_error("engine:\n  max_torque:\n    rpm: [1000, 900]\n    nm: [300, 400]\n");
    CHECK(e.find("test.yaml:2: engine.max_torque.rpm: must be strictly increasing") != std::string::npos);
  }
  SECTION("curve with a stray key") {
    const auto e = load_error("engine:\n  max_torque:\n    rpm: [1000, 2000]\n    nm: [300, 400]\n    Nm: [1, 2]\n");
    CHECK(e.find("engine.max_torque.Nm: unknown key") != std::string::npos);
  }
  SECTION("effect that is not a boolean") {
    CHECK(load_error("effects:\n  lash: maybe\n").find("test.yaml:2: effects.lash: expected true or false") !=
          std::string::npos);
  }
  SECTION("duplicate key") {
    CHECK(load_error("body:\n  mass_kg: 800\n  mass_kg: 900\n") ==
          "test.yaml:3: duplicate key 'body.mass_kg' (first at line 2)");
  }
  SECTION("syntax error") {
    CHECK(load_error("engine:\n  inertia_kgm2: [0.3\n").find("test.yaml:") != std::string::npos);
  }
  SECTION("every problem is reported, not just the first") {
    const auto e = load_error("engine:\n  inertia_kgm2: 9\nbody:\n  mass_kg: -1\nfoo: 1\n");
    CHECK(e.find("engine.inertia_kgm2") != std::string::npos);
    CHECK(e.find("body.mass_kg") != std::string::npos);
    CHECK(e.find("test.yaml:5: foo: unknown key") != std::string::npos);
  }
  SECTION("a cross-parameter problem names its key") {
    CHECK(load_error("vehicle:\n  mass_kg: 1500\nbody:\n  mass_kg: 1200\n").find("body.mass_kg") != std::string::npos);
  }
  SECTION("a missing file names the file") {
    CHECK_THROWS_WITH(load_vehicle_yaml("/nonexistent/vehicle.yaml"), Catch::Contains("/nonexistent/vehicle.yaml"));
  }
}

TEST_CASE("parameters by key, including per-gear keys", "[twin][params]") {
  VehicleParams p = default_params();
  set_param(p, "transmission.stiffness_nm_per_deg[3]", 77.0);
  CHECK(p.transmission.stiffness_nm_per_deg[2] == 77.0);
  CHECK(get_param(p, "transmission.stiffness_nm_per_deg[3]") == 77.0);
  set_param(p, "tire.slip_stiffness_n", 1e5);
  CHECK(p.tire.slip_stiffness_n == 1e5);
  CHECK(param_range("torque_converter.damper.stage1_stiffness_nm_per_deg").min == Approx(12.7));
  CHECK(param_range("torque_converter.damper.stage1_stiffness_nm_per_deg").max == Approx(62.7));
  CHECK_THROWS_AS(set_param(p, "tire.nope", 1.0), dl::config::ConfigError);
  CHECK_THROWS_AS(get_param(p, "transmission.stiffness_nm_per_deg[11]"), dl::config::ConfigError);
  CHECK_THROWS_AS(get_param(p, "transmission.stiffness_nm_per_deg"), dl::config::ConfigError);
}
