// Scenarios, sensors and recordings: YAML errors, the gear x speed x mode matrix, the decoded
// recording's consistency with physics and the DBC, determinism, and the truth file.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include "can/candump.hpp"
#include "can/codec.hpp"
#include "can/dbc.hpp"
#include "twin/driver.hpp"
#include "twin/recorder.hpp"
#include "twin/sensors.hpp"
#include "twin_helpers.hpp"

using namespace dl::twin;

namespace {

const std::string source_dir = DRIVELINE_SOURCE_DIR;

const dl::can::Database& dbc() {
  static const dl::can::Database db = [] {
    auto parsed = dl::can::parse_dbc_file(source_dir + "/dbc/vehicle.dbc");
    REQUIRE(parsed.ok());
    return std::move(*parsed.database);
  }();
  return db;
}

std::string scenario_error(const std::string& text) {
  try {
    (void)load_scenario_text(text, "sc.yaml", twin_test::vehicle());
  } catch (const dl::config::ConfigError& e) {
    return e.what();
  }
  return "";
}

ScenarioRun procedure_run(int gear, double kph, CalibrationKind cal, int drive, double duration_s) {
  ScenarioRun r{Scenario{}, twin_test::vehicle()};
  r.scenario.name = "matrix";
  r.scenario.gear = gear;
  r.scenario.duration_s = duration_s;
  r.scenario.calibration = cal;
  r.params.effects.awd_split = drive == 1;
  r.params.effects.payload_mass = drive == 2;
  r.scenario.seed = static_cast<std::uint64_t>(gear * 1000 + kph);
  ProcedureSpec p;
  p.centre_speed_kph = kph;
  r.scenario.procedure = p;
  return r;
}

struct Decoded {
  std::map<std::string, std::vector<double>> t;  // per signal: frame time (s from start)
  std::map<std::string, std::vector<double>> v;
  std::map<std::uint32_t, std::vector<double>> frame_t;  // per id
  std::vector<dl::can::CanFrame> frames;
};

Decoded record(const ScenarioRun& run, nlohmann::ordered_json* truth = nullptr) {
  const dl::can::Codec codec(dbc());
  Recorder rec(run, dbc());
  Decoded d;
  std::vector<dl::can::SignalValue> values(codec.max_signal_count());
  rec.run([&](const dl::can::CanFrame& f) { d.frames.push_back(f); });
  const double epoch = 1700000000.0;
  for (const auto& f : d.frames) {
    const double ts = static_cast<double>(f.timestamp_ns) * 1e-9 - epoch;
    d.frame_t[f.id].push_back(ts);
    const auto* m = codec.find(f);
    REQUIRE(m != nullptr);
    m->decode(f, values);
    for (std::size_t i = 0; i < m->signal_count(); ++i) {
      d.t[m->signal_name(i)].push_back(ts);
      d.v[m->signal_name(i)].push_back(values[i].value);
    }
  }
  if (truth) *truth = rec.truth();
  return d;
}

double median(std::vector<double> x) {
  std::sort(x.begin(), x.end());
  return x[x.size() / 2];
}

// Value of signal `name` at the sample nearest to time t.
double at(const Decoded& d, const std::string& name, double t) {
  const auto& ts = d.t.at(name);
  const auto it = std::lower_bound(ts.begin(), ts.end(), t);
  const auto i =
      static_cast<std::size_t>(std::min<std::ptrdiff_t>(it - ts.begin(), static_cast<std::ptrdiff_t>(ts.size()) - 1));
  return d.v.at(name)[i];
}

}  // namespace

