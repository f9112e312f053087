// recorder.cpp — scenario → twin → sensors → DBC codec → time-ordered CAN frames, and the truth.
#include "twin/recorder.hpp"

#include "config/gears.hpp"
#include "config/param_table.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <queue>
#include <random>
#include <string_view>

#include "can/codec.hpp"
#include "twin/driver.hpp"
#include "twin/modal.hpp"
#include "twin/sensors.hpp"
#include "twin/simulator.hpp"

namespace dl::twin {

namespace {

enum class Source : std::uint8_t {
  zero,
  constant,
  noise,
  walk,
  counter,
  checksum,
  engine_speed,
  eng_tq_actual,
  eng_tq_request,
  tis_speed,
  tos_speed,
  gear,
  tcc_state,
  drive_mode,
  four_wd,
  tcc_slip,
  wheel_fl,
  wheel_fr,
  wheel_rl,
  wheel_rr,
  vehicle_speed,
  diff_speed,
  prop_torque,
  pedal_pct,
  seat_accel,
  long_accel,
  time_ms,
  odometer_km,
  fuel_rate,
  manifold_kpa,
  throttle_pct,
};

struct SourceSpec {
  std::string_view signal;
  Source source;
  double a = 0.0;  // constant / base value
  double b = 0.0;  // noise rms or random-walk step
};

// The daemon's inputs, then the background traffic. Background values are plausible and change
// slowly; they only have to look like a vehicle's bus.
constexpr std::array<SourceSpec, 60> source_table{{
    {"EngineSpeed", Source::engine_speed},
    {"EngineTorqueActual", Source::eng_tq_actual},
    {"EngineTorqueRequest", Source::eng_tq_request},
    {"TransInputSpeed", Source::tis_speed},
    {"TransOutputSpeed", Source::tos_speed},
    {"GearEngaged", Source::gear},
    {"TccState", Source::tcc_state},
    {"DriveMode", Source::drive_mode},
    {"FourWheelDrive", Source::four_wd},
    {"TccSlipSpeed", Source::tcc_slip},
    {"WheelSpeedFL", Source::wheel_fl},
    {"WheelSpeedFR", Source::wheel_fr},
    {"WheelSpeedRL", Source::wheel_rl},
    {"WheelSpeedRR", Source::wheel_rr},
    {"VehicleSpeed", Source::vehicle_speed},
    {"VehicleSpeedValid", Source::constant, 1},
    {"DiffSpeed", Source::diff_speed},
    {"PropShaftTorque", Source::prop_torque},
    {"AccelPedalPosition", Source::pedal_pct},
    {"SeatTrackAccelX", Source::seat_accel},
    {"LongitudinalAccel", Source::long_accel},
    {"TimeMs", Source::time_ms},
    {"Odometer", Source::odometer_km, 48213.7},
    {"FuelRate", Source::fuel_rate},
    {"ManifoldPressure", Source::manifold_kpa},
    {"ThrottlePosition", Source::throttle_pct},
    {"SteeringWheelAngle", Source::walk, 0.0, 0.05},
    {"SteeringWheelRate", Source::noise, 0.0, 1.5},
    {"BrakePressure", Source::constant, 0},
    {"BrakePedalApplied", Source::constant, 0},
    {"YawRate", Source::noise, 0.0, 0.15},
    {"LateralAccel", Source::noise, 0.0, 0.04},
    {"CoolantTemp", Source::walk, 91, 0.02},
    {"OilTemp", Source::walk, 98, 0.02},
    {"IntakeAirTemp", Source::walk, 29, 0.02},
    {"TransFluidTemp", Source::walk, 79, 0.01},
    {"HeadlampsOn", Source::constant, 1},
    {"TurnSignal", Source::constant, 0},
    {"AmbientLight", Source::walk, 140, 0.5},
    {"DoorsOpen", Source::constant, 0},
    {"SeatbeltDriver", Source::constant, 1},
    {"BatteryVoltage", Source::walk, 14.1, 0.01},
    {"FuelLevel", Source::constant, 62},
    {"CabinTemp", Source::walk, 21.5, 0.01},
    {"BlowerSpeed", Source::constant, 3},
    {"AcCompressorOn", Source::constant, 1},
    {"RearDistance", Source::constant, 510},
    {"FrontDistance", Source::constant, 510},
    {"PressureFL", Source::constant, 240},
    {"PressureFR", Source::constant, 240},
    {"PressureRL", Source::constant, 250},
    {"PressureRR", Source::constant, 250},
    {"Obj1Range", Source::walk, 45, 0.05},
    {"Obj1RangeRate", Source::noise, 0.0, 0.1},
    {"Obj1Angle", Source::walk, 0.5, 0.02},
    {"Obj2Range", Source::walk, 82, 0.05},
    {"Obj2RangeRate", Source::noise, 0.0, 0.1},
    {"Obj2Angle", Source::walk, -3.0, 0.02},
    {"AirbagWarning", Source::constant, 0},
    {"PassengerOccupied", Source::constant, 0},
}};

constexpr std::array<std::string_view, 13> required_signals{
    "EngineSpeed",  "EngineTorqueActual", "TransInputSpeed", "TransOutputSpeed", "DiffSpeed",
    "WheelSpeedRL", "WheelSpeedRR",       "PropShaftTorque", "SeatTrackAccelX",  "AccelPedalPosition",
    "GearEngaged",  "TccState",           "VehicleSpeed"};

struct Binding {
  std::uint32_t signal = 0;
  Source source = Source::zero;
  double a = 0.0, b = 0.0;
  double state = 0.0;  // random walk position
};

struct TxMessage {
  const can::MessageCodec* codec = nullptr;
  double cycle_s = 0.0;
  double latency_s = 0.0;
  double jitter_s = 0.0;
  double next_s = 0.0;
  bool carries_prop_torque = false;
  std::vector<Binding> bindings;
  std::uint64_t counter = 0;
};

struct Later {
  bool operator()(const can::CanFrame& a, const can::CanFrame& b) const noexcept {
    return a.timestamp_ns > b.timestamp_ns;
  }
};

// The earliest next transmission time. Four independent minima: this runs every few steps, and a
// single running minimum kept across the encode calls is a chain of dependent loads and compares
// (it was the recorder's hottest loop).
double earliest_due(const std::vector<TxMessage>& tx) noexcept {
  std::array<double, 4> m{1e300, 1e300, 1e300, 1e300};
  std::size_t i = 0;
  for (; i + 4 <= tx.size(); i += 4) {
    for (std::size_t k = 0; k < 4; ++k) m[k] = std::min(m[k], tx[i + k].next_s);
  }
  for (; i < tx.size(); ++i) m[0] = std::min(m[0], tx[i].next_s);
  return std::min(std::min(m[0], m[1]), std::min(m[2], m[3]));
}

// The first slot at or after t = 0 on the grid of slots through `slot_s`, `cycle_s` apart.
double first_slot_s(double slot_s, double cycle_s) noexcept {
  const double phase = std::fmod(slot_s, cycle_s);
  return phase < 0.0 ? phase + cycle_s : phase;
}

// Shafts with a tone wheel, in the order of the sensors array.
enum Wheel : std::size_t { w_engine, w_tis, w_tos, w_diff, w_rl, w_rr, w_fl, w_fr, wheel_count };

// What an event's truth needs from the run, once per ECU task: where the ECU's request stands
// and the state the analyzer will see.
struct EcuSample {
  double t_s = 0.0;
  double speed_mps = 0.0;
  double pedal = 0.0;
  bool on_pedal = true;
  double request_nm = 0.0;  // the map's (or the demand's) request
  double limited_nm = 0.0;  // the ramp limiter's output
  bool locked = true;
  double clutch_torque_nm = 0.0;  // slipping: kinetic_ratio x capacity with the slip's sign
};

// The sample an event's truth is linearised at, where the analyzer's free decay begins: the
// first ECU task after the event from which the pedal stays still and the ramp limiter stays on
// the request for settle_s (the delay and the lag pass it on meanwhile), the task at the end of
// that span (2 s after the event if there is none), and then, if the lock-up clutch slips there,
// the end of the first such span within relock_s in which it is locked throughout (else it stays
// an open-clutch point). Null without samples.
const EcuSample* event_sample(const std::vector<EcuSample>& ticks, double event_t_s) {
  constexpr double settle_s = 0.1, give_up_s = 2.0, relock_s = 1.5;
  auto it =
      std::lower_bound(ticks.begin(), ticks.end(), event_t_s, [](const EcuSample& a, double t) { return a.t_s < t; });
  if (it == ticks.end()) return ticks.empty() ? nullptr : &ticks.back();
  // Settled over the whole settle_s, not only where it starts, and after a relock as well: a
  // short pulse (SB) settles on its plateau, slips, and relocks on its release ramp.
  using It = std::vector<EcuSample>::const_iterator;
  const auto steady = [](It k) {
    return k->pedal == std::prev(k)->pedal && std::abs(k->limited_nm - k->request_nm) <= 1.0;
  };
  // The tick ending the first span of settle_s, begun at or after `from` and before `until_s`,
  // all of whose ticks are steady (and locked, if `locked`); end() if there is none.
  const auto settled = [&](It from, double until_s, bool locked) {
    const auto ok = [&](It j) { return steady(j) && (!locked || j->locked); };
    for (auto k = from; k != ticks.end() && k->t_s < until_s; ++k) {
      if (!ok(k)) continue;
      auto j = k;
      while (j != ticks.end() && ok(j) && j->t_s < k->t_s + settle_s) ++j;
      if (j == ticks.end() || ok(j)) return j;
      k = j;  // the span broke at j: look on after it
    }
    return ticks.end();
  };
  auto at = settled(std::next(it), event_t_s + give_up_s, false);
  if (at == ticks.end())
    at = std::lower_bound(it, ticks.end(), event_t_s + give_up_s,
                          [](const EcuSample& a, double t) { return a.t_s < t; });
  if (at == ticks.end()) return &ticks.back();
  if (at->locked) return &*at;
  const auto relocked = settled(at, at->t_s + relock_s, true);
  return relocked != ticks.end() ? &*relocked : &*at;
}

}  // namespace

struct Recorder::Impl {
  ScenarioRun run;
  RecorderOptions options;
  can::Codec codec;
  std::vector<TxMessage> tx;
  Simulator sim;
  Driver driver;
  Rng rng;
  std::normal_distribution<double> normal{0.0, 1.0};
  std::array<ToothedWheel, wheel_count> wheels{};
  std::array<bool, wheel_count> counting{};  // count_per_cycle wheels: updated every step
  bool any_counting = false;
  AnalogChannel prop_torque, seat_accel;
  // An instant bridge reads the torque at its slot, interpolated over the step that reached it.
  double bridge_t0_s = -1.0, bridge_t0_nm = 0.0;
  double max_jitter_s = 0.0;
  Observables latest{};
  std::array<double, config::max_gears> gear_speed_sum{};  // for the truth: mean speed driven per gear
  std::array<double, config::max_gears> gear_speed_n{};
  std::vector<EcuSample> ecu_samples;  // reserved for the whole run
  std::uint64_t clamped = 0, unbound = 0;
  bool ran = false;

