// A recording in a DBC that is not the twin's (issue 10: "recordings from a driveline model the
// tool has never seen ... another DBC"): the replay writes its simulation in the twin's own DBC
// and reads it with the twin's bindings (explain/twin_side.hpp). The fixture is a twin recording
// re-encoded into foreign_logger.dbc (tests/common/foreign_dbc.hpp): the same physics, so the
// replay must come back as close as it does through the twin's DBC.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "bundled_configs.hpp"
#include "config/param_table.hpp"
#include "explain/replay.hpp"
#include "explain/twin_side.hpp"
#include "foreign_dbc.hpp"
#include "twin/recorder.hpp"
#include "twin/scenario.hpp"

using namespace dl;
using explain::Trace;

namespace {

using bundled::analyzer;
using bundled::vehicle;

const std::string twin_dbc = bundled::source_dir() + "/dbc/vehicle.dbc";

const pipeline::AnalyzerConfig& foreign_analyzer() {
  static const pipeline::AnalyzerConfig a = pipeline::load_analyzer_config(foreign::analyzer_path());
  return a;
}

// Four tip-ins with their tip-outs in 4th from 62 km/h (test_replay.cpp's drive).
const std::string scenario_text =
    "name: foreign_check\nduration_s: 24\ngear: 4\nstart_speed_kph: 62\nseed: 5\ncalibration: normal\n"
    "profile:\n  type: pedal\n"
    "  t_s:   [0, 1, 1.1, 4, 4.1, 7, 7.1, 10, 10.1, 13, 13.1, 16, 16.1, 19, 19.1, 24]\n"
    "  value: [0, 0, 0.3, 0.3, 0, 0, 0.4, 0.4, 0, 0, 0.25, 0.25, 0, 0, 0.35, 0.35]\n";

const std::vector<can::CanFrame>& twin_recording() {
  static const std::vector<can::CanFrame> frames = [] {
    const twin::ScenarioRun run = twin::load_scenario_text(scenario_text, "foreign_check.yaml", vehicle());
    twin::Recorder rec(run, analyzer().dbc);
    std::vector<can::CanFrame> out;
    (void)rec.run([&](const can::CanFrame& f) { out.push_back(f); });
    return out;
  }();
  return frames;
}

explain::ReplayOptions twin_side_options() {
  explain::ReplayOptions o;
  o.twin_dbc_path = twin_dbc;
  o.twin_sensors = vehicle().sensors;
  return o;
}

const pipeline::ChannelBinding& bound(const pipeline::AnalyzerConfig& a, dsp::Channel c) {
  const auto& b = a.pipeline.channels[dsp::index(c)];
  REQUIRE(b.has_value());
  return *b;
}

}  // namespace

TEST_CASE("twin side: the twin's DBC needs none and another names the twin signals it lacks", "[explain][twin_side]") {
  CHECK(explain::missing_twin_signals(analyzer().dbc).empty());
  const auto missing = explain::missing_twin_signals(foreign_analyzer().dbc);
  CHECK(missing.size() == twin::recorder_required_signals().size());
  CHECK(std::find(missing.begin(), missing.end(), "TransInputSpeed") != missing.end());
}

TEST_CASE("twin side: the twin's bindings for the recording's channels, placed in time by the twin's sensors",
          "[explain][twin_side]") {
  twin::SensorsSection s = vehicle().sensors;
  s.diff_speed_method = twin::SpeedMethod::count_per_cycle;
  s.prop_torque_bandwidth_hz = 20.0;
  pipeline::AnalyzerConfig rec = foreign_analyzer();
  rec.pipeline.channels[dsp::index(dsp::Channel::wheel_rr_rpm)].reset();  // not measured on this vehicle
  rec.pipeline.detector.pedal_on_pct = 7.5;                               // a tunable of the user's
  const pipeline::AnalyzerConfig side = explain::twin_side_config(rec, twin_dbc, s);
  CHECK(side.dbc_path == std::filesystem::absolute(twin_dbc).string());
  CHECK(bound(side, dsp::Channel::tiss_rpm).signal == "TransInputSpeed");
  CHECK(bound(side, dsp::Channel::tiss_rpm).message == "TCM_ShaftSpeeds");
  CHECK(bound(side, dsp::Channel::tiss_rpm).latency_s == 0.0);                  // edge-timed, sent at its slot
  CHECK(bound(side, dsp::Channel::diff_speed_rpm).latency_s == Approx(0.005));  // counted over a 10 ms cycle
  CHECK(bound(side, dsp::Channel::prop_torque_nm).latency_s == Approx(1.0 / (2.0 * std::numbers::pi * 20.0)));
  CHECK(bound(side, dsp::Channel::seat_accel_x_g).scale == Approx(1.0 / 9.80665));  // m/s^2 in the DBC
  CHECK_FALSE(side.pipeline.channels[dsp::index(dsp::Channel::wheel_rr_rpm)].has_value());
  CHECK(side.pipeline.detector.pedal_on_pct == 7.5);
  CHECK(side.pipeline.detector.ratios.final_drive == rec.pipeline.detector.ratios.final_drive);
  // The foreign recording's own DBC is not the twin's: refused by name.
  CHECK_THROWS_WITH(explain::twin_side_config(rec, foreign::dbc_path(), s),
                    Catch::Matchers::Contains("foreign_logger.dbc: not the twin's DBC"));
}

