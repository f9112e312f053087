// Enumerated channels (issue 8): a foreign lock-up encoding (0 unlocked / 1 locked) with a value
// map gives the events and ROM of the twin's 0/1/2 channel; without it a warning names the
// channel and what it said; values outside the map are counted and dropped; `values:` in the
// analyzer file, `values: dbc` and bad labels.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "pipeline/pipeline_json.hpp"
#include "pipeline/pipeline_warnings.hpp"
#include "pipeline_helpers.hpp"

using namespace pipeline_test;
using dl::dsp::Channel;
using dl::pipeline::ValueCode;

namespace {

const Recording& run() {
  static const Recording r = record(R"(name: g4
duration_s: 30
gear: 4
seed: 21
procedure: {centre_speed_kph: 73, band_kph: 6, tip_in_pedal: 0.35, stab_pedal: 0.5, stab_s: 0.5}
)");
  return r;
}

// TccState is bits 4-5 of TCM_Status byte 0 (dbc/vehicle.dbc): rewrite 2 -> 1, 0/1 -> 0.
bool foreign_tcc(dl::can::CanFrame& f) {
  static const std::uint32_t status = analyzer().dbc.find_message("TCM_Status")->id;
  if (f.id != status) return true;
  const int tcc = (f.data[0] >> 4) & 0x3;
  f.data[0] = static_cast<std::uint8_t>((f.data[0] & 0xCF) | ((tcc == 2 ? 1 : 0) << 4));
  return true;
}

std::string run_tool_read(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string rom_text(const Analysis& a) { return dl::pipeline::rom_json(a.rom).dump(); }

std::string events_text(const Analysis& a) {
  std::string s;
  for (const auto& e : a.events) s += dl::pipeline::event_json(e, a.origin_ns).dump() + "\n";
  return s;
}

std::vector<dl::pipeline::Warning> warnings_of(const std::vector<dl::can::CanFrame>& frames,
                                               const dl::pipeline::PipelineConfig& config, bool foreign) {
  return warned(frames, config, [&](dl::can::CanFrame& f) { return !foreign || foreign_tcc(f); }).warnings;
}

}  // namespace

TEST_CASE("a 0/1 lock-up encoding with values {0: open, 1: locked} gives the 0/1/2 channel's events and ROM") {
  const Analysis twin = analyse(run().frames, analyzer().pipeline);
  REQUIRE(twin.events.size() >= 6);
  auto mapped = analyzer().pipeline;
  mapped.channels[dl::dsp::index(Channel::tcc_locked)]->values = {{0.0, 0.0}, {1.0, 2.0}};
  const Analysis foreign = analyse(run().frames, mapped, foreign_tcc);
  CHECK(events_text(foreign) == events_text(twin));
  CHECK(rom_text(foreign) == rom_text(twin));
  CHECK(warnings_of(run().frames, mapped, true).empty());
}

TEST_CASE("the same encoding without a map: read as 'slipping', the decays move, and a warning says why") {
  const Analysis twin = analyse(run().frames, analyzer().pipeline);
  const Analysis unmapped = analyse(run().frames, analyzer().pipeline, foreign_tcc);
  CHECK(rom_text(unmapped) != rom_text(twin));  // what a controller would have been fed
  const auto w = warnings_of(run().frames, analyzer().pipeline, true);
  REQUIRE(w.size() == 1);
  CHECK(w[0].kind == dl::pipeline::WarningKind::tcc_encoding);
  CHECK(w[0].text.find("channels.tcc_locked (TCM_Status.TccState, id 0x0D4) reads 1 (slipping)") != std::string::npos);
  CHECK(w[0].text.find("values: {0: open, 1: locked}") != std::string::npos);
}

TEST_CASE("a value outside the map is counted, dropped and named, never read as a state") {
  auto mapped = analyzer().pipeline;
  mapped.channels[dl::dsp::index(Channel::tcc_locked)]->values = {{0.0, 0.0}, {2.0, 2.0}};  // 1 not listed
  const Analysis a = analyse(run().frames, mapped);
  const auto& u = a.diagnostics.unexpected[dl::dsp::index(Channel::tcc_locked)];
  REQUIRE(u.count > 0);
  CHECK(u.distinct == 1);
  CHECK(u.sample[0] == 1.0);
  std::vector<dl::pipeline::Warning> w;
  for (auto& x : warnings_of(run().frames, mapped, false))
    if (x.kind == dl::pipeline::WarningKind::unexpected_value) w.push_back(x);
  REQUIRE(w.size() == 1);
  CHECK(w[0].text.find("said 1 on " + std::to_string(u.count) + " frames") != std::string::npos);
  CHECK(w[0].text.find("(0 open, 2 locked)") != std::string::npos);
}

TEST_CASE("values in the analyzer file: a map, dbc labels, and labels outside the vocabulary") {
  const std::string dir = (std::filesystem::temp_directory_path() / "dl_value_maps").string();
  std::filesystem::create_directories(dir);
  std::string dbc = run_tool_read(source_dir + "/dbc/vehicle.dbc");
  const std::string old_val = "VAL_ 212 TccState 2 \"Locked\" 1 \"Slipping\" 0 \"Open\" ;";
  REQUIRE(dbc.find(old_val) != std::string::npos);
  dbc.replace(dbc.find(old_val), old_val.size(), "VAL_ 212 TccState 1 \"Lock-up engaged\" 0 \"Unlocked\" ;");
  std::ofstream(dir + "/foreign.dbc") << dbc;
  std::string yaml = run_tool_read(source_dir + "/config/analyzer.yaml");
  yaml.replace(yaml.find("dbc: ../dbc/vehicle.dbc"), 23, "dbc: foreign.dbc");
  const std::string tcc = "  tcc_locked: {message: TCM_Status, signal: TccState}";
  const auto with = [&](const std::string& binding) {
    std::string y = yaml;
    y.replace(y.find(tcc), tcc.size(), binding);
    std::ofstream(dir + "/a.yaml") << y;
    return dir + "/a.yaml";
  };
  // The DBC's labels are taken by default (and said so); 2 is not labelled and stays locked.
  const auto by_dbc = dl::pipeline::load_analyzer_config(with(tcc));
  const auto& v = by_dbc.pipeline.channels[dl::dsp::index(Channel::tcc_locked)]->values;
  CHECK(v == std::vector<ValueCode>{{1.0, 2.0}, {0.0, 0.0}, {2.0, 2.0}});
  bool noted = false;
  for (const auto& n : by_dbc.notes) noted = noted || n.find("values from the DBC's VAL_ table") != std::string::npos;
  CHECK(noted);
  const auto explicit_map =
      dl::pipeline::load_analyzer_config(with(tcc.substr(0, tcc.size() - 1) + ", values: {0: unlocked, 1: locked}}"));
  CHECK(explicit_map.pipeline.channels[dl::dsp::index(Channel::tcc_locked)]->values ==
        std::vector<ValueCode>{{0.0, 0.0}, {1.0, 2.0}});
  try {
    (void)dl::pipeline::load_analyzer_config(with(tcc.substr(0, tcc.size() - 1) + ", values: {0: off, 1: warp}}"));
    FAIL("a label outside the vocabulary must be an error");
  } catch (const dl::config::ConfigError& e) {
    REQUIRE(e.problems().size() == 1);
    CHECK(e.problems()[0].find("channels.tcc_locked.values: 'warp' is not a label of tcc_locked") != std::string::npos);
  }
  try {
    const std::string pedal = "  pedal_pct: {message: ECM_Pedal, signal: AccelPedalPosition}";
    std::string y = yaml;
    y.replace(y.find(pedal), pedal.size(),
              "  pedal_pct: {message: ECM_Pedal, signal: AccelPedalPosition, values: {0: open}}");
    std::ofstream(dir + "/b.yaml") << y;
    (void)dl::pipeline::load_analyzer_config(dir + "/b.yaml");
    FAIL("values on a continuous channel must be an error");
  } catch (const dl::config::ConfigError& e) {
    CHECK(e.problems()[0].find("only the enumerated channels") != std::string::npos);
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("latency_s: a channel's value is placed latency_s before its frame, as if the frame were stamped then") {
  // TIS and TOS share TCM_ShaftSpeeds: declaring 5 ms more on both than the default (half their
  // 10 ms cycle, config/analyzer.yaml declares none) must equal restamping its frames 5 ms early.
  const std::uint32_t speeds = analyzer().dbc.find_message("TCM_ShaftSpeeds")->id;
  auto declared = analyzer().pipeline;
  CHECK(declared.channels[dl::dsp::index(Channel::tiss_rpm)]->latency_s == Approx(0.005));
  CHECK(declared.channels[dl::dsp::index(Channel::toss_rpm)]->latency_s == Approx(0.005));
  declared.channels[dl::dsp::index(Channel::tiss_rpm)]->latency_s = 0.010;
  declared.channels[dl::dsp::index(Channel::toss_rpm)]->latency_s = 0.010;
  const Analysis a = analyse(run().frames, declared);
  const Analysis b = analyse(run().frames, analyzer().pipeline, [&](dl::can::CanFrame& f) {
    if (f.id == speeds) f.timestamp_ns -= 5'000'000;
    return true;
  });
  const Analysis none = analyse(run().frames, analyzer().pipeline);
  REQUIRE(a.events.size() >= 6);
  CHECK(events_text(a) == events_text(b));
  CHECK(rom_text(a) == rom_text(b));
  CHECK(rom_text(a) != rom_text(none));  // it measures something: the lash loop moves
}

TEST_CASE("latency_s in the analyzer file: seconds or half_cycle from the DBC's cycle time, bad values named") {
  const std::string dir = (std::filesystem::temp_directory_path() / "dl_latency").string();
  std::filesystem::create_directories(dir);
  std::string yaml = run_tool_read(source_dir + "/config/analyzer.yaml");
  yaml.replace(yaml.find("dbc: ../dbc/vehicle.dbc"), 23, "dbc: " + source_dir + "/dbc/vehicle.dbc");
  const std::string tiss = "  tiss_rpm: {message: TCM_ShaftSpeeds, signal: TransInputSpeed}";
  const auto load = [&](const std::string& binding) {
    std::string y = yaml;
    y.replace(y.find(tiss), tiss.size(), binding);
    std::ofstream(dir + "/a.yaml") << y;
    return dl::pipeline::load_analyzer_config(dir + "/a.yaml");
  };
  const auto half = load("  tiss_rpm: {message: TCM_ShaftSpeeds, signal: TransInputSpeed, latency_s: half_cycle}");
  CHECK(half.pipeline.channels[dl::dsp::index(Channel::tiss_rpm)]->latency_s == Approx(0.005));  // 10 ms cycle
  const auto fixed = load("  tiss_rpm: {message: TCM_ShaftSpeeds, signal: TransInputSpeed, latency_s: 0.0035}");
  CHECK(fixed.pipeline.channels[dl::dsp::index(Channel::tiss_rpm)]->latency_s == 0.0035);
  CHECK(dl::pipeline::analyzer_config_yaml(fixed, "#").find("latency_s: 0.0035") != std::string::npos);
  for (const char* bad : {"-0.001", "nan", "soon", "1"}) {
    INFO(bad);
    try {
      (void)load(std::string("  tiss_rpm: {message: TCM_ShaftSpeeds, signal: TransInputSpeed, latency_s: ") + bad +
                 "}");
      FAIL("accepted");
    } catch (const dl::config::ConfigError& e) {
      CHECK(e.problems()[0].find("channels.tiss_rpm.latency_s: a number of seconds in [0, 0.2], or half_cycle") !=
            std::string::npos);
    }
  }
  std::filesystem::remove_all(dir);
}