  Impl(const ScenarioRun& r, const can::Database& db, RecorderOptions o)
      : run(r),
        options(o),
        codec(db),
        sim(r.params, r.scenario.gear, r.scenario.calibration),
        driver(r.scenario),
        rng(r.scenario.seed) {
    for (int g : run.scenario.gears_used()) {
      if (g != run.scenario.gear) (void)Simulator(run.params, g);  // throws now, not mid-run, for a bad step
    }
    bind(db);
    configure_wheels(run.params.sensors);
    const auto& s = run.params.sensors;
    prop_torque.configure(s.prop_torque_bandwidth_hz, s.prop_torque_noise_nm, s.prop_torque_resolution_nm);
    seat_accel.configure(s.seat_accel_bandwidth_hz, s.seat_accel_noise_mps2, s.seat_accel_resolution_mps2);
  }

  // After the step that ran the ECU task of command c (issued at t_s).
  void sample_ecu(double t_s, const DriverCommand& c) {
    const Observables o = sim.observe();
    EcuSample e;
    e.t_s = t_s;
    e.speed_mps = o.vehicle_speed_mps;
    e.on_pedal = !c.torque_mode && !c.request_mode;
    e.pedal = e.on_pedal ? c.pedal : 0.0;
    e.request_nm = e.on_pedal ? sim.model().torque_map_nm(c.pedal, o.engine_rpm) : c.torque_nm;
    e.limited_nm = o.torque_request_nm;
    e.locked = o.clutch == ClutchMode::locked;
    const double friction_nm = run.params.torque_converter.lockup.kinetic_ratio * o.lockup_capacity_nm;
    e.clutch_torque_nm = e.locked ? 0.0 : (o.slip_rpm >= 0.0 ? friction_nm : -friction_nm);
    if (ecu_samples.size() < ecu_samples.capacity()) ecu_samples.push_back(e);
  }

