// test_sweep.cpp — the parameter sweep (Tables 12-13): argument parsing, key and range errors,
// and the physics a sweep must show on the committed vehicle.
#include <catch2/catch.hpp>

#include <algorithm>
#include <string>

#include "twin/sweep.hpp"
#include "twin_helpers.hpp"

namespace {

using namespace dl::twin;

const std::string damper_k = "torque_converter.damper.stage1_stiffness_nm_per_deg";

ScenarioRun tito(int gear = 3) {
  SweepOptions o;
  o.gear = gear;
  return ScenarioRun{tito_scenario(o), twin_test::vehicle()};
}

SweepOptions options(int gear = 3) {
  SweepOptions o;
  o.gear = gear;
  return o;
}

SweepRow one(const std::string& key, double fraction, int gear = 3) {
  const SweepResult r = sweep(tito(gear), {Perturbation{{{key, fraction}}}}, options(gear));
  REQUIRE(r.rows.size() == 1);
  const SweepRow& row = r.rows[0];
  UNSCOPED_INFO(row.perturbation.label() << ": TWVDV " << r.baseline.twvdv << " -> " << row.response.twvdv << " ("
                                         << row.d_twvdv_pct << " %), modal f_TO " << r.baseline.modal_to_hz << " -> "
                                         << row.response.modal_to_hz << ", measured " << r.baseline.measured_to_hz
                                         << " -> " << row.response.measured_to_hz);
  CHECK(r.baseline.to_events == 1);
  CHECK(row.measured_valid);
  return row;
}

}  // namespace

TEST_CASE("sweep: a parameter spec gives one perturbation per percentage", "[twin][sweep]") {
  const auto d = parse_param_spec(damper_k);
  REQUIRE(d.size() == 2);
  CHECK(d[0].changes[0].first == damper_k);
  CHECK(d[0].changes[0].second == Approx(-0.1));
  CHECK(d[1].changes[0].second == Approx(0.1));
  const auto p = parse_param_spec("transmission.stiffness_nm_per_deg[3]:-20%, +5%,0%,2.5");
  REQUIRE(p.size() == 4);
  CHECK(p[0].changes[0].second == Approx(-0.2));
  CHECK(p[1].changes[0].second == Approx(0.05));
  CHECK(p[2].changes[0].second == 0.0);
  CHECK(p[3].changes[0].second == Approx(0.025));
  const Perturbation c = parse_combo_spec(damper_k + "=-10%,transmission.stiffness_nm_per_deg[3]=+10%");
  REQUIRE(c.changes.size() == 2);
  CHECK(c.changes[1].first == "transmission.stiffness_nm_per_deg[3]");
  CHECK(c.label() == damper_k + " -10% & transmission.stiffness_nm_per_deg[3] +10%");
}

TEST_CASE("sweep: bad percentages name the argument", "[twin][sweep]") {
  for (const std::string bad : {"k:ten%", "k:-10%,", "k:", "k:-100%", "k:nan", "k:1e999", "k:10%%"}) {
    INFO(bad);
    CHECK_THROWS_WITH(parse_param_spec(bad), Catch::Contains("'" + bad + "'") && Catch::Contains("percentage"));
  }
  CHECK_THROWS_WITH(parse_combo_spec("a=1%,b"), Catch::Contains("'a=1%,b'"));
  CHECK_THROWS_WITH(parse_combo_spec("a=x"), Catch::Contains("'a=x'") && Catch::Contains("percentage"));
}

TEST_CASE("sweep: unknown keys, effect switches and out-of-range values are errors naming the key", "[twin][sweep]") {
  VehicleParams p = twin_test::vehicle();
  CHECK_THROWS_AS(apply_perturbation(p, {{{"transmission.stifness_nm_per_deg[3]", 0.1}}}), dl::config::ConfigError);
  CHECK_THROWS_WITH(apply_perturbation(p, {{{"transmission.stifness_nm_per_deg[3]", 0.1}}}),
                    Catch::Contains("transmission.stifness_nm_per_deg[3]"));
  CHECK_THROWS_WITH(apply_perturbation(p, {{{"effects.lash", 0.1}}}), Catch::Contains("effects.lash"));
  // The damper range is the dissertation's 12.7-62.7 Nm/deg: +100 % leaves it.
  CHECK_THROWS_WITH(apply_perturbation(p, {{{damper_k, 1.0}}}), Catch::Contains(damper_k) && Catch::Contains("range"));
  // A bad key fails the whole sweep before any run.
  CHECK_THROWS_WITH(sweep(tito(), {Perturbation{{{damper_k, 0.1}}}, Perturbation{{{"nope.key", 0.1}}}}, options()),
                    Catch::Contains("nope.key"));
}

TEST_CASE("sweep: a 0 % change reproduces the baseline exactly", "[twin][sweep]") {
  const SweepRow row = one(damper_k, 0.0);
  CHECK(row.d_twvdv_pct == 0.0);
  CHECK(row.d_vdv_pct == 0.0);
  CHECK(row.d_modal_hz_pct == 0.0);
  CHECK(row.d_measured_hz_pct == 0.0);
}

