// Lash uncertainty (issue 8): a piecewise-linear contact law driven through a tip-in-like
// displacement with white speed noise of known rms; the reported per-event sigma against the
// observed scatter over many seeds, the 95 % coverage of the per-event interval, and the
// too_uncertain rejection. The per-gear interval: test_stats_intervals.cpp.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdio>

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

namespace {

// The synthetic loop with its downstream speed replaced by a count per 10 ms cycle: edges of
// `count_deg` (TIS plane) counted over each cycle, the speed sitting at the cycle's middle (its
// latency compensated) and interpolated onto the grid, as the pipeline's resampler does.
std::vector<double> counted(const std::vector<double>& down_rpm, double count_deg, double phase_deg) {
  const std::size_t per_cycle = static_cast<std::size_t>(lash_loop::fs * 0.01);
  std::vector<double> angle(down_rpm.size() + 1, phase_deg);  // deg, at the sample edges
  for (std::size_t i = 0; i < down_rpm.size(); ++i) angle[i + 1] = angle[i] + 6.0 * down_rpm[i] / lash_loop::fs;
  std::vector<double> mid_t, speed;
  for (std::size_t k = 0; (k + 1) * per_cycle < angle.size(); ++k) {
    const double n0 = std::floor(angle[k * per_cycle] / count_deg);
    const double n1 = std::floor(angle[(k + 1) * per_cycle] / count_deg);
    mid_t.push_back((static_cast<double>(k) + 0.5) * static_cast<double>(per_cycle));
    speed.push_back((n1 - n0) * count_deg / 6.0 / 0.01);
  }
  std::vector<double> out(down_rpm.size());
  for (std::size_t i = 0; i < out.size(); ++i) {
    const double x = static_cast<double>(i);
    std::size_t k = 0;
    while (k + 2 < mid_t.size() && mid_t[k + 1] <= x) ++k;
    const double f = std::clamp((x - mid_t[k]) / (mid_t[k + 1] - mid_t[k]), 0.0, 1.0);
    out[i] = (1.0 - f) * speed[k] + f * speed[k + 1];
  }
  return out;
}

}  // namespace

TEST_CASE("lash uncertainty: a counted downstream speed adds count / sqrt 6, and that covers its error",
          "[estimate][lash][sigma]") {
  // A 40-tooth ring gear counted over 10 ms, seen at the TIS plane through a 1.77 gear and a 3.55
  // axle, is 56 deg a count; here 3 deg against the loop's 12 deg lash, so the loop stays one.
  const double count_deg = 3.0;
  LashConfig c;
  c.max_rel_sigma = 10.0;  // keep every estimate: the test is about their scatter
  LashEstimator est;
  REQUIRE(est.configure(c));
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> phase(0.0, count_deg);
  const Synthetic s = synthetic(Law{});
  std::vector<double> err, sigma;
  for (int k = 0; k < 40; ++k) {
    const std::vector<double> down = counted(s.down, count_deg, phase(rng));
    LashWindow w{s.up, down, s.torque, s.trigger};
    w.downstream_count_deg = count_deg;
    const LashEstimate e = est.estimate(w);
    if (!e.ok()) continue;
    CHECK(e.count_sigma_deg == Approx(count_deg / std::sqrt(6.0)));
    CHECK(e.lash_sigma_deg >= e.count_sigma_deg);
    err.push_back(e.lash_deg - lash_loop::lash_true_deg);
    sigma.push_back(e.lash_sigma_deg);
    w.downstream_count_deg = 0.0;  // the same window, its count not declared: no count term
    CHECK(est.estimate(w).count_sigma_deg == 0.0);
  }
  // A count also bends the short coast line: some phases fail a region check (poor_fit,
  // stiffness_out_of_range, no_drive_contact: 9 of 40 here), which is a status, not a wrong value.
  REQUIRE(err.size() >= 25);
  std::size_t within = 0;
  for (std::size_t i = 0; i < err.size(); ++i) within += std::abs(err[i]) <= 2.0 * sigma[i] ? 1U : 0U;
  std::printf(
      "\ncounted downstream (%.1f deg a count): %zu estimates, rms error %.2f deg, mean sigma %.2f deg, "
      "%zu within 2 sigma\n",
      count_deg, err.size(), std::sqrt(lash_loop::mean([&] {
        std::vector<double> sq;
        for (double x : err) sq.push_back(x * x);
        return sq;
      }())),
      lash_loop::mean(sigma), within);
  CHECK(static_cast<double>(within) >= 0.9 * static_cast<double>(err.size()));
}