  void configure_wheels(const SensorsSection& s) {
    struct Spec {
      double teeth, pitch_error_rms;
      SpeedMethod method;
    };
    const Spec engine{s.engine_teeth, s.engine_pitch_error_rms, s.engine_speed_method};
    const Spec wheel{s.wheel_teeth, s.wheel_pitch_error_rms, s.wheel_speed_method};
    const std::array<Spec, wheel_count> spec{engine,
                                             {s.tis_teeth, s.tis_pitch_error_rms, s.tis_speed_method},
                                             {s.tos_teeth, s.tos_pitch_error_rms, s.tos_speed_method},
                                             {s.diff_teeth, s.diff_pitch_error_rms, s.diff_speed_method},
                                             wheel,
                                             wheel,
                                             wheel,
                                             wheel};
    for (std::size_t i = 0; i < wheel_count; ++i) {
      wheels[i].configure(static_cast<int>(spec[i].teeth), s.timer_resolution_s, spec[i].pitch_error_rms, rng,
                          s.method(spec[i].method));
      counting[i] = wheels[i].method() == SpeedMethod::count_per_cycle;
      any_counting = any_counting || counting[i];
    }
  }

  [[nodiscard]] MessageTiming timing_of(const can::Message& m) const {
    return recorder_message_timing(m, run.params.sensors);
  }

