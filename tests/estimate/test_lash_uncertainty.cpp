// Lash uncertainty (issue 8): a piecewise-linear contact law driven through a tip-in-like
// displacement with white speed noise of known rms; the reported per-event sigma against the
// observed scatter over many seeds, the 95 % coverage of the per-event interval, and the
// too_uncertain rejection. The per-gear interval: test_stats_intervals.cpp.
#include <catch2/catch.hpp>

#include "lash_loop.hpp"

using namespace lash_loop;

TEST_CASE("lash uncertainty: the per-event sigma matches the scatter over seeds", "[estimate][lash][sigma]") {
  for (double noise_rpm : {1.0, 3.0, 6.0}) {
    const Trials t = run(noise_rpm, 200);
    INFO("speed noise " << noise_rpm << " rpm per shaft: " << t.lash.size() << " ok, mean " << mean(t.lash)
                        << " scatter " << stddev(t.lash) << " mean sigma " << mean(t.sigma));
    REQUIRE(t.lash.size() >= 190);
    CHECK(mean(t.sigma) == Approx(stddev(t.lash)).epsilon(0.25));
    std::size_t covered = 0;
    for (std::size_t i = 0; i < t.lash.size(); ++i) {
      if (std::abs(t.lash[i] - lash_true_deg) <= 1.96 * t.sigma[i]) ++covered;
    }
    const double coverage = static_cast<double>(covered) / static_cast<double>(t.lash.size());
    INFO("per-event 95 % coverage " << coverage);
    CHECK(coverage >= 0.90);
    CHECK(coverage <= 0.98);
  }
}

TEST_CASE("lash uncertainty: an event whose noise is comparable to its lash is too_uncertain", "[estimate][lash]") {
  LashConfig c;
  c.max_rel_sigma = 0.02;  // 12 deg +- 0.24: 3 rpm noise gives ~0.75 deg
  const Trials strict = run(3.0, 20, c);
  CHECK(strict.not_ok == 20);
  LashEstimator est;
  REQUIRE(est.configure(c));
  const Synthetic s = synthetic(3.0, 7);
  const LashEstimate e = est.estimate({s.up, s.down, s.torque, s.trigger});
  CHECK(e.status == LashStatus::too_uncertain);
  CHECK(to_string(e.status) == "too_uncertain");
  CHECK(e.lash_sigma_deg > 0.02 * e.lash_deg);
  // Clean signals stay well inside the default limit and r² does not tell the two apart.
  const Trials loose = run(3.0, 20);
  CHECK(loose.not_ok == 0);
  c.max_rel_sigma = 0.0;
  CHECK_FALSE(est.configure(c));
}
