// Per-gear intervals (issue 8): the lash figure's 95 % interval over synthetic gears, the MAD
// screen over all stored values, the weighted mean and Birge ratio by hand, the fixed history, and
// the shuffle frequency / damping interval's coverage on normal samples.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <vector>

#include "estimate/stats.hpp"
#include "lash_loop.hpp"

using namespace lash_loop;

TEST_CASE("lash uncertainty: the per-gear 95 % interval covers the truth in 90-98 % of trials",
          "[estimate][lash][sigma]") {
  // 200 gears of 6 events each at 3 rpm per shaft: the weighted mean's interval against 12 deg.
  LashEstimator est;
  REQUIRE(est.configure({}));
  std::size_t covered = 0, trials = 0;
  std::uint64_t seed = 1000;
  for (int trial = 0; trial < 200; ++trial) {
    LashStats stats;
    for (int k = 0; k < 6; ++k) {
      const Synthetic s = synthetic(3.0, ++seed);
      const LashEstimate e = est.estimate({s.up, s.down, s.torque, s.trigger});
      if (e.ok()) stats.add(e.lash_deg, e.lash_sigma_deg, e.k_drive_nm_per_deg, e.k_coast_nm_per_deg);
    }
    const LashStatsSummary sum = stats.summary();
    REQUIRE(sum.lash_ci95_deg.valid);
    ++trials;
    if (sum.lash_ci95_deg.lo <= lash_true_deg && lash_true_deg <= sum.lash_ci95_deg.hi) ++covered;
  }
  const double coverage = static_cast<double>(covered) / static_cast<double>(trials);
  INFO("per-gear coverage " << coverage);
  // The half-width max(1.96 s_int, t(n-1) s_ext) over-covers by construction at small n: with
  // exact per-event sigmas and six normal values it covers 97.7 % (98.3 % with sigmas 10 % high;
  // numpy, 40000 trials), so the upper bound is looser than for the per-event interval. The
  // lower bound is the honesty test; the upper one catches sigmas inflated by half (~100 %).
  CHECK(coverage >= 0.90);
  CHECK(coverage <= 0.995);
}

TEST_CASE("lash stats: the MAD screen keeps a clean sample and drops a planted outlier anywhere", "[estimate][stats]") {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<double> clean;
  for (int i = 0; i < 12; ++i) clean.push_back(10.0 + 2.0 * n(rng));  // 20 % scatter, as with tone-wheel noise
  LashStats all;
  for (double x : clean) all.add(x, 2.0, 30.0, 20.0);
  CHECK(all.summary().lash_deg.n == clean.size());
  CHECK(all.summary().lash_deg.rejected == 0);
  for (std::size_t at : {std::size_t{0}, std::size_t{6}, clean.size()}) {
    INFO("outlier at " << at);
    std::vector<double> v = clean;
    v.insert(v.begin() + static_cast<std::ptrdiff_t>(at), 40.0);
    LashStats s;
    for (double x : v) s.add(x, 2.0, 30.0, 20.0);
    const LashStatsSummary sum = s.summary();
    CHECK(sum.lash_deg.rejected == 1);
    CHECK(sum.lash_deg.n == clean.size());
    CHECK(sum.lash_deg.mean == Approx(mean(clean)).epsilon(1e-12));  // equal weights: the plain mean
  }
}

TEST_CASE("lash stats: weights, Birge ratio and the fixed-size history", "[estimate][stats]") {
  LashStats s;
  s.add(10.0, 1.0, 30.0, 20.0);
  // One value: 1.96 sigma around it.
  CHECK(s.summary().lash_ci95_deg.lo == Approx(10.0 - 1.959964));
  s.add(12.0, 2.0, 30.0, 20.0);
  const LashStatsSummary two = s.summary();
  // Weights 1 and 1/4: mean (10 + 12 / 4) / 1.25 = 10.4; s_int = 1 / sqrt(1.25).
  CHECK(two.lash_deg.mean == Approx(10.4));
  CHECK(two.internal_sigma_deg == Approx(1.0 / std::sqrt(1.25)));
  // chi2 = 0.4^2 + 1.6^2 / 4 = 0.8, Birge sqrt(0.8); external t(1) * s_int * 0.894 > 1.96 s_int.
  CHECK(two.birge_ratio == Approx(std::sqrt(0.8)));
  CHECK(two.lash_ci95_deg.half_width() == Approx(12.706205 * two.internal_sigma_deg * std::sqrt(0.8)));
  // The history keeps the last 64; older values are overwritten, counted.
  LashStats h;
  for (int i = 0; i < 100; ++i) h.add(i < 36 ? 50.0 : 10.0, 1.0, 30.0, 20.0);
  const LashStatsSummary hs = h.summary();
  CHECK(hs.stored == LashStats::lash_capacity);
  CHECK(hs.evicted == 36);
  CHECK(hs.lash_deg.mean == Approx(10.0));
}

TEST_CASE("shuffle stats: the 95 % interval of the mean covers the centre of normal samples", "[estimate][stats]") {
  for (std::uint64_t n_events : {std::uint64_t{3}, std::uint64_t{8}, std::uint64_t{30}}) {
    std::mt19937_64 rng(11 + n_events);
    std::normal_distribution<double> f(3.4, 0.05), z(0.12, 0.02);
    std::size_t covered_f = 0, covered_z = 0;
    const int trials = 400;
    for (int t = 0; t < trials; ++t) {
      ShuffleStats s;
      for (std::uint64_t i = 0; i < n_events; ++i) s.add(f(rng), z(rng), 1.0);
      const ShuffleStatsSummary sum = s.summary();
      const Interval fi = sum.freq_ci95_hz, zi = sum.zeta_ci95;
      REQUIRE(fi.valid);
      if (fi.lo <= 3.4 && 3.4 <= fi.hi) ++covered_f;
      if (zi.lo <= 0.12 && 0.12 <= zi.hi) ++covered_z;
    }
    INFO(n_events << " events: coverage f " << covered_f << " zeta " << covered_z << " of " << trials);
    CHECK(static_cast<double>(covered_f) >= 0.90 * trials);
    CHECK(static_cast<double>(covered_f) <= 0.98 * trials);
    CHECK(static_cast<double>(covered_z) >= 0.90 * trials);
    CHECK(static_cast<double>(covered_z) <= 0.98 * trials);
  }
  ShuffleStats one;
  one.add(3.4, 0.1, 1.0);
  CHECK_FALSE(one.summary().freq_ci95_hz.valid);
  // A planted outlier does not reach the interval.
  ShuffleStats planted;
  for (double f : {3.40, 3.41, 3.39, 3.40, 3.42, 3.38, 9.0}) planted.add(f, 0.1, 1.0);
  CHECK(planted.summary().freq_ci95_hz.hi < 3.43);
  CHECK(t975(0) == Approx(1.959964));
  CHECK(t975(1) == Approx(12.706205));
  CHECK(t975(40) == Approx(2.021075).epsilon(1e-4));  // scipy.stats.t.ppf(0.975, 40)
  CHECK(t975(200) == Approx(1.971896).epsilon(1e-4));
}