  void check_message_names(const can::Database& db) const {
    std::vector<std::string> unknown;
    for (const MessageTiming& e : run.params.sensors.messages) {
      const bool found = std::any_of(db.messages.begin(), db.messages.end(),
                                     [&](const can::Message& m) { return m.name == e.message; });
      if (!found) unknown.push_back(e.origin + ": sensors.messages." + e.message + ": no such message in the DBC");
    }
    if (!unknown.empty()) throw config::ConfigError(std::move(unknown));
  }

  void bind(const can::Database& db) {
    check_message_names(db);
    std::vector<std::string> missing;
    for (const std::string& name : recorder_missing_signals(db, run.params.sensors))
      missing.push_back("dbc: no cyclic message carries signal " + name);
    if (!missing.empty()) throw config::ConfigError(std::move(missing));
    for (const auto& m : db.messages) {
      const MessageTiming timing = timing_of(m);
      if (!(*timing.cycle_s > 0) || m.is_pseudo || m.invalid_id) continue;
      TxMessage t;
      t.codec = codec.find(m.id, m.extended);
      if (t.codec == nullptr) continue;
      t.cycle_s = *timing.cycle_s;
      t.latency_s = *timing.latency_s;
      t.jitter_s = *timing.jitter_s;
      max_jitter_s = std::max(max_jitter_s, t.jitter_s);
      t.next_s = std::round(rng.uniform() * t.cycle_s * 1e4) * 1e-4;  // each node starts at its own phase
      for (const FirstFrame& f : options.first_frames) {
        if (f.id == m.id && f.extended == m.extended) t.next_s = first_slot_s(f.t_s - t.latency_s, t.cycle_s);
      }
      for (std::size_t i = 0; i < t.codec->signal_count(); ++i) {
        Binding b;
        b.signal = static_cast<std::uint32_t>(i);
        const std::string& name = t.codec->signal_name(i);
        const auto it = std::find_if(source_table.begin(), source_table.end(),
                                     [&](const SourceSpec& s) { return s.signal == name; });
        if (it != source_table.end()) {
          b.source = it->source;
          b.a = it->a;
          b.b = it->b;
          b.state = it->a;
          t.carries_prop_torque = t.carries_prop_torque || b.source == Source::prop_torque;
        } else if (name.size() >= 7 && name.compare(name.size() - 7, 7, "Counter") == 0) {
          b.source = Source::counter;
        } else if (name.size() >= 8 && name.compare(name.size() - 8, 8, "Checksum") == 0) {
          b.source = Source::checksum;
        } else {
          ++unbound;
        }
        t.bindings.push_back(b);
      }
      // Checksums last: they cover the other bytes.
      std::stable_partition(t.bindings.begin(), t.bindings.end(),
                            [](const Binding& b) { return b.source != Source::checksum; });
      tx.push_back(std::move(t));
    }
  }

  [[nodiscard]] std::array<double, wheel_count> angles() const noexcept {
    const StateVec& x = sim.state();
    const double r = sim.model().rolling_radius_m();
    const bool awd = sim.model().awd();
    return {x[dof_engine],
            x[dof_tis],
            x[dof_tos],
            x[dof_ring],
            x[dof_wheel_rl],
            x[dof_wheel_rr],
            awd ? x[dof_wheel_fl] : x[dof_chassis] / r,
            awd ? x[dof_wheel_fr] : x[dof_chassis] / r};
  }

