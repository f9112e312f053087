// The rigid-ring rear tires (tire.belt_inertia_fraction > 0), the twin's model-form option:
// checked against the lumped twin it must converge on, a lumped twin with the series stiffness, a
// two-inertia closed form for the rim-belt mode, and its own time response.
#include <catch2/catch.hpp>

#include <cmath>

#include "twin/modal.hpp"
#include "twin/simulator.hpp"
#include "twin_helpers.hpp"

using namespace dl::twin;

namespace {

VehicleParams with_belt(double fraction, double sidewall_nm_per_rad) {
  VehicleParams p = twin_test::vehicle();
  p.tire.belt_inertia_fraction = fraction;
  p.tire.sidewall_stiffness_nm_per_rad = sidewall_nm_per_rad;
  return p;
}

double rel(double a, double b) { return std::abs(a / b - 1.0); }

}  // namespace

TEST_CASE("a stiff sidewall converges on the lumped wheel", "[twin][belt]") {
  const VehicleParams lumped = twin_test::vehicle();
  for (int gear = 3; gear <= 6; ++gear) {
    INFO("gear " << gear);
    const GearModes a = gear_modes(lumped, gear);
    const GearModes soft = gear_modes(with_belt(0.45, 8e4), gear);
    const GearModes stiff = gear_modes(with_belt(0.45, 8e6), gear);
    CHECK(rel(stiff.ti.damped_freq_hz, a.ti.damped_freq_hz) < 1e-3);
    CHECK(rel(stiff.to.damped_freq_hz, a.to.damped_freq_hz) < 1e-3);
    // The sidewall's compliance is in series with the half shaft: the soft one lowers the shuffle.
    CHECK(soft.ti.damped_freq_hz < 0.99 * a.ti.damped_freq_hz);
    CHECK(soft.to.damped_freq_hz < 0.99 * a.to.damped_freq_hz);
  }
}

TEST_CASE("at the shuffle the sidewall acts as a spring in series with the half shaft", "[twin][belt]") {
  // A lumped twin whose half shafts have the series stiffness of shaft and sidewall: the shuffle
  // sees the same compliance; only where the belt's inertia sits differs (outside the sidewall).
  const VehicleParams belt = with_belt(0.45, 8e4);
  VehicleParams series = twin_test::vehicle();
  series.half_shaft.stiffness_nm_per_rad =
      1.0 / (1.0 / belt.half_shaft.stiffness_nm_per_rad + 1.0 / belt.tire.sidewall_stiffness_nm_per_rad);
  for (int gear = 3; gear <= 6; ++gear) {
    INFO("gear " << gear);
    const GearModes a = gear_modes(belt, gear);
    const GearModes b = gear_modes(series, gear);
    CHECK(rel(a.ti.damped_freq_hz, b.ti.damped_freq_hz) < 0.01);
    CHECK(rel(a.to.damped_freq_hz, b.to.damped_freq_hz) < 0.01);
  }
}

TEST_CASE("the wheel modes sit at their closed forms, and the belt adds the rim-belt mode", "[twin][belt]") {
  // Above 20 Hz the ring barely moves (the half shaft grounds the rim) and the contact patch's
  // slip damper is stiff against the carcass spring (grounding the belt by kc r^2). Lumped, the
  // wheel is one inertia between those two springs; with the belt, rim and belt are two inertias:
  //   rim -- k_hs -- ground, rim -- k_sw -- belt, belt -- kc r^2 -- ground,
  // with an in-phase mode below the lumped one and an out-of-phase (sidewall) mode well above.
  const VehicleParams p = with_belt(0.45, 8e4);
  const double j_w = p.wheel.inertia_kgm2, j_rim = 0.55 * j_w, j_belt = 0.45 * j_w;
  const double k_hs = p.half_shaft.stiffness_nm_per_rad, k_sw = p.tire.sidewall_stiffness_nm_per_rad;
  const double k_c = p.tire.carcass_stiffness_n_per_m * p.tire.rolling_radius_m * p.tire.rolling_radius_m;
  const double lumped_hz = std::sqrt((k_hs + k_c) / j_w) / (2.0 * M_PI);
  // det(K - w^2 J) = 0 for K = [[k_hs + k_sw, -k_sw], [-k_sw, k_sw + k_c]], J = diag(j_rim, j_belt).
  const double a = j_rim * j_belt, b = -((k_hs + k_sw) * j_belt + (k_sw + k_c) * j_rim);
  const double c = (k_hs + k_sw) * (k_sw + k_c) - k_sw * k_sw;
  const double root = std::sqrt(b * b - 4.0 * a * c);
  const double low_hz = std::sqrt((-b - root) / (2.0 * a)) / (2.0 * M_PI);
  const double high_hz = std::sqrt((-b + root) / (2.0 * a)) / (2.0 * M_PI);

  // The frequency of the twin's mode nearest f among those living in the rear wheels and belts
  // (at least 70 % of their kinetic energy there); 0 when there is none.
  const auto nearest = [](const std::vector<Mode>& all, double f_hz) {
    double best = 0.0;
    for (const Mode& m : all) {
      const double e = m.energy[dof_wheel_rl] + m.energy[dof_wheel_rr] + m.energy[dof_belt_rl] + m.energy[dof_belt_rr];
      if (e > 0.7 && std::abs(m.freq_hz - f_hz) < std::abs(best - f_hz)) best = m.freq_hz;
    }
    return best;
  };
  const double v_mps = p.linearisation.speed_kph / 3.6, t_nm = p.linearisation.drive_torque_nm;
  const std::vector<Mode> belt = modes(linearise(p, 4, v_mps, t_nm));
  const std::vector<Mode> lumped = modes(linearise(twin_test::vehicle(), 4, v_mps, t_nm));
  INFO("closed forms: lumped " << lumped_hz << " Hz, rim-belt " << low_hz << " and " << high_hz << " Hz");
  CHECK(rel(nearest(lumped, lumped_hz), lumped_hz) < 0.1);
  CHECK(rel(nearest(belt, low_hz), low_hz) < 0.03);
  CHECK(nearest(belt, low_hz) < nearest(lumped, lumped_hz));
  CHECK(rel(nearest(belt, high_hz), high_hz) < 0.05);
  // The sidewall mode is the belt's own: the lumped twin's wheels have nothing near it.
  CHECK(rel(nearest(lumped, high_hz), high_hz) > 0.2);
}

