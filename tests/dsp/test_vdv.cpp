// test_vdv.cpp — VDV (Eq. 20), TOSSd (Eq. 21) and TWVDV (Eq. 22) against an independent
// numpy/scipy implementation and closed-form cases.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <random>
#include <string>

#include "dsp/vdv.hpp"
#include "golden_io.hpp"

using namespace dl::dsp;

namespace {

double rel(double got, double want) { return std::abs(got - want) / std::abs(want); }

// "# fs_hz=500 tire_radius_m=0.39 ..." -> the value after key=.
double header_value(const std::string& path, const std::string& key) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  const auto at = line.find(key + "=");
  REQUIRE(at != std::string::npos);
  return std::stod(line.substr(at + key.size() + 1));
}

}  // namespace

TEST_CASE("sliding VDV equals the numpy window sums exactly on the same weighted signal") {
  const test::Csv sig = test::read_csv(test::golden_path("vdv_signals.csv"));
  const test::Csv win = test::read_csv(test::golden_path("vdv_windows.csv"));
  const auto aw = sig.numbers("accel_wk_ref");
  const auto first = win.numbers("first_sample");
  const auto want = win.numbers("vdv_ref");
  SlidingVdv v;
  REQUIRE(v.configure({500.0, 1.5, 0.75}));
  CHECK(v.window_samples() == 750);
  CHECK(v.hop_samples() == 188);
  std::size_t k = 0;
  double worst = 0.0;
  for (double a : aw) {
    if (!v.process(a)) continue;
    REQUIRE(k < want.size());
    CHECK(static_cast<double>(v.last().first_sample) == first[k]);
    CHECK(v.last().valid());
    worst = std::max(worst, rel(v.last().vdv, want[k]));
    ++k;
  }
  CHECK(k == want.size());
  std::printf("SlidingVdv vs numpy on the same weighted signal: max relative difference %.2e\n", worst);
  CHECK(worst < 1e-9);
}

TEST_CASE("VDV, TOSSd VDV and TWVDV from raw signals agree with the independent python chain within 0.5 %") {
  const std::string sig_path = test::golden_path("vdv_signals.csv");
  const test::Csv sig = test::read_csv(sig_path);
  const test::Csv win = test::read_csv(test::golden_path("vdv_windows.csv"));
  const auto accel = sig.numbers("accel_g");
  const auto torque = sig.numbers("torque_nm");
  const auto toss = sig.numbers("toss_rpm");
  const auto want_a = win.numbers("vdv_accel");
  const auto want_t = win.numbers("vdv_torque");
  const auto want_p = win.numbers("twvdv_product");
  const auto want_g = win.numbers("twvdv_geometric");
  const auto want_x = win.numbers("vdv_tossd_g");

  TwvdvMeter tw;
  REQUIRE(tw.configure(TwvdvConfig{}));  // defaults: 500 Hz, 1.5 s, 75 %, Wk, Eq. 22, per sample
  VdvMeter tossd_vdv;
  REQUIRE(tossd_vdv.configure({500.0, 1.5, 0.75}, IsoWeighting::wk));
  TossdEstimator tossd;
  REQUIRE(tossd.configure({header_value(sig_path, "fs_hz"), header_value(sig_path, "tire_radius_m"),
                           header_value(sig_path, "final_drive"), header_value(sig_path, "eff")}));

  double worst_a = 0, worst_t = 0, worst_p = 0, worst_g = 0, worst_x = 0;
  std::size_t k = 0, kx = 0;
  for (std::size_t i = 0; i < accel.size(); ++i) {
    if (tw.process(accel[i], torque[i])) {
      const TwvdvWindow& w = tw.last();
      REQUIRE(k < want_a.size());
      CHECK(w.valid);
      CHECK(w.twvdv == w.twvdv_product);  // Eq. 22 is the default form
      worst_a = std::max(worst_a, rel(w.vdv_accel, want_a[k]));
      worst_t = std::max(worst_t, rel(w.vdv_torque, want_t[k]));
      worst_p = std::max(worst_p, rel(w.twvdv_product, want_p[k]));
      worst_g = std::max(worst_g, rel(w.twvdv_geometric, want_g[k]));
      ++k;
    }
    if (tossd_vdv.process(tossd.process_g(toss[i]))) {
      REQUIRE(kx < want_x.size());
      worst_x = std::max(worst_x, rel(tossd_vdv.last().vdv, want_x[kx]));
      ++kx;
    }
  }
  CHECK(k == want_a.size());
  CHECK(kx == want_x.size());
  std::printf(
      "VDV chain vs independent python (exact Annex A response by FFT), max relative difference: VDV accel "
      "%.3f %%, torque dose %.3f %%, TWVDV product %.3f %%, TWVDV geometric %.3f %%, TOSSd VDV %.3f %%\n",
      100 * worst_a, 100 * worst_t, 100 * worst_p, 100 * worst_g, 100 * worst_x);
  CHECK(worst_a < 0.005);
  CHECK(worst_t < 0.005);
  CHECK(worst_p < 0.005);
  CHECK(worst_g < 0.005);
  CHECK(worst_x < 0.005);
}

