// test_lag.cpp — the speed-torque lag estimator on closed-form signals: a tip-in's torque step
// response ringing at 4.5 Hz, the relative speed its exact derivative over a stiffness delayed by a
// known tau, white noise on both at the analysis rate; a lash traverse inserted (the mask must keep
// it out); the per-recording median's interval coverage; the allocation-free contract.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "alloc_counter.hpp"
#include "estimate/lag.hpp"

namespace {

using dl::estimate::LagConfig;
using dl::estimate::LagEstimate;
using dl::estimate::LagEstimator;
using dl::estimate::LagStats;
using dl::estimate::LagStatus;
using dl::estimate::LagWindow;

constexpr double fs = 500.0;     // the pipeline's default grid
constexpr double freq_hz = 4.5;  // damped shuffle frequency
constexpr double zeta = 0.1;
constexpr double k_nm_per_deg = 30.0;  // TIS-plane series stiffness
constexpr double coast_nm = -40.0;     // TIS-plane torque before the tip-in
constexpr double drive_nm = 150.0;     // ... and after it
constexpr double step_s = 0.8;         // when the step response starts
constexpr double window_s = 3.0;

// Coast torque unloading linearly to zero, then the step response of a damped oscillator up to
// the drive torque; and the derivative of that.
constexpr double ramp_s = 0.3;  // the coast unloading before the step
double torque(double t) {
  if (t < step_s - ramp_s) return coast_nm;
  if (t < step_s) return coast_nm * (step_s - t) / ramp_s;
  const double wd = 2.0 * std::numbers::pi * freq_hz, sigma = zeta * wd / std::sqrt(1.0 - zeta * zeta);
  const double u = t - step_s;
  return drive_nm * (1.0 - std::exp(-sigma * u) * (std::cos(wd * u) + sigma / wd * std::sin(wd * u)));
}
double torque_rate(double t) {
  if (t < step_s - ramp_s) return 0.0;
  if (t < step_s) return -coast_nm / ramp_s;
  const double wd = 2.0 * std::numbers::pi * freq_hz, sigma = zeta * wd / std::sqrt(1.0 - zeta * zeta);
  const double u = t - step_s;
  return drive_nm * (sigma * sigma + wd * wd) / wd * std::exp(-sigma * u) * std::sin(wd * u);
}

struct Signals {
  std::vector<double> relative_rpm, torque_nm;
  std::size_t traverse_begin = 0, traverse_end = 0;
};

// Relative speed (rpm) = dT/dt / k (deg/s) / 6, `tau_s` late; noise rms in rpm and Nm. With a
// traverse: for 80 ms from the step the torque sits at zero while the free play is crossed at a
// half-sine relative speed (no spring there), then the ringing follows.
Signals make(double tau_s, double speed_noise_rpm, double torque_noise_nm, unsigned seed, bool traverse) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> unit(0.0, 1.0);
  const auto n = static_cast<std::size_t>(window_s * fs);
  const double traverse_s = traverse ? 0.08 : 0.0;
  // Time as the spring sees it: the ringing starts after the traverse.
  const auto spring_t = [&](double t) { return t < step_s ? t : (t < step_s + traverse_s ? step_s : t - traverse_s); };
  Signals s;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / fs;
    const double tq = t >= step_s && t < step_s + traverse_s ? 0.0 : torque(spring_t(t));
    const double tl = t - tau_s;  // the speed's sample describes this instant
    const double rel = tl >= step_s && tl < step_s + traverse_s
                           ? 60.0 * std::sin(std::numbers::pi * (tl - step_s) / traverse_s)  // the free travel
                           : torque_rate(spring_t(tl)) / k_nm_per_deg / 6.0;
    s.relative_rpm.push_back(rel + speed_noise_rpm * unit(rng));
    s.torque_nm.push_back(tq + torque_noise_nm * unit(rng));
  }
  if (traverse) {
    s.traverse_begin = static_cast<std::size_t>(step_s * fs);
    s.traverse_end = static_cast<std::size_t>((step_s + traverse_s) * fs);
  }
  return s;
}

LagEstimator configured() {
  LagEstimator e;
  LagConfig c;
  c.sample_rate_hz = fs;
  c.max_window_s = 4.0;
  REQUIRE(e.configure(c));
  return e;
}

LagEstimate run(LagEstimator& e, const Signals& s, bool masked) {
  LagWindow w;
  w.relative_rpm = s.relative_rpm;
  w.torque_nm = s.torque_nm;
  if (masked) {
    w.traverse_begin = s.traverse_begin;
    w.traverse_end = s.traverse_end;
  }
  return e.estimate(w);
}

}  // namespace

