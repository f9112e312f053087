// The ECU's torque loop on the pedal (modal.hpp, close_torque_loop): a flat map leaves the open-loop
// mode as it is, the Padé order hardly matters, and on a steep part of the map a simulated pedal
// step rings at the closed-loop frequency, not at the open-loop one.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "twin/modal.hpp"
#include "twin/response.hpp"
#include "twin/simulator.hpp"
#include "twin_helpers.hpp"

using namespace dl::twin;

namespace {

Curve flat(double y) {
  Curve c;
  c.n = 2;
  c.x[0] = 0.0;
  c.x[1] = 8000.0;
  c.y[0] = c.y[1] = y;
  return c;
}

// 5th gear at 35 km/h: the engine near 1300 rpm, where full load climbs 350 -> 520 Nm.
constexpr int gear = 5;
constexpr double speed_mps = 35.0 / 3.6;

EventPoint point(double torque_nm, double pedal) {
  EventPoint at;
  at.gear = gear;
  at.speed_mps = speed_mps;
  at.engine_torque_nm = torque_nm;
  at.pedal = pedal;
  return at;
}

Mode open_loop(const VehicleParams& p, const EventPoint& at) {
  const auto m = find_mode(modes(linearise(p, at.gear, at.speed_mps, at.engine_torque_nm)), ModeKind::shuffle);
  REQUIRE(m);
  return *m;
}

// The twin on the pedal, lock-up held locked: at `from_nm` from `start_mps` on a grade, then at
// step_s a pedal step to what requests `to_nm` there. The shuffle from the TIS-plane twist rate
// once the torque settled, and the mean vehicle speed and request over the oscillation counted.
// The step comes late because initialise() is quasi-static, not the accelerating steady state:
// the ring of that start (zeta 0.06 at 5 Hz, 7 % left after 1.4 s) beats with the step's shuffle
// (a step at 1 s measured 1.3 % below the closed loop, a 5 Nm one 4 %). The grade holds the speed
// about constant: on the flat it rose 33 -> 44 km/h over the window, the engine crossed the map's
// 1500 rpm breakpoint and the rising torque moved the twist rate's zero.
struct PedalStep {
  Oscillation osc;
  double speed_mps = 0.0;
  double pedal = 0.0;
  double torque_nm = 0.0;  // the settled request
};

PedalStep pedal_step(const VehicleParams& p, double start_mps, double from_nm, double to_nm, double step_s,
                     double grade_rad) {
  Simulator sim(p, gear);
  sim.initialise(start_mps, from_nm);
  sim.set_grade(grade_rad);
  const double rpm = sim.observe().engine_rpm;
  const double drag = p.engine.drag_torque(rpm), full = p.engine.max_torque(rpm);
  PedalStep out;
  out.pedal = (to_nm - drag) / (full - drag);
  std::vector<double> t, y, v, q;
  while (sim.time_s() < step_s + 3.0) {
    if (sim.time_s() >= step_s) sim.set_pedal(out.pedal);
    sim.step();
    const Observables o = sim.observe();
    t.push_back(o.t_s);
    y.push_back(o.twist_rate_tis_rad_s);
    v.push_back(o.vehicle_speed_mps);
    q.push_back(o.torque_request_nm);
  }
  out.osc = measure_oscillation(t, y, step_s + 0.4, step_s + 3.0, 0.1);
  double sum_v = 0.0, sum_q = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i] < out.osc.first_crossing_s || t[i] > out.osc.last_crossing_s) continue;
    sum_v += v[i];
    sum_q += q[i];
    ++n;
  }
  REQUIRE(n > 0);
  out.speed_mps = sum_v / n;
  out.torque_nm = sum_q / n;
  return out;
}

}  // namespace

