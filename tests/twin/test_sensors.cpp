// The sensor models against closed forms: count-per-cycle speeds (quantisation, mean, half-cycle
// lag), the seeded per-wheel pitch-error pattern, the instant and the 40 Hz bridge, ADC steps;
// the recorder's per-message cycle, latency and jitter; the sensors keys' errors; the rough set.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <set>
#include <vector>

#include "can/candump.hpp"
#include "can/codec.hpp"
#include "can/dbc.hpp"
#include "twin/recorder.hpp"
#include "twin/sensors.hpp"
#include "twin_helpers.hpp"

using namespace dl::twin;

namespace {

const std::string source_dir = DRIVELINE_SOURCE_DIR;
constexpr double two_pi = 6.283185307179586;

// Seconds since the recorder's epoch, exact to the nanosecond (a double of the whole stamp is not).
double since_epoch_s(const dl::can::CanFrame& f) {
  return static_cast<double>(f.timestamp_ns - 1'700'000'000'000'000'000LL) * 1e-9;
}

// Drives `w` along the shaft angle `angle(t)` in steps of `step_s`, sampling at the slots
// c * cycle_s + phase_s (c = 1..cycles) after the step that reaches each, as the recorder does:
// a slot inside a step sees that whole step's edges. Returns the samples.
std::vector<double> drive(ToothedWheel& w, const std::function<double(double)>& angle, double cycle_s, int cycles,
                          double step_s = 5e-4, double phase_s = 0.0) {
  w.reset(0.0, angle(0.0), 0.0);
  std::vector<double> out;
  for (long n = 0; static_cast<int>(out.size()) < cycles; ++n) {
    const double t0 = static_cast<double>(n) * step_s, t1 = static_cast<double>(n + 1) * step_s;
    w.update(t0, angle(t0), t1, angle(t1));
    const double slot = static_cast<double>(out.size() + 1) * cycle_s + phase_s;
    if (slot <= t1 + 1e-12) out.push_back(w.sample(slot));
  }
  return out;
}

double mean(const std::vector<double>& x) {
  double s = 0.0;
  for (double v : x) s += v;
  return s / static_cast<double>(x.size());
}

const dl::can::Database& dbc() {
  static const dl::can::Database db = [] {
    auto parsed = dl::can::parse_dbc_file(source_dir + "/dbc/vehicle.dbc");
    REQUIRE(parsed.ok());
    return std::move(*parsed.database);
  }();
  return db;
}

ScenarioRun road(const std::string& name, double duration_s) {
  ScenarioRun run = load_scenario(source_dir + "/config/scenarios/" + name + ".yaml", twin_test::vehicle());
  run.scenario.duration_s = duration_s;
  return run;
}

std::vector<dl::can::CanFrame> record(const ScenarioRun& run) {
  Recorder rec(run, dbc());
  std::vector<dl::can::CanFrame> frames;
  (void)rec.run([&](const dl::can::CanFrame& f) { frames.push_back(f); });
  return frames;
}

// Decoded values of `signal` in the frames, with their times (s from the epoch of the recorder).
std::vector<std::pair<double, double>> signal(const std::vector<dl::can::CanFrame>& frames, const std::string& name) {
  const dl::can::Codec codec(dbc());
  std::vector<dl::can::SignalValue> values(codec.max_signal_count());
  std::vector<std::pair<double, double>> out;
  for (const auto& f : frames) {
    const auto* m = codec.find(f);
    if (m == nullptr) continue;
    for (std::size_t i = 0; i < m->signal_count(); ++i) {
      if (m->signal_name(i) != name) continue;
      m->decode(f, values);
      out.emplace_back(since_epoch_s(f), values[i].value);
    }
  }
  return out;
}

std::string vehicle_error(const std::string& text) {
  try {
    (void)load_vehicle_yaml_text(text, "test.yaml");
  } catch (const dl::config::ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("count_per_cycle at constant speed: one-tooth steps around the true mean", "[twin][sensors]") {
  Rng rng(11);
  ToothedWheel w;
  w.configure(40, 1e-8, 0.0, rng, SpeedMethod::count_per_cycle);
  const double cycle_s = 0.01, pitch = two_pi / 40;
  const double speed = 3.3 * pitch / cycle_s;  // 3.3 teeth per reading, like the ring-gear pickup
  const int n = 500;
  // Slots inside steps; the first cycle runs from the reset at 0 to T + 0.37 ms, so it is left out.
  auto s = drive(
      w, [&](double t) { return 0.05 + speed * t; }, cycle_s, n + 1, 5e-4, 3.7e-4);
  s.erase(s.begin());
  const double step = pitch / cycle_s;  // one tooth per cycle
  std::set<long> counts;
  for (double v : s) {
    const double k = v / step;
    CHECK(k == Approx(std::round(k)).margin(1e-6));
    counts.insert(std::lround(k));
  }
  CHECK(counts == std::set<long>{3, 4});  // floor and ceil of 3.3, nothing else
  // The counts telescope: their sum is the angle turned to within one tooth.
  CHECK(std::abs(mean(s) - speed) <= step / n + 1e-9);
}

TEST_CASE("count_per_cycle on a speed ramp is half a cycle late", "[twin][sensors]") {
  Rng rng(12);
  const double cycle_s = 0.01, w0 = 100.0, accel = 200.0;  // rad/s, rad/s^2
  const auto angle = [&](double t) { return w0 * t + 0.5 * accel * t * t; };
  const int n = 300;
  for (const double pitch_error : {0.0, 0.01}) {
    INFO("pitch error " << pitch_error);
    ToothedWheel w;
    w.configure(400, 1e-8, pitch_error, rng, SpeedMethod::count_per_cycle);
    const double phase_s = 3.7e-4;  // slots inside steps: edges after the slot belong to the next cycle
    const auto s = drive(w, angle, cycle_s, n, 5e-4, phase_s);
    // mean over slots of (true speed at the slot - measured) / accel: the lag
    double lag = 0.0;
    for (int c = 1; c <= n; ++c) {
      lag += (w0 + accel * (c * cycle_s + phase_s) - s[static_cast<std::size_t>(c - 1)]) / accel;
    }
    lag /= n;
    // Closed form: a count over [t - T, t] is the mean speed, the speed at t - T/2; the counts'
    // sum errs by at most one tooth (+ the edge error): pitch / (n T accel) of lag.
    const double bound = (two_pi / 400) * (1.0 + 2.0 * 5.0 * pitch_error) / (n * cycle_s * accel);
    CHECK(std::abs(lag - cycle_s / 2) <= bound);
  }
}

TEST_CASE("edge_timed on a speed ramp: late by half the window, not quantised", "[twin][sensors]") {
  Rng rng(13);
  ToothedWheel w;
  w.configure(400, 1e-8, 0.0, rng, SpeedMethod::edge_timed);
  const double cycle_s = 0.01, w0 = 100.0, accel = 200.0;
  const auto s = drive(
      w, [&](double t) { return w0 * t + 0.5 * accel * t * t; }, cycle_s, 300);
  const double pitch = two_pi / 400;
  for (int c = 2; c <= 300; ++c) {
    const double t = c * cycle_s, truth = w0 + accel * t;
    // Window between last edges, ending within one tooth time before the slot.
    const double lag = (truth - s[static_cast<std::size_t>(c - 1)]) / accel;
    CHECK(lag >= cycle_s / 2 - 2e-6);
    CHECK(lag <= cycle_s / 2 + pitch / truth + 2e-6);
  }
}

TEST_CASE("the pitch-error pattern: the configured rms, fixed for the run, reproduced by the seed", "[twin][sensors]") {
  // One edge per sample at constant speed: each reading is speed / (1 + e[k] - e[k-1]), so the
  // readings give the edge errors e up to a constant; the wheel closes on itself (zero mean).
  const auto pattern = [](std::uint64_t seed, double rms, int teeth) {
    Rng rng(seed);
    ToothedWheel w;
    w.configure(teeth, 1e-10, rms, rng, SpeedMethod::edge_timed);
    const double speed = 50.0, pitch = two_pi / teeth;
    const double sample_s = pitch / speed;
    const auto s = drive(
        w, [&](double t) { return 0.5 * pitch + speed * t; }, sample_s, 2 * teeth, sample_s / 8);
    std::vector<double> e{0.0};
    for (std::size_t k = 1; k < s.size(); ++k) e.push_back(e.back() + speed / s[k] - 1.0);
    return e;  // 2 revolutions
  };
  for (const double rms : {0.01, 0.002}) {
    INFO("rms " << rms);
    const int teeth = 400;
    const auto e = pattern(7, rms, teeth);
    const auto n = static_cast<std::size_t>(teeth);
    double m = 0.0, ss = 0.0;
    for (std::size_t k = 0; k < n; ++k) m += e[k] / teeth;
    for (std::size_t k = 0; k < n; ++k) ss += (e[k] - m) * (e[k] - m) / teeth;
    // 400 draws: the sample rms is within 4 standard errors (1/sqrt(2 * 400) = 3.5 %) of rms.
    CHECK(std::sqrt(ss) == Approx(rms).epsilon(0.14));
    double periodic = 0.0;  // the second revolution repeats the first: fixed for the run
    for (std::size_t k = 0; k + n < e.size(); ++k) periodic = std::max(periodic, std::abs(e[k + n] - e[k]));
    CHECK(periodic < rms * 2e-3);
  }
  CHECK(pattern(7, 0.01, 40) == pattern(7, 0.01, 40));
  CHECK(pattern(7, 0.01, 40) != pattern(8, 0.01, 40));
  for (double v : pattern(7, 0.0, 40)) CHECK(std::abs(v) < 1e-7);
}

TEST_CASE("one wheel's pitch error does not move another wheel's pattern or noise", "[twin][sensors]") {
  const auto second = [](double first_rms) {
    Rng rng(21);
    ToothedWheel a, b;
    a.configure(40, 1e-7, first_rms, rng);
    b.configure(48, 1e-7, 0.01, rng);
    return std::make_pair(drive(
                              b, [](double t) { return 80.0 * t; }, 0.01, 50),
                          rng());
  };
  CHECK(second(0.0) == second(0.02));
}

TEST_CASE("the strain bridge: instant has zero lag, 40 Hz lags by its time constant", "[twin][sensors]") {
  Rng rng(3);
  const double dt = 2e-3, rate = 1000.0;  // Nm/s ramp, updated every 2 ms as the recorder does
  SECTION("bandwidth 0 is instant") {
    AnalogChannel c;
    c.configure(0.0, 0.0, 0.01);
    CHECK(c.instant());
    c.reset(0.0);
    for (int n = 1; n <= 100; ++n) {
      c.update(rate * n * dt, dt);
      CHECK(c.sample(rng) == Approx(quantise(rate * n * dt, 0.01)).margin(1e-12));
    }
  }
  SECTION("40 Hz: the discrete first order's ramp lag dt / (exp(dt / tau) - 1)") {
    AnalogChannel c;
    c.configure(40.0, 0.0, 1e-6);
    CHECK_FALSE(c.instant());
    c.reset(0.0);
    double y = 0.0;
    for (int n = 1; n <= 200; ++n) {
      c.update(rate * n * dt, dt);
      y = c.sample(rng);
    }
    const double tau = 1.0 / (two_pi * 40.0);
    CHECK((rate * 200 * dt - y) / rate == Approx(dt / std::expm1(dt / tau)).epsilon(1e-3));
  }
}

TEST_CASE("ADC resolution: readings are whole steps, rounded to the nearest", "[twin][sensors]") {
  Rng rng(4);
  AnalogChannel c;
  c.configure(0.0, 0.0, 0.5);
  c.reset(10.26);
  CHECK(c.sample(rng) == 10.5);
  c.reset(-10.24);
  CHECK(c.sample(rng) == -10.0);
  c.configure(0.0, 3.0, 0.5);  // with noise, still on the grid
  for (int i = 0; i < 50; ++i) {
    const double v = c.sample(rng);
    CHECK(v / 0.5 == std::round(v / 0.5));
  }
}

TEST_CASE("sensors keys: bad values and names give file:line and the key", "[twin][sensors][params]") {
  CHECK(vehicle_error("sensors:\n  speed_method: counted\n")
            .find("test.yaml:2: sensors.speed_method: expected edge_timed or count_per_cycle") != std::string::npos);
  CHECK(vehicle_error("sensors:\n  speed_method: inherit\n").find("test.yaml:2: sensors.speed_method") !=
        std::string::npos);
  CHECK(vehicle_error("sensors:\n  tis_speed_method: fast\n")
            .find("test.yaml:2: sensors.tis_speed_method: expected inherit, edge_timed or count_per_cycle") !=
        std::string::npos);
  CHECK(vehicle_error("sensors:\n  diff_pitch_error_rms: 0.2\n")
            .find("test.yaml:2: sensors.diff_pitch_error_rms: 0.2 outside [0, 0.05]") != std::string::npos);
  CHECK(vehicle_error("sensors:\n  prop_torque_bandwidth_hz: -1\n")
            .find("test.yaml:2: sensors.prop_torque_bandwidth_hz: -1 outside") != std::string::npos);
  CHECK(vehicle_error("sensors:\n  tooth_spacing_error: 5e-4\n")
            .find("test.yaml:2: sensors.tooth_spacing_error: unknown key") != std::string::npos);
  CHECK(vehicle_error("sensors:\n  messages:\n    TCM_ShaftSpeeds: {cycle_s: 0}\n")
            .find("test.yaml:3: sensors.messages.TCM_ShaftSpeeds.cycle_s: expected a number in [0.001, 10] s") !=
        std::string::npos);
  CHECK(vehicle_error("sensors:\n  messages:\n    TCM_ShaftSpeeds:\n      delay_s: 0.001\n")
            .find("test.yaml:4: sensors.messages.TCM_ShaftSpeeds.delay_s: unknown key") != std::string::npos);
  CHECK(vehicle_error("sensors:\n  messages: [1, 2]\n").find("test.yaml:2: sensors.messages: expected a mapping") !=
        std::string::npos);
  // A name the DBC lacks is found when the recorder binds, still with the place it was written.
  ScenarioRun run = load_scenario_text("procedure: {}\noverrides:\n  sensors:\n    messages:\n      TCM_Speeds: {}\n",
                                       "sc.yaml", twin_test::vehicle());
  CHECK_THROWS_WITH(Recorder(run, dbc()), Catch::Contains("sc.yaml:5: sensors.messages.TCM_Speeds: no such message"));
}

TEST_CASE("sensors keys round-trip through to_yaml, messages merge field by field", "[twin][sensors][params]") {
  const VehicleParams a = load_vehicle_yaml_text(
      "sensors:\n  speed_method: count_per_cycle\n  tis_speed_method: edge_timed\n  messages:\n"
      "    TCM_ShaftSpeeds: {cycle_s: 0.02, latency_s: 0.003}\n",
      "a.yaml");
  const VehicleParams p = load_scenario_text(
                              "procedure: {}\noverrides: {sensors: {messages: {TCM_ShaftSpeeds: {jitter_s: 0}, "
                              "ECM_Pedal: {cycle_s: 0.05}}}}",
                              "b.yaml", a)
                              .params;
  REQUIRE(p.sensors.messages.size() == 2);
  CHECK(p.sensors.messages[0].cycle_s == 0.02);
  CHECK(p.sensors.messages[0].latency_s == 0.003);
  CHECK(p.sensors.messages[0].jitter_s == 0.0);
  CHECK_FALSE(p.sensors.messages[1].latency_s.has_value());
  CHECK(p.sensors.method(p.sensors.tis_speed_method) == SpeedMethod::edge_timed);
  CHECK(p.sensors.method(p.sensors.tos_speed_method) == SpeedMethod::count_per_cycle);
  const VehicleParams q = load_vehicle_yaml_text(to_yaml(p), "round-trip");
  CHECK(to_yaml(q) == to_yaml(p));
  CHECK(q.sensors.messages[1].cycle_s == 0.05);
  CHECK(default_params().sensors.messages.empty());
  CHECK(to_yaml(default_params()).find("messages: {}") != std::string::npos);
}

TEST_CASE("per-message cycle, latency and jitter", "[twin][sensors][recording]") {
  const auto frame_times = [](const std::string& overrides, std::uint32_t id) {
    const std::string text = "seed: 9\nduration_s: 3\ngear: 4\nprocedure: {centre_speed_kph: 73}\n" + overrides;
    const ScenarioRun run = load_scenario_text(text, "sc.yaml", twin_test::vehicle());
    std::vector<double> t;
    for (const auto& f : record(run)) {
      if (f.id == id) t.push_back(since_epoch_s(f));
    }
    return t;
  };
  const std::string base = "overrides: {sensors: {messages: {TCM_ShaftSpeeds: {cycle_s: 0.02, jitter_s: 0}}}}\n";
  const std::string late =
      "overrides: {sensors: {messages: {TCM_ShaftSpeeds: {cycle_s: 0.02, jitter_s: 0, latency_s: 0.003}}}}\n";
  const auto a = frame_times(base, 208), b = frame_times(late, 208);
  REQUIRE(a.size() >= 149);
  REQUIRE(b.size() == a.size());
  for (std::size_t i = 1; i < a.size(); ++i) CHECK(a[i] - a[i - 1] == Approx(0.02).margin(2e-9));
  for (std::size_t i = 0; i < a.size(); ++i) CHECK(b[i] - a[i] == Approx(0.003).margin(2e-9));
  // The other messages keep the DBC's cycle and the general jitter (ECM_EngineSpeedTorque: 10 ms).
  const auto ecm = frame_times(base, 200);
  double spread = 0.0;
  for (std::size_t i = 1; i < ecm.size(); ++i) spread = std::max(spread, std::abs(ecm[i] - ecm[i - 1] - 0.01));
  CHECK(spread > 1e-6);
  CHECK(spread < 2.1e-4);
}

TEST_CASE("the defaults reproduce the bundled recording's frames", "[twin][sensors][recording]") {
  // road_g3_56.log.xz was made by tools/twin/make_recordings.sh (40 s); a shorter run of the same
  // scenario gives the same frames up to its end, so 3 s check every sensor model's default.
  const auto frames = record(road("road_g3_56", 3.0));
  dl::can::CandumpReader r(source_dir + "/data/recordings/road_g3_56.log.xz");
  dl::can::CanFrame f;
  std::size_t i = 0;
  const std::int64_t end_ns = frames.back().timestamp_ns - 5'000'000;
  while (r.next(f) && f.timestamp_ns < end_ns) {
    REQUIRE(i < frames.size());
    INFO("frame " << i);
    CHECK(f.id == frames[i].id);
    CHECK(f.data == frames[i].data);
    CHECK(std::abs(f.timestamp_ns - frames[i].timestamp_ns) < 1000);
    ++i;
  }
  CHECK(i > 4000);
}

TEST_CASE("the rough-sensor scenarios: one sensors block, counted ring-gear and wheel speeds",
          "[twin][sensors][rough]") {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(source_dir + "/config/scenarios")) {
    if (e.path().stem().string().rfind("rough_", 0) == 0) names.push_back(e.path().stem().string());
  }
  std::sort(names.begin(), names.end());
  REQUIRE(names == std::vector<std::string>{"rough_g3_56", "rough_g4_73", "rough_g5_73", "rough_g6_88"});
  std::string first;
  for (const auto& name : names) {
    INFO(name);
    const ScenarioRun rough = road(name, 1.0);
    const ScenarioRun clean = road("road" + name.substr(5), 1.0);
    CHECK(rough.scenario.seed == clean.scenario.seed);  // same drive, same seed: only sensors differ
    CHECK(rough.scenario.procedure->centre_speed_kph == clean.scenario.procedure->centre_speed_kph);
    VehicleParams sensors_only = clean.params;
    sensors_only.sensors = rough.params.sensors;
    CHECK(to_yaml(sensors_only) == to_yaml(rough.params));  // nothing but the sensors changed
    const SensorsSection& s = rough.params.sensors;
    for (SpeedMethod m : {s.diff_speed_method, s.wheel_speed_method})
      CHECK(s.method(m) == SpeedMethod::count_per_cycle);
    for (SpeedMethod m : {s.tis_speed_method, s.tos_speed_method}) CHECK(s.method(m) == SpeedMethod::edge_timed);
    CHECK(s.method(s.engine_speed_method) == SpeedMethod::edge_timed);
    for (double rms : {s.tis_pitch_error_rms, s.tos_pitch_error_rms, s.diff_pitch_error_rms, s.wheel_pitch_error_rms}) {
      CHECK(rms == 0.01);
    }
    CHECK(s.diff_teeth == 40);
    CHECK(s.prop_torque_bandwidth_hz == 0.0);
    if (first.empty()) first = to_yaml(rough.params);
    CHECK(to_yaml(rough.params) == first);
  }
}

TEST_CASE("a rough recording: counted speeds in whole teeth per 10 ms cycle, ~3 ring-gear teeth a reading",
          "[twin][sensors][rough][recording]") {
  const auto frames = record(road("rough_g4_73", 4.0));
  const std::map<std::string, double> teeth{{"DiffSpeed", 40}, {"WheelSpeedRL", 50}};  // the counted ones
  for (const auto& [name, n] : teeth) {
    INFO(name);
    const double rpm_per_tooth = 60.0 / (n * 0.01);
    const auto v = signal(frames, name);
    REQUIRE(v.size() > 300);
    for (std::size_t i = 1; i < v.size(); ++i) {
      CHECK(v[i].second / rpm_per_tooth == Approx(std::round(v[i].second / rpm_per_tooth)).margin(1e-3));
    }
    if (name == "DiffSpeed") {
      double m = 0.0;
      for (const auto& p : v) m += p.second / rpm_per_tooth / static_cast<double>(v.size());
      CHECK(m > 2.5);
      CHECK(m < 4.0);
    }
  }
}

TEST_CASE("a rough run's seed changes its sensors, not its drive or its truth", "[twin][sensors][rough]") {
  // What a multi-seed accuracy test relies on: `driveline sim --seed N` on a rough scenario gives
  // new tooth patterns and noise over the same events and the same truth.
  const auto run = [](std::uint64_t seed, std::vector<dl::can::CanFrame>& frames) {
    ScenarioRun r = road("rough_g5_73", 16.0);
    r.scenario.seed = seed;
    Recorder rec(r, dbc());
    frames.clear();
    (void)rec.run([&](const dl::can::CanFrame& f) { frames.push_back(f); });
    return rec.truth();
  };
  std::vector<dl::can::CanFrame> a, b;
  const auto truth_a = run(1, a);
  const auto truth_b = run(2, b);
  CHECK(truth_a == truth_b);
  CHECK(truth_a["events"].size() >= 3);
  const auto tis_a = signal(a, "TransInputSpeed"), tis_b = signal(b, "TransInputSpeed");
  REQUIRE(tis_a.size() > 1000);
  REQUIRE(tis_b.size() > 1000);
  std::size_t differ = 0;
  for (std::size_t i = 0; i < std::min(tis_a.size(), tis_b.size()); ++i) differ += tis_a[i].second != tis_b[i].second;
  CHECK(differ > tis_a.size() / 10);
}
