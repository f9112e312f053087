// Modal analysis: closed-form two-inertia checks of the integrator and the eigen-solution, the
// Table 11 targets, TI/TO asymmetry, the body and pitch modes, and the JSON layout.
#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <set>

#include "twin/modal.hpp"
#include "twin/rk4.hpp"
#include "twin_helpers.hpp"

using namespace dl::twin;

namespace {

// Two inertias J1, J2 joined by spring k and damper c; state (θ1, θ2, ω1, ω2).
constexpr double ja = 0.3, jb = 1.7, k = 5000.0;

void two_inertia(double c, const std::array<double, 4>& x, std::array<double, 4>& dx) {
  const double t = k * (x[0] - x[1]) + c * (x[2] - x[3]);
  dx = {x[2], x[3], -t / ja, t / jb};
}

// Error of the relative angle a quarter period past `periods` free periods (where the exact
// value is zero, so the error is the phase error times the amplitude), at `steps` per period.
double rk4_error(int steps, int periods) {
  const double wn = std::sqrt(k * (ja + jb) / (ja * jb));
  const double h = 2.0 * M_PI / wn / steps;
  std::array<double, 4> x{0.01, 0.0, 0.0, 0.0};  // relative angle 0.01 rad, at rest
  for (int i = 0; i < steps * periods + steps / 4; ++i) {
    rk4_step([](double, const std::array<double, 4>& s, std::array<double, 4>& d) { two_inertia(0.0, s, d); }, 0.0, x,
             h);
  }
  return std::abs(x[0] - x[1]);
}

}  // namespace

TEST_CASE("RK4 on a free two-inertia system converges at fourth order", "[twin][modal]") {
  const double e1 = rk4_error(48, 10);
  const double e2 = rk4_error(96, 10);
  CHECK(e1 < 1e-5);  // 0.1 % of the amplitude after ten periods at 48 steps per period
  const double order = std::log2(e1 / e2);
  CHECK(order > 3.7);
  CHECK(order < 4.3);
  // Momentum is conserved exactly by the scheme (it is linear in the state).
  std::array<double, 4> x{0.01, 0.0, 3.0, -1.0};
  const double p0 = ja * x[2] + jb * x[3];
  for (int i = 0; i < 1000; ++i) {
    rk4_step([](double, const std::array<double, 4>& s, std::array<double, 4>& d) { two_inertia(20.0, s, d); }, 0.0, x,
             1e-3);
  }
  CHECK(ja * x[2] + jb * x[3] == Approx(p0).epsilon(1e-12));
}

TEST_CASE("generalized eigen-solution of a damped two-inertia system matches the closed form", "[twin][modal]") {
  const double c = 25.0;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(4, 4), e = Eigen::MatrixXd::Identity(4, 4);
  a(0, 2) = a(1, 3) = 1.0;
  a(2, 0) = -k, a(2, 1) = k, a(2, 2) = -c, a(2, 3) = c;
  a(3, 0) = k, a(3, 1) = -k, a(3, 2) = c, a(3, 3) = -c;
  e(2, 2) = ja;
  e(3, 3) = jb;
  const auto pairs = oscillatory_eigenpairs(a, e);
  REQUIRE(pairs.size() == 1);  // the rigid-body pair (λ = 0) is not oscillatory
  const double wn = std::sqrt(k * (ja + jb) / (ja * jb));
  const double zeta = c * (ja + jb) / (ja * jb) / (2.0 * wn);
  const auto lam = pairs[0].lambda;
  CHECK(std::abs(lam) == Approx(wn).epsilon(1e-9));
  CHECK(-lam.real() / std::abs(lam) == Approx(zeta).epsilon(1e-9));
  // Mode shape: momentum balance J1 v1 + J2 v2 = 0 in the oscillating mode.
  const auto v = pairs[0].vector;
  CHECK(std::abs(ja * v[0] + jb * v[1]) < 1e-9 * std::abs(v[0]));
}

TEST_CASE("the default vehicle meets Table 11 within 3 % with TO below TI", "[twin][modal][table11]") {
  const VehicleParams p = twin_test::vehicle();
  struct Target {
    int gear;
    double ti_hz, to_hz;
  };
  const std::array<Target, 4> table11{{{3, 3.42, 3.38}, {4, 4.34, 4.33}, {5, 4.90, 4.94}, {6, 5.51, 5.49}}};
  for (const auto& t : table11) {
    INFO("gear " << t.gear);
    const GearModes g = gear_modes(p, t.gear);
    CHECK(std::abs(g.ti.damped_freq_hz / t.ti_hz - 1.0) < 0.03);
    CHECK(std::abs(g.to.damped_freq_hz / t.to_hz - 1.0) < 0.03);
    CHECK(g.to.damped_freq_hz < g.ti.damped_freq_hz);
    // A shuffle mode: engine side in phase, the engine among the largest amplitudes at TIS plane.
    CHECK(g.ti.shape[dof_engine] > 0.8);
    CHECK(g.ti.shape[dof_tis] > 0.5);
    CHECK(g.ti.zeta > 0.02);
    CHECK(g.ti.zeta < 0.4);
  }
}