TEST_CASE("sweep: the measured TO shuffle frequency agrees with the modal one", "[twin][sweep]") {
  for (int gear = 3; gear <= 6; ++gear) {
    const ToResponse r = to_response(tito(gear), options(gear));
    INFO("gear " << gear << ": modal " << r.modal_to_hz << " Hz, measured " << r.measured_to_hz << " Hz");
    REQUIRE(r.measured_events == 1);
    CHECK(r.measured_to_hz == Approx(r.modal_to_hz).epsilon(0.05));
    CHECK(r.twvdv > 0.0);
  }
}

// The fraction that takes `key` of the committed vehicle to `value` (Table 13 gives absolute
// damper stiffnesses). Nudged inside the declared range so round-off cannot leave it.
double fraction_to(const std::string& key, double value) {
  const dl::config::ParamRow r = param_range(key);
  value = std::clamp(value, r.min + 1e-6 * (r.max - r.min), r.max - 1e-6 * (r.max - r.min));
  return value / get_param(twin_test::vehicle(), key) - 1.0;
}

TEST_CASE("sweep: a stiffer lock-up damper raises the TO shuffle frequency, a softer one lowers it", "[twin][sweep]") {
  // Table 13's rows 22.7 and 62.7 Nm/deg. In this calibration the damper is far stiffer than the
  // gear train in series with it, so the shift is a few tenths of a percent.
  const SweepRow soft = one(damper_k, fraction_to(damper_k, 22.7), 4);
  CHECK(soft.d_modal_hz_pct < -0.1);
  CHECK(soft.d_measured_hz_pct < -0.1);
  const SweepRow stiff = one(damper_k, fraction_to(damper_k, 62.7), 4);
  CHECK(stiff.d_modal_hz_pct > 0.1);
  CHECK(stiff.d_measured_hz_pct > 0.1);
}

TEST_CASE("sweep: stiffer half shafts raise the TO shuffle frequency, softer ones lower it", "[twin][sweep]") {
  const SweepRow up = one("half_shaft.stiffness_nm_per_rad", 0.2);
  CHECK(up.d_modal_hz_pct > 1.0);
  CHECK(up.d_measured_hz_pct > 1.0);
  const SweepRow down = one("half_shaft.stiffness_nm_per_rad", -0.2);
  CHECK(down.d_modal_hz_pct < -1.0);
  CHECK(down.d_measured_hz_pct < -1.0);
}

TEST_CASE("sweep: more body-mount damping lowers the TO TWVDV", "[twin][sweep]") {
  const SweepRow row = one("body.mount_damping_ns_per_m", 0.5);
  CHECK(row.d_twvdv_pct < -2.0);
  CHECK(row.d_vdv_pct < -2.0);
}

// Table 12 rows 2 and 4 (-10 % TC clutch K_eq: -2.25 %, +10 %: +2.14 %) and Table 13's columns
// (TO TWVDV rising with the TC clutch stiffness from 12.7 to 62.7 Nm/deg). The twin reproduces
// the direction in gears 4-6, not in gear 3 (there the change is within +-0.2 %, of either
// sign). Table 12's transmission-stiffness and body rows are not reproduced (see the README).
TEST_CASE("sweep: a softer lock-up damper lowers the TO TWVDV (Tables 12 and 13)", "[twin][sweep]") {
  for (int gear = 4; gear <= 6; ++gear) {
    const SweepResult r =
        sweep(tito(gear), {Perturbation{{{damper_k, -0.1}}}, Perturbation{{{damper_k, 0.1}}}}, options(gear));
    INFO("gear " << gear << ": -10 % " << r.rows[0].d_twvdv_pct << " %, +10 % " << r.rows[1].d_twvdv_pct << " %");
    CHECK(r.rows[0].d_twvdv_pct < 0.0);
    CHECK(r.rows[1].d_twvdv_pct > 0.0);
  }
  const SweepResult t13 = sweep(
      tito(6),
      {Perturbation{{{damper_k, fraction_to(damper_k, 12.7)}}}, Perturbation{{{damper_k, fraction_to(damper_k, 32.7)}}},
       Perturbation{{{damper_k, fraction_to(damper_k, 62.7)}}}},
      options(6));
  INFO("gear 6 TO TWVDV at 12.7 / 32.7 / 62.7 Nm/deg: "
       << t13.rows[0].response.twvdv << " / " << t13.rows[1].response.twvdv << " / " << t13.rows[2].response.twvdv);
  CHECK(t13.rows[0].response.twvdv < t13.rows[1].response.twvdv);
  CHECK(t13.rows[1].response.twvdv < t13.rows[2].response.twvdv);
  // Table 13 spans +33 % over that range (24.3 -> 32.3 at 310 Nm/deg); ask for at least +10 %.
  CHECK(t13.rows[2].response.twvdv > 1.1 * t13.rows[0].response.twvdv);
}
