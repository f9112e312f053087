// test_filters.cpp — Butterworth / Chebyshev II designs and the SOS filter against scipy golden
// vectors, plus properties that hold for any design.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <random>
#include <vector>

#include "dsp/iir_design.hpp"
#include "dsp/sos.hpp"
#include "golden_io.hpp"

using namespace dl::dsp;

namespace {

nlohmann::json load_filters() {
  std::ifstream in(test::golden_path("filters.json"));
  REQUIRE(in.good());
  return nlohmann::json::parse(in);
}

FilterSpec spec_of(const nlohmann::json& c) {
  FilterSpec s;
  s.family = c.at("family") == "butterworth" ? FilterFamily::butterworth : FilterFamily::chebyshev2;
  const std::string band = c.at("band");
  s.band = band == "lowpass" ? FilterBand::lowpass : band == "highpass" ? FilterBand::highpass : FilterBand::bandpass;
  s.order = c.at("order");
  s.sample_rate_hz = c.at("fs");
  s.edge_hz = c.at("edges")[0];
  if (s.band == FilterBand::bandpass) s.edge_high_hz = c.at("edges")[1];
  s.stopband_atten_db = c.at("rs");
  return s;
}

double rel_err(double got, double want) { return std::abs(got - want) / std::max(1.0, std::abs(want)); }

double max_rel_err(const std::vector<double>& got, const std::vector<double>& want) {
  REQUIRE(got.size() == want.size());
  double m = 0.0;
  for (std::size_t i = 0; i < got.size(); ++i) m = std::max(m, rel_err(got[i], want[i]));
  return m;
}

std::vector<double> coeffs_of(const SosCoefficients& sos) {
  std::vector<double> out;
  for (const Biquad& s : sos.view()) {
    for (double v : {s.b0, s.b1, s.b2, 1.0, s.a1, s.a2}) out.push_back(v);
  }
  return out;
}

std::vector<double> stream(SosFilter& f, const std::vector<double>& x) {
  std::vector<double> y;
  for (double v : x) y.push_back(f.process(v));
  return y;
}

// Steady-state amplitude of the filter's response to a unit sine (after the start-up transient).
double sine_gain(SosFilter& f, double f_hz, double seconds) {
  const double fs = f.sample_rate_hz();
  const auto n = static_cast<std::size_t>(seconds * fs);
  f.reset();
  double peak = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double y = f.process(std::sin(2.0 * std::numbers::pi * f_hz * static_cast<double>(i) / fs));
    if (i > n / 2) peak = std::max(peak, std::abs(y));
  }
  return peak;
}

std::vector<FilterSpec> property_specs() {
  std::vector<FilterSpec> out;
  for (FilterFamily fam : {FilterFamily::butterworth, FilterFamily::chebyshev2}) {
    for (int order : {1, 2, 3, 4, 7, 10}) {
      out.push_back({fam, FilterBand::lowpass, order, 500.0, 12.0, 0.0, 45.0});
      out.push_back({fam, FilterBand::highpass, order, 500.0, 3.0, 0.0, 45.0});
      out.push_back({fam, FilterBand::bandpass, order, 500.0, 2.0, 8.0, 45.0});
    }
  }
  return out;
}

}  // namespace

