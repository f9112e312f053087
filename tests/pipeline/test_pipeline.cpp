// The pipeline end to end on twin recordings made in-process (frames -> decode -> grid ->
// detector -> estimators -> ROM), its configuration file, and the edge cases of issue 4: no
// events, missing optional channels, events during a shift, a 0.3 s stab, saturated sensors, a
// gap in the log, unknown and short frames.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>

#include "pipeline/pipeline_json.hpp"
#include "pipeline_helpers.hpp"

using namespace pipeline_test;
using dl::dsp::Channel;
using dl::pipeline::AnalyzerConfigError;

namespace {

const std::string g3_run = R"(name: g3
duration_s: 30
gear: 3
seed: 11
procedure: {centre_speed_kph: 56, band_kph: 6, tip_in_pedal: 0.35, stab_pedal: 0.5, stab_s: 0.5}
)";

std::string profile(const std::string& t, const std::string& v, double duration_s, const std::string& extra = "") {
  return "name: profile\nduration_s: " + std::to_string(duration_s) + "\ngear: 4\nstart_speed_kph: 70\nseed: 5\n" + extra +
         "profile: {type: pedal, t_s: [" + t + "], value: [" + v + "]}\n";
}

const Recording& g3() {
  static const Recording r = record(g3_run);
  return r;
}

std::string config_text(const std::string& channels_extra, const std::string& tail = "") {
  return "dbc: ../dbc/vehicle.dbc\nvehicle: vehicle.yaml\nchannels:\n"
         "  tiss_rpm: {message: TCM_ShaftSpeeds, signal: TransInputSpeed}\n"
         "  pedal_pct: {message: ECM_Pedal, signal: AccelPedalPosition}\n"
         "  gear: {message: TCM_Status, signal: GearEngaged}\n" +
         channels_extra + tail;
}

dl::pipeline::AnalyzerConfig load_text(const std::string& text) {
  return dl::pipeline::load_analyzer_config_text(text, "cfg.yaml", source_dir + "/config");
}

bool all_finite(const nlohmann::ordered_json& j) {
  if (j.is_number()) return std::isfinite(j.get<double>());
  if (j.is_object() || j.is_array()) {
    for (const auto& v : j) {
      if (!all_finite(v)) return false;
    }
  }
  return true;
}

}  // namespace

TEST_CASE("config/analyzer.yaml loads, binds every channel to dbc/vehicle.dbc and converts the seat unit") {
  const auto& c = analyzer();
  for (std::size_t i = 0; i < dl::dsp::channel_count; ++i) CHECK(c.pipeline.channels[i].has_value());
  CHECK(c.pipeline.channels[dl::dsp::index(Channel::seat_accel_x_g)]->scale == Approx(1.0 / 9.80665));
  CHECK(c.pipeline.channels[dl::dsp::index(Channel::tiss_rpm)]->scale == 1.0);
  CHECK(c.pipeline.bank.channel[dl::dsp::index(Channel::tiss_rpm)].nominal_cycle_s == Approx(0.010));
  CHECK(c.pipeline.bank.channel[dl::dsp::index(Channel::pedal_pct)].nominal_cycle_s == Approx(0.020));
  CHECK(c.pipeline.detector.ratios.gear_ratio(3) == Approx(2.146));
  CHECK(c.pipeline.detector.ratios.final_drive == Approx(3.55));
}

TEST_CASE("a binding to a missing message or signal names the file:line, the YAML key and the name") {
  const std::string bad = config_text("  toss_rpm: {message: TCM_Shafts, signal: TransOutputSpeed}\n"
                                      "  prop_torque_nm: {message: DAQ_DiffSpeedPropTorque, signal: PropTorque}\n");
  try {
    (void)load_text(bad);
    FAIL("no error");
  } catch (const AnalyzerConfigError& e) {
    REQUIRE(e.problems().size() == 2);
    CHECK_THAT(e.problems()[0], Catch::StartsWith("cfg.yaml:7: channels.toss_rpm: message 'TCM_Shafts' is not in"));
    CHECK_THAT(e.problems()[1], Catch::StartsWith("cfg.yaml:8: channels.prop_torque_nm:") &&
                                    Catch::Contains("has no signal 'PropTorque'"));
  }
}

TEST_CASE("unknown channels, tunables and keys, and out-of-range values are all reported at once") {
  const std::string bad = config_text("  tis_speed: {message: TCM_ShaftSpeeds, signal: TransInputSpeed}\n",
                                      "detector:\n  pedal_on_pct: 150\n  no_such: 1\nshuffle:\n  method: magic\nfoo: 1\n");
  try {
    (void)load_text(bad);
    FAIL("no error");
  } catch (const AnalyzerConfigError& e) {
    const auto& p = e.problems();
    REQUIRE(p.size() == 5);
    CHECK_THAT(p[0], Catch::Contains("channels.tis_speed: unknown channel"));
    CHECK_THAT(p[1], Catch::Contains("detector.pedal_on_pct: 150 is outside [0.1, 90]"));
    CHECK_THAT(p[2], Catch::Contains("detector.no_such: unknown tunable"));
    CHECK_THAT(p[3], Catch::Contains("shuffle.method: 'magic' is not one of peaks|pencil"));
    CHECK_THAT(p[4], Catch::Contains("foo: unknown key"));
  }
}