TEST_CASE("white noise up to Nyquist: the Wk VDV agrees with the exact analogue weighting within 0.5 %") {
  const test::Csv sig = test::read_csv(test::golden_path("vdv_signals.csv"));
  const test::Csv win = test::read_csv(test::golden_path("vdv_windows.csv"));
  const auto white = sig.numbers("white_g");
  const auto want = win.numbers("vdv_white");
  VdvMeter m;
  REQUIRE(m.configure({500.0, 1.5, 0.75}, IsoWeighting::wk));
  std::size_t k = 0;
  double worst = 0.0;
  for (double v : white) {
    if (!m.process(v)) continue;
    REQUIRE(k < want.size());
    worst = std::max(worst, rel(m.last().vdv, want[k]));
    ++k;
  }
  CHECK(k == want.size());
  std::printf("Wk VDV of white noise to Nyquist vs exact analogue weighting: max relative difference %.3f %%\n",
              100 * worst);
  CHECK(worst < 0.005);
}

TEST_CASE("closed forms: a constant and a sine") {
  SlidingVdv v;
  REQUIRE(v.configure({500.0, 1.5, 0.5}));
  double got = 0.0;
  for (int i = 0; i < 750; ++i) {
    if (v.process(0.2)) got = v.last().vdv;
  }
  CHECK(got == Approx(0.2 * std::pow(1.5, 0.25)).epsilon(1e-12));  // (a^4 T)^(1/4)

  // A sine of amplitude A over whole periods: mean of sin^4 is 3/8.
  SlidingVdv s;
  REQUIRE(s.configure({1000.0, 2.0, 0.0}));
  double vdv = 0.0;
  for (int i = 0; i < 2000; ++i) {
    if (s.process(0.7 * std::sin(2.0 * std::numbers::pi * 5.0 * i / 1000.0))) vdv = s.last().vdv;
  }
  CHECK(vdv == Approx(0.7 * std::pow(2.0 * 3.0 / 8.0, 0.25)).epsilon(1e-9));
}

TEST_CASE("windows start every hop and the running sum does not drift") {
  SlidingVdv v;
  REQUIRE(v.configure({500.0, 1.5, 0.75}));
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<double> x(1'000'000);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = noise(rng) * (i % 50'000 < 25'000 ? 1e-3 : 10.0);
  std::uint64_t windows = 0;
  double worst = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!v.process(x[i])) continue;
    REQUIRE(v.last().first_sample == windows * 188);
    ++windows;
    if (windows % 97 == 0) {  // spot checks against a direct sum
      double sum = 0.0;
      for (std::size_t j = v.last().first_sample; j <= i; ++j) sum += std::pow(x[j], 4);
      worst = std::max(worst, rel(v.last().vdv, std::pow(sum / 500.0, 0.25)));
    }
  }
  CHECK(windows == (x.size() - 750) / 188 + 1);
  CHECK(worst < 1e-12);
}

