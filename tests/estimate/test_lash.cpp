// Lash estimator: a piecewise-linear contact law with known lash and stiffnesses driven through a
// tip-in-like displacement, input errors, the allocation-free contract, and twin tip-ins in gears
// 3-6 against the twin's total lash at the TIS plane.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "alloc_counter.hpp"
#include "estimate/lash.hpp"
#include "lash_loop.hpp"
#include "twin_signals.hpp"

using namespace dl::estimate;
using lash_loop::fs;
using lash_loop::Law;
using lash_loop::Synthetic;
using lash_loop::synthetic;

namespace {

LashEstimator make() {
  LashEstimator e;
  REQUIRE(e.configure({}));
  return e;
}

}  // namespace

TEST_CASE("lash: invalid settings are refused with a message", "[estimate][lash]") {
  LashEstimator e;
  std::string_view why;
  LashConfig c;
  c.coast_to = 0.95;
  CHECK_FALSE(e.configure(c, &why));
  CHECK(why.find("coast_to") != std::string_view::npos);
  c = {};
  c.k_min_nm_per_deg = 2000.0;
  CHECK_FALSE(e.configure(c, &why));
  c = {};
  c.lowpass_hz = 300.0;
  CHECK_FALSE(e.configure(c, &why));
  CHECK(e.estimate({}).status == LashStatus::not_configured);
}

TEST_CASE("lash: a piecewise-linear contact law gives back its lash and stiffnesses", "[estimate][lash]") {
  LashEstimator est = make();
  for (const Law& law : {Law{}, Law{8.0, 45.0, 40.0, -60.0, 200.0}, Law{16.0, 12.0, 11.0, -30.0, 90.0}}) {
    INFO("lash " << law.lash_deg << " kd " << law.k_drive << " kc " << law.k_coast);
    const Synthetic s = synthetic(law);
    const LashEstimate e = est.estimate({s.up, s.down, s.torque, s.trigger});
    REQUIRE(e.ok());
    // The low-pass rounds the sharp corner where the synthetic torque starts to unload, which
    // tilts the short coast line a little; the drive line is long and exact.
    CHECK(e.lash_deg == Approx(law.lash_deg).epsilon(0.02));
    CHECK(e.k_drive_nm_per_deg == Approx(law.k_drive).epsilon(0.02));
    CHECK(e.k_coast_nm_per_deg == Approx(law.k_coast).epsilon(0.10));
    CHECK(e.coast.r2 > 0.99);
    CHECK(e.drive.r2 > 0.99);
    CHECK(e.pre_torque_nm == Approx(law.pre_nm).epsilon(0.01));
    CHECK(e.coast.end <= e.reversal);
    CHECK(e.drive.begin > e.reversal);
    CHECK(est.displacement_deg().size() == s.up.size());
  }
}

TEST_CASE("lash: a torque offset is removed, noise costs little", "[estimate][lash]") {
  LashEstimator est = make();
  Law law;
  law.offset_nm = 6.0;
  law.torque_noise_nm = 2.0;
  law.speed_noise_rpm = 0.2;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    INFO("seed " << seed);
    const Synthetic s = synthetic(law, seed);
    const LashEstimate e = est.estimate({s.up, s.down, s.torque, s.trigger});
    REQUIRE(e.ok());
    CHECK(e.torque_offset_nm == Approx(6.0).margin(1.5));
    CHECK(e.lash_deg == Approx(law.lash_deg).epsilon(0.03));
    CHECK(e.k_drive_nm_per_deg == Approx(law.k_drive).epsilon(0.05));
    CHECK(e.k_coast_nm_per_deg == Approx(law.k_coast).epsilon(0.20));  // 14 samples of coast line, 2 Nm noise
  }
}

