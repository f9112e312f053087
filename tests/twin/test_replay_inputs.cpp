// The twin inputs a replay needs (issue 10 step 1): a torque request that bypasses the torque map
// and ramp limiter (a recorded one already shows them) but keeps the transport delay, and a
// lock-up state commanded from outside the TCM's schedule; both from a scenario file too.
#include <catch2/catch.hpp>

#include <string>

#include "config/param_table.hpp"
#include "twin/driver.hpp"
#include "twin/scenario.hpp"
#include "twin/simulator.hpp"
#include "twin_helpers.hpp"

using namespace dl::twin;

namespace {

// The ECU's request (limiter output) 25 ms after a step from 0 to 200 Nm given as `how`.
double request_after_step(bool as_request) {
  Simulator sim(twin_test::vehicle(), 4);
  sim.initialise(70.0 / 3.6, 0.0);
  if (as_request) {
    sim.set_torque_request(200.0);
  } else {
    sim.set_torque_demand(200.0);
  }
  sim.advance(0.025);
  return sim.observe().torque_request_nm;
}

}  // namespace

TEST_CASE("simulator: a torque request passes the ramp limiter untouched, the delay still acts", "[twin][replay]") {
  CHECK(request_after_step(true) == 200.0);
  // The same step as a demand is rate-limited: the lash band's 500 Nm/s for the first 45 Nm.
  CHECK(request_after_step(false) < 60.0);

  // Delivered torque follows the request only after the transport delay (torque_delay_s).
  const VehicleParams p = twin_test::vehicle();
  REQUIRE(p.effects.torque_delay);
  REQUIRE(p.engine.torque_delay_s >= 0.02);
  Simulator sim(p, 4);
  sim.initialise(70.0 / 3.6, 0.0);
  sim.set_torque_request(200.0);
  sim.advance(p.engine.torque_delay_s - 0.01);
  CHECK(sim.observe().engine_torque_nm < 5.0);
  sim.advance(0.3);
  CHECK(sim.observe().engine_torque_nm > 190.0);
  // A pedal ends the request: the map and limiter are back.
  sim.set_pedal(0.0);
  sim.advance(0.02);
  CHECK(sim.observe().torque_request_nm > 150.0);
}

TEST_CASE("simulator: the lock-up clutch follows an outside command over the schedule", "[twin][replay]") {
  const VehicleParams p = twin_test::vehicle();
  REQUIRE(p.effects.tc_slip);
  Simulator open(p, 4);
  open.initialise(70.0 / 3.6, 100.0);  // scheduled and locked here by the TCM's own schedule
  REQUIRE(open.observe().lockup_capacity_nm > 100.0);
  open.set_lockup_command(LockupCommand::open);
  open.advance(0.2);
  CHECK(open.observe().lockup_capacity_nm == 0.0);
  CHECK(open.observe().clutch == ClutchMode::slipping);

  // Below min_speed_kph the schedule would open it; applied keeps the capacity up.
  Simulator applied(p, 4);
  applied.initialise(15.0 / 3.6, 50.0);
  applied.set_lockup_command(LockupCommand::applied);
  applied.advance(0.5);
  CHECK(applied.observe().lockup_capacity_nm > 40.0);
  Simulator scheduled(p, 4);
  scheduled.initialise(15.0 / 3.6, 50.0);
  scheduled.advance(0.5);
  CHECK(scheduled.observe().lockup_capacity_nm == 0.0);
}

TEST_CASE("scenario: request profiles and a lock-up schedule load and drive the driver", "[twin][replay]") {
  const std::string text =
      "name: r\nduration_s: 5\ngear: 4\nstart_speed_kph: 60\n"
      "profile: {type: request, t_s: [0, 1, 2], value: [0, 150, 150]}\n"
      "lockup_schedule: [{t_s: 0, applied: true}, {t_s: 2.5, applied: false}]\n";
  const ScenarioRun run = load_scenario_text(text, "r.yaml", twin_test::vehicle());
  REQUIRE(run.scenario.profile);
  CHECK(run.scenario.profile->torque);
  CHECK(run.scenario.profile->request);
  REQUIRE(run.scenario.lockup_schedule.size() == 2);
  Driver d(run.scenario);
  const DriverCommand early = d.update(1.0, 0.01, 16.0, 10.0);
  CHECK(early.request_mode);
  CHECK(early.torque_nm == 150.0);
  CHECK(early.lockup == LockupCommand::applied);
  CHECK(d.update(3.0, 0.01, 16.0, 30.0).lockup == LockupCommand::open);

  try {
    (void)load_scenario_text(
        "name: r\nprofile: {type: request, t_s: [0, 1], value: [0, 1]}\n"
        "lockup_schedule: [{t_s: 2, applied: true}, {t_s: 1, applied: maybe}]\n",
        "bad.yaml", twin_test::vehicle());
    FAIL("loaded");
  } catch (const dl::config::ConfigError& e) {
    CHECK(std::string(e.what()).find("bad.yaml:3: lockup_schedule[1].applied: expected true or false") !=
          std::string::npos);
  }
}