  [[nodiscard]] double value(Binding& b, TxMessage& m, double t_s, std::array<double, wheel_count>& speeds) noexcept {
    const Observables& o = latest;
    const double rpm = rpm_per_rad_s;
    switch (b.source) {
      case Source::zero:
        return 0.0;
      case Source::constant:
        return b.a;
      case Source::noise:
        return b.a + b.b * normal(rng);
      case Source::walk:
        return b.state += b.b * normal(rng) - 0.01 * (b.state - b.a);  // mean-reverting
      case Source::counter:
        return static_cast<double>(m.counter);
      case Source::checksum:
        return 0.0;
      case Source::engine_speed:
        return speeds[w_engine] * rpm;
      case Source::eng_tq_actual:
        return o.can_engine_torque_nm;
      case Source::eng_tq_request:
        return o.torque_request_nm;
      case Source::tis_speed:
        return speeds[w_tis] * rpm;
      case Source::tos_speed:
        return speeds[w_tos] * rpm;
      case Source::gear:
        return o.gear;
      case Source::tcc_state:
        return o.clutch == ClutchMode::locked ? 2.0 : (o.lockup_capacity_nm > 0.0 ? 1.0 : 0.0);
      case Source::drive_mode:
        return run.scenario.calibration == CalibrationKind::sport ? 1.0 : 0.0;
      case Source::four_wd:
        return run.params.effects.awd_split ? 1.0 : 0.0;
      case Source::tcc_slip:
        return o.slip_rpm;
      case Source::wheel_fl:
        return speeds[w_fl] * rpm;
      case Source::wheel_fr:
        return speeds[w_fr] * rpm;
      case Source::wheel_rl:
        return speeds[w_rl] * rpm;
      case Source::wheel_rr:
        return speeds[w_rr] * rpm;
      case Source::vehicle_speed:  // the ABS's reference speed: the undriven (or all) wheels
        return 3.6 * sim.model().rolling_radius_m() *
               (run.params.effects.awd_split ? 0.25 * (speeds[w_fl] + speeds[w_fr] + speeds[w_rl] + speeds[w_rr])
                                             : 0.5 * (speeds[w_fl] + speeds[w_fr]));
      case Source::diff_speed:
        return speeds[w_diff] * rpm;
      case Source::prop_torque:
        if (prop_torque.instant()) prop_torque.update(bridge_at(t_s), 0.0);
        return prop_torque.sample(rng);
      case Source::pedal_pct:
        return quantise(100.0 * o.pedal, run.params.sensors.pedal_resolution_pct);
      case Source::seat_accel:
        return seat_accel.sample(rng);
      case Source::long_accel:
        return quantise(o.chassis_accel_mps2 + run.params.sensors.long_accel_noise_mps2 * normal(rng),
                        run.params.sensors.long_accel_resolution_mps2);
      case Source::time_ms:
        return std::floor(t_s * 1e3);
      case Source::odometer_km:
        return b.a + sim.state()[dof_chassis] * 1e-3;
      case Source::fuel_rate:
        return std::max(0.0, o.engine_torque_nm) * o.engine_rpm * 2.2e-5 + 0.8;
      case Source::manifold_kpa:
        return 30.0 + 70.0 * std::clamp(o.engine_torque_nm / 600.0, 0.0, 1.0);
      case Source::throttle_pct:
        return 100.0 * o.pedal;
    }
    return 0.0;
  }

  void encode(TxMessage& m, double t_s, std::array<double, wheel_count>& speeds, can::CanFrame& frame) noexcept {
    m.codec->init_frame(frame);
    for (Binding& b : m.bindings) {
      const can::SignalLayout& lay = m.codec->layout(b.signal);
      if (b.source == Source::counter || b.source == Source::checksum) {
        std::uint64_t raw = m.counter;
        if (b.source == Source::checksum) {
          raw = 0;
          for (std::size_t i = 0; i + 1 < frame.len; ++i) raw += frame.data[i];
        }
        (void)m.codec->set_raw(frame, b.signal, raw & ((lay.length >= 64 ? 0ULL : 1ULL << lay.length) - 1ULL));
        continue;
      }
      double v = value(b, m, t_s, speeds);
      if (lay.has_range && (v < lay.minimum || v > lay.maximum)) {
        v = std::clamp(v, lay.minimum, lay.maximum);
        ++clamped;
      }
      if (!m.codec->set_physical(frame, b.signal, v).ok()) ++clamped;
    }
    ++m.counter;
  }

  // The true prop-shaft torque at `t_s`, inside the step just taken: linear between its ends
  // when the step's start was observed (see run()), else the step's end.
  [[nodiscard]] double bridge_at(double t_s) const noexcept {
    const Observables now = sim.observe();
    if (bridge_t0_s < 0.0 || now.t_s <= bridge_t0_s || t_s < bridge_t0_s) return now.prop_torque_nm;
    const double w = (t_s - bridge_t0_s) / (now.t_s - bridge_t0_s);
    return bridge_t0_nm + std::min(w, 1.0) * (now.prop_torque_nm - bridge_t0_nm);
  }

