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
using dl::config::ConfigError;
using dl::dsp::Channel;

namespace {

const std::string g3_run = R"(name: g3
duration_s: 30
gear: 3
seed: 11
procedure: {centre_speed_kph: 56, band_kph: 6, tip_in_pedal: 0.35, stab_pedal: 0.5, stab_s: 0.5}
)";

std::string profile(const std::string& t, const std::string& v, double duration_s, const std::string& extra = "") {
  return "name: profile\nduration_s: " + std::to_string(duration_s) + "\ngear: 4\nstart_speed_kph: 70\nseed: 5\n" +
         extra + "profile: {type: pedal, t_s: [" + t + "], value: [" + v + "]}\n";
}

const Recording& g3() {
  static const Recording r = record(g3_run);
  return r;
}

const std::string pickup_vehicle =
    "{gear_ratios: [4.696, 2.985, 2.146, 1.769, 1.52, 1.275, 1, 0.854, 0.689, 0.636], final_drive: 3.55, "
    "tire_rolling_radius_m: 0.4}";

std::string config_text(const std::string& channels_extra, const std::string& tail = "",
                        const std::string& vehicle = pickup_vehicle) {
  return "dbc: ../dbc/vehicle.dbc\nvehicle: " + vehicle +
         "\nchannels:\n"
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
  CHECK(c.pipeline.tire_radius_m == Approx(0.40));
}

TEST_CASE("the vehicle block: 1 to 10 gears, reverse optional, every other field required") {
  const auto six = load_text(config_text("", "",
                                         "{gear_ratios: [5.1, 3.2, 2.1, 1.5, 1.1, 0.85], reverse_ratio: 4.8, "
                                         "final_drive: 3.91, tire_rolling_radius_m: 0.36}"));
  const auto& r = six.pipeline.detector.ratios;
  CHECK(r.gear_ratio(1) == 5.1);
  CHECK(r.gear_ratio(6) == 0.85);
  CHECK(r.gear_ratio(7) == 0.0);  // not fitted: never a ratio from another vehicle
  CHECK(r.final_drive == 3.91);
  CHECK(six.pipeline.tire_radius_m == 0.36);
  REQUIRE(six.reverse_ratio.has_value());
  CHECK(*six.reverse_ratio == 4.8);
  CHECK_FALSE(load_text(config_text("")).reverse_ratio.has_value());
}

