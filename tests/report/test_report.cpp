// test_report.cpp — the run report's C++ side (tools/driveline/report): the min/max decimator
// against a brute-force reference, the shuffle and lash curves against closed-form signals, and
// the page's assembly (markers replaced, the data block unbreakable by a file name), and the
// explain report's whole-recording overview against a brute-force pass. The pages in a real
// browser are browser_test.mjs and explain_browser_test.mjs (CTest label browser).
#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "decimator.hpp"
#include "event_plots.hpp"
#include "explain_report.hpp"
#include "report_assets.hpp"
#include "report_page.hpp"
#include "run_report.hpp"

using dl::report::MinMaxDecimator;

namespace {

struct Sample {
  double t_s;
  double v;
  bool valid;
};

// Every sample into the bucket floor(t / width) of the final width: what the decimator must hold.
void check_against_reference(const MinMaxDecimator& d, const std::vector<Sample>& samples) {
  const double w = d.width_s();
  std::size_t used = 0;
  for (const auto& s : samples) used = std::max(used, static_cast<std::size_t>(std::max(0.0, s.t_s / w)) + 1);
  REQUIRE(d.buckets() == used);
  std::vector<dl::report::MinMax> ref(used);
  for (const auto& s : samples) {
    if (s.valid) ref[static_cast<std::size_t>(std::max(0.0, s.t_s / w))].add(s.v);
  }
  for (std::size_t b = 0; b < used; ++b) {
    INFO("bucket " << b);
    REQUIRE(d.at(b, 0).any == ref[b].any);
    if (!ref[b].any) continue;
    CHECK(d.at(b, 0).min == ref[b].min);
    CHECK(d.at(b, 0).max == ref[b].max);
  }
}

}  // namespace

TEST_CASE("decimator: min and max per bucket equal a brute-force pass at the final width") {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (const std::size_t n : {10UL, 999UL, 20000UL, 123457UL}) {
    MinMaxDecimator d(1, 64, 0.002);
    std::vector<Sample> samples;
    for (std::size_t i = 0; i < n; ++i) {
      // Irregular spacing around 2 ms and one sample in five invalid.
      const Sample s{static_cast<double>(i) * 0.002 + 0.001 * u(rng), noise(rng), u(rng) > 0.2};
      samples.push_back(s);
      const double v[1] = {s.v};
      const bool ok[1] = {s.valid};
      d.add(s.t_s, v, ok);
    }
    INFO(n << " samples");
    check_against_reference(d, samples);
    if (n > 64) {
      CHECK(d.buckets() > 32);  // merged only as far as needed: between max/2 and max buckets
      CHECK(d.buckets() <= 64);
    }
  }
}

TEST_CASE("decimator: a one-sample spike survives an hour at 500 Hz in 4096 buckets") {
  MinMaxDecimator d(2, 4096, 0.002);
  const std::size_t n = 3600 * 500;
  const std::size_t spike = 1234567;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / 500.0;
    const double v[2] = {std::sin(t), i == spike ? 100.0 : 0.0};
    const bool ok[2] = {true, true};
    d.add(t, v, ok);
  }
  CHECK(d.buckets() <= 4096);
  CHECK(d.buckets() > 2048);
  double top = 0.0;
  std::size_t where = 0;
  for (std::size_t b = 0; b < d.buckets(); ++b) {
    if (d.at(b, 1).max > top) {
      top = d.at(b, 1).max;
      where = b;
    }
  }
  CHECK(top == 100.0);
  CHECK(where == static_cast<std::size_t>(static_cast<double>(spike) / 500.0 / d.width_s()));
  CHECK(d.at(0, 0).min == Approx(0.0).margin(1e-12));
}

TEST_CASE("decimator: refuses an odd bucket count and a zero width") {
  CHECK_THROWS_AS(MinMaxDecimator(1, 63, 0.002), std::invalid_argument);
  CHECK_THROWS_AS(MinMaxDecimator(1, 64, 0.0), std::invalid_argument);
  CHECK_THROWS_AS(MinMaxDecimator(0, 64, 0.002), std::invalid_argument);
}

