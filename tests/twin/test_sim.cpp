// Time-domain behaviour of the twin: step convergence, agreement of the measured shuffle with the
// modal solution, the lash traversal order of Fig. 98-100, slip damping (Fig. 29), the effects,
// and an allocation-free step.
#include <catch2/catch.hpp>

#include <cmath>

#include "counting_new.hpp"
#include "twin/modal.hpp"
#include "twin_helpers.hpp"

using namespace dl::twin;

namespace {

// Time after t0 at which a lash element first reaches the given contact side.
double first_contact(const twin_test::Trace& tr, std::size_t lash, std::int8_t side, double t0 = 1.0) {
  for (const auto& o : tr.obs) {
    if (o.t_s >= t0 && o.lash[lash].contact == side) return o.t_s;
  }
  return 1e9;
}

}  // namespace

TEST_CASE("halving the step changes a recorded shuffle frequency by less than 0.1 %", "[twin][sim][convergence]") {
  const VehicleParams p = twin_test::vehicle();  // every default effect on: lash, slip, hysteresis
  for (int gear : {3, 5}) {
    for (bool tip_in : {true, false}) {
      INFO("gear " << gear << (tip_in ? " TI" : " TO"));
      VehicleParams half = p;
      half.integration.step_s = p.integration.step_s / 2.0;
      const Oscillation a = twin_test::shuffle_of(twin_test::tip(p, gear, tip_in));
      const Oscillation b = twin_test::shuffle_of(twin_test::tip(half, gear, tip_in));
      REQUIRE(a.ok);
      REQUIRE(b.ok);
      CHECK(a.half_cycles >= 4);
      CHECK(std::abs(a.freq_hz / b.freq_hz - 1.0) < 1e-3);
      CHECK(a.freq_hz > 2.0);
      CHECK(a.freq_hz < 8.0);
    }
  }
}

TEST_CASE("the shuffle measured from the time response matches the modal solution", "[twin][sim][modal]") {
  // Independent of the eigen-solution: zero crossings of the TIS-plane relative speed after a
  // torque step, with the clutch locked and the damper friction off (test_hysteresis.cpp: on).
  VehicleParams p = twin_test::vehicle();
  p.effects.tc_slip = false;
  p.effects.damper_hysteresis = false;
  twin_test::check_time_response_matches_modal(p);
}

TEST_CASE("lash closes transmission, spline, differential on TI and the reverse on TO", "[twin][sim][lash]") {
  const VehicleParams p = twin_test::vehicle();
  for (int gear = 3; gear <= 6; ++gear) {
    INFO("gear " << gear);
    const auto ti = twin_test::tip(p, gear, true, 2.0, true);
    const double tr = first_contact(ti, lash_trans, 1), sp = first_contact(ti, lash_spline, 1),
                 df = first_contact(ti, lash_diff, 1);
    CHECK(tr < sp);
    CHECK(sp < df);
    CHECK(df < 1.8);
    const auto to = twin_test::tip(p, gear, false, 2.0, true);
    const double tr2 = first_contact(to, lash_trans, -1), sp2 = first_contact(to, lash_spline, -1),
                 df2 = first_contact(to, lash_diff, -1);
    CHECK(df2 < sp2);
    CHECK(sp2 < tr2);
    CHECK(tr2 < 1.8);
    // Before the event every element sat in the contact the steady torque asks for.
    CHECK(ti.obs.front().lash[lash_diff].contact == -1);
    CHECK(to.obs.front().lash[lash_diff].contact == 1);
  }
}

TEST_CASE("prop-shaft torque is zero while the spline or the differential is in its gap", "[twin][sim][lash]") {
  const auto ti = twin_test::tip(twin_test::vehicle(), 3, true, 2.0, true);
  int in_gap = 0;
  for (const auto& o : ti.obs) {
    if (o.lash[lash_spline].contact == 0) {
      ++in_gap;
      CHECK(o.prop_torque_nm == 0.0);
    }
  }
  CHECK(in_gap > 0);
}