TEST_CASE("scenario YAML errors name the file, line and key", "[twin][scenario]") {
  CHECK(scenario_error("gear: 3\nprocedure: {centre_speed_kph: 56}\nspeeed: 3\n")
            .find("sc.yaml:3: speeed: unknown key") != std::string::npos);
  CHECK(scenario_error("calibration: eco\nprocedure: {}\n").find("sc.yaml:1: calibration: expected normal or sport") !=
        std::string::npos);
  CHECK(scenario_error("gear: 12\nprocedure: {}\n").find("sc.yaml:1: gear: 12 outside [1, 10]") != std::string::npos);
  CHECK(scenario_error("procedure: {stab_s: 1.5}\n").find("procedure.stab_s: 1.5 outside") != std::string::npos);
  CHECK(scenario_error("procedure: {}\nprofile: {type: pedal, t_s: [0, 1], value: [0, 1]}\n")
            .find("exactly one of procedure or profile") != std::string::npos);
  CHECK(scenario_error("profile: {type: pedal, t_s: [0, 2, 1], value: [0, 1, 0]}\n")
            .find("profile.t_s: must be strictly increasing") != std::string::npos);
  CHECK(scenario_error("procedure: {}\noverrides:\n  engine:\n    inertia: 0.3\n")
            .find("sc.yaml:4: engine.inertia: unknown key") != std::string::npos);
  CHECK(scenario_error("procedure: {}\noverrides:\n  effects: {lash: 0}\n")
            .find("effects.lash: expected true or false") != std::string::npos);
  CHECK(scenario_error("procedure: {}\ngrade: {t_s: [0, 10], distance_m: [0, 5], percent: [0, 1]}\n")
            .find("exactly one of t_s or distance_m") != std::string::npos);
  CHECK_THROWS_WITH(load_scenario("/nonexistent.yaml", twin_test::vehicle()), Catch::Contains("/nonexistent.yaml"));
}

TEST_CASE("every committed scenario loads", "[twin][scenario]") {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(source_dir + "/config/scenarios")) {
    if (e.path().extension() != ".yaml") continue;
    INFO(e.path());
    const ScenarioRun r = load_scenario(e.path().string(), twin_test::vehicle());
    CHECK(r.scenario.duration_s > 0.0);
    ++n;
  }
  CHECK(n >= 10);
  const ScenarioRun locked =
      load_scenario(source_dir + "/config/scenarios/torque_steps_locked.yaml", twin_test::vehicle());
  CHECK_FALSE(locked.params.effects.tc_slip);  // overrides reach the vehicle
  CHECK(locked.params.calibration.normal.rise_rate_nm_per_s == 3000.0);
  const ScenarioRun awd =
      load_scenario(source_dir + "/config/scenarios/road_g4_73_sport_4wd.yaml", twin_test::vehicle());
  CHECK(awd.params.effects.awd_split);
  CHECK(awd.scenario.calibration == CalibrationKind::sport);
}

TEST_CASE("road procedure runs for gears 3-6 x 56/73/88 km/h x normal/sport x 2WD/4WD/loaded",
          "[twin][scenario][matrix]") {
  for (int gear = 3; gear <= 6; ++gear) {
    for (double kph : {56.0, 73.0, 88.0}) {
      for (auto cal : {CalibrationKind::normal, CalibrationKind::sport}) {
        for (int drive = 0; drive < 3; ++drive) {
          INFO("gear " << gear << " " << kph << " km/h " << (cal == CalibrationKind::sport ? "sport" : "normal")
                       << " drive " << drive);
          const ScenarioRun run = procedure_run(gear, kph, cal, drive, 32.0);
          Recorder rec(run, dbc());
          std::uint64_t frames = 0;
          const RecordingStats st = rec.run([&](const dl::can::CanFrame&) { ++frames; });
          CHECK(st.frames == frames);
          CHECK(st.frames_per_s() >= 1500.0);
          CHECK(st.clamped_values == 0);
          const auto truth = rec.truth();
          std::set<std::string> types;
          for (const auto& e : truth["events"]) types.insert(e["type"].get<std::string>());
          CHECK(types == std::set<std::string>{"TI", "TO", "SB"});
          const double f_ti = truth["gears"][std::to_string(gear)]["ti_freq_hz"].get<double>();
          CHECK(f_ti > 2.0);
          CHECK(f_ti < 9.0);
        }
      }
    }
  }
}