// x(t) = trend + A e^(-sigma t) cos(omega t + phi) from the trigger: the band-passed trace holds
// the sinusoid, and the fit with the estimate's sigma and omega finds its amplitude at the span
// start, A e^(-sigma t_start) (closed form).
TEST_CASE("shuffle trace: the fitted sinusoid has the closed-form amplitude and follows the band-passed signal") {
  const double fs = 500.0, f = 4.4, zeta = 0.1, a = 12.0, phi = 0.7;
  const double omega = 2.0 * std::numbers::pi * f;
  const double sigma = zeta * omega / std::sqrt(1.0 - zeta * zeta);
  std::vector<double> x;
  for (int i = 0; i < 2000; ++i) {
    const double t = i / fs;
    x.push_back(3000.0 + 40.0 * t - 6.0 * t * t + a * std::exp(-sigma * t) * std::cos(omega * t + phi));
  }
  dl::estimate::ShuffleEstimate e;
  e.status = dl::estimate::ShuffleStatus::ok;
  e.freq_hz = f;
  e.zeta = zeta;
  e.start_s = 0.6;
  e.span_s = 1.5;
  const auto t = dl::report::shuffle_trace(x, fs, e, 300);
  REQUIRE(t.valid);
  CHECK(t.t0_s == Approx(0.6));
  CHECK(t.fit.size() <= 300);
  CHECK(t.fit.size() == t.bandpassed.size());
  CHECK(t.sigma_1_s == Approx(sigma));
  CHECK(t.amplitude == Approx(a * std::exp(-sigma * 0.6)).epsilon(0.03));
  double ss = 0.0, ss_res = 0.0;
  for (std::size_t i = 0; i < t.fit.size(); ++i) {
    ss += t.bandpassed[i] * t.bandpassed[i];
    ss_res += (t.bandpassed[i] - t.fit[i]) * (t.bandpassed[i] - t.fit[i]);
  }
  CHECK(1.0 - ss_res / ss > 0.99);
  // The trend is gone: the band-passed trace averages to about zero, not 3000 rpm.
  double mean = 0.0;
  for (double v : t.bandpassed) mean += v / static_cast<double>(t.bandpassed.size());
  CHECK(std::fabs(mean) < 0.5);

  e.status = dl::estimate::ShuffleStatus::poor_fit;
  CHECK_FALSE(dl::report::shuffle_trace(x, fs, e, 300).valid);
  e.status = dl::estimate::ShuffleStatus::ok;
  e.start_s = 3.5;  // the span would run past the window
  CHECK_FALSE(dl::report::shuffle_trace(x, fs, e, 300).valid);
}

TEST_CASE("lash trace: the range thinned, the offset removed, each line over its region's torque") {
  std::vector<double> disp, torque;
  for (int i = 0; i < 1000; ++i) {
    disp.push_back(0.01 * i);
    torque.push_back(-100.0 + 0.3 * i);
  }
  dl::estimate::LashEstimate e;
  e.range_begin = 100;
  e.range_end = 900;
  e.torque_offset_nm = 5.0;
  e.coast = {150, 250, 0.02, -3.0, 0.9, 0.1};
  e.drive = {700, 900, 0.01, 4.0, 0.9, 0.1};
  const auto t = dl::report::lash_trace(e, disp, torque, 300);
  REQUIRE(t.valid);
  CHECK(t.torque_nm.size() <= 300);
  CHECK(t.torque_nm.front() == Approx(torque[100] - 5.0));
  CHECK(t.displacement_deg.front() == Approx(disp[100]));
  CHECK(t.coast.torque_lo_nm == Approx(torque[150] - 5.0));
  CHECK(t.coast.torque_hi_nm == Approx(torque[249] - 5.0));
  CHECK(t.drive.torque_hi_nm == Approx(torque[899] - 5.0));
  CHECK(t.drive.intercept_deg == 4.0);
  e.coast = {};
  CHECK_FALSE(dl::report::lash_trace(e, disp, torque, 300).valid);
}

TEST_CASE("page: every marker replaced once and a file name cannot end the data block") {
  nlohmann::ordered_json data = {{"source", {{"log", "a</script><script>alert(1)</script>.log"}}}, {"n", 3}};
  const std::string page = dl::report::render_run_report(data);
  CHECK(page.find("@@DATA@@") == std::string::npos);
  CHECK(page.find("@@UPLOT_JS@@") == std::string::npos);
  CHECK(page.find("@@REPORT_JS@@") == std::string::npos);
  CHECK(page.find("@@UPLOT_CSS@@") == std::string::npos);
  CHECK(page.find("@@REPORT_CSS@@") == std::string::npos);
  CHECK(page.find(dl::report::assets::report_css()) != std::string::npos);
  CHECK(page.find("alert(1)</script>") == std::string::npos);
  CHECK(nlohmann::ordered_json::parse(report_page::data_block(page)) == data);
  // The embedded files are there, whole: uPlot's IIFE and the report's own entry point.
  CHECK(page.find("var uPlot") != std::string::npos);
  CHECK(page.find(dl::report::assets::report_js()) != std::string::npos);
  CHECK(dl::report::assets::uplot_js().size() > 40000);
}