TEST_CASE("a bad vehicle block names file:line: vehicle.<key> for every problem") {
  const auto problems = [](const std::string& vehicle) {
    try {
      (void)load_text(config_text("", "", vehicle));
    } catch (const ConfigError& e) {
      return e.problems();
    }
    return std::vector<std::string>{};
  };
  SECTION("a missing field, each one") {
    const auto p = problems("{gear_ratios: [3.5, 2.0, 1.0]}");
    REQUIRE(p.size() == 2);
    CHECK(p[0] == "cfg.yaml:2: vehicle.final_drive: missing (ring gear / pinion)");
    CHECK(p[1] == "cfg.yaml:2: vehicle.tire_rolling_radius_m: missing (m, for TOSSd)");
    const auto q = problems("{final_drive: 3.55, tire_rolling_radius_m: 0.4}");
    REQUIRE(q.size() == 1);
    CHECK_THAT(q[0], Catch::StartsWith("cfg.yaml:2: vehicle.gear_ratios: missing"));
  }
  SECTION("not a number, not positive, not finite") {
    const auto p = problems("{gear_ratios: [3.5, x, 0, -1, .inf], final_drive: 3.55abc, tire_rolling_radius_m: .nan}");
    REQUIRE(p.size() == 6);
    CHECK(p[0] == "cfg.yaml:2: vehicle.gear_ratios[2]: not a number");
    CHECK(p[1] == "cfg.yaml:2: vehicle.gear_ratios[3]: must be positive, not 0");
    CHECK(p[2] == "cfg.yaml:2: vehicle.gear_ratios[4]: must be positive, not -1");
    CHECK(p[3] == "cfg.yaml:2: vehicle.gear_ratios[5]: must be a finite number");
    CHECK(p[4] == "cfg.yaml:2: vehicle.final_drive: not a number");
    CHECK(p[5] == "cfg.yaml:2: vehicle.tire_rolling_radius_m: must be a finite number");
  }
  SECTION("no gears, eleven gears, a scalar, an unknown key") {
    CHECK_THAT(problems("{gear_ratios: [], final_drive: 3.55, tire_rolling_radius_m: 0.4}").at(0),
               Catch::Equals("cfg.yaml:2: vehicle.gear_ratios: 0 ratios; list 1 to 10 (TIS/TOS), first gear first"));
    CHECK_THAT(
        problems("{gear_ratios: [9, 8, 7, 6, 5, 4, 3, 2, 1, 0.9, 0.8], final_drive: 3.55, tire_rolling_radius_m: 0.4}")
            .at(0),
        Catch::StartsWith("cfg.yaml:2: vehicle.gear_ratios: 11 ratios; list 1 to 10"));
    CHECK_THAT(problems("{gear_ratios: 3.5, final_drive: 3.55, tire_rolling_radius_m: 0.4}").at(0),
               Catch::StartsWith("cfg.yaml:2: vehicle.gear_ratios: not a list"));
    const auto p = problems("{gear_ratios: [3.5], final_drive: 3.55, tire_rolling_radius_m: 0.4, tire_radius_m: 0.4}");
    REQUIRE(p.size() == 1);
    CHECK_THAT(p[0], Catch::StartsWith("cfg.yaml:2: vehicle.tire_radius_m: unknown key"));
  }
  SECTION("the old file path and the old ratios block are errors, not silently read") {
    const auto p = problems("vehicle.yaml");
    REQUIRE(p.size() == 1);
    CHECK_THAT(p[0],
               Catch::StartsWith("cfg.yaml:2: vehicle: a vehicle file is no longer read: write the block inline"));
    const auto q = problems(pickup_vehicle + "\nratios: {gears: [3.5], final_drive: 3.73}");
    REQUIRE(q.size() == 1);
    CHECK_THAT(q[0], Catch::StartsWith("cfg.yaml:3: ratios: unknown key"));
  }
  SECTION("no vehicle block at all") {
    try {
      (void)load_text(
          "dbc: ../dbc/vehicle.dbc\nchannels:\n  tiss_rpm: {message: TCM_ShaftSpeeds, signal: TransInputSpeed}\n");
      FAIL("no error");
    } catch (const ConfigError& e) {
      REQUIRE(e.problems().size() == 1);
      CHECK(e.problems()[0] == "cfg.yaml: vehicle: missing (gear_ratios, final_drive, tire_rolling_radius_m)");
    }
  }
}

TEST_CASE("a binding to a missing message or signal names the file:line, the YAML key and the name") {
  const std::string bad = config_text(
      "  toss_rpm: {message: TCM_Shafts, signal: TransOutputSpeed}\n"
      "  prop_torque_nm: {message: DAQ_DiffSpeedPropTorque, signal: PropTorque}\n");
  try {
    (void)load_text(bad);
    FAIL("no error");
  } catch (const ConfigError& e) {
    REQUIRE(e.problems().size() == 2);
    CHECK_THAT(e.problems()[0], Catch::StartsWith("cfg.yaml:7: channels.toss_rpm: message 'TCM_Shafts' is not in"));
    CHECK_THAT(e.problems()[1], Catch::StartsWith("cfg.yaml:8: channels.prop_torque_nm:") &&
                                    Catch::Contains("has no signal 'PropTorque'"));
  }
}

