// Incremental statistics: Welford against a two-pass reference, P² against the exact median, the
// online 2-sigma rule against injected outliers, companions gated on the primary value.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "estimate/stats.hpp"

using namespace dl::estimate;

namespace {

struct TwoPass {
  double mean = 0.0, std = 0.0;
};
TwoPass two_pass(const std::vector<double>& v) {
  TwoPass r;
  for (double x : v) r.mean += x;
  r.mean /= static_cast<double>(v.size());
  for (double x : v) r.std += (x - r.mean) * (x - r.mean);
  r.std = std::sqrt(r.std / static_cast<double>(v.size() - 1));
  return r;
}

double exact_median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

TEST_CASE("Welford equals a two-pass reference, also on a large offset", "[estimate][stats]") {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  for (double offset : {0.0, 1e6}) {
    std::vector<double> v;
    Welford w;
    for (int i = 0; i < 5000; ++i) {
      v.push_back(offset + 3.0 * n(rng));
      w.add(v.back());
    }
    const TwoPass ref = two_pass(v);
    CHECK(w.count() == 5000);
    CHECK(w.mean() == Approx(ref.mean).epsilon(1e-14));
    CHECK(w.stddev() == Approx(ref.std).epsilon(1e-9));
  }
  Welford one;
  one.add(4.0);
  CHECK(one.variance() == 0.0);
}

TEST_CASE("P2 median tracks the exact median, exact below five values", "[estimate][stats]") {
  P2Quantile q;
  CHECK(q.value() == 0.0);
  for (double x : {5.0, 1.0, 3.0}) q.add(x);
  CHECK(q.value() == 3.0);
  q.add(10.0);
  CHECK(q.value() == Approx(4.0));  // (3 + 5) / 2

  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(2.0, 0.5);
  std::exponential_distribution<double> e(1.0);
  for (int dist = 0; dist < 2; ++dist) {
    P2Quantile m;
    std::vector<double> v;
    for (int i = 0; i < 20000; ++i) {
      v.push_back(dist == 0 ? n(rng) : e(rng));
      m.add(v.back());
    }
    CHECK(std::abs(m.value() - exact_median(v)) < 0.01);
  }
}

TEST_CASE("2-sigma rule: injected outliers rejected, good data kept at the normal rate", "[estimate][stats]") {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(5.0, 0.1);
  RobustStats s;
  std::vector<double> good;
  int outliers_rejected = 0;
  // An outlier inside the warm-up, then one every 50 values, alternating sides, 10 sigma out.
  s.add(n(rng));
  s.add(6.0);  // warm-up outlier
  for (int i = 0; i < 3; ++i) {
    good.push_back(n(rng));
    s.add(good.back());
  }
  for (int i = 1; i <= 2000; ++i) {
    if (i % 50 == 0) {
      outliers_rejected += s.add(i % 100 == 0 ? 6.0 : 4.0) == AddResult::rejected ? 1 : 0;
      continue;
    }
    good.push_back(n(rng));
    s.add(good.back());
  }
  const StatsSummary sum = s.summary();
  CHECK(outliers_rejected == 40);
  // 40 injected + the warm-up one + the good values beyond 2 sigma (4.55 % of a normal).
  const double good_rejected = static_cast<double>(sum.rejected - 41);
  const double rate = good_rejected / static_cast<double>(good.size());
  INFO("good values rejected: " << rate * 100.0 << " %");
  CHECK(rate > 0.025);
  CHECK(rate < 0.07);  // uncorrected for the truncation it would drift to ~16 %
  CHECK(sum.mean == Approx(5.0).margin(0.01));
  CHECK(sum.median == Approx(5.0).margin(0.01));
  CHECK(s.gate_sigma() == Approx(0.1).epsilon(0.1));
  CHECK(sum.n + sum.rejected == 2000 - 40 + 5 + 40);
}

TEST_CASE("warm-up screening removes an early outlier that would open the gate", "[estimate][stats]") {
  RobustStats s({2.0, 5});
  for (double x : {1.00, 1.02, 50.0, 0.98, 1.01}) CHECK(s.add(x) == AddResult::pending);
  StatsSummary sum = s.summary();
  CHECK(sum.rejected == 1);
  CHECK(sum.n == 4);
  CHECK(sum.mean == Approx(1.0025));
  CHECK(s.add(1.5) == AddResult::rejected);
  CHECK(s.add(1.01) == AddResult::accepted);
  // Identical warm-up values (MAD = 0): the outlier among them still goes.
  RobustStats q({2.0, 5});
  for (double x : {5.0, 5.0, 5.0, 5.0, 100.0}) q.add(x);
  CHECK(q.summary().rejected == 1);
  CHECK(q.summary().mean == 5.0);
}

TEST_CASE("a tight cluster is not shredded by the gate: its sigma has a relative floor", "[estimate][stats]") {
  // Eleven 6th-gear tip-ins of the rough set on engine speed, Hz: scatter 0.12 %. On the raw
  // scatter the 2-sigma gate (after a 0.04 % warm-up spread) rejected six of them.
  const std::vector<double> f{5.552, 5.552, 5.543, 5.544, 5.553, 5.544, 5.547, 5.541, 5.549, 5.549, 5.550};
  RobustStats s;  // default floor 0.2 % of the mean
  for (double x : f) CHECK(s.add(x) != AddResult::rejected);
  CHECK(s.summary().n == f.size());
  CHECK(s.add(5.55 * 1.02) == AddResult::rejected);  // 2 % off is still an outlier
  RobustStatsConfig none;
  none.min_gate_rel = 0.0;
  RobustStats raw(none);
  std::size_t rejected = 0;
  for (double x : f) rejected += raw.add(x) == AddResult::rejected ? 1U : 0U;
  CHECK(rejected >= 3);  // what the floor is for
}

TEST_CASE("non-finite values are counted and ignored, settings are clamped", "[estimate][stats]") {
  RobustStats s;
  CHECK(s.add(std::nan("")) == AddResult::nonfinite);
  CHECK(s.add(INFINITY) == AddResult::nonfinite);
  CHECK(s.summary().nonfinite == 2);
  CHECK(s.summary().n == 0);
  RobustStats t;
  CHECK_FALSE(t.configure({0.5, 40}));
  CHECK(t.configure({2.0, 5}));
}

TEST_CASE("companions follow the primary value's acceptance", "[estimate][stats]") {
  LashStats l;
  for (int i = 0; i < 20; ++i) l.add(14.0 + 0.01 * (i % 5), 0.5, 100.0, 80.0);
  CHECK(l.add(30.0, 0.5, 5000.0, 5000.0) == AddResult::rejected);
  const LashStatsSummary s = l.summary();
  CHECK(s.lash_deg.rejected == 1);
  CHECK(s.k_drive_nm_per_deg.mean == Approx(100.0));
  CHECK(s.k_coast_nm_per_deg.mean == Approx(80.0));
  // A non-finite companion makes the whole entry non-finite.
  CHECK(l.add(14.0, 0.5, std::nan(""), 80.0) == AddResult::nonfinite);
  CHECK(l.add(14.0, 0.0, 100.0, 80.0) == AddResult::nonfinite);  // no uncertainty: no weight
}

TEST_CASE("tables are per gear and event type, gears outside 1..10 are refused", "[estimate][stats]") {
  EstimateTables t;
  t.configure({});
  for (int i = 0; i < 6; ++i) {
    CHECK(t.add_shuffle(3, EventKind::tip_in, 3.4 + 0.01 * i, 0.12, 10.0));
    CHECK(t.add_shuffle(3, EventKind::tip_out, 3.3, 0.11, 8.0));
  }
  AddResult r{};
  CHECK(t.add_lash(4, 12.0, 0.5, 90.0, 85.0, &r));
  CHECK(r == AddResult::pending);
  CHECK_FALSE(t.add_shuffle(0, EventKind::tip_in, 3.0, 0.1, 1.0));
  CHECK_FALSE(t.add_lash(11, 1.0, 1.0, 1.0, 1.0));
  CHECK(t.shuffle(3, EventKind::tip_in).freq_hz.n == 6);
  CHECK(t.shuffle(3, EventKind::tip_in).freq_hz.mean == Approx(3.425));
  CHECK(t.shuffle(3, EventKind::tip_out).freq_hz.mean == Approx(3.3));
  CHECK(t.shuffle(4, EventKind::tip_in).freq_hz.n == 0);
  CHECK(t.lash(4).lash_deg.n == 1);
  CHECK(t.shuffle(12, EventKind::tip_in).freq_hz.n == 0);
}