TEST_CASE("the rigid-ring twin's time response matches its modal solution", "[twin][belt][sim]") {
  VehicleParams p = with_belt(0.45, 8e4);
  p.effects.tc_slip = false;
  p.effects.damper_hysteresis = false;
  twin_test::check_time_response_matches_modal(p);
}

TEST_CASE("the rigid-ring twin starts in equilibrium and keeps the vehicle's total inertia", "[twin][belt][sim]") {
  // At the torque that holds a cruise, from the quasi-static state nothing moves relative to
  // anything and the sidewall's twist carries the half-shaft torque; under a torque step the
  // vehicle accelerates as the lumped twin does (the wheel's inertia is split, not added).
  VehicleParams lumped = twin_test::vehicle();
  lumped.effects.tc_slip = false;
  VehicleParams belt = lumped;
  belt.tire.belt_inertia_fraction = 0.45;
  const double v = 72.0 / 3.6;
  const double road_n = belt.vehicle.road_load_f0_n + belt.vehicle.road_load_f1_n_per_mps * v +
                        belt.vehicle.road_load_f2_n_per_mps2 * v * v;
  Model m;
  m.configure(belt, 4);
  const double t_eng = road_n * belt.tire.rolling_radius_m / (m.gear_ratio() * m.final_drive());
  Simulator a(lumped, 4), b(belt, 4);
  a.initialise(v, t_eng);
  b.initialise(v, t_eng);
  const double twist0 = b.state()[dof_wheel_rl] - b.state()[dof_belt_rl];
  CHECK(twist0 * belt.tire.sidewall_stiffness_nm_per_rad == Approx(0.5 * road_n * belt.tire.rolling_radius_m));
  // At t = 0 the rim and the belt carry no net torque: the sidewall passes the half shaft's on.
  StateVec f{};
  StepInputs in;
  in.cmd_start_nm = t_eng;
  m.forces(0.0, m.quasi_static(v, t_eng), in, f, nullptr);
  const double t_half0 = 0.5 * road_n * belt.tire.rolling_radius_m;
  CHECK(std::abs(f[vel(dof_wheel_rl)]) < 1e-6 * t_half0);
  CHECK(std::abs(f[vel(dof_belt_rl)]) < 1e-6 * t_half0);
  b.advance(0.5);
  // The spin losses the cruise torque leaves out slow the vehicle a little: the sidewall then
  // carries the half shaft's torque less the rim's share of that deceleration.
  const StateVec& x = b.state();
  CHECK(std::abs(x[vel(dof_belt_rl)] / x[vel(dof_wheel_rl)] - 1.0) < 1e-4);
  const double t_sidewall = belt.tire.sidewall_stiffness_nm_per_rad * (x[dof_wheel_rl] - x[dof_belt_rl]);
  const double t_half = belt.half_shaft.stiffness_nm_per_rad * (x[dof_ring] - x[dof_wheel_rl]);
  INFO("sidewall " << t_sidewall << " Nm, half shaft " << t_half << " Nm, at start " << 0.5 * road_n * 0.4);
  CHECK(t_sidewall == Approx(t_half).epsilon(0.02));
  a.advance(0.5);
  a.set_torque_demand(200.0);
  b.set_torque_demand(200.0);
  a.advance(4.5);
  b.advance(4.5);
  INFO("lumped " << a.observe().vehicle_speed_mps << " m/s, belt " << b.observe().vehicle_speed_mps << " m/s");
  CHECK(rel(b.observe().vehicle_speed_mps - v, a.observe().vehicle_speed_mps - v) < 1e-3);
}

TEST_CASE("without a belt the sidewall's figures change nothing", "[twin][belt][sim]") {
  VehicleParams p = twin_test::vehicle();
  VehicleParams q = p;
  q.tire.sidewall_stiffness_nm_per_rad = 2e4;
  q.tire.sidewall_damping_ratio = 0.5;
  Simulator a(p, 4), b(q, 4);
  a.initialise(20.0, 100.0);
  b.initialise(20.0, 100.0);
  a.set_torque_demand(-40.0);
  b.set_torque_demand(-40.0);
  for (int i = 0; i < 4000; ++i) {
    a.step();
    b.step();
  }
  CHECK(a.state() == b.state());
  CHECK(a.state()[dof_belt_rl] == 0.0);
  CHECK(a.state()[vel(dof_belt_rr)] == 0.0);
}