TEST_CASE("unknown channels, tunables and keys, and out-of-range values are all reported at once") {
  const std::string bad =
      config_text("  tis_speed: {message: TCM_ShaftSpeeds, signal: TransInputSpeed}\n",
                  "detector:\n  pedal_on_pct: 150\n  no_such: 1\nshuffle:\n  method: magic\nfoo: 1\n");
  try {
    (void)load_text(bad);
    FAIL("no error");
  } catch (const ConfigError& e) {
    const auto& p = e.problems();
    REQUIRE(p.size() == 5);
    CHECK_THAT(p[0], Catch::Contains("channels.tis_speed: unknown channel"));
    CHECK_THAT(p[1], Catch::Contains("detector.pedal_on_pct: 150 is outside [0.1, 90]"));
    CHECK_THAT(p[2], Catch::Contains("detector.no_such: unknown tunable"));
    CHECK_THAT(p[3], Catch::Contains("shuffle.method: 'magic' is not one of peaks|pencil"));
    CHECK_THAT(p[4], Catch::Contains("foo: unknown key"));
  }
}

TEST_CASE("a tunable set in the file reaches the pipeline, --print-config output loads back identically") {
  const auto c = load_text(config_text("", "detector:\n  pedal_on_pct: 7.5\nvdv:\n  form: geometric_mean_code\n"));
  CHECK(c.pipeline.detector.pedal_on_pct == 7.5);
  CHECK(c.pipeline.twvdv.form == dl::dsp::TwvdvForm::geometric_mean_code);
  const std::string written = dl::pipeline::analyzer_config_yaml(c, "# test");
  const auto back = load_text(written);
  for (const auto& t : dl::pipeline::tunables()) {
    INFO(t.row.key);
    CHECK(t.get(back.pipeline) == t.get(c.pipeline));
  }
  CHECK(back.pipeline.channels[dl::dsp::index(Channel::tiss_rpm)]->signal == "TransInputSpeed");
  CHECK(back.pipeline.detector.ratios.gear == c.pipeline.detector.ratios.gear);
  CHECK(back.pipeline.detector.ratios.final_drive == c.pipeline.detector.ratios.final_drive);
  CHECK(back.pipeline.tire_radius_m == c.pipeline.tire_radius_m);
  CHECK_FALSE(back.reverse_ratio.has_value());

  const auto six = load_text(config_text("", "",
                                         "{gear_ratios: [5.1, 3.2, 2.1, 1.5, 1.1, 0.85], reverse_ratio: 4.8, "
                                         "final_drive: 3.91, tire_rolling_radius_m: 0.36}"));
  const auto six_back = load_text(dl::pipeline::analyzer_config_yaml(six, "# six"));
  CHECK(six_back.pipeline.detector.ratios.gear == six.pipeline.detector.ratios.gear);
  CHECK(six_back.pipeline.detector.ratios.final_drive == 3.91);
  CHECK(six_back.pipeline.tire_radius_m == 0.36);
  CHECK(six_back.reverse_ratio == six.reverse_ratio);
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
    CHECK(j.size() == 17);  // the documented event keys (tests/cli/test_analyze.cpp lists them)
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

TEST_CASE("a tip-in right after a shift is rejected and counted, one well after it is kept") {
  // 4th, shift to 5th at 5 s, tip-in 0.2 s later, tip-out at 9 s, tip-in at 13 s.
  const Recording r = record(profile("0, 5.2, 5.25, 9, 9.05, 13, 13.05, 18", "0, 0, 0.35, 0.35, 0, 0, 0.35, 0.35", 18,
                                     "gear_schedule:\n  - {t_s: 5, gear: 5}\n"));
  const Analysis a = analyse(r.frames, analyzer().pipeline);
  CHECK(a.diagnostics.detector.rejected_shift + a.diagnostics.detector.rejected_ratio >= 1);
  for (const auto& e : a.events) CHECK(std::abs(a.t_s(e) - 5.2) > 0.5);
  const bool kept =
      std::any_of(a.events.begin(), a.events.end(), [&](const auto& e) { return std::abs(a.t_s(e) - 13.0) < 0.1; });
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
