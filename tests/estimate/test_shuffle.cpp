// Shuffle estimator: closed-form damped sinusoids (single cases, then bias and spread over many
// noisy trials), input errors, the allocation-free contract, and twin tip-ins / tip-outs in gears
// 3-6 against the modal damped frequency.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "alloc_counter.hpp"
#include "estimate/shuffle.hpp"
#include "twin_signals.hpp"

using namespace dl::estimate;

namespace {

constexpr double fs = 500.0;

struct Decay {
  double f_hz = 4.5, zeta = 0.1, amp = 20.0, phase = 0.3, trend_per_s = 40.0, noise = 1.0, t0_s = 0.2;
};

// 4 s after a trigger: a ramp (the forced part) up to t0_s, then the free decay, on a trend.
std::vector<double> decay(const Decay& d, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  const double wd = 2.0 * M_PI * d.f_hz;
  const double sigma = d.zeta * wd / std::sqrt(1.0 - d.zeta * d.zeta);
  std::vector<double> w(2000);
  for (std::size_t i = 0; i < w.size(); ++i) {
    const double t = static_cast<double>(i) / fs, td = t - d.t0_s;
    const double osc = td >= 0.0 ? d.amp * std::exp(-sigma * td) * std::cos(wd * td + d.phase)
                                 : d.amp * std::cos(d.phase) * t / d.t0_s;
    w[i] = 1500.0 + d.trend_per_s * t + osc + d.noise * n(rng);
  }
  return w;
}

ShuffleEstimator make(ShuffleMethod m = ShuffleMethod::pencil) {
  ShuffleEstimator e;
  ShuffleConfig c;
  c.method = m;
  REQUIRE(e.configure(c));
  return e;
}

struct Spread {
  double f_bias = 0.0, f_sd = 0.0, z_bias = 0.0, z_sd = 0.0;
  int failed = 0;
};

// Relative errors of frequency and damping over `trials` random phases, trends and onsets.
Spread trials(ShuffleEstimator& est, ShuffleMethod m, double f, double z, int trials, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> ef, ez;
  Spread s;
  for (int k = 0; k < trials; ++k) {
    Decay d;
    d.f_hz = f;
    d.zeta = z;
    d.phase = 2.0 * M_PI * u(rng);
    d.trend_per_s = 100.0 * (u(rng) - 0.5);
    d.t0_s = 0.1 + 0.2 * u(rng);
    const ShuffleEstimate e = est.estimate_with(m, decay(d, rng));
    if (!e.ok()) {
      ++s.failed;
      continue;
    }
    ef.push_back(e.freq_hz / f - 1.0);
    ez.push_back(e.zeta / z - 1.0);
  }
  const auto stat = [](const std::vector<double>& v, double& mean, double& sd) {
    mean = sd = 0.0;
    if (v.size() < 2) return;
    for (double x : v) mean += x;
    mean /= static_cast<double>(v.size());
    for (double x : v) sd += (x - mean) * (x - mean);
    sd = std::sqrt(sd / static_cast<double>(v.size() - 1));
  };
  stat(ef, s.f_bias, s.f_sd);
  stat(ez, s.z_bias, s.z_sd);
  return s;
}

}  // namespace

TEST_CASE("invalid settings are refused with a message", "[estimate][shuffle]") {
  ShuffleEstimator e;
  std::string_view why;
  ShuffleConfig c;
  c.band_low_hz = 9.0;
  CHECK_FALSE(e.configure(c, &why));
  CHECK(why.find("band") != std::string_view::npos);
  c = {};
  c.model_order = 5;
  CHECK_FALSE(e.configure(c, &why));
  CHECK(why.find("model_order") != std::string_view::npos);
  c = {};
  c.pencil_rate_hz = 10.0;
  CHECK_FALSE(e.configure(c, &why));
  CHECK_FALSE(e.configured());
  const std::vector<double> w(2000, 1.0);
  CHECK(e.estimate(w).status == ShuffleStatus::not_configured);
}