  // Before a step: an instant bridge due inside it needs the torque at the step's start.
  void observe_bridge_start(double t0_s, double h_s) noexcept {
    bridge_t0_s = -1.0;
    for (const TxMessage& m : tx) {
      if (m.carries_prop_torque && m.next_s <= t0_s + h_s) {
        bridge_t0_s = t0_s;
        bridge_t0_nm = sim.observe().prop_torque_nm;
        return;
      }
    }
  }

  // One sample per message, at its slot: a tone wheel is read by the one message that carries its speed.
  void sample_wheels(const TxMessage& m, std::array<double, wheel_count>& speeds) noexcept {
    const double t = m.next_s;
    for (const Binding& b : m.bindings) {
      switch (b.source) {
        case Source::engine_speed:
          speeds[w_engine] = wheels[w_engine].sample(t);
          break;
        case Source::tis_speed:
          speeds[w_tis] = wheels[w_tis].sample(t);
          break;
        case Source::tos_speed:
          speeds[w_tos] = wheels[w_tos].sample(t);
          break;
        case Source::diff_speed:
          speeds[w_diff] = wheels[w_diff].sample(t);
          break;
        case Source::wheel_fl:
          speeds[w_fl] = wheels[w_fl].sample(t);
          break;
        case Source::wheel_fr:
          speeds[w_fr] = wheels[w_fr].sample(t);
          break;
        case Source::wheel_rl:
          speeds[w_rl] = wheels[w_rl].sample(t);
          break;
        case Source::wheel_rr:
          speeds[w_rr] = wheels[w_rr].sample(t);
          break;
        default:
          break;
      }
    }
  }

  // count_per_cycle wheels every step: the slot closing a cycle may fall in any step, and all
  // edges up to it must have been seen when it is sampled.
  void count_step(double t0_s, double t1_s, std::array<double, wheel_count>& a_prev) noexcept {
    const auto a1 = angles();
    for (std::size_t i = 0; i < wheel_count; ++i) {
      if (counting[i]) wheels[i].update(t0_s, a_prev[i], t1_s, a1[i]);
    }
    a_prev = a1;
  }