TEST_CASE("a tunable set in the file reaches the pipeline; --print-config output loads back identically") {
  const auto c = load_text(config_text("", "detector:\n  pedal_on_pct: 7.5\nvdv:\n  form: geometric_mean_code\n"));
  CHECK(c.pipeline.detector.pedal_on_pct == 7.5);
  CHECK(c.pipeline.twvdv.form == dl::dsp::TwvdvForm::geometric_mean_code);
  const std::string written = dl::pipeline::analyzer_config_yaml(c, "# test");
  const auto back = load_text(written);
  for (const auto& t : dl::pipeline::tunables()) {
    INFO(t.key);
    CHECK(t.get(back.pipeline) == t.get(c.pipeline));
  }
  CHECK(back.pipeline.channels[dl::dsp::index(Channel::tiss_rpm)]->signal == "TransInputSpeed");
}

TEST_CASE("pipeline over a 3rd-gear road run: every truth event found within 30 ms, nothing extra") {
  const Recording& r = g3();
  const Analysis a = analyse(r.frames, analyzer().pipeline);
  const Match m = match(a, r.truth);
  CHECK(m.truth >= 6);
  CHECK(m.matched == m.truth);
  CHECK(m.found == m.truth);
  CHECK(m.max_error_s <= 0.030);
  CHECK(a.diagnostics.frames == r.frames.size());
  CHECK(a.diagnostics.unknown_ids == 0);
  CHECK(a.diagnostics.decode_failures == 0);
  CHECK(a.diagnostics.unbound_frames > 0);  // background traffic of the bus
  CHECK(a.diagnostics.vdv_windows > 0);
  for (const auto& e : a.events) {
    CHECK(e.event.gear == 3);
    CHECK(e.vdv_valid);
    const auto j = dl::pipeline::event_json(e, a.origin_ns);
    CHECK(all_finite(j));
    CHECK(j.size() == 15);
  }
}

TEST_CASE("a recording without events gives no events and still VDV windows") {
  const Recording r = record(profile("0, 20", "0, 0", 20));
  const Analysis a = analyse(r.frames, analyzer().pipeline);
  CHECK(r.truth["events"].empty());
  CHECK(a.events.empty());
  CHECK(a.diagnostics.rows > 9000);
  CHECK(a.diagnostics.vdv_windows > 40);
  CHECK_FALSE(a.rom.of(4).any());
}

TEST_CASE("a 0.3 s stab is one SB at the truth time") {
  const Recording r = record(profile("0, 3, 3.02, 3.3, 3.32, 10", "0, 0, 0.5, 0.5, 0, 0", 10));
  const Analysis a = analyse(r.frames, analyzer().pipeline);
  REQUIRE(r.truth["events"].size() == 1);
  CHECK(r.truth["events"][0]["type"] == "SB");
  REQUIRE(a.events.size() == 1);
  CHECK(a.events[0].event.type == dl::detect::EventType::sb);
  CHECK(std::abs(a.t_s(a.events[0]) - r.truth["events"][0]["t_s"].get<double>()) <= 0.030);
  CHECK_FALSE(a.events[0].in_rom_shuffle);  // stabs are reported, not averaged
}

TEST_CASE("a tip-in right after a shift is rejected and counted; one well after it is kept") {
  // 4th, shift to 5th at 5 s, tip-in 0.2 s later, tip-out at 9 s, tip-in at 13 s.
  const Recording r = record(profile("0, 5.2, 5.25, 9, 9.05, 13, 13.05, 18", "0, 0, 0.35, 0.35, 0, 0, 0.35, 0.35", 18,
                                     "gear_schedule:\n  - {t_s: 5, gear: 5}\n"));
  const Analysis a = analyse(r.frames, analyzer().pipeline);
  CHECK(a.diagnostics.detector.rejected_shift + a.diagnostics.detector.rejected_ratio >= 1);
  for (const auto& e : a.events) CHECK(std::abs(a.t_s(e) - 5.2) > 0.5);
  const bool kept = std::any_of(a.events.begin(), a.events.end(), [&](const auto& e) { return std::abs(a.t_s(e) - 13.0) < 0.1; });
  CHECK(kept);
  CHECK(a.diagnostics.detector.gear_changes >= 1);
}