TEST_CASE("designs match scipy.signal coefficients, responses, delays and outputs") {
  const nlohmann::json doc = load_filters();
  const std::vector<double> x = doc.at("x").get<std::vector<double>>();
  double max_coeff = 0.0, max_resp = 0.0, max_gd = 0.0, max_filt = 0.0, max_steady = 0.0, max_ff = 0.0;
  for (const auto& c : doc.at("cases")) {
    const FilterSpec spec = spec_of(c);
    INFO("case " << c.at("family") << " " << c.at("band") << " order " << spec.order << " fs " << spec.sample_rate_hz);
    const DesignResult d = design_iir(spec);
    REQUIRE(d.ok());
    const auto sos_json = c.at("sos").get<std::vector<std::vector<double>>>();
    REQUIRE(d.sos.count == sos_json.size());
    std::vector<double> want;
    for (const auto& row : sos_json) want.insert(want.end(), row.begin(), row.end());
    max_coeff = std::max(max_coeff, max_rel_err(coeffs_of(d.sos), want));

    const auto freqs = c.at("freqs").get<std::vector<double>>();
    const auto h_re = c.at("h_re").get<std::vector<double>>();
    const auto h_im = c.at("h_im").get<std::vector<double>>();
    const auto gd = c.at("group_delay_samples").get<std::vector<double>>();
    for (std::size_t i = 0; i < freqs.size(); ++i) {
      const auto h = sos_response(d.sos, freqs[i], spec.sample_rate_hz);
      max_resp = std::max({max_resp, rel_err(h.real(), h_re[i]), rel_err(h.imag(), h_im[i])});
      max_gd = std::max(max_gd, rel_err(sos_group_delay_samples(d.sos, freqs[i], spec.sample_rate_hz), gd[i]));
    }

    std::vector<double> y = x;
    SosState zero{};
    sosfilt(d.sos, y, zero);
    max_filt = std::max(max_filt, max_rel_err(y, c.at("sosfilt").get<std::vector<double>>()));

    SosFilter f;
    REQUIRE(f.configure(d.sos, spec.sample_rate_hz));
    max_steady = std::max(max_steady, max_rel_err(stream(f, x), c.at("sosfilt_steady").get<std::vector<double>>()));

    REQUIRE(sosfiltfilt_default_padlen(d.sos) == c.at("padlen").get<std::size_t>());
    std::vector<double> ff;
    REQUIRE(sosfiltfilt(d.sos, x, ff) == FiltfiltStatus::ok);
    max_ff = std::max(max_ff, max_rel_err(ff, c.at("sosfiltfilt").get<std::vector<double>>()));
  }
  std::printf(
      "scipy agreement (max |diff| / max(1,|ref|)): coefficients %.2e, response %.2e, group delay %.2e, "
      "sosfilt %.2e, sosfilt steady start %.2e, sosfiltfilt %.2e\n",
      max_coeff, max_resp, max_gd, max_filt, max_steady, max_ff);
  CHECK(max_coeff <= 1e-6);
  CHECK(max_resp <= 1e-6);
  CHECK(max_gd <= 1e-6);
  CHECK(max_filt <= 1e-6);
  CHECK(max_steady <= 1e-6);
  CHECK(max_ff <= 1e-6);
}

TEST_CASE("Butterworth magnitude follows the bilinear closed form for every order") {
  // |H|^2 = 1 / (1 + (tan(pi f/fs) / tan(pi fc/fs))^(2N)) for the prewarped low-pass.
  for (int order = 1; order <= 20; ++order) {
    const FilterSpec spec{FilterFamily::butterworth, FilterBand::lowpass, order, 500.0, 25.0, 0.0, 0.0};
    const DesignResult d = design_iir(spec);
    REQUIRE(d.ok());
    for (double f : {0.0, 5.0, 20.0, 25.0, 40.0, 100.0, 200.0}) {
      const double ratio = std::tan(std::numbers::pi * f / 500.0) / std::tan(std::numbers::pi * 25.0 / 500.0);
      const double want = 1.0 / std::sqrt(1.0 + std::pow(ratio, 2.0 * order));
      INFO("order " << order << " f " << f);
      CHECK(std::abs(std::abs(sos_response(d.sos, f, 500.0)) - want) < 1e-9);
    }
  }
}

TEST_CASE("Chebyshev II attenuates the whole stop band by the designed dB, measured on sines") {
  for (int order : {2, 3, 5, 8}) {
    for (double rs : {30.0, 50.0}) {
      const FilterSpec spec{FilterFamily::chebyshev2, FilterBand::lowpass, order, 500.0, 40.0, 0.0, rs};
      SosFilter f;
      REQUIRE(configure_filter(f, spec) == DesignError::none);
      INFO("order " << order << " rs " << rs);
      for (double fr = 40.0; fr < 250.0; fr += 3.0) {
        CHECK(20.0 * std::log10(std::abs(f.response(fr))) <= -rs + 1e-6);
      }
      for (double fr : {40.0, 55.0, 90.0}) {
        const double measured = sine_gain(f, fr, 4.0);
        CHECK(20.0 * std::log10(measured) <= -rs + 0.1);
        CHECK(measured == Approx(std::abs(f.response(fr))).epsilon(0.02));
      }
    }
  }
}

TEST_CASE("a constant input gives the DC response from the first sample") {
  for (const FilterSpec& spec : property_specs()) {
    SosFilter f;
    REQUIRE(configure_filter(f, spec) == DesignError::none);
    const double dc = f.response(0.0).real();
    INFO("band " << static_cast<int>(spec.band) << " family " << static_cast<int>(spec.family) << " order "
                 << spec.order);
    if (spec.band == FilterBand::lowpass) {
      CHECK(dc == Approx(1.0).epsilon(1e-12));
    } else if (spec.family == FilterFamily::butterworth) {
      CHECK(dc == 0.0);  // zeros at exactly z = 1
    } else {
      // An even-order Chebyshev II has no zero at DC: DC lies in the equiripple stop band.
      CHECK(std::abs(dc) <= std::pow(10.0, -spec.stopband_atten_db / 20.0) * (1.0 + 1e-9));
    }
    for (int i = 0; i < 2000; ++i) {
      const double y = f.process(7.5);
      REQUIRE(std::abs(y - 7.5 * dc) < 1e-9);
    }
    f.reset();  // the next sample re-primes: a new level is again flat from its first sample
    for (int i = 0; i < 500; ++i) REQUIRE(std::abs(f.process(-3.0) + 3.0 * dc) < 1e-9);
  }
}