  void start() {
    const Scenario& s = run.scenario;
    const double v = s.start_speed_mps();
    Model m;
    m.configure(run.params, s.gear);
    const double engine_rpm = v / m.rolling_radius_m() * m.gear_ratio() * m.final_drive() * rpm_per_rad_s;
    double torque = m.torque_map_nm(0.0, engine_rpm);
    if (s.profile)
      torque = s.profile->torque ? interpolate(s.profile->t_s, s.profile->value, 0.0)
                                 : m.torque_map_nm(s.profile->value.front(), engine_rpm);
    sim.initialise(v, torque);
    const auto a = angles();
    const StateVec& x = sim.state();
    const double r = sim.model().rolling_radius_m();
    const std::array<double, wheel_count> w{x[vel(dof_engine)],      x[vel(dof_tis)],        x[vel(dof_tos)],
                                            x[vel(dof_ring)],        x[vel(dof_wheel_rl)],   x[vel(dof_wheel_rr)],
                                            x[vel(dof_chassis)] / r, x[vel(dof_chassis)] / r};
    for (std::size_t i = 0; i < wheel_count; ++i) wheels[i].reset(0.0, a[i], w[i]);
    latest = sim.observe();
    prop_torque.reset(latest.prop_torque_nm);
    seat_accel.reset(latest.seat_accel_mps2);
  }
};

std::span<const std::string_view> recorder_required_signals() noexcept { return required_signals; }

MessageTiming recorder_message_timing(const can::Message& m, const SensorsSection& s) {
  MessageTiming t{m.name, m.cycle_time_ms * 1e-3, s.bus_latency_s, s.bus_jitter_s, {}};
  for (const MessageTiming& e : s.messages) {
    if (e.message != m.name) continue;
    if (e.cycle_s) t.cycle_s = e.cycle_s;
    if (e.latency_s) t.latency_s = e.latency_s;
    if (e.jitter_s) t.jitter_s = e.jitter_s;
  }
  return t;
}

std::vector<std::string> recorder_missing_signals(const can::Database& db, const SensorsSection& s) {
  std::vector<std::string> missing;
  for (std::string_view name : required_signals) {
    bool found = false;
    for (const auto& m : db.messages)
      found = found || (*recorder_message_timing(m, s).cycle_s > 0 && m.find_signal(name) != nullptr);
    if (!found) missing.emplace_back(name);
  }
  return missing;
}

Recorder::Recorder(const ScenarioRun& run, const can::Database& dbc, RecorderOptions options)
    : impl_(std::make_unique<Impl>(run, dbc, options)) {}

Recorder::~Recorder() = default;

RecordingStats Recorder::run(const Sink& sink) {
  Impl& im = *impl_;
  im.start();
  Simulator& sim = im.sim;
  const double h = sim.step_s();
  const double ecu_dt = sim.ecu_period_s();
  const auto steps_per_tick = static_cast<std::uint64_t>(std::llround(ecu_dt / h));
  const auto steps_per_obs = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(2e-3 / h)));
  const double obs_dt = static_cast<double>(steps_per_obs) * h;
  const auto epoch_ns = static_cast<std::int64_t>(std::llround(im.options.epoch_s * 1e9));
  const double jitter = im.max_jitter_s;
  const bool instant_bridge = im.prop_torque.instant();
  std::vector<can::CanFrame> heap_storage;
  heap_storage.reserve(1024);
  std::priority_queue<can::CanFrame, std::vector<can::CanFrame>, Later> pending(Later{}, std::move(heap_storage));
  std::array<double, wheel_count> speeds{};
  for (std::size_t i = 0; i < wheel_count; ++i) speeds[i] = im.wheels[i].sample(sim.time_s());
  RecordingStats stats;
  const double x0 = sim.state()[dof_chassis];
  const auto n_steps = static_cast<std::uint64_t>(std::llround(im.run.scenario.duration_s / h));
  im.ecu_samples.clear();
  im.ecu_samples.reserve(n_steps / steps_per_tick + 2);
  double next_due_s = 0.0;
  auto a0 = im.angles();
  auto a_step = a0;
  std::uint64_t to_tick = 0, to_obs = steps_per_obs;
  const auto steps_per_wheel = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(1e-3 / h)));
  std::uint64_t to_wheel = steps_per_wheel;
  double t_wheel = sim.time_s();
  for (std::uint64_t n = 0; n < n_steps; ++n) {
    const double t0 = sim.time_s();
    const bool tick = to_tick-- == 0;
    DriverCommand c;
    if (tick) {
      to_tick = steps_per_tick - 1;
      c = im.driver.update(t0, ecu_dt, sim.state()[vel(dof_chassis)], sim.state()[dof_chassis] - x0);
      apply_command(sim, c);
    }
    if (instant_bridge) im.observe_bridge_start(t0, h);
    sim.step();
    if (tick) im.sample_ecu(t0, c);
    const double t1 = sim.time_s();
    if (im.any_counting) im.count_step(t0, t1, a_step);
    // Edge-timed tone wheels every `steps_per_wheel` steps: edge times are interpolated in angle,
    // and over 1 ms a shaft's angle is linear in time to far better than the timer resolution.
    if (--to_wheel == 0) {
      to_wheel = steps_per_wheel;
      const auto a1 = im.angles();
      for (std::size_t i = 0; i < wheel_count; ++i) {
        if (!im.counting[i]) im.wheels[i].update(t_wheel, a0[i], t1, a1[i]);
      }
      a0 = a1;
      t_wheel = t1;
    }
    if (--to_obs == 0) {
      to_obs = steps_per_obs;
      im.latest = sim.observe();
      const auto g = static_cast<std::size_t>(im.latest.gear - 1);
      im.gear_speed_sum[g] += im.latest.vehicle_speed_mps;
      im.gear_speed_n[g] += 1.0;
      im.prop_torque.update(im.latest.prop_torque_nm, obs_dt);
      im.seat_accel.update(im.latest.seat_accel_mps2, obs_dt);
    }
    if (t1 < next_due_s) continue;
    for (TxMessage& m : im.tx) {
      while (m.next_s <= t1) {
        im.sample_wheels(m, speeds);
        can::CanFrame f;
        im.encode(m, m.next_s, speeds, f);
        const double at = m.next_s + m.latency_s + m.jitter_s * im.rng.uniform();
        f.timestamp_ns = epoch_ns + static_cast<std::int64_t>(std::llround(at * 1e9));
        pending.push(f);
        m.next_s += m.cycle_s;
      }
    }
    next_due_s = earliest_due(im.tx);
    // Nothing earlier than t1 - jitter can still arrive; release what is older.
    const std::int64_t release_ns = epoch_ns + static_cast<std::int64_t>(std::llround((t1 - jitter - h) * 1e9));
    while (!pending.empty() && pending.top().timestamp_ns < release_ns) {
      sink(pending.top());
      pending.pop();
      ++stats.frames;
    }
  }
  while (!pending.empty()) {
    sink(pending.top());
    pending.pop();
    ++stats.frames;
  }
  im.driver.finish(sim.time_s());
  stats.duration_s = sim.time_s();
  stats.clamped_values = im.clamped;
  stats.unbound_signals = im.unbound;
  im.ran = true;
  return stats;
}