TEST_CASE("a recording decodes to signals consistent with the DBC and with physics", "[twin][recording]") {
  const ScenarioRun run = load_scenario(source_dir + "/config/scenarios/road_g4_73.yaml", twin_test::vehicle());
  ScenarioRun shorter = run;
  shorter.scenario.duration_s = 30.0;
  nlohmann::ordered_json truth;
  const Decoded d = record(shorter, &truth);

  SECTION("cycle times are the DBC's, timestamps never go back") {
    for (const auto& m : dbc().messages) {
      if (m.cycle_time_ms == 0) continue;
      INFO(m.name);
      const auto& ts = d.frame_t.at(m.id);
      std::vector<double> dt;
      for (std::size_t i = 1; i < ts.size(); ++i) dt.push_back(ts[i] - ts[i - 1]);
      CHECK(median(dt) == Approx(m.cycle_time_ms * 1e-3).epsilon(0.05));
    }
    for (std::size_t i = 1; i < d.frames.size(); ++i) CHECK(d.frames[i].timestamp_ns >= d.frames[i - 1].timestamp_ns);
    CHECK(static_cast<double>(d.frames.size()) / 30.0 >= 1500.0);
  }
  SECTION("shaft speeds agree through the ratios; vehicle speed through the rolling radius") {
    const auto& p = shorter.params;
    std::vector<double> tis_over_tos, tos_over_diff, speed_ratio;
    for (std::size_t i = 0; i < d.t.at("TransInputSpeed").size(); ++i) {
      const double t = d.t.at("TransInputSpeed")[i];
      tis_over_tos.push_back(d.v.at("TransInputSpeed")[i] / d.v.at("TransOutputSpeed")[i]);
      tos_over_diff.push_back(d.v.at("TransOutputSpeed")[i] / at(d, "DiffSpeed", t));
      speed_ratio.push_back(at(d, "VehicleSpeed", t) /
                            (at(d, "WheelSpeedFL", t) / rpm_per_rad_s * p.tire.rolling_radius_m * 3.6));
    }
    CHECK(median(tis_over_tos) == Approx(p.transmission.ratios[3]).epsilon(0.005));
    CHECK(median(tos_over_diff) == Approx(p.differential.ratio).epsilon(0.005));
    CHECK(median(speed_ratio) == Approx(1.0).epsilon(0.01));
    // Speed quantisation: tone-wheel speeds are not a smooth float copy of the truth.
    std::set<double> distinct(d.v.at("TransInputSpeed").begin(), d.v.at("TransInputSpeed").end());
    CHECK(distinct.size() > 100);
  }
  SECTION("status signals and counters") {
    for (double g : d.v.at("GearEngaged")) CHECK(g == 4.0);
    for (double dm : d.v.at("DriveMode")) CHECK(dm == 0.0);
    std::set<double> tcc(d.v.at("TccState").begin(), d.v.at("TccState").end());
    CHECK(tcc.count(2.0) == 1);  // locked most of the time
    CHECK(tcc.count(1.0) == 1);  // and slipping on tip-ins
    const auto& c = d.v.at("EcmCounter");
    for (std::size_t i = 1; i < c.size(); ++i) CHECK(c[i] == std::fmod(c[i - 1] + 1.0, 16.0));
  }
  SECTION("prop-shaft torque follows the engine torque through the gear in steady drive") {
    const double ig = shorter.params.transmission.ratios[3];
    std::vector<double> ratio;
    for (std::size_t i = 0; i < d.t.at("PropShaftTorque").size(); ++i) {
      const double t = d.t.at("PropShaftTorque")[i];
      const double eng = at(d, "EngineTorqueActual", t);
      if (eng > 150.0) ratio.push_back(d.v.at("PropShaftTorque")[i] / (eng * ig));
    }
    REQUIRE(ratio.size() > 50);
    // The CAN estimate is biased high (gain 1.04, +6 Nm) and the spin losses take a little.
    CHECK(median(ratio) > 0.85);
    CHECK(median(ratio) < 1.0);
  }
  SECTION("the truth's events are the pedal signal's Eq. 8 events") {
    // Independent classification from the decoded 20 ms pedal signal.
    std::vector<std::pair<std::string, double>> found;
    const auto& pt = d.t.at("AccelPedalPosition");
    const auto& pv = d.v.at("AccelPedalPosition");
    double rise = -1.0;
    for (std::size_t i = 1; i < pv.size(); ++i) {
      if (pv[i - 1] <= 5.0 && pv[i] > 5.0) rise = pt[i];
      if (pv[i - 1] > 5.0 && pv[i] <= 5.0 && rise >= 0.0) {
        if (pt[i] - rise < 1.0) {
          found.emplace_back("SB", rise);
        } else {
          found.emplace_back("TI", rise);
          found.emplace_back("TO", pt[i]);
        }
        rise = -1.0;
      }
    }
    std::vector<std::pair<std::string, double>> expected;
    for (const auto& e : truth["events"]) {
      if (e["t_s"].get<double>() < pt.back() - 1.5)
        expected.emplace_back(e["type"].get<std::string>(), e["t_s"].get<double>());
    }
    REQUIRE(found.size() >= expected.size());
    for (std::size_t i = 0; i < expected.size(); ++i) {
      INFO("event " << i);
      CHECK(found[i].first == expected[i].first);
      CHECK(std::abs(found[i].second - expected[i].second) < 0.045);  // one 20 ms pedal frame + jitter
    }
  }
}