TEST_CASE("streaming in chunks equals processing sample by sample") {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise;
  std::vector<double> x(5000);
  for (double& v : x) v = noise(rng);
  for (const FilterSpec& spec : property_specs()) {
    SosFilter a, b;
    REQUIRE(configure_filter(a, spec) == DesignError::none);
    REQUIRE(configure_filter(b, spec) == DesignError::none);
    const std::vector<double> want = stream(a, x);
    std::vector<double> got(x.size());
    std::size_t pos = 0;
    std::uniform_int_distribution<std::size_t> chunk(1, 97);
    while (pos < x.size()) {
      const std::size_t n = std::min(chunk(rng), x.size() - pos);
      b.process(std::span<const double>(x).subspan(pos, n), std::span<double>(got).subspan(pos, n));
      pos += n;
    }
    REQUIRE(got == want);
  }
}

TEST_CASE("non-finite input is counted and held, never passed downstream") {
  const FilterSpec spec{FilterFamily::butterworth, FilterBand::bandpass, 3, 500.0, 2.0, 8.0, 0.0};
  SosFilter with_nan, without;
  REQUIRE(configure_filter(with_nan, spec) == DesignError::none);
  REQUIRE(configure_filter(without, spec) == DesignError::none);
  std::vector<double> x(1000);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = std::sin(0.05 * static_cast<double>(i)) + 0.3;
  std::vector<double> a, b;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (i == 400) {
      const double held = with_nan.process(std::numeric_limits<double>::quiet_NaN());
      CHECK(held == a.back());
      const double held_inf = with_nan.process(std::numeric_limits<double>::infinity());
      CHECK(held_inf == a.back());
    }
    a.push_back(with_nan.process(x[i]));
    b.push_back(without.process(x[i]));
  }
  CHECK(std::all_of(a.begin(), a.end(), [](double v) { return std::isfinite(v); }));
  CHECK(a == b);  // the state was untouched: skipping bad samples is all that happened
  CHECK(with_nan.health().nonfinite_inputs == 2);
  CHECK(with_nan.health().valid);
}

TEST_CASE("invalid settings are reported and leave the filter pass-through") {
  const FilterSpec good{FilterFamily::chebyshev2, FilterBand::bandpass, 4, 500.0, 2.0, 10.0, 40.0};
  struct Bad {
    FilterSpec spec;
    DesignError error;
  };
  std::vector<Bad> bad;
  auto with = [&](auto change, DesignError e) {
    FilterSpec s = good;
    change(s);
    bad.push_back({s, e});
  };
  with([](FilterSpec& s) { s.order = 0; }, DesignError::bad_order);
  with([](FilterSpec& s) { s.order = 33; }, DesignError::bad_order);
  with([](FilterSpec& s) { s.sample_rate_hz = 0.0; }, DesignError::bad_sample_rate);
  with([](FilterSpec& s) { s.sample_rate_hz = std::nan(""); }, DesignError::bad_sample_rate);
  with([](FilterSpec& s) { s.edge_hz = 0.0; }, DesignError::bad_edge);
  with([](FilterSpec& s) { s.edge_high_hz = 250.0; }, DesignError::bad_edge);
  with([](FilterSpec& s) { s.edge_high_hz = 1.0; }, DesignError::bad_edge);
  with([](FilterSpec& s) { s.stopband_atten_db = 0.0; }, DesignError::bad_attenuation);
  for (const Bad& b : bad) {
    SosFilter f;
    CHECK(configure_filter(f, b.spec) == b.error);
    CHECK_FALSE(f.valid());
    CHECK_FALSE(f.health().valid);
    CHECK_FALSE(to_string(b.error).empty());
    for (double v : {1.0, -2.5, 1e6}) CHECK(f.process(v) == v);
    CHECK(f.group_delay_s(1.0) == 0.0);
  }
  SosFilter f;
  CHECK_FALSE(f.configure(SosCoefficients{}, 500.0));  // empty cascade
  SosCoefficients unstable;
  unstable.push(Biquad{1.0, 0.0, 0.0, -2.1, 1.2});
  CHECK_FALSE(f.configure(unstable, 500.0));
  CHECK(f.process(4.0) == 4.0);
}