namespace {

// Band-passed peak-to-peak seat acceleration of a pedal tip-in from a 56 km/h coast (Fig. 29's
// metric: peak-peak shuffle acceleration).
double seat_pp(const VehicleParams& p, int gear, double pedal) {
  Simulator sim(p, gear);
  sim.initialise(56.0 / 3.6, -30.0);
  sim.set_pedal(0.0);
  std::vector<double> t, a;
  while (sim.time_s() < 4.0) {
    if (sim.time_s() >= 1.0) sim.set_pedal(pedal);
    sim.step();
    t.push_back(sim.time_s());
    a.push_back(sim.observe().seat_accel_mps2);
  }
  return twin_test::shuffle_band_pp(t, a, 1.0);
}

}  // namespace

TEST_CASE("a slipping converter clutch lowers the peak-peak seat acceleration (Fig. 29)", "[twin][sim][slip]") {
  const VehicleParams slip = twin_test::vehicle();
  VehicleParams locked = slip;
  locked.effects.tc_slip = false;
  for (int gear = 3; gear <= 6; ++gear) {
    INFO("gear " << gear);
    CHECK(seat_pp(slip, gear, 0.5) < 0.9 * seat_pp(locked, gear, 0.5));
  }
}

TEST_CASE("tire slip damping lowers the peak-peak seat acceleration", "[twin][sim][slip]") {
  // The converter is held locked so the tire's own contribution is what changes.
  VehicleParams on = twin_test::vehicle();
  on.effects.tc_slip = false;
  VehicleParams off = on;
  off.effects.tire_slip = false;
  double ratio_sum = 0.0;
  for (int gear = 3; gear <= 6; ++gear) {
    INFO("gear " << gear);
    const double a = seat_pp(on, gear, 0.5), b = seat_pp(off, gear, 0.5);
    CHECK(a < b);
    ratio_sum += a / b;
  }
  CHECK(ratio_sum / 4.0 < 0.97);
  // And it is the slip that damps the shuffle: without it the modal damping nearly vanishes.
  CHECK(gear_modes(off, 3).ti.zeta < 0.3 * gear_modes(on, 3).ti.zeta);
}

TEST_CASE("effects switch their physics", "[twin][sim][effects]") {
  const VehicleParams base = twin_test::vehicle();
  SECTION("lash off: no element ever opens a gap") {
    VehicleParams p = base;
    p.effects.lash = false;
    for (bool tip_in : {true, false}) {
      for (const auto& o : twin_test::tip(p, 3, tip_in, 2.0, true).obs) {
        for (std::size_t i = 0; i < lash_diff + 1; ++i) CHECK(o.lash[i].contact != 0);
      }
    }
  }
  SECTION("torque delay off: delivered torque responds sooner") {
    VehicleParams p = base;
    p.effects.torque_delay = false;
    const auto rise_time = [](const VehicleParams& q) {
      for (const auto& o : twin_test::tip(q, 3, true, 1.6, true).obs) {
        if (o.engine_torque_nm > 0.0) return o.t_s;
      }
      return 1e9;
    };
    CHECK(rise_time(p) + 0.03 < rise_time(base));
  }
  SECTION("4WD: the front axle carries drive torque") {
    VehicleParams p = base;
    p.effects.awd_split = true;
    Simulator sim(p, 3);
    sim.initialise(72.0 / 3.6, 150.0);
    sim.advance(2.0);
    const Observables o = sim.observe();
    CHECK(o.lash[lash_front_diff].contact == 1);
    CHECK(o.lash[lash_chain].contact == 1);
    CHECK(o.wheel_fl_rpm > o.vehicle_speed_mps / p.tire.rolling_radius_m * rpm_per_rad_s);  // driven: it slips
  }
  SECTION("grade and payload slow the vehicle at equal torque") {
    const auto speed_after = [](VehicleParams q, double grade) {
      Simulator sim(q, 4);
      sim.initialise(72.0 / 3.6, 150.0);
      sim.set_grade(grade);
      sim.advance(3.0);
      return sim.observe().vehicle_speed_mps;
    };
    const double level = speed_after(base, 0.0);
    CHECK(speed_after(base, 0.05) < level - 0.5);
    VehicleParams no_grade = base;
    no_grade.effects.road_grade = false;
    CHECK(speed_after(no_grade, 0.05) == Approx(level).epsilon(1e-9));
    VehicleParams loaded = base;
    loaded.effects.payload_mass = true;
    CHECK(speed_after(loaded, 0.0) < level - 0.02);
  }
  SECTION("body coupling off: the seat moves with the chassis") {
    VehicleParams p = base;
    p.effects.body_coupling = false;
    for (const auto& o : twin_test::tip(p, 3, true, 2.0, true).obs) {
      CHECK(o.seat_accel_mps2 == Approx(o.chassis_accel_mps2).margin(1e-9));
    }
  }
}