TEST_CASE("the truth file has exactly the issue's layout", "[twin][recording]") {
  ScenarioRun run = load_scenario(source_dir + "/config/scenarios/mixed_drive.yaml", twin_test::vehicle());
  run.scenario.duration_s = 70.0;
  Recorder rec(run, dbc());
  (void)rec.run([](const dl::can::CanFrame&) {});
  const auto t = rec.truth();
  std::vector<std::string> keys;
  for (const auto& [k, v] : t.items()) keys.push_back(k);
  CHECK(keys == std::vector<std::string>{"vehicle", "effects", "overrides", "gears", "events"});
  CHECK(t["overrides"].is_object());
  CHECK(t["overrides"].empty());  // mixed_drive sets nothing: the vehicle file as it is
  CHECK(t["effects"].size() == 10);
  for (auto name : effect_names()) CHECK(t["effects"][std::string(name)].is_boolean());
  CHECK(t["gears"].size() == 4);  // 3, 4, 5, 6 of the schedule
  for (const auto& [g, v] : t["gears"].items()) {
    std::set<std::string> gk;
    for (const auto& [k, x] : v.items()) gk.insert(k);
    CHECK(gk == std::set<std::string>{"ti_freq_hz", "to_freq_hz", "ti_zeta", "to_zeta", "lash_deg", "ti_open_freq_hz",
                                      "to_open_freq_hz", "ti_open_zeta", "to_open_zeta"});
    for (const auto& [k, x] : v.items()) {
      INFO("gear " << g << " " << k);
      REQUIRE(x.is_number());
      CHECK(std::isfinite(x.get<double>()));
      CHECK(x.get<double>() > 0.0);
    }
    CHECK(v["to_freq_hz"].get<double>() < v["ti_freq_hz"].get<double>());
    CHECK(v["lash_deg"].get<double>() > 5.0);  // a few degrees at the wheels, times the ratios
    // Lock-up open: less engine inertia in the mode and the converter's slip damping it.
    CHECK(v["ti_open_zeta"].get<double>() > v["ti_zeta"].get<double>());
    CHECK(v["to_open_zeta"].get<double>() > v["to_zeta"].get<double>());
  }
  double prev = -1.0;
  std::set<int> gears_seen;
  for (const auto& e : t["events"]) {
    std::set<std::string> ek;
    for (const auto& [k, x] : e.items()) ek.insert(k);
    // The three keys, then the event's own operating point and shuffle (recorder.hpp).
    CHECK(ek == std::set<std::string>{"type", "t_s", "gear", "lockup", "point_t_s", "speed_kph", "pedal",
                                      "engine_torque_nm", "clutch_torque_nm", "engine_rpm", "map_gain_nm_per_rpm",
                                      "shuffle_freq_hz", "shuffle_zeta"});
    CHECK((e["lockup"] == "locked" || e["lockup"] == "open"));
    CHECK(e["point_t_s"].get<double>() > e["t_s"].get<double>());
    REQUIRE(e["shuffle_freq_hz"].is_number());
    CHECK(e["shuffle_freq_hz"].get<double>() > 2.0);
    CHECK(e["shuffle_freq_hz"].get<double>() < 12.0);
    CHECK(e["shuffle_zeta"].get<double>() > 0.0);
    CHECK(e["t_s"].get<double>() >= prev);
    prev = e["t_s"].get<double>();
    gears_seen.insert(e["gear"].get<int>());
  }
  CHECK(gears_seen == std::set<int>{3, 4, 5, 6});
}