TEST_CASE("both methods recover a clean damped sinusoid on a trend", "[estimate][shuffle]") {
  ShuffleEstimator est = make();
  std::mt19937_64 rng(1);
  for (double f : {3.0, 4.5, 7.0}) {
    Decay d;
    d.f_hz = f;
    d.zeta = 0.08;
    d.noise = 0.2;
    const std::vector<double> w = decay(d, rng);
    for (ShuffleMethod m : {ShuffleMethod::peaks, ShuffleMethod::pencil}) {
      INFO(to_string(m) << " f " << f);
      const ShuffleEstimate e = est.estimate_with(m, w);
      REQUIRE(e.ok());
      CHECK(e.freq_hz == Approx(f).epsilon(m == ShuffleMethod::pencil ? 0.002 : 0.01));
      CHECK(e.zeta == Approx(0.08).epsilon(m == ShuffleMethod::pencil ? 0.05 : 0.25));
      CHECK(e.r2 > 0.5);
    }
    const ShuffleEstimate p = est.estimate(w);
    CHECK(p.amplitude ==
          Approx(d.amp * std::exp(-0.08 * 2.0 * M_PI * f / std::sqrt(1.0 - 0.0064) * (p.start_s - d.t0_s)))
              .epsilon(0.05));
    CHECK(p.start_s >= d.t0_s - 0.005);  // the scan found the free decay, not the ramp
    CHECK(p.order_spread < 0.01);
    // An onset hint moves the origin of the search; nothing before it is used.
    const ShuffleEstimate h = est.estimate(w, 150);
    REQUIRE(h.ok());
    CHECK(h.start_s >= 0.3);
    CHECK(h.freq_hz == Approx(f).epsilon(0.002));
  }
}

TEST_CASE("bias and spread over noisy trials: pencil within bounds, better than peaks", "[estimate][shuffle][trials]") {
  ShuffleEstimator est = make();
  std::printf("\nshuffle estimators, 60 noisy trials each (amplitude 20, noise rms 1, random phase/trend/onset)\n");
  std::printf(
      "  f_hz  zeta | peaks: fail  f bias   f sd  z bias   z sd | pencil: fail  f bias   f sd  z bias   z sd\n");
  std::uint64_t seed = 100;
  for (double f : {3.0, 4.5, 6.0}) {
    for (double z : {0.05, 0.1, 0.2}) {
      const Spread pk = trials(est, ShuffleMethod::peaks, f, z, 60, seed);
      const Spread pe = trials(est, ShuffleMethod::pencil, f, z, 60, seed++);
      std::printf(
          "  %4.1f  %4.2f |        %3d %+6.2f%% %5.2f%% %+6.1f%% %5.1f%% |         %3d %+6.2f%% %5.2f%% %+6.1f%% "
          "%5.1f%%\n",
          f, z, pk.failed, 100 * pk.f_bias, 100 * pk.f_sd, 100 * pk.z_bias, 100 * pk.z_sd, pe.failed, 100 * pe.f_bias,
          100 * pe.f_sd, 100 * pe.z_bias, 100 * pe.z_sd);
      INFO("f " << f << " zeta " << z);
      CHECK(pe.failed <= 1);
      CHECK(std::abs(pe.f_bias) < 0.005);
      CHECK(pe.f_sd < 0.02);
      CHECK(std::abs(pe.z_bias) < 0.05);
      CHECK(pe.z_sd < 0.10);
      // The dissertation's method: frequency and damping good at light damping only.
      if (z <= 0.1) {
        CHECK(std::abs(pk.f_bias) < 0.01);
        CHECK(std::abs(pk.z_bias) < 0.25);
      }
      CHECK(std::abs(pe.f_bias) + pe.f_sd <= std::abs(pk.f_bias) + pk.f_sd);
    }
  }
}

TEST_CASE("bad windows give a status, never NaN", "[estimate][shuffle]") {
  ShuffleEstimator est = make();
  std::mt19937_64 rng(2);
  std::vector<double> w = decay({}, rng);
  for (ShuffleMethod m : {ShuffleMethod::peaks, ShuffleMethod::pencil}) {
    INFO(to_string(m));
    std::vector<double> bad = w;
    bad[700] = std::nan("");
    CHECK(est.estimate_with(m, bad).status == ShuffleStatus::nonfinite_input);
    const std::vector<double> flat(2000, 1200.0);
    const ShuffleEstimate f = est.estimate_with(m, flat);
    CHECK_FALSE(f.ok());
    CHECK(std::isfinite(f.freq_hz));
    CHECK(est.estimate_with(m, std::vector<double>(w.begin(), w.begin() + 300)).status == ShuffleStatus::too_short);
    CHECK(est.estimate_with(m, std::span<const double>{}).status == ShuffleStatus::too_short);
  }
  // An oscillation outside the band is not reported as shuffle.
  Decay d;
  d.f_hz = 12.0;
  const ShuffleEstimate out = est.estimate(decay(d, rng));
  CHECK_FALSE(out.ok());
  // Pure noise: rejected in (nearly) every window.
  std::normal_distribution<double> n(0.0, 1.0);
  int accepted = 0;
  for (int k = 0; k < 20; ++k) {
    std::vector<double> noise(2000);
    for (double& v : noise) v = 1000.0 + n(rng);
    accepted += est.estimate(noise).ok() ? 1 : 0;
  }
  CHECK(accepted <= 1);
}