TEST_CASE("TO is below TI with stiffness asymmetry and equal within 0.5 % without", "[twin][modal]") {
  VehicleParams on = twin_test::vehicle();
  VehicleParams off = on;
  off.effects.stiffness_asymmetry = false;
  for (int gear = 3; gear <= 6; ++gear) {
    INFO("gear " << gear);
    const GearModes a = gear_modes(on, gear);
    const GearModes b = gear_modes(off, gear);
    CHECK(a.to.damped_freq_hz < a.ti.damped_freq_hz);
    CHECK(std::abs(b.to.damped_freq_hz / b.ti.damped_freq_hz - 1.0) < 0.005);
    // The asymmetry softens coast contact only: drive-contact frequency is unchanged.
    CHECK(a.ti.damped_freq_hz == Approx(b.ti.damped_freq_hz).epsilon(1e-6));
  }
}

TEST_CASE("body-on-frame and pitch modes sit at their Ch. 5.2 targets", "[twin][modal]") {
  const VehicleParams p = twin_test::vehicle();
  const GearModes g = gear_modes(p, 3);
  REQUIRE(g.body_hz);
  REQUIRE(g.pp_pitch_hz);
  REQUIRE(g.diff_pitch_hz);
  CHECK(*g.body_hz == Approx(1.1).epsilon(0.05));
  CHECK(*g.pp_pitch_hz == Approx(11.0).epsilon(0.05));
  CHECK(*g.diff_pitch_hz == Approx(41.0).epsilon(0.05));
  VehicleParams rigid = p;
  rigid.effects.body_coupling = false;
  const GearModes r = gear_modes(rigid, 3);
  CHECK_FALSE(r.body_hz);
  CHECK_FALSE(r.pp_pitch_hz);
  // Payload on the body mounts lowers the body-on-frame mode (Table 12's +225 kg row).
  VehicleParams loaded = p;
  loaded.effects.payload_mass = true;
  CHECK(*gear_modes(loaded, 3).body_hz < *g.body_hz * 0.97);
}

TEST_CASE("shuffle frequency rises from gear to gear and with 4WD", "[twin][modal]") {
  const VehicleParams p = twin_test::vehicle();
  double prev = 0.0;
  for (int gear = 1; gear <= 10; ++gear) {
    const double f = gear_modes(p, gear).ti.damped_freq_hz;
    CHECK(f > prev);
    prev = f;
  }
  // Fig. 63: engaging 4WD adds stiffness faster than inertia and raises the shuffle frequency.
  VehicleParams awd = p;
  awd.effects.awd_split = true;
  CHECK(gear_modes(awd, 3).ti.damped_freq_hz > gear_modes(p, 3).ti.damped_freq_hz);
}

TEST_CASE("modes JSON has exactly the issue's layout", "[twin][modal]") {
  const VehicleParams p = twin_test::vehicle();
  std::map<int, GearModes> gears;
  for (int g = 3; g <= 6; ++g) gears[g] = gear_modes(p, g);
  Model ref;
  ref.configure(p, 3);
  const nlohmann::ordered_json j = modes_json(gears, ref);
  REQUIRE(j.size() == 1);
  REQUIRE(j.contains("gears"));
  CHECK(j["gears"].size() == 4);
  for (const auto& [name, g] : j["gears"].items()) {
    std::set<std::string> keys;
    for (const auto& [k2, v] : g.items()) keys.insert(k2);
    CHECK(keys == std::set<std::string>{"ti", "to", "ti_open", "to_open", "body_hz", "pp_pitch_hz", "diff_pitch_hz"});
    for (const char* side : {"ti", "to", "ti_open", "to_open"}) {
      INFO(name << " " << side);
      const bool open = std::string(side).ends_with("_open");
      std::set<std::string> mk;
      for (const auto& [k2, v] : g[side].items()) mk.insert(k2);
      std::set<std::string> want{"freq_hz", "damped_freq_hz", "zeta", "shape"};
      if (open) want.insert({"engine_rpm", "turbine_rpm", "slip_rpm", "turbine_torque_nm"});
      CHECK(mk == want);
      CHECK(g[side]["shape"].contains("engine"));
      CHECK(g[side]["shape"].contains("wheel_rl"));
      // The piston moves on its own only when the clutch is open.
      CHECK(g[side]["shape"].contains("piston") == open);
    }
    CHECK(g["body_hz"].is_number());
  }
  CHECK(j["gears"]["3"]["ti"]["damped_freq_hz"].get<double>() == Approx(gears[3].ti.damped_freq_hz));
  REQUIRE(gears[3].to_open);
  CHECK(j["gears"]["3"]["to_open"]["damped_freq_hz"].get<double>() == Approx(gears[3].to_open->mode.damped_freq_hz));
  CHECK(j["gears"]["3"]["to_open"]["slip_rpm"].get<double>() < 0.0);  // the turbine overruns on coast
  // An open point that does not exist is null, not a number.
  std::map<int, GearModes> slow{{6, gear_modes(p, 6, 10.0 / 3.6)}};
  CHECK(modes_json(slow, ref)["gears"]["6"]["to_open"].is_null());
}
