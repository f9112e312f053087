// FRF (Welch H1 + coherence): against scipy's welch/csd/coherence on golden vectors, pooled TI
// windows against the same scipy result, a closed-form second-order system driven by noise, and
// refused input.
#include <catch2/catch.hpp>

#include <cmath>
#include <complex>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "estimate/frf.hpp"

using namespace dl::estimate;

namespace {

const std::string golden_dir = std::string(DRIVELINE_SOURCE_DIR) + "/tests/estimate/golden/";

// A CSV of numbers with '#' comment lines and one header line.
std::vector<std::vector<double>> read_csv(const std::string& path) {
  std::ifstream in(path);
  INFO(path);
  REQUIRE(in.good());
  std::vector<std::vector<double>> rows;
  std::string line;
  bool header = true;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header) {
      header = false;
      continue;
    }
    std::vector<double> row;
    std::stringstream s(line);
    std::string cell;
    while (std::getline(s, cell, ',')) row.push_back(std::stod(cell));
    rows.push_back(std::move(row));
  }
  return rows;
}

struct Golden {
  std::vector<double> x, y;
  std::vector<std::vector<double>> spectra;  // f, pxx, pyy, pxy_re, pxy_im, cxy, h1_re, h1_im
};

const Golden& golden() {
  static const Golden g = [] {
    Golden r;
    for (const auto& row : read_csv(golden_dir + "frf_signals.csv")) {
      r.x.push_back(row.at(1));
      r.y.push_back(row.at(2));
    }
    r.spectra = read_csv(golden_dir + "frf_spectra.csv");
    return r;
  }();
  return g;
}

FrfConfig golden_config() {
  FrfConfig c;
  c.sample_rate_hz = 500.0;
  c.segment_length = 512;
  c.overlap_samples = 256;
  return c;
}

bool close(std::complex<double> a, std::complex<double> b, double rel) { return std::abs(a - b) <= rel * std::abs(b); }

// Every bin of `r` equals scipy's golden spectra (rows f, pxx, pyy, pxy_re, pxy_im, cxy, h1_re,
// h1_im) to `rel`, relative; by default the whole-signal ones.
void check_against_scipy(const FrfResult& r, double rel, const std::vector<std::vector<double>>* spectra = nullptr) {
  const auto& s = spectra != nullptr ? *spectra : golden().spectra;
  REQUIRE(r.freq_hz.size() == s.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < s.size(); ++k) {
    const auto& g = s[k];
    INFO("bin " << k << " f " << g[0] << " Hz");
    CHECK(r.freq_hz[k] == Approx(g[0]).epsilon(1e-12));
    CHECK(close(r.pxx[k], g[1], rel));
    CHECK(close(r.pyy[k], g[2], rel));
    CHECK(close(r.pxy[k], {g[3], g[4]}, rel));
    CHECK(close(r.coherence[k], g[5], rel));
    CHECK(close(r.h1[k], {g[6], g[7]}, rel));
    worst = std::max(worst,
                     std::abs(r.h1[k] - std::complex<double>(g[6], g[7])) / std::abs(std::complex<double>(g[6], g[7])));
  }
  WARN("worst H1 relative error against scipy: " << worst);
}

// x -> y through a second-order system K w0^2 / (s^2 + 2 zeta w0 s + w0^2), bilinear with the
// frequency prewarped at w0, so that the digital response at f0 is exactly the analogue one:
// H(j w0) = -j K / (2 zeta): |H| = K / (2 zeta), phase -90 deg.
struct Resonance {
  double b0, b1, b2, a1, a2;
  Resonance(double f0_hz, double zeta, double gain, double fs_hz) {
    const double w0 = 2.0 * std::numbers::pi * f0_hz;
    const double c = w0 / std::tan(w0 / (2.0 * fs_hz));
    const double a0 = c * c + 2.0 * zeta * w0 * c + w0 * w0;
    b0 = gain * w0 * w0 / a0;
    b1 = 2.0 * b0;
    b2 = b0;
    a1 = (2.0 * w0 * w0 - 2.0 * c * c) / a0;
    a2 = (c * c - 2.0 * zeta * w0 * c + w0 * w0) / a0;
  }
  std::vector<double> filter(const std::vector<double>& x) const {
    std::vector<double> y(x.size());
    double x1 = 0, x2 = 0, y1 = 0, y2 = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      y[i] = b0 * x[i] + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
      x2 = x1;
      x1 = x[i];
      y2 = y1;
      y1 = y[i];
    }
    return y;
  }
  std::complex<double> response(double f_hz, double fs_hz) const {
    const std::complex<double> z1 = std::polar(1.0, -2.0 * std::numbers::pi * f_hz / fs_hz);  // z^-1
    return (b0 + b1 * z1 + b2 * z1 * z1) / (1.0 + a1 * z1 + a2 * z1 * z1);
  }
};