TEST_CASE("twin side: a recording in another DBC replays as close as the same recording in the twin's",
          "[explain][twin_side]") {
  const std::vector<can::CanFrame> foreign_frames = foreign::reencode(twin_recording(), analyzer().dbc);
  REQUIRE(foreign_frames.size() > 10000);
  const explain::Replay same = explain::replay_frames(twin_recording(), "foreign_check", analyzer(), vehicle());
  const explain::Replayer rp =
      explain::Replayer::from_frames(foreign_frames, "foreign_check", foreign_analyzer(), twin_side_options());
  CHECK(rp.foreign_dbc());
  CHECK(rp.simulation_side().dbc_path.find("vehicle.dbc") != std::string::npos);
  const explain::Replay other = rp.replay(vehicle());
  REQUIRE(other.events.size() == same.events.size());
  const auto a = explain::fit_over_events(same);
  const auto b = explain::fit_over_events(other);
  for (Trace t : {Trace::tis_rpm, Trace::tos_rpm, Trace::diff_rpm, Trace::engine_rpm, Trace::prop_torque_nm,
                  Trace::seat_accel_mps2}) {
    const std::size_t i = explain::index(t);
    INFO(explain::trace_name(t) << ": nrmse " << a[i].nrmse << " through the twin's DBC, " << b[i].nrmse
                                << " through the foreign one");
    std::printf("%-16s nrmse twin DBC %.5f  foreign DBC %.5f\n", explain::trace_name(t).data(), a[i].nrmse, b[i].nrmse);
    REQUIRE(b[i].samples > 10000);
    CHECK(b[i].nrmse <= 1.3 * a[i].nrmse + 0.001);
  }
  // The same recording read with a wrong latency for its torque bridge (0 for 4 ms) no longer
  // lines up: the comparison sees the time base (the check above can fail).
  pipeline::AnalyzerConfig late = foreign_analyzer();
  late.pipeline.channels[dsp::index(dsp::Channel::prop_torque_nm)]->latency_s = 0.030;
  const explain::Replay skewed =
      explain::Replayer::from_frames(foreign_frames, "foreign_check", late, twin_side_options()).replay(vehicle());
  const auto c = explain::fit_over_events(skewed);
  const std::size_t p = explain::index(Trace::prop_torque_nm);
  CHECK(c[p].nrmse > 1.5 * b[p].nrmse);
}

TEST_CASE("twin side: a recording in another DBC without the twin's DBC is refused, saying what is needed",
          "[explain][twin_side]") {
  const std::vector<can::CanFrame> foreign_frames = foreign::reencode(twin_recording(), analyzer().dbc);
  CHECK_THROWS_WITH(explain::Replayer::from_frames(foreign_frames, "rec.log", foreign_analyzer()),
                    Catch::Matchers::Contains("rec.log: replay:") && Catch::Matchers::Contains("not the twin's DBC") &&
                        Catch::Matchers::Contains("TransInputSpeed"));
}

// Another logger rarely has the twin's DAQ: without the seat accelerometer, the strain bridge and
// the differential pickup, the replay compares what is measured (the shaft and wheel speeds), and
// a logger without a gear signal is refused by what it lacks.
TEST_CASE("twin side: a logger measuring fewer channels replays on what it has, and one without a gear is refused",
          "[explain][twin_side]") {
  const std::vector<can::CanFrame> foreign_frames = foreign::reencode(twin_recording(), analyzer().dbc);
  pipeline::AnalyzerConfig lean = foreign_analyzer();
  for (dsp::Channel c : {dsp::Channel::seat_accel_x_g, dsp::Channel::prop_torque_nm, dsp::Channel::diff_speed_rpm})
    lean.pipeline.channels[dsp::index(c)].reset();
  const explain::Replayer rp = explain::Replayer::from_frames(foreign_frames, "lean.log", lean, twin_side_options());
  CHECK_FALSE(rp.simulation_side().pipeline.channels[dsp::index(dsp::Channel::seat_accel_x_g)].has_value());
  const auto fit = explain::fit_over_events(rp.replay(vehicle()));
  for (Trace t : {Trace::seat_accel_mps2, Trace::prop_torque_nm, Trace::diff_rpm})
    CHECK(fit[explain::index(t)].samples == 0);
  for (Trace t : {Trace::tis_rpm, Trace::tos_rpm, Trace::engine_rpm}) {
    INFO(explain::trace_name(t));
    CHECK(fit[explain::index(t)].samples > 10000);
    CHECK(fit[explain::index(t)].nrmse < 0.005);
  }
  pipeline::AnalyzerConfig no_gear = foreign_analyzer();
  no_gear.pipeline.channels[dsp::index(dsp::Channel::gear)].reset();
  CHECK_THROWS_WITH(
      explain::Replayer::from_frames(foreign_frames, "no_gear.log", no_gear, twin_side_options()).replay(vehicle()),
      Catch::Matchers::Contains("no_gear.log: replay:") && Catch::Matchers::Contains("gear"));
}