TEST_CASE("non-finite samples invalidate only the windows that contain them") {
  SlidingVdv v;
  REQUIRE(v.configure({100.0, 1.0, 0.5}));  // 100 samples, hop 50
  std::vector<VdvWindow> out;
  for (int i = 0; i < 400; ++i) {
    const double a = i == 120 ? std::numeric_limits<double>::quiet_NaN() : 0.1;
    if (v.process(a)) out.push_back(v.last());
  }
  REQUIRE(out.size() == 7);  // windows start at 0, 50, ..., 300
  for (const VdvWindow& w : out) {
    const bool contains = w.first_sample <= 120 && 120 < w.first_sample + w.samples;
    CHECK(w.valid() == !contains);
    CHECK(std::isfinite(w.vdv));
  }
  TwvdvMeter tw;
  TwvdvConfig cfg;
  cfg.vdv = {100.0, 1.0, 0.5};
  REQUIRE(tw.configure(cfg));
  int invalid = 0, windows = 0;
  for (int i = 0; i < 400; ++i) {
    const double tq = i == 250 ? std::numeric_limits<double>::infinity() : 100.0 + i;
    if (tw.process(0.05 * std::sin(i * 0.3), tq)) {
      ++windows;
      invalid += tw.last().valid ? 0 : 1;
      CHECK(std::isfinite(tw.last().twvdv));
    }
  }
  CHECK(windows == 7);
  CHECK(invalid == 2);  // the windows starting at 200 and 250 hold sample 250
}

TEST_CASE("both TWVDV forms are reported and the configured one is selected") {
  TwvdvConfig cfg;
  cfg.vdv = {500.0, 1.5, 0.0};
  cfg.form = TwvdvForm::geometric_mean_code;
  TwvdvMeter tw;
  REQUIRE(tw.configure(cfg));
  bool got = false;
  for (int i = 0; i < 750; ++i) {
    const double t = i / 500.0;
    got = tw.process(0.1 * std::sin(2 * std::numbers::pi * 3.0 * t), 200.0 * std::sin(2 * std::numbers::pi * 4.0 * t));
  }
  REQUIRE(got);
  const TwvdvWindow& w = tw.last();
  CHECK(w.twvdv == w.twvdv_geometric);
  CHECK(w.twvdv_product == Approx(w.vdv_accel * w.vdv_torque).epsilon(1e-15));
  CHECK(w.twvdv_geometric == Approx(std::sqrt(w.vdv_accel * w.vdv_torque)).epsilon(1e-15));

  // per_second scales the torque difference by fs, so the torque dose scales by fs as well.
  TwvdvConfig per_s = cfg;
  per_s.torque_difference = TorqueDifference::per_second;
  TwvdvMeter tw2;
  REQUIRE(tw2.configure(per_s));
  for (int i = 0; i < 750; ++i) {
    const double t = i / 500.0;
    (void)tw2.process(0.1 * std::sin(2 * std::numbers::pi * 3.0 * t), 200.0 * std::sin(2 * std::numbers::pi * 4.0 * t));
  }
  CHECK(tw2.last().vdv_torque == Approx(500.0 * w.vdv_torque).epsilon(1e-9));
}

TEST_CASE("TOSSd follows Eq. 21 and flags bad input") {
  TossdEstimator e;
  REQUIRE(e.configure({500.0, 0.4, 4.0, 0.95}));
  CHECK(e.process_mps2(1000.0) == 0.0);  // first sample: no difference yet
  // 1 rpm per sample at 500 Hz = 500 rpm/s at the output; wheel = /4; * 2 pi r eff / 60.
  const double want = 2.0 * std::numbers::pi * 0.4 * 0.95 * 500.0 / (60.0 * 4.0);
  CHECK(e.process_mps2(1001.0) == Approx(want).epsilon(1e-12));
  CHECK(e.process_g(1002.0) == Approx(want / standard_gravity_mps2).epsilon(1e-12));
  CHECK(e.process_mps2(std::numeric_limits<double>::quiet_NaN()) == 0.0);
  CHECK(e.nonfinite_inputs() == 1);
  CHECK(e.process_mps2(2000.0) == 0.0);  // re-primed: no jump across the bad sample
  TossdEstimator bad;
  CHECK_FALSE(bad.configure({500.0, 0.4, 0.0, 1.0}));
  CHECK_FALSE(bad.valid());
  SlidingVdv v;
  CHECK_FALSE(v.configure({500.0, 1.5, 1.0}));
  CHECK_FALSE(v.configure({0.0, 1.5, 0.5}));
  CHECK_FALSE(v.process(1.0));
}