TEST_CASE("lash: bad windows give a status", "[estimate][lash]") {
  LashEstimator est = make();
  const Synthetic s = synthetic({});
  std::vector<double> shorter(s.up.begin(), s.up.end() - 1);
  CHECK(est.estimate({shorter, s.down, s.torque, s.trigger}).status == LashStatus::size_mismatch);
  std::vector<double> bad = s.torque;
  bad[400] = INFINITY;
  CHECK(est.estimate({s.up, s.down, bad, s.trigger}).status == LashStatus::nonfinite_input);
  CHECK(est.displacement_deg().empty());
  // The trigger too close to the start: not enough history before the reversal.
  const std::vector<double> cut_up(s.up.begin() + 200, s.up.end()), cut_down(s.down.begin() + 200, s.down.end()),
      cut_tq(s.torque.begin() + 200, s.torque.end());
  CHECK(est.estimate({cut_up, cut_down, cut_tq, s.trigger - 200}).status == LashStatus::too_short);
  // No torque reversal: a steady coast.
  const std::vector<double> coast(s.torque.size(), -40.0), same(s.up.size(), 3000.0);
  CHECK(est.estimate({same, same, coast, s.trigger}).status == LashStatus::no_reversal);
  // Already in drive before the event: no coast contact to fit.
  Synthetic d = synthetic({});
  for (double& t : d.torque) t = std::max(t, 20.0);
  d.torque[s.trigger + 30] = -1.0;  // a glitch makes a reversal
  const LashEstimate e = est.estimate({d.up, d.down, d.torque, d.trigger});
  CHECK_FALSE(e.ok());
  CHECK(std::isfinite(e.lash_deg));
}

TEST_CASE("lash: estimate() allocates nothing after configure()", "[estimate][lash][alloc]") {
  if (!est_test::counting()) {
    WARN("allocation counting unavailable under a sanitizer");
    return;
  }
  LashEstimator est = make();
  const Synthetic s = synthetic({});
  const long before = est_test::allocations();
  const LashEstimate e = est.estimate({s.up, s.down, s.torque, s.trigger});
  CHECK(est_test::allocations() == before);
  CHECK(e.ok());
}

TEST_CASE("lash: twin tip-ins in gears 3-6 against the twin's total lash", "[estimate][lash][twin]") {
  // Upstream TIS, downstream the differential (ring) speed times gear ratio and final drive,
  // torque the prop-shaft bridge divided by the gear ratio (TIS plane); all as on the bus
  // (tone wheels at 10 ms, DBC resolution, bridge noise) on the 500 Hz grid. The window starts
  // 0.5 s before the torque-demand step.
  LashEstimator est = make();
  std::printf("\nlash vs twin truth (TIS plane), CAN-like signals\n");
  std::printf("  vehicle gear seed | truth lash  k_drive k_coast | lash     err   k_drive k_coast  r2 c/d\n");
  for (int locked = 1; locked >= 0; --locked) {
    const dl::twin::VehicleParams p = locked ? est_test::locked_vehicle() : est_test::vehicle();
    for (int gear = 3; gear <= 6; ++gear) {
      for (std::uint64_t seed = 1; seed <= 3; ++seed) {
        const est_test::TipRun run = est_test::tip(p, gear, true, seed, 3.0);
        const std::vector<double> down = run.diff_at_tis(run.measured);
        const std::size_t a = run.trigger - 250, b = run.trigger + 750;
        const auto cut = [&](const std::vector<double>& v) {
          return std::vector<double>(v.begin() + static_cast<std::ptrdiff_t>(a),
                                     v.begin() + static_cast<std::ptrdiff_t>(b));
        };
        const std::vector<double> up = cut(run.measured.tis_rpm), dn = cut(down);
        std::vector<double> tq = cut(run.measured.prop_nm);
        for (double& t : tq) t /= run.ratio;
        const LashEstimate e = est.estimate({up, dn, tq, run.trigger - a});
        std::printf("  %-7s %4d %4d | %10.2f %8.1f %7.1f | %6.2f %+6.1f%% %7.1f %7.1f  %.2f/%.2f %s\n",
                    locked ? "locked" : "default", gear, static_cast<int>(seed), run.lash_tis_deg,
                    run.k_drive_tis_nm_per_deg, run.k_coast_tis_nm_per_deg, e.lash_deg,
                    100.0 * (e.lash_deg / run.lash_tis_deg - 1.0), e.k_drive_nm_per_deg, e.k_coast_nm_per_deg,
                    e.coast.r2, e.drive.r2, e.ok() ? "" : std::string(to_string(e.status)).c_str());
        INFO((locked ? "locked" : "default") << " gear " << gear << " seed " << seed);
        REQUIRE(e.ok());
        CHECK(std::abs(e.lash_deg / run.lash_tis_deg - 1.0) <= 0.10);
        // Dynamic loading against the static series stiffness: the drive line is long and
        // close; the coast line is short (the unloading takes ~50 ms) and noisier.
        CHECK(std::abs(e.k_drive_nm_per_deg / run.k_drive_tis_nm_per_deg - 1.0) <= 0.20);
        CHECK(std::abs(e.k_coast_nm_per_deg / run.k_coast_tis_nm_per_deg - 1.0) <= 0.30);
      }
    }
  }
}
