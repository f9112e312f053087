// The lock-up damper's friction in the linearisation: the modes (and so the truth files) are of
// the vehicle the simulator integrates, with damper_hysteresis on.
#include <catch2/catch.hpp>

#include <cmath>

#include "twin/modal.hpp"
#include "twin_helpers.hpp"

using namespace dl::twin;

TEST_CASE("with damper friction on, the time-domain shuffle matches the modal solution",
          "[twin][sim][modal][hysteresis]") {
  // Zero crossings of the TIS-plane relative speed after a torque step, as in test_sim.cpp's
  // check without friction. Before the Dahl tangent entered the linearisation the simulated
  // shuffle ran 1.2 % (3rd) to 4.2 % (6th) above it.
  VehicleParams p = twin_test::vehicle();
  p.effects.tc_slip = false;
  REQUIRE(p.effects.damper_hysteresis);
  REQUIRE(p.torque_converter.damper.hysteresis_torque_nm > 0.0);
  twin_test::check_time_response_matches_modal(p);
}

TEST_CASE("the damper friction stiffens the linearised shuffle only when it is on", "[twin][modal][hysteresis]") {
  VehicleParams on = twin_test::vehicle();
  VehicleParams off = on;
  off.effects.damper_hysteresis = false;
  VehicleParams soft = on;
  soft.torque_converter.damper.hysteresis_stiffness_nm_per_deg *= 0.5;
  VehicleParams none = on;
  none.torque_converter.damper.hysteresis_torque_nm = 0.0;
  for (int gear = 3; gear <= 6; ++gear) {
    INFO("gear " << gear);
    const double f_on = gear_modes(on, gear).ti.damped_freq_hz;
    const double f_off = gear_modes(off, gear).ti.damped_freq_hz;
    CHECK(f_on > f_off * 1.005);
    CHECK(gear_modes(soft, gear).ti.damped_freq_hz > f_off);
    CHECK(gear_modes(soft, gear).ti.damped_freq_hz < f_on);
    CHECK(gear_modes(none, gear).ti.damped_freq_hz == Approx(f_off).epsilon(1e-9));
  }
}
