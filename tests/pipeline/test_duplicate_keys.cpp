// A repeated key in the analyzer file is an error naming both lines and the key path, at any
// depth, in block and flow mappings; every repeat is reported, and nothing else is (the loader
// stops before reading a document it cannot read unambiguously).
#include <catch2/catch.hpp>

#include "pipeline_helpers.hpp"

using dl::config::ConfigError;

namespace {

// Lines 1-9; each case appends from line 10.
const std::string base =
    "dbc: ../dbc/vehicle.dbc\n"
    "vehicle: {gear_ratios: [4.696, 2.985, 2.146], final_drive: 3.55, tire_rolling_radius_m: 0.4}\n"
    "channels:\n"
    "  tiss_rpm: {message: TCM_ShaftSpeeds, signal: TransInputSpeed}\n"
    "  pedal_pct: {message: ECM_Pedal, signal: AccelPedalPosition}\n"
    "  gear: {message: TCM_Status, signal: GearEngaged}\n"
    "detector:\n"
    "  pedal_on_pct: 5\n"
    "  pedal_off_pct: 4\n";

dl::pipeline::AnalyzerConfig load(const std::string& text) {
  return dl::pipeline::load_analyzer_config_text(text, "cfg.yaml", pipeline_test::source_dir + "/config");
}

std::vector<std::string> problems(const std::string& text) {
  try {
    (void)load(text);
  } catch (const ConfigError& e) {
    return e.problems();
  }
  return {};
}

}  // namespace

TEST_CASE("analyzer file: a top-level duplicate key names both lines") {
  const auto p = problems(base + "dbc: ../dbc/other.dbc\n");
  REQUIRE(p.size() == 1);
  CHECK(p[0] == "cfg.yaml:10: duplicate key 'dbc' (first at line 1)");
}

TEST_CASE("analyzer file: nested duplicates, block and flow, are each reported with their key path") {
  SECTION("in a block section") {
    const auto p = problems(base + "  pedal_on_pct: 7\n");
    REQUIRE(p.size() == 1);
    CHECK(p[0] == "cfg.yaml:10: duplicate key 'detector.pedal_on_pct' (first at line 8)");
  }
  SECTION("in a flow binding, and a whole section repeated, all at once") {
    std::string text = base;
    text.replace(text.find("signal: GearEngaged"), 19, "signal: GearEngaged, signal: TccState");
    const auto p = problems(text + "channels:\n  gear: {message: TCM_Status, signal: GearEngaged}\n");
    REQUIRE(p.size() == 2);
    CHECK(p[0] == "cfg.yaml:6: duplicate key 'channels.gear.signal' (first at line 6)");
    CHECK(p[1] == "cfg.yaml:10: duplicate key 'channels' (first at line 3)");
  }
}

TEST_CASE("analyzer file: the same key in different mappings is no duplicate and loads") {
  // `message` and `signal` in every binding, `vehicle` as a section and not again.
  const auto c = load(base);
  CHECK(c.pipeline.detector.pedal_on_pct == 5.0);
  CHECK(c.pipeline.channels[dl::dsp::index(dl::dsp::Channel::gear)]->signal == "GearEngaged");
  CHECK_NOTHROW(dl::pipeline::load_analyzer_config(pipeline_test::source_dir + "/config/analyzer.yaml"));
}

TEST_CASE("analyzer file: a key that is a sequence or empty is an error, not an uncaught exception") {
  // fuzz_analyzer_config: the loader read every top-level key with as<std::string>(), outside its
  // YAML::Exception guard, so a non-scalar key escaped as a YAML::TypedBadConversion.
  const auto p = problems(base + "  ~: 6\n[a, b]: 1\n");
  REQUIRE(p.size() == 2);
  CHECK(p[0] == "cfg.yaml:10: detector: a key must be a plain name, not empty (null)");
  CHECK(p[1] == "cfg.yaml:11: <top>: a key must be a plain name, not a sequence");
}