std::vector<double> white_noise(std::size_t n, double sigma, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> d(0.0, sigma);
  std::vector<double> v(n);
  for (auto& s : v) s = d(rng);
  return v;
}

double phase_deg(std::complex<double> h) { return std::arg(h) * 180.0 / std::numbers::pi; }

}  // namespace

TEST_CASE("frf: one window equals scipy welch/csd/coherence to 1e-6", "[frf]") {
  const Golden& g = golden();
  REQUIRE(g.x.size() == 4096);
  FrfAccumulator acc;
  std::string_view error;
  REQUIRE(acc.configure(golden_config(), &error));
  CHECK(acc.add(g.x, g.y) == 15);  // (4096 - 256) / 256 segments, scipy's count
  const FrfResult r = acc.result();
  CHECK(r.segments == 15);
  CHECK(r.windows == 1);
  check_against_scipy(r, 1e-6);
}

TEST_CASE("frf: pooled windows average their segments, weighted by segment count", "[frf]") {
  // scipy's segments of the 4096 samples start at k * 256, k = 0..14. The window [0, 2304) holds
  // exactly k = 0..7 (8 segments), the window [2048, 4096) exactly k = 8..14 (7 segments), so the
  // two windows together hold the same 15 segments and their pooled average must equal scipy on
  // the whole signal: Pooled = (8 P_a + 7 P_b) / 15. The plain mean of the two windows' own
  // averages, (P_a + P_b) / 2, would not.
  const Golden& g = golden();
  const std::span<const double> x(g.x), y(g.y);
  FrfAccumulator acc;
  REQUIRE(acc.configure(golden_config()));
  CHECK(acc.add(x.subspan(0, 2304), y.subspan(0, 2304)) == 8);
  CHECK(acc.add(x.subspan(2048), y.subspan(2048)) == 7);
  const FrfResult pooled = acc.result();
  CHECK(pooled.windows == 2);
  CHECK(pooled.segments == 15);
  check_against_scipy(pooled, 1e-6);

  // The same through the per-gear table; another gear stays empty.
  FrfTable table;
  REQUIRE(table.configure(golden_config()));
  CHECK(table.add(4, x.subspan(2048), y.subspan(2048)) == 7);
  CHECK(table.add(4, x.subspan(0, 2304), y.subspan(0, 2304)) == 8);
  REQUIRE(table.gear(4) != nullptr);
  check_against_scipy(table.gear(4)->result(), 1e-6);
  REQUIRE(table.gear(3) != nullptr);
  CHECK(table.gear(3)->result().segments == 0);

  // A window's segments weigh by their number: the mean of the two windows' own results is off.
  FrfAccumulator a, b;
  REQUIRE(a.configure(golden_config()));
  REQUIRE(b.configure(golden_config()));
  a.add(x.subspan(0, 2304), y.subspan(0, 2304));
  b.add(x.subspan(2048), y.subspan(2048));
  const FrfResult ra = a.result(), rb = b.result();
  for (std::size_t k = 0; k < pooled.pxx.size(); ++k) {
    const double weighted = (8.0 * ra.pxx[k] + 7.0 * rb.pxx[k]) / 15.0;
    CHECK(pooled.pxx[k] == Approx(weighted).epsilon(1e-12));
  }
}

TEST_CASE("frf: two unequal windows off the segment grid equal scipy's per-window results pooled by segment count",
          "[frf]") {
  // frf_pooled.csv: scipy on [0, 1500) (4 segments) and [1700, 4096) (8 segments) separately,
  // combined as (4 P_a + 8 P_b) / 12 in numpy (see make_golden.py).
  const Golden& g = golden();
  const auto pooled = read_csv(golden_dir + "frf_pooled.csv");
  const std::span<const double> x(g.x), y(g.y);
  FrfAccumulator acc;
  REQUIRE(acc.configure(golden_config()));
  CHECK(acc.add(x.subspan(0, 1500), y.subspan(0, 1500)) == 4);
  CHECK(acc.add(x.subspan(1700), y.subspan(1700)) == 8);
  check_against_scipy(acc.result(), 1e-6, &pooled);
}