TEST_CASE("torque loop: a flat torque map or a torque demand gives exactly the open-loop mode", "[modal][loop]") {
  VehicleParams p = twin_test::vehicle();
  const EventPoint at = point(150.0, 0.3);
  const Mode steep_open = open_loop(p, at);
  EventPoint demand = at;
  demand.on_pedal = false;
  const auto by_demand = event_shuffle(p, demand);
  REQUIRE(by_demand);
  CHECK(by_demand->loop.gain_nm_s_per_rad == 0.0);
  CHECK(by_demand->mode.damped_freq_hz == steep_open.damped_freq_hz);
  CHECK(by_demand->mode.zeta == steep_open.zeta);

  p.engine.max_torque = flat(600.0);
  p.engine.drag_torque = flat(-40.0);
  const auto flat_map = event_shuffle(p, at);
  REQUIRE(flat_map);
  CHECK(flat_map->loop.gain_nm_s_per_rad == 0.0);
  CHECK(flat_map->mode.damped_freq_hz == open_loop(p, at).damped_freq_hz);
  CHECK(flat_map->mode.zeta == open_loop(p, at).zeta);

  // A vanishing gain through the appended Padé states: continuous with the open loop.
  const Linearisation lin = linearise(p, gear, speed_mps, 150.0);
  const auto tiny = find_mode(modes(close_torque_loop(lin, {1e-9, 0.04})), ModeKind::shuffle);
  REQUIRE(tiny);
  CHECK(tiny->damped_freq_hz == Approx(flat_map->mode.damped_freq_hz).epsilon(1e-8));
}

TEST_CASE("torque loop: on a steep map the loop moves the shuffle, and the Pade order hardly matters",
          "[modal][loop]") {
  const VehicleParams p = twin_test::vehicle();
  const EventPoint at = point(150.0, 0.3);
  const Mode open = open_loop(p, at);
  const TorqueLoop loop = pedal_torque_loop(p, at.pedal, 1300.0);
  // 0.3 x (520 - 350) / 500 + (1 - 0.3) x (-30 + 20) / 800 Nm/rpm between 1000 and 1500 rpm.
  CHECK(loop.gain_nm_s_per_rad / rpm_per_rad_s == Approx(0.3 * 170.0 / 500.0 - 0.7 * 10.0 / 800.0).epsilon(1e-6));
  CHECK(loop.delay_s == Approx(0.04).epsilon(1e-9));  // 3 ticks of transport delay + the ramp's period

  std::vector<double> hz;
  for (int order = 1; order <= 6; ++order) {
    const auto m = event_shuffle(p, at, order);
    REQUIRE(m);
    hz.push_back(m->mode.damped_freq_hz);
  }
  INFO("open loop " << open.damped_freq_hz << " Hz; orders 1-6: " << hz[0] << " " << hz[1] << " " << hz[2] << " "
                    << hz[3] << " " << hz[4] << " " << hz[5]);
  CHECK(std::abs(hz[5] / open.damped_freq_hz - 1.0) > 0.01);
  for (std::size_t k = 1; k < hz.size(); ++k) CHECK(std::abs(hz[k] / hz[5] - 1.0) < 1e-3);
}

TEST_CASE("torque loop: a pedal step on the steep map rings at the closed-loop shuffle within 1 %, not the open-loop",
          "[modal][loop]") {
  VehicleParams p = twin_test::vehicle();
  p.effects.tc_slip = false;  // held locked: the loop of the locked mode alone
  const PedalStep s = pedal_step(p, speed_mps, 120.0, 150.0, 3.0, 0.07);
  REQUIRE(s.osc.ok);
  EventPoint at = point(s.torque_nm, s.pedal);
  at.speed_mps = s.speed_mps;
  const auto closed = event_shuffle(p, at);
  REQUIRE(closed);
  const Mode open = open_loop(p, at);
  INFO("time domain " << s.osc.freq_hz << " Hz over " << s.osc.half_cycles << " half cycles at " << s.speed_mps * 3.6
                      << " km/h, " << closed->engine_rpm << " rpm, pedal " << s.pedal << "; closed loop "
                      << closed->mode.damped_freq_hz << " Hz, open loop " << open.damped_freq_hz << " Hz");
  CHECK(std::abs(s.osc.freq_hz / closed->mode.damped_freq_hz - 1.0) < 0.01);
  CHECK(std::abs(s.osc.freq_hz / open.damped_freq_hz - 1.0) > 0.01);
}