TEST_CASE("estimate() allocates nothing after configure()", "[estimate][shuffle][alloc]") {
  if (!est_test::counting()) {
    WARN("allocation counting unavailable under a sanitizer");
    return;
  }
  ShuffleEstimator est = make();
  std::mt19937_64 rng(3);
  const std::vector<double> w = decay({}, rng);
  const long before = est_test::allocations();
  double sink = 0.0;
  for (ShuffleMethod m : {ShuffleMethod::peaks, ShuffleMethod::pencil}) sink += est.estimate_with(m, w).freq_hz;
  sink += est.estimate(w, 150).freq_hz;
  sink += est.estimate(std::span<const double>(w).first(1100)).freq_hz;  // a shorter span
  const long after = est_test::allocations();
  CHECK(sink > 0.0);
  CHECK(after == before);
  // The counter does see allocations (the check above can fail).
  std::vector<double>* v = new std::vector<double>(10);
  CHECK(est_test::allocations() > after);
  delete v;
}

TEST_CASE("twin tip-in and tip-out in gears 3-6: shuffle against the modal damped frequency",
          "[estimate][shuffle][twin]") {
  // Truth: the twin's linearisation (locked converter, no damper friction, as the twin's own
  // modal-versus-time test). Signal: TIS speed measured as on the bus (tone wheel, 10 ms, DBC
  // resolution) on the 500 Hz grid, from the torque-demand step on.
  const dl::twin::VehicleParams p = est_test::locked_vehicle();
  ShuffleEstimator est = make();
  std::printf("\nshuffle vs twin truth (TIS speed, CAN-like), 3 sensor seeds per case\n");
  std::printf("  gear ev | truth f_hz  zeta | peaks f_hz   err    zeta   err | pencil f_hz   err    zeta   err\n");
  for (int gear = 3; gear <= 6; ++gear) {
    const dl::twin::GearModes modes = dl::twin::gear_modes(p, gear);
    for (bool tip_in : {true, false}) {
      const dl::twin::Mode& truth = tip_in ? modes.ti : modes.to;
      for (std::uint64_t seed = 1; seed <= 3; ++seed) {
        const est_test::TipRun run = est_test::tip(p, gear, tip_in, seed);
        const std::vector<double> w = est_test::after_trigger(run.measured.tis_rpm, run.trigger);
        const ShuffleEstimate pk = est.estimate_with(ShuffleMethod::peaks, w);
        const ShuffleEstimate pe = est.estimate(w);
        const auto err = [](double v, double t) { return 100.0 * (v / t - 1.0); };
        std::printf("  %4d %s | %10.3f %5.3f | %10.3f %+5.1f%% %6.3f %+4.0f%% | %11.3f %+5.1f%% %6.3f %+4.0f%%%s\n",
                    gear, tip_in ? "TI" : "TO", truth.damped_freq_hz, truth.zeta, pk.freq_hz,
                    err(pk.freq_hz, truth.damped_freq_hz), pk.zeta, err(pk.zeta, truth.zeta), pe.freq_hz,
                    err(pe.freq_hz, truth.damped_freq_hz), pe.zeta, err(pe.zeta, truth.zeta),
                    pk.ok() ? "" : " (peaks rejected)");
        INFO("gear " << gear << (tip_in ? " TI" : " TO") << " seed " << seed);
        REQUIRE(pe.ok());
        CHECK(std::abs(pe.freq_hz / truth.damped_freq_hz - 1.0) <= 0.02);
        CHECK(std::abs(pe.zeta / truth.zeta - 1.0) <= 0.25);
      }
    }
  }
}