TEST_CASE("a seed reproduces a recording, another seed changes it", "[twin][recording]") {
  const auto make = [](std::uint64_t seed) {
    ScenarioRun run = procedure_run(5, 73.0, CalibrationKind::normal, 0, 8.0);
    run.scenario.seed = seed;
    return record(run).frames;
  };
  const auto a = make(1), b = make(1), c = make(2);
  CHECK(a == b);
  CHECK(a != c);
}

TEST_CASE("a recording written by CandumpWriter reads back frame for frame", "[twin][recording]") {
  const auto path = std::filesystem::temp_directory_path() / "twin_test_recording.log";
  const ScenarioRun run = procedure_run(3, 56.0, CalibrationKind::sport, 1, 5.0);
  Recorder rec(run, dbc());
  std::vector<dl::can::CanFrame> sent;
  {
    dl::can::CandumpWriter w(path.string());
    (void)rec.run([&](const dl::can::CanFrame& f) {
      sent.push_back(f);
      w.write(f, "can0");
    });
    w.close();
  }
  dl::can::CandumpReader r(path.string());
  dl::can::CanFrame f;
  std::size_t i = 0;
  while (r.next(f)) {
    REQUIRE(i < sent.size());
    CHECK(f.id == sent[i].id);
    CHECK(f.data == sent[i].data);
    CHECK(std::abs(f.timestamp_ns - sent[i].timestamp_ns) < 1000);  // candump keeps microseconds
    ++i;
  }
  CHECK(i == sent.size());
  CHECK(r.error_count() == 0);
  std::filesystem::remove(path);
}

TEST_CASE("tone-wheel speed measurement", "[twin][sensors]") {
  Rng rng(5);
  SECTION("exact at constant speed without pitch errors") {
    ToothedWheel w;
    w.configure(48, 1e-7, 0.0, rng);
    const double speed = 150.0;  // rad/s
    w.reset(0.0, 0.3, speed);
    double t = 0.0, a = 0.3;
    for (int slot = 0; slot < 50; ++slot) {
      for (int i = 0; i < 20; ++i) {
        w.update(t, a, t + 5e-4, a + speed * 5e-4);
        t += 5e-4;
        a += speed * 5e-4;
      }
      CHECK(w.sample(t) == Approx(speed).epsilon(1e-5));
    }
  }
  SECTION("pitch errors add tooth noise but no bias") {
    ToothedWheel w;
    w.configure(36, 1e-6, 2e-3, rng);
    const double speed = 300.0;
    w.reset(0.0, 0.0, speed);
    double t = 0.0, a = 0.0, sum = 0.0, spread = 0.0;
    const int n = 400;
    for (int slot = 0; slot < n; ++slot) {
      for (int i = 0; i < 20; ++i) {
        w.update(t, a, t + 5e-4, a + speed * 5e-4);
        t += 5e-4;
        a += speed * 5e-4;
      }
      const double s = w.sample(t);
      sum += s;
      spread = std::max(spread, std::abs(s - speed));
    }
    CHECK(sum / n == Approx(speed).epsilon(2e-4));
    CHECK(spread > 0.0);
  }
  SECTION("too slow for an edge per window: the last speed is held") {
    ToothedWheel w;
    w.configure(10, 1e-6, 0.0, rng);
    w.reset(0.0, 0.0, 1.0);
    double t = 0.0, a = 0.0;
    for (int i = 0; i < 20; ++i) {  // 10 ms at 1 rad/s: no edge (pitch 0.63 rad)
      w.update(t, a, t + 5e-4, a + 5e-4);
      t += 5e-4;
      a += 5e-4;
    }
    CHECK(w.sample(t) == 1.0);
  }
}
