// The candidate library (explain/effects.hpp): one candidate per twin effect, each apply doing
// what its parameter says, and the nuisances.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "explain/effects.hpp"
#include "twin/params.hpp"

using namespace dl;

namespace {

twin::VehicleParams all_off() {
  twin::VehicleParams v = twin::default_params();
  for (std::string_view name : twin::effect_names()) twin::effect_ref(v.effects, name) = false;
  return v;
}

}  // namespace

TEST_CASE("explain effects: the library has exactly the twin's ten effects, each with its prior") {
  const auto names = twin::effect_names();
  REQUIRE(explain::effect_library().size() == names.size());
  for (std::size_t i = 0; i < names.size(); ++i) {
    const explain::Effect& e = explain::effect_library()[i];
    CHECK(e.name == names[i]);
    CHECK(explain::find_effect(e.name) == &e);
    CHECK_FALSE(e.explanation.empty());
    for (const explain::ParamSpec& p : e.parameters()) {
      INFO(e.name << " " << p.name);
      CHECK(p.lo < p.hi);
      CHECK(p.floor >= 0.0);
      if (!std::isnan(p.neutral)) CHECK((p.neutral >= p.lo && p.neutral <= p.hi));
      if (!p.key.empty()) {  // a vehicle key: its range must hold the prior
        const config::ParamRow row = twin::param_range(p.key);
        CHECK(p.lo >= row.min);
        CHECK(p.hi <= row.max);
      }
    }
  }
  CHECK(explain::find_effect("no_such_effect") == nullptr);
}

TEST_CASE("explain effects: each apply switches its effect on and sets its parameter") {
  for (const explain::Effect& e : explain::effect_library()) {
    INFO(e.name);
    twin::VehicleParams v = all_off();
    explain::InputChange in;
    std::vector<double> x;
    for (const explain::ParamSpec& p : e.parameters()) x.push_back(0.5 * (p.lo + p.hi));
    e.apply(v, in, x);
    if (e.name != "road_grade") {
      CHECK(explain::effect_present(v, e.name));
    } else {
      CHECK(v.effects.road_grade);
      CHECK_FALSE(explain::effect_present(v, e.name));  // the replay never knows the grade
      CHECK(in.grade_pct == x[0]);
    }
    for (std::size_t i = 0; i < e.param_count; ++i) {
      if (!e.params[i].key.empty()) CHECK(twin::get_param(v, e.params[i].key) == x[i]);
    }
  }
}

TEST_CASE("explain effects: the lash scale multiplies every gap of the file") {
  const twin::VehicleParams file = twin::default_params();
  twin::VehicleParams v = file;
  explain::InputChange in;
  const std::vector<double> x{0.5};
  explain::find_effect("lash")->apply(v, in, x);
  for (std::size_t g = 0; g < file.transmission.lash_deg.size(); ++g)
    CHECK(v.transmission.lash_deg[g] == Approx(0.5 * file.transmission.lash_deg[g]));
  CHECK(v.prop_shaft.spline_lash_deg == Approx(0.5 * file.prop_shaft.spline_lash_deg));
  CHECK(v.differential.lash_deg == Approx(0.5 * file.differential.lash_deg));
}

TEST_CASE("explain effects: a torque delay is whole ECU ticks plus the rest taken off the input phase") {
  twin::VehicleParams v = all_off();
  v.ecu.period_s = 0.01;
  explain::InputChange in;
  in.advance_s = 0.004;  // what a nuisance may have set: the delay's rest is taken off it
  const std::vector<double> x{0.037};
  const explain::Effect* e = explain::find_effect("torque_delay");
  REQUIRE(e != nullptr);
  CHECK(e->pins_input_phase);
  e->apply(v, in, x);
  CHECK(v.effects.torque_delay);
  CHECK(v.engine.torque_delay_s == Approx(0.03));
  CHECK(in.advance_s == Approx(0.004 - 0.007));
  // Read by the twin as whole ticks (lround of 0.03 / 0.01): 3 ticks, and 7 ms later input.
}

TEST_CASE("explain effects: the nuisances follow the input cycle and the seat channel") {
  const explain::NuisanceSet all = explain::nuisances(0.01, true);
  REQUIRE(all.count == 3);
  CHECK(all.items[0].spec.name == "input_advance_s");
  CHECK(all.items[0].spec.hi == 0.01);
  const explain::NuisanceSet no_cycle = explain::nuisances(0.0, false);
  REQUIRE(no_cycle.count == 1);
  CHECK(no_cycle.items[0].spec.name == "gear_train_stiffness_scale");
  twin::VehicleParams v = twin::default_params();
  const twin::VehicleParams file = v;
  explain::InputChange in;
  const std::vector<double> k{1.1};
  no_cycle.items[0].apply(v, in, k);
  for (std::size_t g = 0; g < v.transmission.stiffness_nm_per_deg.size(); ++g)
    CHECK(v.transmission.stiffness_nm_per_deg[g] == Approx(1.1 * file.transmission.stiffness_nm_per_deg[g]));
}