TEST_CASE("frf: a second-order system driven by noise gives its closed-form response", "[frf]") {
  // f0 on a bin (41 fs / n), zeta 0.1 like the shuffle mode, gain 2e-3 g/Nm. Long segments so the
  // half-power bandwidth (2 zeta f0 = 1 Hz) spans 8 bins and the impulse response (time constant
  // 1 / (zeta w0) = 0.32 s) is short against a segment (8.2 s).
  constexpr double fs = 500.0;
  FrfConfig c;
  c.sample_rate_hz = fs;
  c.segment_length = 4096;
  c.overlap_samples = 2048;
  const double f0 = 41.0 * fs / 4096.0;
  const double zeta = 0.1, gain = 2e-3;
  const Resonance sys(f0, zeta, gain, fs);
  const std::vector<double> x = white_noise(200000, 50.0, 7);
  const std::vector<double> y = sys.filter(x);
  FrfAccumulator acc;
  REQUIRE(acc.configure(c));
  REQUIRE(acc.add(x, y) > 90);
  const FrfResult r = acc.result();
  REQUIRE(r.freq_hz[41] == Approx(f0));
  INFO("|H1(f0)| " << std::abs(r.h1[41]) << " truth " << gain / (2 * zeta) << "; phase " << phase_deg(r.h1[41])
                   << " deg; coherence " << r.coherence[41]);
  CHECK(std::abs(r.h1[41]) == Approx(gain / (2.0 * zeta)).epsilon(0.02));
  CHECK(phase_deg(r.h1[41]) == Approx(-90.0).margin(2.0));
  // The peak of |H1| at the resonance bin or a neighbour (the damped peak sits 1 % below f0).
  std::size_t peak = 1;
  for (std::size_t k = 1; k < r.freq_hz.size(); ++k)
    if (std::abs(r.h1[k]) > std::abs(r.h1[peak])) peak = k;
  CHECK(std::abs(static_cast<double>(peak) - 41.0) <= 1.0);
  // Over 1-20 Hz, against the exact digital response; coherence near 1 without noise. What
  // keeps it below 1 is leakage: the response to input from before a segment's start (and the
  // Hann window's resolution, 1.5 bins against the 8-bin peak) is not in the segment's x. Both
  // are largest at the resonance, where the phase turns fastest: scipy.signal.coherence on the
  // same system gives 0.980 there (numpy noise), and the |H1| resolution bias -(1/3)(Be/Br)^2
  // with Be = 1.5 fs/n, Br = 2 zeta f0 is -1.1 %.
  double worst_mag = 0.0, worst_deg = 0.0, min_coh = 1.0, min_coh_off = 1.0;
  for (std::size_t k = 0; k < r.freq_hz.size(); ++k) {
    if (r.freq_hz[k] < 1.0 || r.freq_hz[k] > 20.0) continue;
    const std::complex<double> h = sys.response(r.freq_hz[k], fs);
    worst_mag = std::max(worst_mag, std::abs(std::abs(r.h1[k]) - std::abs(h)) / std::abs(h));
    worst_deg = std::max(worst_deg, std::abs(phase_deg(r.h1[k] / h)));
    min_coh = std::min(min_coh, r.coherence[k]);
    if (std::abs(r.freq_hz[k] - f0) > 2.0) min_coh_off = std::min(min_coh_off, r.coherence[k]);
  }
  INFO("1-20 Hz: worst |H1| error " << 100 * worst_mag << " %, phase " << worst_deg << " deg, min coherence " << min_coh
                                    << ", " << min_coh_off << " more than 2 Hz from f0");
  CHECK(worst_mag <= 0.03);
  CHECK(worst_deg <= 2.0);
  CHECK(min_coh >= 0.97);
  CHECK(min_coh_off >= 0.995);

  // Output noise: H1 stays unbiased (the noise is uncorrelated with x) while the coherence
  // drops to the signal's share of the output power.
  std::vector<double> noisy = y;
  const std::vector<double> n = white_noise(y.size(), 0.02, 11);
  for (std::size_t i = 0; i < y.size(); ++i) noisy[i] += n[i];
  FrfAccumulator acc_noisy;
  REQUIRE(acc_noisy.configure(c));
  acc_noisy.add(x, noisy);
  const FrfResult rn = acc_noisy.result();
  CHECK(std::abs(rn.h1[41]) == Approx(gain / (2.0 * zeta)).epsilon(0.03));
  // Expected coherence: Syy_signal / (Syy_signal + Snn), Snn = 2 sigma^2 / fs (one-sided white),
  // compared as a mean over 8-12 Hz (33 bins) because one bin's estimate scatters by ~0.03 at
  // ~100 overlapped segments.
  double measured = 0.0, expected = 0.0;
  int bins = 0;
  for (std::size_t k = 0; k < r.freq_hz.size(); ++k) {
    if (r.freq_hz[k] < 8.0 || r.freq_hz[k] > 12.0) continue;
    const double sig = std::norm(sys.response(r.freq_hz[k], fs)) * r.pxx[k];
    expected += sig / (sig + 2.0 * 0.02 * 0.02 / fs);
    measured += rn.coherence[k];
    ++bins;
  }
  measured /= bins;
  expected /= bins;
  INFO("noisy: |H1(f0)| " << std::abs(rn.h1[41]) << "; mean coherence 8-12 Hz " << measured << " expected "
                          << expected);
  CHECK(measured == Approx(expected).margin(0.03));
  CHECK(measured < 0.9);
}