TEST_CASE("group delay is the slope of the designed phase") {
  for (const FilterSpec& spec : property_specs()) {
    const DesignResult d = design_iir(spec);
    REQUIRE(d.ok());
    const double fc = spec.band == FilterBand::lowpass ? 5.0 : passband_centre_hz(spec);
    const double df = 1e-4;
    const auto phase = [&](double f) { return std::arg(sos_response(d.sos, f, spec.sample_rate_hz)); };
    double dphi = phase(fc + df) - phase(fc - df);
    if (dphi > std::numbers::pi) dphi -= 2.0 * std::numbers::pi;
    if (dphi < -std::numbers::pi) dphi += 2.0 * std::numbers::pi;
    const double numeric_s = -dphi / (2.0 * std::numbers::pi * 2.0 * df);
    SosFilter f;
    REQUIRE(f.configure(d.sos, spec.sample_rate_hz));
    CHECK(f.group_delay_s(fc) == Approx(numeric_s).epsilon(1e-4));
  }
}

TEST_CASE("a low-pass delays a slow sine by its reported group delay") {
  const FilterSpec spec{FilterFamily::butterworth, FilterBand::lowpass, 4, 500.0, 20.0, 0.0, 0.0};
  SosFilter f;
  REQUIRE(configure_filter(f, spec) == DesignError::none);
  const double f_sig = 0.5;
  const double delay_s = f.group_delay_s(0.0);
  CHECK(delay_s > 0.0);
  // Find the output's zero crossing after 10 s and compare with the input's.
  double prev = 0.0, crossing = -1.0;
  for (int i = 0; i < 6000; ++i) {
    const double t = i / 500.0;
    const double y = f.process(std::sin(2.0 * std::numbers::pi * f_sig * t));
    if (t > 10.0 && prev < 0.0 && y >= 0.0 && crossing < 0.0) crossing = t - 1.0 / 500.0 * y / (y - prev);
    prev = y;
  }
  REQUIRE(crossing > 0.0);
  CHECK(crossing - 10.0 == Approx(delay_s).margin(2e-4));
}

TEST_CASE("sosfiltfilt reports bad windows and buffers instead of failing silently") {
  const DesignResult d = design_iir({FilterFamily::butterworth, FilterBand::lowpass, 4, 500.0, 10.0, 0.0, 0.0});
  REQUIRE(d.ok());
  const std::size_t padlen = sosfiltfilt_default_padlen(d.sos);
  CHECK(padlen == 15);
  std::vector<double> x(100, 1.0), y(100), scratch(sosfiltfilt_scratch_size(100, padlen));
  CHECK(sosfiltfilt(d.sos, x, y, scratch) == FiltfiltStatus::ok);
  for (double v : y) CHECK(v == Approx(1.0).epsilon(1e-12));
  std::vector<double> short_x(padlen, 1.0), short_y(padlen);
  CHECK(sosfiltfilt(d.sos, short_x, short_y, scratch) == FiltfiltStatus::too_short);
  std::vector<double> small(10);
  CHECK(sosfiltfilt(d.sos, x, y, small) == FiltfiltStatus::scratch_too_small);
  std::vector<double> y_wrong(99);
  CHECK(sosfiltfilt(d.sos, x, y_wrong, scratch) == FiltfiltStatus::size_mismatch);
  x[50] = std::numeric_limits<double>::quiet_NaN();
  CHECK(sosfiltfilt(d.sos, x, y, scratch) == FiltfiltStatus::nonfinite_input);
  CHECK(std::all_of(y.begin(), y.end(), [](double v) { return v == 0.0; }));
  CHECK(sosfiltfilt(SosCoefficients{}, x, y, scratch) == FiltfiltStatus::bad_filter);
  // An explicit padlen of 0 filters without extension, like scipy's padlen=0.
  std::vector<double> ones(100, 2.0);
  CHECK(sosfiltfilt(d.sos, ones, y, scratch, 0) == FiltfiltStatus::ok);
  CHECK(y[0] == Approx(2.0).epsilon(1e-12));
}

TEST_CASE("sosfiltfilt is zero-phase: a pass-band sine comes out aligned") {
  const DesignResult d = design_iir({FilterFamily::butterworth, FilterBand::bandpass, 3, 500.0, 2.0, 8.0, 0.0});
  REQUIRE(d.ok());
  std::vector<double> x(8000);
  for (std::size_t i = 0; i < x.size(); ++i)
    x[i] = std::sin(2.0 * std::numbers::pi * 4.0 * static_cast<double>(i) / 500.0);
  std::vector<double> y;
  REQUIRE(sosfiltfilt(d.sos, x, y) == FiltfiltStatus::ok);
  const double g2 = std::norm(sos_response(d.sos, 4.0, 500.0));  // |H|^2: forward and backward
  // Away from the ends (where the start-up transients of both passes live) the output is the
  // input scaled by |H|^2 with no shift.
  for (std::size_t i = 3000; i < 5000; ++i) REQUIRE(std::abs(y[i] - g2 * x[i]) < 1e-6);
}