namespace {

// An event with its operating point and its own shuffle there, the ECU's torque loop closed
// (modal.hpp): the mode the analyzer measures for it, under the lock-up state it files it under.
nlohmann::ordered_json event_truth(const VehicleParams& p, const DriveEvent& e, const std::vector<EcuSample>& ticks) {
  const auto round_to = [](double v, double per_unit) { return std::round(v * per_unit) / per_unit; };
  nlohmann::ordered_json j = {{"type", event_name(e.type)}, {"t_s", round_to(e.t_s, 1e4)}, {"gear", e.gear}};
  const EcuSample* s = event_sample(ticks, e.t_s);
  if (s == nullptr) return j;
  EventPoint at;
  at.gear = e.gear;
  at.speed_mps = s->speed_mps;
  at.engine_torque_nm = s->limited_nm;
  at.pedal = s->pedal;
  at.on_pedal = s->on_pedal;
  at.locked = s->locked;
  // The linearisation takes a slipping clutch as carrying a part of the engine torque; at the
  // sampled instant its friction can exceed it (it is about to lock) or oppose it.
  at.clutch_torque_nm =
      std::clamp(s->clutch_torque_nm, std::min(0.0, at.engine_torque_nm), std::max(0.0, at.engine_torque_nm));
  const std::optional<EventShuffle> m = event_shuffle(p, at);
  j["lockup"] = at.locked ? "locked" : "open";
  j["point_t_s"] = round_to(s->t_s, 1e4);
  j["speed_kph"] = round_to(at.speed_mps * 3.6, 1e3);
  j["pedal"] = round_to(at.pedal, 1e4);
  j["engine_torque_nm"] = round_to(at.engine_torque_nm, 1e2);
  j["clutch_torque_nm"] = round_to(at.clutch_torque_nm, 1e2);
  j["engine_rpm"] = m ? nlohmann::ordered_json(round_to(m->engine_rpm, 1e2)) : nlohmann::ordered_json(nullptr);
  j["map_gain_nm_per_rpm"] = m ? nlohmann::ordered_json(m->loop.gain_nm_s_per_rad / rpm_per_rad_s) : nullptr;
  j["shuffle_freq_hz"] = m ? nlohmann::ordered_json(m->mode.damped_freq_hz) : nullptr;
  j["shuffle_zeta"] = m ? nlohmann::ordered_json(m->mode.zeta) : nullptr;
  return j;
}

}  // namespace

nlohmann::ordered_json Recorder::truth() const {
  const Impl& im = *impl_;
  const VehicleParams& p = im.run.params;
  nlohmann::ordered_json effects = nlohmann::ordered_json::object();
  Effects fx = p.effects;
  for (auto name : effect_names()) effects[std::string(name)] = effect_ref(fx, name);
  nlohmann::ordered_json gears = nlohmann::ordered_json::object();
  for (int g : im.run.scenario.gears_used()) {
    // Linearised at the mean speed driven in that gear (tire slip damping depends on speed).
    const auto gi = static_cast<std::size_t>(g - 1);
    const double v =
        im.gear_speed_n[gi] > 0.0 ? im.gear_speed_sum[gi] / im.gear_speed_n[gi] : im.run.scenario.reference_speed_mps();
    const GearModes m = gear_modes(p, g, v);
    Model model;
    model.configure(p, g);
    // The lock-up-open shuffle (modal.hpp) beside the locked one; null where it does not exist.
    const auto open = [](const std::optional<OpenShuffle>& o, bool zeta) {
      return o ? nlohmann::ordered_json(zeta ? o->mode.zeta : o->mode.damped_freq_hz) : nlohmann::ordered_json(nullptr);
    };
    gears[std::to_string(g)] = {{"ti_freq_hz", m.ti.damped_freq_hz},
                                {"to_freq_hz", m.to.damped_freq_hz},
                                {"ti_zeta", m.ti.zeta},
                                {"to_zeta", m.to.zeta},
                                {"lash_deg", model.total_lash_tis_rad() / rad_per_deg},
                                {"ti_open_freq_hz", open(m.ti_open, false)},
                                {"to_open_freq_hz", open(m.to_open, false)},
                                {"ti_open_zeta", open(m.ti_open, true)},
                                {"to_open_zeta", open(m.to_open, true)}};
  }
  nlohmann::ordered_json events = nlohmann::ordered_json::array();
  for (const DriveEvent& e : im.driver.events()) events.push_back(event_truth(p, e, im.ecu_samples));
  return {{"vehicle", p.vehicle.name},
          {"effects", effects},
          {"overrides", im.run.overrides},
          {"gears", gears},
          {"events", events}};
}

}  // namespace dl::twin