// Twenty events per lag: each one's error, and what the recording reports (the pooled median).
struct Trials {
  double bias_s = 0.0, rms_s = 0.0, worst_s = 0.0;
  int usable = 0;
  dl::estimate::LagSummary pooled{};
};

Trials trials(LagEstimator& e, double tau_s, double speed_noise_rpm, bool traverse, bool masked) {
  Trials t;
  LagStats stats;
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const LagEstimate r = run(e, make(tau_s, speed_noise_rpm, 1.0, seed, traverse), masked);
    if (!r.ok()) continue;
    ++t.usable;
    stats.add(r.lag_s);
    const double err = r.lag_s - tau_s;
    t.bias_s += err;
    t.rms_s += err * err;
    t.worst_s = std::max(t.worst_s, std::abs(err));
  }
  if (t.usable > 0) {
    t.bias_s /= t.usable;
    t.rms_s = std::sqrt(t.rms_s / t.usable);
  }
  t.pooled = stats.summary(5);
  return t;
}

TEST_CASE("lag: a known delay of the relative speed behind dT/dt is found within 0.5 ms", "[estimate][lag]") {
  LagEstimator e = configured();
  for (const double tau_s : {0.0, 0.0037, 0.005, -0.002}) {
    // Peak relative speed about 24 rpm, 2 rpm rms of white speed noise at 500 Hz (a TIS tone wheel
    // with 1 % edge error), 1 Nm rms on a 150 Nm step. Noise-limited: measured rms 0.47-0.49 ms
    // per event, bias under 0.05 ms (200 seeds).
    const Trials t = trials(e, tau_s, 2.0, false, false);
    INFO("tau " << tau_s * 1e3 << " ms: bias " << t.bias_s * 1e3 << " ms, rms " << t.rms_s * 1e3 << " ms, worst "
                << t.worst_s * 1e3 << " ms, pooled " << t.pooled.median_s * 1e3 << " ms [" << t.pooled.ci95_s.lo * 1e3
                << ", " << t.pooled.ci95_s.hi * 1e3 << "]");
    CHECK(t.usable == 20);
    CHECK(std::abs(t.bias_s) < 0.25e-3);
    CHECK(t.rms_s < 0.65e-3);
    CHECK(std::abs(t.pooled.median_s - tau_s) < 0.5e-3);
    REQUIRE(t.pooled.ci95_s.valid);
    CHECK(t.pooled.ci95_s.lo <= tau_s);
    CHECK(tau_s <= t.pooled.ci95_s.hi);
    // A quarter of that noise: every single event within 0.5 ms (measured worst 0.35 ms of 200).
    const Trials quiet = trials(e, tau_s, 0.5, false, false);
    INFO("quiet: worst " << quiet.worst_s * 1e3 << " ms");
    CHECK(quiet.usable == 20);
    CHECK(quiet.worst_s < 0.5e-3);
  }
}

TEST_CASE("lag: the traverse mask keeps the free travel out of the correlation", "[estimate][lag]") {
  LagEstimator e = configured();
  LagEstimator any;  // takes any peak, so the unmasked estimate gives a number to compare
  LagConfig c;
  c.sample_rate_hz = fs;
  c.min_correlation = 0.0;
  REQUIRE(any.configure(c));
  for (const double tau_s : {0.0, 0.0037, -0.002}) {
    const Trials masked = trials(e, tau_s, 2.0, true, true);
    const Trials unmasked = trials(e, tau_s, 2.0, true, false);
    INFO("tau " << tau_s * 1e3 << " ms: masked pooled " << masked.pooled.median_s * 1e3 << " ms (rms "
                << masked.rms_s * 1e3 << " ms); unmasked usable " << unmasked.usable << " of 20");
    CHECK(masked.usable == 20);
    CHECK(std::abs(masked.pooled.median_s - tau_s) < 0.5e-3);
    CHECK(masked.rms_s < 0.65e-3);
    CHECK(unmasked.usable < 20);
    // Noise-free: masked the lag is exact; unmasked the travel pulse, where dT/dt is zero, sinks
    // the correlation (measured 0.50) and drags the peak taken anyway (measured -0.33 ms).
    const Signals clean = make(tau_s, 0.0, 0.0, 1, true);
    const LagEstimate m = run(any, clean, true), u = run(any, clean, false);
    INFO("clean: masked " << (m.lag_s - tau_s) * 1e3 << " ms (c " << m.correlation << "), unmasked "
                          << (u.lag_s - tau_s) * 1e3 << " ms (c " << u.correlation << ")");
    CHECK(std::abs(m.lag_s - tau_s) < 0.05e-3);
    CHECK(m.correlation > 0.99);
    CHECK(std::abs(u.lag_s - tau_s) > 0.2e-3);
    CHECK(u.correlation < 0.7);
  }
}

