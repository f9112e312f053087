// test_iso2631.cpp — ISO 2631-1 weightings: analogue form vs the standard's tables and an
// independent python evaluation, digital form vs analogue at 250, 500 and 1000 Hz.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <string>

#include "dsp/iso2631.hpp"
#include "golden_io.hpp"

using namespace dl::dsp;

namespace {

constexpr IsoWeighting all_weightings[] = {IsoWeighting::wk, IsoWeighting::wd, IsoWeighting::wf,
                                           IsoWeighting::wc, IsoWeighting::we, IsoWeighting::wj};

IsoWeighting weighting_named(const std::string& name) {
  const auto w = iso_weighting_from_name(name);
  REQUIRE(w.has_value());
  return *w;
}

double db(double v) { return 20.0 * std::log10(v); }

// Half a unit in the last printed digit of a table entry such as "0.64" or "1039".
double half_unit(const std::string& printed) {
  const auto dot = printed.find('.');
  const int decimals = dot == std::string::npos ? 0 : static_cast<int>(printed.size() - dot - 1);
  return 0.5 * std::pow(10.0, -decimals);
}

}  // namespace

TEST_CASE("the analogue weightings equal the independent python evaluation of Annex A") {
  const test::Csv csv = test::read_csv(test::golden_path("iso_analog.csv"));
  REQUIRE(csv.rows.size() == 6 * 44);
  double worst = 0.0;
  for (const auto& row : csv.rows) {
    const double f = std::stod(row[1]);
    const double want = std::stod(row[2]);
    const double got = std::abs(iso2631_analog_response(iso2631_params(weighting_named(row[0])), f));
    worst = std::max(worst, std::abs(got - want) / want);
  }
  std::printf("analogue weighting vs python Annex A: max relative difference %.2e\n", worst);
  CHECK(worst < 1e-9);
}

TEST_CASE("the analogue weightings match ISO 2631-1 Tables 3 and 4 from 0.5 to 80 Hz") {
  const test::Csv csv = test::read_csv(test::golden_path("iso_table.csv"));
  REQUIRE(csv.rows.size() == 30 * 5 + 24);
  double worst_db = 0.0;
  std::size_t tested = 0;
  for (const auto& row : csv.rows) {
    const double f = std::stod(row[1]);
    if (f < 0.5 || f > 80.0) continue;
    const double table = std::stod(row[2]);
    const double got = 1000.0 * std::abs(iso2631_analog_response(iso2631_params(weighting_named(row[0])), f));
    const double err_db = db(got / table);
    INFO(row[0] << " at " << row[1] << " Hz: table " << row[2] << ", Annex A " << got << " (" << err_db << " dB)");
    // Within 0.05 dB, or (for the few entries printed with two significant figures, such as Wf
    // 0.64 at 2.5 Hz, where one unit in the last digit is more than 0.05 dB) within the printed
    // rounding.
    const bool within_db = std::abs(err_db) <= 0.05;
    const bool within_rounding = std::abs(got - table) <= half_unit(row[2]);
    CHECK((within_db || within_rounding));
    if (within_db) worst_db = std::max(worst_db, std::abs(err_db));
    ++tested;
  }
  std::printf(
      "analogue weighting vs ISO 2631-1 Tables 3/4 (0.5-80 Hz, %zu entries): max %.4f dB where the table "
      "has 3 significant figures\n",
      tested, worst_db);
  CHECK(tested == 5 * 23 + 10);
}

TEST_CASE("the digital weightings match the analogue form within 0.1 dB up to 80 Hz") {
  for (double fs : {250.0, 500.0, 1000.0}) {
    double worst = 0.0;
    for (IsoWeighting w : all_weightings) {
      const IsoWeightingParams p = iso2631_params(w);
      const IsoDesign d = design_iso2631(p, fs);
      REQUIRE(d.ok);
      // 600 log-spaced frequencies from 0.01 Hz to 80 Hz.
      for (int i = 0; i < 600; ++i) {
        const double f = std::pow(10.0, -2.0 + (std::log10(80.0) + 2.0) * i / 599.0);
        const double err = db(std::abs(sos_response(d.sos, f, fs)) / std::abs(iso2631_analog_response(p, f)));
        INFO(to_string(w) << " fs " << fs << " f " << f);
        REQUIRE(std::abs(err) <= 0.1);
        worst = std::max(worst, std::abs(err));
      }
      CHECK(sos_response(d.sos, 0.0, fs) == std::complex<double>(0.0, 0.0));  // exact zero at DC
    }
    std::printf("digital vs analogue weighting at %.0f Hz: max %.4f dB (0.01-80 Hz, all six)\n", fs, worst);
  }
}