TEST_CASE("frf: bad input is refused and counted by cause, bad settings are refused with a message", "[frf]") {
  std::string_view error;
  FrfAccumulator acc;
  const std::vector<double> ok(1024, 1.0);
  CHECK(acc.add(ok, ok) == 0);
  CHECK(acc.last_reject() == FrfReject::not_configured);

  FrfConfig c = golden_config();
  c.segment_length = 4;
  CHECK_FALSE(acc.configure(c, &error));
  CHECK(error.find("segment length") != std::string_view::npos);
  c = golden_config();
  c.overlap_samples = 512;
  CHECK_FALSE(acc.configure(c, &error));
  CHECK(error.find("overlap") != std::string_view::npos);
  c = golden_config();
  c.sample_rate_hz = std::numeric_limits<double>::quiet_NaN();
  CHECK_FALSE(acc.configure(c, &error));
  CHECK(error.find("sample rate") != std::string_view::npos);
  c.sample_rate_hz = 0.0;
  CHECK_FALSE(acc.configure(c, &error));

  REQUIRE(acc.configure(golden_config(), &error));
  // A failed reconfiguration keeps the working one and its sums.
  const std::vector<double> x = white_noise(2048, 1.0, 3);
  CHECK(acc.add(x, x) == 7);
  c.sample_rate_hz = -1.0;
  CHECK_FALSE(acc.configure(c, &error));
  CHECK(acc.segments() == 7);
  CHECK(acc.config().sample_rate_hz == 500.0);

  const std::vector<double> short_window(511, 0.0);
  CHECK(acc.add(short_window, short_window) == 0);
  CHECK(acc.last_reject() == FrfReject::too_short);
  const std::vector<double> other(2047, 0.0);
  CHECK(acc.add(x, other) == 0);
  CHECK(acc.last_reject() == FrfReject::mismatched);
  std::vector<double> bad = x;
  bad[1000] = std::numeric_limits<double>::quiet_NaN();
  CHECK(acc.add(x, bad) == 0);
  CHECK(acc.last_reject() == FrfReject::nonfinite);
  bad[1000] = std::numeric_limits<double>::infinity();
  CHECK(acc.add(bad, x) == 0);
  CHECK(acc.rejected_windows() == 4);
  CHECK(acc.rejected(FrfReject::too_short) == 1);
  CHECK(acc.rejected(FrfReject::mismatched) == 1);
  CHECK(acc.rejected(FrfReject::nonfinite) == 2);
  CHECK(to_string(FrfReject::nonfinite) == "non-finite sample");
  // Refused windows left the result untouched: still the one good window.
  const FrfResult r = acc.result();
  CHECK(r.windows == 1);
  CHECK(r.segments == 7);
  for (double v : r.coherence) CHECK((std::isfinite(v) && v >= 0.0 && v <= 1.0 + 1e-12));

  FrfTable table;
  CHECK(table.add(3, x, x) == 0);  // not configured
  CHECK(table.gear(3) == nullptr);
  CHECK(table.rejected_gear() == 1);
  REQUIRE(table.configure(golden_config()));  // starts the count afresh
  CHECK(table.add(0, x, x) == 0);
  CHECK(table.add(11, x, x) == 0);
  CHECK(table.rejected_gear() == 2);
  CHECK(table.gear(11) == nullptr);
  CHECK_FALSE(table.configure(c, &error));
  CHECK(error.find("sample rate") != std::string_view::npos);

  acc.reset();
  CHECK(acc.result().segments == 0);
  CHECK(acc.rejected_windows() == 0);
}