TEST_CASE("lag: what is not usable says why", "[estimate][lag]") {
  LagEstimator e = configured();
  const Signals good = make(0.004, 2.0, 1.0, 7, false);
  SECTION("a lag beyond the search range is at its edge, not a number inside it") {
    CHECK(run(e, make(0.045, 2.0, 1.0, 7, false), false).status == LagStatus::at_search_edge);
  }
  SECTION("noise alone correlates weakly") {
    Signals s = good;
    std::mt19937_64 rng(3);
    std::normal_distribution<double> noise(0.0, 2.0);
    for (double& v : s.relative_rpm) v = noise(rng);
    CHECK(run(e, s, false).status == LagStatus::weak_correlation);
  }
  SECTION("a flat window has no motion") {
    Signals s = good;
    std::fill(s.relative_rpm.begin(), s.relative_rpm.end(), 3.0);
    CHECK(run(e, s, false).status == LagStatus::no_motion);
  }
  SECTION("a traverse covering nearly the whole window leaves too little contact") {
    LagWindow w{good.relative_rpm, good.torque_nm, 0, 0, 10, good.relative_rpm.size() - 10};
    CHECK(e.estimate(w).status == LagStatus::too_little_contact);
  }
  SECTION("input errors") {
    LagWindow w{good.relative_rpm, std::span<const double>(good.torque_nm).first(100)};
    CHECK(e.estimate(w).status == LagStatus::size_mismatch);
    Signals s = good;
    s.torque_nm[50] = NAN;
    CHECK(run(e, s, false).status == LagStatus::nonfinite_input);
    const std::vector<double> longer(2500, 0.0);
    CHECK(e.estimate({longer, longer}).status == LagStatus::too_long);
    LagEstimator none;
    CHECK(none.estimate({good.relative_rpm, good.torque_nm}).status == LagStatus::not_configured);
  }
  SECTION("bad settings are refused with a reason") {
    LagEstimator bad;
    LagConfig c;
    c.max_lag_s = 0.001;  // half a sample at 500 Hz
    std::string_view why;
    CHECK_FALSE(bad.configure(c, &why));
    CHECK(why.find("max_lag_s") != std::string_view::npos);
  }
}

TEST_CASE("lag: the pooled median's 95 % interval covers the true lag in about 95 % of recordings", "[estimate][lag]") {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> event(0.003, 0.0008);  // per-event lags around 3 ms
  for (const std::size_t n : {6UL, 12UL, 40UL}) {
    int covered = 0;
    constexpr int trials = 4000;
    for (int t = 0; t < trials; ++t) {
      LagStats s;
      for (std::size_t i = 0; i < n; ++i) s.add(event(rng));
      const auto sum = s.summary(5);
      // The screen may drop a value or two of six: too few left is no interval, counted as a miss.
      if (sum.ci95_s.valid && sum.ci95_s.lo <= 0.003 && 0.003 <= sum.ci95_s.hi) ++covered;
    }
    const double coverage = static_cast<double>(covered) / trials;
    INFO(n << " events: coverage " << coverage);
    CHECK(coverage > 0.93);
    CHECK(coverage < 0.985);
  }
  LagStats s;
  for (const double v : {0.001, 0.002, 0.003, 0.004}) s.add(v);
  CHECK_FALSE(s.summary(5).ci95_s.valid);  // below min_events: a median, no interval
  CHECK(s.summary(5).median_s == Approx(0.0025));
  CHECK_FALSE(s.add(NAN));
  CHECK(s.summary(5).stored == 4);
  s.add(0.0025);
  s.add(0.05);  // one wild event among six: screened out of the median and the interval
  const auto screened = s.summary(5);
  CHECK(screened.used == 5);
  CHECK(screened.median_s == Approx(0.0025));
  REQUIRE(screened.ci95_s.valid);
  CHECK(screened.ci95_s.hi < 0.005);
}

TEST_CASE("lag: estimate() allocates nothing after configure()", "[estimate][lag][alloc]") {
  if (!est_test::counting()) {
    WARN("allocation counting unavailable under a sanitizer");
    return;
  }
  LagEstimator e = configured();
  const Signals s = make(0.003, 2.0, 1.0, 5, true);
  LagStats stats;
  const long before = est_test::allocations();
  const LagEstimate r = run(e, s, true);
  stats.add(r.lag_s);
  const auto sum = stats.summary(1);
  CHECK(est_test::allocations() == before);
  CHECK(r.ok());
  CHECK(sum.stored == 1);
}