TEST_CASE("steady cruise: the torque that matches road load holds the speed", "[twin][sim]") {
  const VehicleParams p = twin_test::vehicle();
  const double v = 80.0 / 3.6;
  const double road_n =
      p.vehicle.road_load_f0_n + p.vehicle.road_load_f1_n_per_mps * v + p.vehicle.road_load_f2_n_per_mps2 * v * v;
  Model m;
  m.configure(p, 6);
  // Engine torque for that force, less the drivetrain's own spin losses (a few Nm at the engine).
  const double t_eng = road_n * p.tire.rolling_radius_m / (m.gear_ratio() * m.final_drive());
  Simulator sim(p, 6);
  sim.initialise(v, t_eng);
  sim.advance(5.0);
  CHECK(sim.observe().vehicle_speed_mps == Approx(v).margin(0.25));
}

TEST_CASE("a shift re-synchronises the turbine and the clutch locks again", "[twin][sim]") {
  Simulator sim(twin_test::vehicle(), 3);
  sim.initialise(60.0 / 3.6, 120.0);
  sim.advance(1.0);
  sim.set_gear(4);
  sim.advance(3.0);
  const Observables o = sim.observe();
  CHECK(o.gear == 4);
  CHECK(std::isfinite(o.engine_rpm));
  CHECK(o.clutch == ClutchMode::locked);
  CHECK(o.tis_rpm == Approx(o.tos_rpm * 1.769).epsilon(0.01));
}

TEST_CASE("a step too large for the stiffest element is refused with its name", "[twin][sim]") {
  VehicleParams p = twin_test::vehicle();
  p.integration.step_s = 2e-3;
  CHECK_THROWS_WITH(Simulator(p, 1), Catch::Contains("integration.step_s") && Catch::Contains("local mode"));
}

TEST_CASE("step() allocates nothing and stays finite through TI, TO and stabs", "[twin][sim]") {
  VehicleParams p = twin_test::vehicle();
  p.effects.awd_split = true;
  Simulator sim(p, 3, CalibrationKind::sport);
  sim.initialise(56.0 / 3.6, -30.0);
  counting_new::arm(true);
  for (int i = 0; i < 40000; ++i) {  // 20 s
    const double t = sim.time_s();
    const double phase = std::fmod(t, 5.0);
    sim.set_pedal(phase < 2.0 ? 0.4 : (phase > 3.0 && phase < 3.5 ? 0.8 : 0.0));
    sim.set_grade(0.02 * std::sin(0.3 * t));
    sim.step();
  }
  counting_new::arm(false);
  CHECK(counting_new::count() == 0);
  const Observables o = sim.observe();
  for (double v : {o.engine_rpm, o.tis_rpm, o.vehicle_speed_mps, o.seat_accel_mps2, o.prop_torque_nm})
    CHECK(std::isfinite(v));
  CHECK(o.vehicle_speed_mps > 5.0);
  CHECK(o.vehicle_speed_mps < 60.0);
}
