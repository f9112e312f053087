// ROM intervals in the JSON (issue 8): a gear whose 95 % interval is wider than the declared
// limit shows the interval and withholds the value; the limits and the per-event lash limit are
// registry tunables, range-checked at load.
#include <catch2/catch.hpp>

#include "pipeline/pipeline_json.hpp"
#include "pipeline_helpers.hpp"
#include "rom/rom_store.hpp"

using dl::config::ConfigError;
using dl::estimate::EventKind;

namespace {

const std::string base =
    "dbc: ../dbc/vehicle.dbc\n"
    "vehicle: {gear_ratios: [4.696, 2.985, 2.146], final_drive: 3.55, tire_rolling_radius_m: 0.4}\n"
    "channels:\n"
    "  tiss_rpm: {message: TCM_ShaftSpeeds, signal: TransInputSpeed}\n"
    "  pedal_pct: {message: ECM_Pedal, signal: AccelPedalPosition}\n"
    "  gear: {message: TCM_Status, signal: GearEngaged}\n";

dl::pipeline::AnalyzerConfig load(const std::string& text) {
  return dl::pipeline::load_analyzer_config_text(text, "cfg.yaml", pipeline_test::source_dir + "/config");
}

}  // namespace

TEST_CASE("rom json: a lash interval wider than stats.max_lash_ci95_rel is not converged, value null",
          "[pipeline][rom]") {
  dl::rom::RomStore store;
  dl::estimate::RobustStatsConfig c;
  c.max_lash_ci95_rel = 0.10;
  store.configure(c);
  // 3rd: five values 12 +- 0.1, each +- 0.2: converged. 4th: 8, 12, 16 each +- 0.5: scatter far
  // beyond the sigmas (Birge ~ 8), t(2) on it: not converged.
  for (double x : {11.9, 12.0, 12.1, 12.0, 11.95}) store.add_lash(3, x, 0.2, 30.0, 20.0);
  for (double x : {8.0, 12.0, 16.0}) store.add_lash(4, x, 0.5, 30.0, 20.0);
  const auto j = dl::pipeline::rom_json(store.snapshot());
  const auto& g3 = j["3"];
  CHECK(g3["lash_status"] == "ok");
  REQUIRE(g3["lash_deg"].is_number());
  CHECK(g3["lash_deg"].get<double>() == Approx(11.99));
  REQUIRE(g3["lash_ci95_deg"].is_array());
  CHECK(g3["lash_ci95_deg"][0].get<double>() < 11.99);
  CHECK(g3["lash_ci95_deg"][1].get<double>() > 11.99);
  const auto& g4 = j["4"];
  CHECK(g4["lash_status"] == "not_converged");
  CHECK(g4["lash_deg"].is_null());
  REQUIRE(g4["lash_ci95_deg"].is_array());
  CHECK(g4["lash_ci95_deg"][1].get<double>() - g4["lash_ci95_deg"][0].get<double>() > 2 * 0.10 * 12.0);
  CHECK(g4["lash_n"] == 3);
  CHECK(g4["lash_birge_ratio"].get<double>() > 5.0);
}

TEST_CASE("rom json: shuffle intervals, one event, and a median outside its interval", "[pipeline][rom]") {
  dl::rom::RomStore store;
  store.configure({});
  for (double f : {3.40, 3.41, 3.39, 3.40, 3.42, 3.38}) store.add_shuffle(3, EventKind::tip_in, f, 0.1, 1.0);
  store.add_shuffle(3, EventKind::tip_out, 3.3, 0.1, 1.0);
  // A bimodal start, as seen on the rough set's 5th-gear TOs: the warm-up screen keeps the lower
  // cluster, the history's screen the upper one; the figure is not given.
  for (double f : {4.83, 4.53, 4.53, 4.48, 4.48, 4.84, 4.85, 4.83, 4.85, 4.88})
    store.add_shuffle(5, EventKind::tip_out, f, 0.1, 1.0);
  const auto j = dl::pipeline::rom_json(store.snapshot());
  const auto& ti = j["3"]["ti"];
  CHECK(ti["status"] == "ok");
  REQUIRE(ti["freq_ci95_hz"].is_array());
  CHECK(ti["freq_ci95_hz"][0].get<double>() < 3.40);
  CHECK(ti["freq_ci95_hz"][1].get<double>() > 3.40);
  REQUIRE(ti["zeta_ci95"].is_array());
  const auto& to = j["3"]["to"];
  CHECK(to["status"] == "one_event");
  CHECK(to["freq_hz"] == 3.3);
  CHECK(to["freq_ci95_hz"].is_null());
  const auto& to5 = j["5"]["to"];
  CHECK(to5["status"] == "not_converged");
  CHECK(to5["freq_hz"].is_null());
  REQUIRE(to5["freq_ci95_hz"].is_array());
  CHECK(to5["freq_ci95_hz"][0].get<double>() > 4.8);
}

TEST_CASE("analyzer file: the interval limits are tunables with a range", "[pipeline][rom]") {
  const auto cfg =
      load(base + "stats:\n  max_lash_ci95_rel: 0.15\n  max_freq_ci95_rel: 0.02\nlash:\n  max_rel_sigma: 0.3\n");
  CHECK(cfg.pipeline.stats.max_lash_ci95_rel == 0.15);
  CHECK(cfg.pipeline.stats.max_freq_ci95_rel == 0.02);
  CHECK(cfg.pipeline.lash.max_rel_sigma == 0.3);
  CHECK_THROWS_AS(load(base + "stats:\n  max_lash_ci95_rel: 0\n"), ConfigError);
  CHECK_THROWS_AS(load(base + "lash:\n  max_rel_sigma: 20\n"), ConfigError);
}