TEST_CASE("explain page: every marker replaced once, the blob parses back, a file name cannot end it") {
  const nlohmann::ordered_json overview = dl::report::explain_overview_json(500.0, {});
  const std::vector<dl::report::OverviewEvent> events = {{1.5, "TI", 4, true}, {4.25, "TO", 4, false}};
  const nlohmann::ordered_json doc = {{"verdict", "no_significant_mismatch"},
                                      {"findings", nlohmann::ordered_json::array()}};
  const dl::report::ExplainSource source{"v.yaml", "a.yaml", "x.dbc", "r</script><script>alert(1)</script>.log", 2.5};
  const nlohmann::ordered_json data = dl::report::explain_report_data(doc, source, overview, events);
  const std::string page = dl::report::render_explain_report(data);
  for (const char* marker : {"@@DATA@@", "@@UPLOT_JS@@", "@@EXPLAIN_JS@@", "@@UPLOT_CSS@@", "@@REPORT_CSS@@"}) {
    INFO(marker);
    CHECK(page.find(marker) == std::string::npos);
  }
  CHECK(page.find("alert(1)</script>") == std::string::npos);
  const auto back = nlohmann::ordered_json::parse(report_page::data_block(page));
  CHECK(back == data);
  CHECK(back["explain"] == doc);
  CHECK(back["source"]["log"] == source.log_path);
  REQUIRE(back["events"].size() == 2);
  CHECK(back["events"][1]["t_s"].get<double>() == 4.25);
  CHECK_FALSE(back["events"][1]["heldout"].get<bool>());
  CHECK(page.find(dl::report::assets::explain_js()) != std::string::npos);
  CHECK(page.find("<title>driveline explain report</title>") != std::string::npos);
  CHECK(page.find(dl::report::assets::report_css()) != std::string::npos);
}

TEST_CASE("explain overview: residuals per bucket equal a brute-force pass, gaps stay gaps, empty channels go") {
  constexpr double rate_hz = 500.0;
  constexpr std::size_t rows = 10000;  // 20 s: 4 rows a bucket once 4096 buckets no longer hold it
  std::vector<double> rec(rows), bef(rows), aft(rows), none(rows, std::nan(""));
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (std::size_t i = 0; i < rows; ++i) {
    const double t = static_cast<double>(i) / rate_hz;
    rec[i] = 100.0 * std::sin(2.0 * std::numbers::pi * 4.0 * t);
    bef[i] = rec[i] - 3.0 * noise(rng);
    aft[i] = rec[i] - 0.5 * noise(rng);
    if (i >= 2000 && i < 2400) aft[i] = std::nan("");  // 0.8 s without a simulated value
  }
  const std::vector<dl::report::OverviewChannel> channels = {{"tis_rpm", rec, bef, aft}, {"seat", none, none, none}};
  const nlohmann::ordered_json j = dl::report::explain_overview_json(rate_hz, channels);
  REQUIRE(j["names"] == nlohmann::ordered_json({"tis_rpm/recorded", "tis_rpm/before", "tis_rpm/after"}));
  const double width_s = j["width_s"].get<double>();
  CHECK(width_s == Approx(4.0 / rate_hz));
  const std::size_t buckets = j["min"][0].size();
  REQUIRE(buckets == rows / 4);
  // Each row into bucket floor(t / width) of the final width, t as the overview computes it.
  std::vector<std::array<dl::report::MinMax, 3>> ref(buckets);
  for (std::size_t i = 0; i < rows; ++i) {
    const auto b = static_cast<std::size_t>((static_cast<double>(i) / rate_hz) / width_s);
    REQUIRE(b < buckets);
    ref[b][0].add(rec[i]);
    ref[b][1].add(rec[i] - bef[i]);
    ref[b][2].add(rec[i] - aft[i]);  // NaN: not added
  }
  for (std::size_t b = 0; b < buckets; ++b) {
    INFO("bucket " << b);
    for (std::size_t k = 0; k < 3; ++k) {
      REQUIRE(j["min"][k][b].is_null() == !ref[b][k].any);
      if (!ref[b][k].any) continue;
      CHECK(j["min"][k][b].get<double>() == Approx(ref[b][k].min).epsilon(1e-4));  // 5 significant digits kept
      CHECK(j["max"][k][b].get<double>() == Approx(ref[b][k].max).epsilon(1e-4));
    }
  }
  const std::size_t per = rows / buckets;
  CHECK(j["min"][2][2000 / per].is_null());
  CHECK(j["min"][2][2396 / per].is_null());
  CHECK_FALSE(j["min"][2][2400 / per].is_null());
}