TEST_CASE("the digital weightings follow the analogue phase to within 0.1 sample") {
  for (double fs : {250.0, 500.0, 1000.0}) {
    double worst = 0.0;
    for (IsoWeighting w : all_weightings) {
      const IsoWeightingParams p = iso2631_params(w);
      const IsoDesign d = design_iso2631(p, fs);
      REQUIRE(d.ok);
      // The band where each weighting matters: 0.5..40 Hz, 0.05..2 Hz for the motion-sickness Wf.
      const double lo = w == IsoWeighting::wf ? 0.05 : 0.5;
      const double hi = w == IsoWeighting::wf ? 2.0 : 40.0;
      for (int i = 0; i < 100; ++i) {
        const double f = lo * std::pow(hi / lo, i / 99.0);
        const double err = sos_group_delay_samples(d.sos, f, fs) - iso2631_analog_group_delay_s(p, f) * fs;
        INFO(to_string(w) << " fs " << fs << " f " << f);
        REQUIRE(std::abs(err) <= 0.1);
        worst = std::max(worst, std::abs(err));
      }
    }
    std::printf("digital vs analogue weighting group delay at %.0f Hz: max %.3f samples\n", fs, worst);
  }
}

TEST_CASE("a constant gives zero out of every weighting, sines come out with the analogue gain") {
  for (double fs : {250.0, 500.0, 1000.0}) {
    for (IsoWeighting w : all_weightings) {
      SosFilter f;
      REQUIRE(configure_weighting(f, w, fs));
      for (int i = 0; i < 5000; ++i) REQUIRE(std::abs(f.process(3.0)) < 1e-12);
    }
  }
  SosFilter wk;
  REQUIRE(configure_weighting(wk, IsoWeighting::wk, 500.0));
  const IsoWeightingParams p = iso2631_params(IsoWeighting::wk);
  for (double f_hz : {1.0, 4.0, 8.0, 16.0, 63.0}) {
    wk.reset();
    double peak = 0.0;
    const int n = 30 * 500;
    for (int i = 0; i < n; ++i) {
      const double y = wk.process(std::sin(2.0 * std::numbers::pi * f_hz * i / 500.0) + 0.5);
      if (i > n / 2) peak = std::max(peak, std::abs(y));
    }
    INFO("Wk sine at " << f_hz << " Hz");
    CHECK(std::abs(db(peak / std::abs(iso2631_analog_response(p, f_hz)))) < 0.1);
  }
}

TEST_CASE("Q6 is a parameter of its own") {
  IsoWeightingParams p = iso2631_params(IsoWeighting::wk);
  REQUIRE(p.q5 == 0.91);
  REQUIRE(p.q6 == 0.91);
  const double before = std::abs(iso2631_analog_response(p, 3.35));
  p.q6 = 0.5;
  const double after = std::abs(iso2631_analog_response(p, 3.35));
  // At f6 the step's denominator is j/Q6, so halving Q6 halves the gain there (numerator unchanged).
  CHECK(after / before == Approx(0.5 / 0.91).epsilon(1e-12));
  const IsoDesign d = design_iso2631(p, 500.0);
  REQUIRE(d.ok);
  CHECK(std::abs(sos_response(d.sos, 3.35, 500.0)) == Approx(after).epsilon(1e-3));
}

TEST_CASE("invalid weighting settings leave the filter pass-through and flagged") {
  SosFilter f;
  CHECK_FALSE(configure_weighting(f, IsoWeighting::wk, 0.0));
  CHECK_FALSE(f.valid());
  CHECK(f.process(2.0) == 2.0);
  CHECK(f.process(std::numeric_limits<double>::quiet_NaN()) == 2.0);
  CHECK(f.health().nonfinite_inputs == 1);
  IsoWeightingParams p = iso2631_params(IsoWeighting::wd);
  p.q4 = -1.0;
  CHECK_FALSE(design_iso2631(p, 500.0).ok);
  CHECK_FALSE(iso_weighting_from_name("Wx").has_value());
  CHECK(iso_weighting_from_name("k") == IsoWeighting::wk);
  CHECK(iso_weighting_from_name("Wj") == IsoWeighting::wj);
  CHECK(to_string(IsoWeighting::wf) == "Wf");
}