TEST_CASE("missing optional channels: events still found, dependent metrics invalid, VDV from TOSSd") {
  const Recording& r = g3();
  const auto cfg = config_without({Channel::seat_accel_x_g, Channel::prop_torque_nm, Channel::engine_speed_rpm,
                                   Channel::diff_speed_rpm, Channel::wheel_rl_rpm, Channel::wheel_rr_rpm,
                                   Channel::vehicle_speed_kph, Channel::drive_mode, Channel::tcc_locked});
  const Analysis a = analyse(r.frames, cfg);
  const Match m = match(a, r.truth);
  CHECK(m.matched == m.truth);
  CHECK(m.max_error_s <= 0.030);
  REQUIRE(!a.windows.empty());
  CHECK_FALSE(a.windows.front().seat);
  for (const auto& e : a.events) {
    CHECK_FALSE(e.event.pp_seat_g.valid);
    CHECK(e.event.lash_crossings == -1);
    CHECK(e.event.tcc == dl::detect::TccClass::unknown);
    CHECK_FALSE(e.lash_run);
    CHECK(e.event.pp_rpm[1].valid);  // TIS is still there
  }
  CHECK(a.diagnostics.lash_skipped >= 1);
  CHECK_FALSE(a.diagnostics.present[dl::dsp::index(Channel::seat_accel_x_g)]);
}

TEST_CASE("without a pedal the torque trigger finds the same events") {
  const Recording& r = g3();
  const Analysis a = analyse(r.frames, config_without({Channel::pedal_pct}));
  const Match m = match(a, r.truth, 0.3);
  CHECK(m.matched == m.truth);
  CHECK(m.found == m.truth);
  for (const auto& e : a.events) CHECK(e.event.source == dl::detect::TriggerSource::torque);
}

TEST_CASE("a one-second gap in the log is counted per channel and does not lose the other events") {
  const Recording& r = g3();
  const std::int64_t t0 = r.frames.front().timestamp_ns;
  // The gap sits between events (truth events of this run are ~3, 8, 12, 15 s...).
  const auto in_gap = [&](const dl::can::CanFrame& f) {
    const double t = static_cast<double>(f.timestamp_ns - t0) * 1e-9;
    return t > 5.5 && t < 6.5;
  };
  const Analysis a = analyse(r.frames, analyzer().pipeline, [&](dl::can::CanFrame& f) { return !in_gap(f); });
  const auto& tis = a.diagnostics.channel[dl::dsp::index(Channel::tiss_rpm)];
  CHECK(tis.gaps >= 1);
  CHECK(tis.stale_outputs > 100);
  const Match m = match(a, r.truth);
  CHECK(m.matched == m.truth);
  CHECK(a.diagnostics.vdv_invalid_windows >= 1);
}

TEST_CASE("saturated sensors (seat accelerometer clipped, TIS stuck at full scale) give finite, flagged results") {
  const Recording& r = g3();
  const dl::can::Codec codec(analyzer().dbc);
  const auto* seat = codec.find("DAQ_SeatTrackAccel");
  const auto* shafts = codec.find("TCM_ShaftSpeeds");
  REQUIRE(seat != nullptr);
  REQUIRE(shafts != nullptr);
  const std::int64_t t0 = r.frames.front().timestamp_ns;
  const auto saturate = [&](dl::can::CanFrame& f) {
    if (f.id == seat->id()) {
      std::vector<dl::can::SignalValue> v(seat->signal_count());
      seat->decode(f, v);
      const double clipped = std::clamp(v[0].value, -0.3, 0.3);  // a +-0.3 m/s^2 range
      (void)seat->set_physical(f, 0, clipped);
    }
    const double t = static_cast<double>(f.timestamp_ns - t0) * 1e-9;
    if (f.id == shafts->id() && t > 14.0 && t < 14.5) (void)shafts->set_raw(f, 0, 0xFFFF);
    return true;
  };
  const Analysis a = analyse(r.frames, analyzer().pipeline, saturate);
  REQUIRE(!a.events.empty());
  for (const auto& e : a.events) {
    CHECK(all_finite(dl::pipeline::event_json(e, a.origin_ns)));
    if (e.event.pp_seat_g.valid) CHECK(e.event.pp_seat_g.value <= 0.6 / 9.80665 * 1.3);
  }
  CHECK(all_finite(dl::pipeline::rom_json(a.rom)));
  CHECK(all_finite(dl::pipeline::diagnostics_json(a.diagnostics)));
}

TEST_CASE("unknown ids, error and remote frames, and short frames are counted, never decoded") {
  const Recording& r = g3();
  std::vector<dl::can::CanFrame> frames(r.frames.begin(), r.frames.begin() + 20000);
  dl::can::CanFrame unknown = frames[100];
  unknown.id = 0x555;
  dl::can::CanFrame error = frames[101];
  error.flags = dl::can::flag_error;
  dl::can::CanFrame remote = frames[102];
  remote.flags = dl::can::flag_remote;
  frames.insert(frames.begin() + 103, {unknown, error, remote});
  const dl::can::Codec codec(analyzer().dbc);
  const auto* shafts = codec.find("TCM_ShaftSpeeds");
  std::size_t shortened = 0;
  const Analysis a = analyse(frames, analyzer().pipeline, [&](dl::can::CanFrame& f) {
    if (f.id == shafts->id() && shortened < 5) {
      f.len = 2;  // carries TIS, not TOS
      ++shortened;
    }
    return true;
  });
  CHECK(a.diagnostics.unknown_ids == 1);
  CHECK(a.diagnostics.error_frames == 1);
  CHECK(a.diagnostics.remote_frames == 1);
  CHECK(a.diagnostics.decode_failures == 5);
  CHECK(a.diagnostics.frames == frames.size());
}
