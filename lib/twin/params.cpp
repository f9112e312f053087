// params.cpp — the parameter registry (the one place every twin parameter is declared), the
// YAML loader that validates against it, and the writer that emits it back.
#include "twin/params.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <sstream>

#include "config/text.hpp"
#include "config/yaml_node.hpp"

namespace dl::twin {

using config::ConfigError;
using config::format_number;
using config::parse_number;
using config::where;

namespace {

enum class Kind { scalar, gears, curve, flag, text, choice, messages };

// A registry row: the shared declaration (key, unit, range: scalar / per-gear element / curve y,
// meaning) and what the twin needs around it.
struct Spec {
  Kind kind = Kind::scalar;
  config::ParamRow row;
  double def = 0.0;  // scalar default (flag: 0/1)
  double& (*scalar_ref)(VehicleParams&) = nullptr;
  GearArray& (*gears_ref)(VehicleParams&) = nullptr;
  Curve& (*curve_ref)(VehicleParams&) = nullptr;
  bool Effects::*effect = nullptr;
  std::string& (*text_ref)(VehicleParams&) = nullptr;
  SpeedMethod& (*method_ref)(VehicleParams&) = nullptr;
  SpeedMethod method_def = SpeedMethod::edge_timed;
  GearArray gear_def{};
  std::vector<double> curve_x, curve_y;
  std::string_view x_name, y_name, x_unit;
  double x_min = 0.0, x_max = 0.0;
  std::string_view text_def;
  bool integer = false;
};

// The declarations. The macro turns a member path into both the YAML key and an accessor, so a
// key can never drift from the field it sets.
#define DL_SCALAR(path, def_, min_, max_, unit_, doc_)                     \
  [] {                                                                     \
    Spec spec_;                                                            \
    spec_.kind = Kind::scalar;                                             \
    spec_.row.key = #path;                                                 \
    spec_.def = def_;                                                      \
    spec_.row.min = min_;                                                  \
    spec_.row.max = max_;                                                  \
    spec_.row.unit = unit_;                                                \
    spec_.row.meaning = doc_;                                              \
    spec_.scalar_ref = [](VehicleParams& p) -> double& { return p.path; }; \
    return spec_;                                                          \
  }()
#define DL_GEARS(path, min_, max_, unit_, doc_, ...)                         \
  [] {                                                                       \
    Spec spec_;                                                              \
    spec_.kind = Kind::gears;                                                \
    spec_.row.key = #path;                                                   \
    spec_.row.min = min_;                                                    \
    spec_.row.max = max_;                                                    \
    spec_.row.unit = unit_;                                                  \
    spec_.row.meaning = doc_;                                                \
    spec_.gear_def = GearArray{__VA_ARGS__};                                 \
    spec_.gears_ref = [](VehicleParams& p) -> GearArray& { return p.path; }; \
    return spec_;                                                            \
  }()
// The ten effect switches, each listed once: the registry's flags, effect_names() and
// effect_ref() all read this table; the defaults are Effects' member initialisers.
struct EffectRow {
  std::string_view key;  // "effects.<name>"
  bool Effects::*member;
  std::string_view meaning;
  [[nodiscard]] std::string_view name() const noexcept { return key.substr(key.find('.') + 1); }
};

constexpr std::array<EffectRow, effect_count> effect_table{{
    {"effects.stiffness_asymmetry", &Effects::stiffness_asymmetry, "drive/coast contact stiffness differ"},
    {"effects.lash", &Effects::lash, "backlash gaps"},
    {"effects.tc_slip", &Effects::tc_slip, "lock-up clutch may slip or open"},
    {"effects.damper_hysteresis", &Effects::damper_hysteresis, "lock-up damper friction hysteresis"},
    {"effects.body_coupling", &Effects::body_coupling, "body-on-frame mode and pitch reactions"},
    {"effects.road_grade", &Effects::road_grade, "scenario grade profile"},
    {"effects.torque_delay", &Effects::torque_delay, "engine torque delay and lag"},
    {"effects.payload_mass", &Effects::payload_mass, "payload in the bed"},
    {"effects.awd_split", &Effects::awd_split, "4WD engaged"},
    {"effects.tire_slip", &Effects::tire_slip, "tire longitudinal slip"},
}};

void add_effects(std::vector<Spec>& r) {
  const Effects defaults{};
  for (const EffectRow& e : effect_table) {
    Spec s;
    s.kind = Kind::flag;
    s.row = {e.key, "", 0.0, 1.0, e.meaning};
    s.def = defaults.*e.member ? 1.0 : 0.0;
    s.effect = e.member;
    r.push_back(s);
  }
}

Spec curve_spec(std::string_view key, Curve& (*ref)(VehicleParams&), std::string_view x_name, std::string_view x_unit,
                double x_min, double x_max, std::string_view y_name, std::string_view y_unit, double y_min,
                double y_max, std::vector<double> x, std::vector<double> y, std::string_view doc) {
  Spec s;
  s.kind = Kind::curve;
  s.row.key = key;
  s.curve_ref = ref;
  s.x_name = x_name;
  s.x_unit = x_unit;
  s.x_min = x_min;
  s.x_max = x_max;
  s.y_name = y_name;
  s.row.unit = y_unit;
  s.row.min = y_min;
  s.row.max = y_max;
  s.curve_x = std::move(x);
  s.curve_y = std::move(y);
  s.row.meaning = doc;
  return s;
}

// A speed-method choice; only a wheel's own key (default inherit) may inherit.
Spec method_spec(std::string_view key, SpeedMethod& (*ref)(VehicleParams&), SpeedMethod def, std::string_view doc) {
  Spec s;
  s.kind = Kind::choice;
  s.row = {key, "", 0.0, 0.0, doc};
  s.method_ref = ref;
  s.method_def = def;
  return s;
}

void add_analog_sensors(std::vector<Spec>& r) {
  r.push_back(DL_SCALAR(sensors.prop_torque_noise_nm, 4, 0, 100, "Nm", "rms noise of the prop-shaft strain bridge"));
  r.push_back(DL_SCALAR(sensors.prop_torque_bandwidth_hz, 40, 0, 1000, "Hz",
                        "strain-bridge telemetry low-pass (first order); 0 = instant, sampled when sent"));
  r.push_back(DL_SCALAR(sensors.prop_torque_resolution_nm, 0.5, 0.01, 20, "Nm", "strain-bridge resolution"));
  r.push_back(DL_SCALAR(sensors.seat_accel_noise_mps2, 0.03, 0, 2, "m/s^2",
                        "rms noise of the seat-track accelerometer (incl. road input)"));
  r.push_back(DL_SCALAR(sensors.seat_accel_bandwidth_hz, 100, 1, 1000, "Hz",
                        "accelerometer anti-alias low-pass (first order)"));
  r.push_back(DL_SCALAR(sensors.seat_accel_resolution_mps2, 0.005, 0.0001, 0.5, "m/s^2", "accelerometer resolution"));
  r.push_back(DL_SCALAR(sensors.long_accel_noise_mps2, 0.02, 0, 2, "m/s^2", "rms noise of the ABS longitudinal accel"));
  r.push_back(DL_SCALAR(sensors.long_accel_resolution_mps2, 0, 0, 0.5, "m/s^2",
                        "ABS longitudinal accel resolution; 0 = only the DBC signal's factor"));
  r.push_back(DL_SCALAR(sensors.pedal_resolution_pct, 0.4, 0.01, 5, "%", "pedal position resolution"));
}

// The instrumentation, per wheel where a real vehicle differs per wheel. The defaults are the
// twin's original sensors: edge-timed speeds, 5e-4 pitch error everywhere, a 40 Hz bridge.
void add_sensors(std::vector<Spec>& r) {
  const auto teeth = [&r](Spec s) {
    s.integer = true;
    r.push_back(s);
  };
  teeth(DL_SCALAR(sensors.engine_teeth, 132, 8, 400, "teeth", "flexplate ring gear seen by the engine-speed pickup"));
  teeth(DL_SCALAR(sensors.tis_teeth, 36, 8, 400, "teeth", "transmission input speed tone wheel"));
  teeth(DL_SCALAR(sensors.tos_teeth, 48, 8, 400, "teeth", "transmission output speed tone wheel"));
  teeth(DL_SCALAR(sensors.diff_teeth, 40, 8, 400, "teeth", "differential (ring gear) pickup"));
  teeth(DL_SCALAR(sensors.wheel_teeth, 50, 8, 400, "teeth", "ABS tone rings"));
  // Edge positions, not tooth widths: a width is the difference of two edges, so it errs by ~1.41x this.
  static constexpr std::string_view pitch_doc =
      "rms tooth-edge position error, fraction of the pitch (a fixed, seeded pattern)";
  r.push_back(DL_SCALAR(sensors.engine_pitch_error_rms, 5e-4, 0, 0.05, "1", pitch_doc));
  r.push_back(DL_SCALAR(sensors.tis_pitch_error_rms, 5e-4, 0, 0.05, "1", pitch_doc));
  r.push_back(DL_SCALAR(sensors.tos_pitch_error_rms, 5e-4, 0, 0.05, "1", pitch_doc));
  r.push_back(DL_SCALAR(sensors.diff_pitch_error_rms, 5e-4, 0, 0.05, "1", pitch_doc));
  r.push_back(DL_SCALAR(sensors.wheel_pitch_error_rms, 5e-4, 0, 0.05, "1", pitch_doc));
  r.push_back(method_spec(
      "sensors.speed_method", [](VehicleParams& p) -> SpeedMethod& { return p.sensors.speed_method; },
      SpeedMethod::edge_timed,
      "edge_timed: edges x pitch / time between last edges; count_per_cycle: edges in the "
      "cycle x pitch / cycle time"));
  static constexpr std::string_view wheel_doc = "this wheel's speed method; inherit: sensors.speed_method";
  r.push_back(method_spec(
      "sensors.engine_speed_method", [](VehicleParams& p) -> SpeedMethod& { return p.sensors.engine_speed_method; },
      SpeedMethod::inherit, wheel_doc));
  r.push_back(method_spec(
      "sensors.tis_speed_method", [](VehicleParams& p) -> SpeedMethod& { return p.sensors.tis_speed_method; },
      SpeedMethod::inherit, wheel_doc));
  r.push_back(method_spec(
      "sensors.tos_speed_method", [](VehicleParams& p) -> SpeedMethod& { return p.sensors.tos_speed_method; },
      SpeedMethod::inherit, wheel_doc));
  r.push_back(method_spec(
      "sensors.diff_speed_method", [](VehicleParams& p) -> SpeedMethod& { return p.sensors.diff_speed_method; },
      SpeedMethod::inherit, wheel_doc));
  r.push_back(method_spec(
      "sensors.wheel_speed_method", [](VehicleParams& p) -> SpeedMethod& { return p.sensors.wheel_speed_method; },
      SpeedMethod::inherit, wheel_doc));
  r.push_back(
      DL_SCALAR(sensors.timer_resolution_s, 1e-6, 1e-8, 1e-4, "s", "edge time-stamp resolution of the speed inputs"));
  add_analog_sensors(r);
  r.push_back(DL_SCALAR(sensors.bus_latency_s, 0, 0, 0.05, "s",
                        "fixed delay from a message's cycle slot (when it samples) to its transmission"));
  r.push_back(
      DL_SCALAR(sensors.bus_jitter_s, 2e-4, 0, 2e-3, "s", "largest transmit delay of a frame after its cycle slot"));
  Spec m;
  m.kind = Kind::messages;
  m.row = {"sensors.messages", "", 0.0, 0.0,
           "per DBC message name: {cycle_s, latency_s, jitter_s}, each optional (default: DBC cycle, bus_latency_s, "
           "bus_jitter_s)"};
  r.push_back(m);
}

std::vector<Spec> make_registry() {
  std::vector<Spec> r;
  {
    Spec s;
    s.kind = Kind::text;
    s.row.key = "vehicle.name";
    s.row.meaning = "label copied into truth files";
    s.text_def = "light-duty RWD pickup, 10-speed automatic (twin default)";
    s.text_ref = [](VehicleParams& p) -> std::string& { return p.vehicle.name; };
    r.push_back(s);
  }
  r.push_back(DL_SCALAR(vehicle.mass_kg, 2500, 1500, 4500, "kg", "curb mass including the body, excluding payload"));
  r.push_back(
      DL_SCALAR(vehicle.road_load_f0_n, 178, 0, 1500, "N", "road load F0 (Eq. 1), full-size pickup coast-down"));
  r.push_back(DL_SCALAR(vehicle.road_load_f1_n_per_mps, 4.0, 0, 60, "N/(m/s)", "road load F1 (Eq. 1)"));
  r.push_back(DL_SCALAR(vehicle.road_load_f2_n_per_mps2, 0.78, 0, 3, "N/(m/s)^2", "road load F2 (Eq. 1)"));

  r.push_back(
      DL_SCALAR(engine.inertia_kgm2, 0.36, 0.25, 0.40, "kg m^2", "engine + flexplate + converter cover and pump"));
  r.push_back(curve_spec(
      "engine.max_torque", [](VehicleParams& p) -> Curve& { return p.engine.max_torque; }, "rpm", "rpm", 0, 9000, "nm",
      "Nm", 0, 2000, {700, 1000, 1500, 2000, 2500, 3000, 3500, 4000, 4500, 5000, 5500, 6000},
      {250, 350, 520, 590, 610, 620, 630, 620, 600, 570, 530, 470}, "full-pedal torque map vs engine speed"));
  r.push_back(curve_spec(
      "engine.drag_torque", [](VehicleParams& p) -> Curve& { return p.engine.drag_torque; }, "rpm", "rpm", 0, 9000,
      "nm", "Nm", -500, 0, {700, 1500, 2500, 3500, 4500, 6000}, {-20, -30, -40, -50, -62, -80},
      "closed-pedal (fuel cut) torque vs engine speed"));
  r.push_back(
      DL_SCALAR(engine.torque_lag_s, 0.02, 0, 0.3, "s", "first-order build-up of delivered torque (torque_delay)"));
  r.push_back(DL_SCALAR(engine.torque_delay_s, 0.03, 0, 0.3, "s",
                        "transport delay request->delivered, whole ECU ticks (torque_delay)"));
  r.push_back(
      DL_SCALAR(engine.can_torque_gain, 1.04, 0.8, 1.25, "1", "CAN-reported torque = gain * delivered + offset"));
  r.push_back(DL_SCALAR(engine.can_torque_offset_nm, 6, -60, 60, "Nm", "offset of the CAN-reported torque estimate"));
  r.push_back(DL_SCALAR(engine.can_torque_delay_s, 0.02, 0, 0.3, "s", "age of the CAN-reported torque estimate"));
  r.push_back(DL_SCALAR(engine.can_torque_lag_s, 0.04, 0, 0.5, "s", "smoothing of the CAN-reported torque estimate"));
  r.push_back(DL_SCALAR(ecu.period_s, 0.01, 0.002, 0.05, "s", "torque-management task period"));

  r.push_back(
      DL_SCALAR(calibration.normal.lash_band_low_nm, -15, -200, 0, "Nm", "lower edge of the slow lash-ramp band"));
  r.push_back(
      DL_SCALAR(calibration.normal.lash_band_high_nm, 45, 0, 300, "Nm", "upper edge of the slow lash-ramp band"));
  r.push_back(
      DL_SCALAR(calibration.normal.lash_rate_nm_per_s, 500, 20, 5000, "Nm/s", "ramp rate through the lash band"));
  r.push_back(DL_SCALAR(calibration.normal.rise_rate_nm_per_s, 1800, 50, 20000, "Nm/s", "rising ramp rate after lash"));
  r.push_back(
      DL_SCALAR(calibration.normal.fall_rate_nm_per_s, 1200, 50, 20000, "Nm/s", "falling ramp rate outside the band"));
  r.push_back(DL_SCALAR(calibration.normal.hold_torque_nm, 330, 0, 1000, "Nm", "rising ramp pauses here (Fig. 60 A)"));
  r.push_back(DL_SCALAR(calibration.normal.hold_time_s, 0.35, 0, 3, "s", "length of that pause, 0 = none"));
  r.push_back(
      DL_SCALAR(calibration.normal.lockup_apply_time_s, 0.45, 0.01, 5, "s", "lock-up capacity build-up time constant"));
  r.push_back(
      DL_SCALAR(calibration.sport.lash_band_low_nm, -15, -200, 0, "Nm", "lower edge of the slow lash-ramp band"));
  r.push_back(
      DL_SCALAR(calibration.sport.lash_band_high_nm, 45, 0, 300, "Nm", "upper edge of the slow lash-ramp band"));
  r.push_back(
      DL_SCALAR(calibration.sport.lash_rate_nm_per_s, 1100, 20, 5000, "Nm/s", "ramp rate through the lash band"));
  r.push_back(DL_SCALAR(calibration.sport.rise_rate_nm_per_s, 4000, 50, 20000, "Nm/s", "rising ramp rate after lash"));
  r.push_back(
      DL_SCALAR(calibration.sport.fall_rate_nm_per_s, 2500, 50, 20000, "Nm/s", "falling ramp rate outside the band"));
  r.push_back(DL_SCALAR(calibration.sport.hold_torque_nm, 330, 0, 1000, "Nm", "rising ramp pauses here"));
  r.push_back(
      DL_SCALAR(calibration.sport.hold_time_s, 0, 0, 3, "s", "length of that pause, 0 = none (Sport drives through)"));
  r.push_back(
      DL_SCALAR(calibration.sport.lockup_apply_time_s, 0.15, 0.01, 5, "s", "lock-up capacity build-up time constant"));

  r.push_back(DL_SCALAR(torque_converter.piston_inertia_kgm2, 0.02, 0.005, 0.1, "kg m^2",
                        "lock-up piston + damper input plates"));
  r.push_back(DL_SCALAR(torque_converter.turbine_inertia_kgm2, 0.10, 0.03, 0.25, "kg m^2",
                        "turbine, input shaft and input-side gearbox parts (TIS plane)"));
  r.push_back(curve_spec(
      "torque_converter.k_factor", [](VehicleParams& p) -> Curve& { return p.torque_converter.k_factor; },
      "speed_ratio", "1", 0, 0.999, "rpm_per_sqrt_nm", "rpm/sqrt(Nm)", 20, 5000, {0, 0.3, 0.6, 0.8, 0.9, 0.95, 0.98},
      {110, 112, 120, 140, 180, 260, 450},
      "capacity (K-factor) vs turbine/pump speed ratio; capacity 1/K^2 reaches 0 at ratio 1"));
  r.push_back(curve_spec(
      "torque_converter.torque_ratio", [](VehicleParams& p) -> Curve& { return p.torque_converter.torque_ratio; },
      "speed_ratio", "1", 0, 1, "ratio", "1", 0.5, 4, {0, 0.4, 0.85, 1.0}, {2.0, 1.6, 1.0, 1.0},
      "turbine/pump torque ratio vs speed ratio"));
  r.push_back(DL_SCALAR(torque_converter.overrun_capacity_ratio, 0.6, 0.1, 2, "1",
                        "capacity when the turbine drives the pump, relative"));
  r.push_back(DL_SCALAR(torque_converter.damper.stage1_stiffness_nm_per_deg, 42.7, 12.7, 62.7, "Nm/deg",
                        "lock-up damper first stage (Table 13 range)"));
  r.push_back(
      DL_SCALAR(torque_converter.damper.stage1_angle_deg, 8, 1, 30, "deg", "damper deflection where stage 2 begins"));
  r.push_back(DL_SCALAR(torque_converter.damper.stage2_stiffness_nm_per_deg, 90, 12.7, 300, "Nm/deg",
                        "lock-up damper second stage (Fig. 92)"));
  r.push_back(DL_SCALAR(torque_converter.damper.coast_stiffness_ratio, 1.0, 0.5, 1.0, "1",
                        "coast-side / drive-side damper stiffness (stiffness_asymmetry)"));
  r.push_back(
      DL_SCALAR(torque_converter.damper.damping_beta_s, 0.003, 0, 0.05, "s", "viscous damping = beta * stiffness"));
  r.push_back(DL_SCALAR(torque_converter.damper.hysteresis_torque_nm, 12, 0, 150, "Nm",
                        "half-height of the friction hysteresis loop (Fig. 92)"));
  r.push_back(DL_SCALAR(torque_converter.damper.hysteresis_stiffness_nm_per_deg, 60, 1, 1000, "Nm/deg",
                        "initial slope of the hysteresis friction (Dahl)"));
  r.push_back(
      DL_SCALAR(torque_converter.lockup.capacity_max_nm, 1100, 100, 3000, "Nm", "largest lock-up clutch capacity"));
  r.push_back(DL_SCALAR(torque_converter.lockup.capacity_margin, 1.2, 1, 3, "1",
                        "commanded capacity / |requested torque| when locked"));
  r.push_back(DL_SCALAR(torque_converter.lockup.capacity_min_nm, 40, 0, 500, "Nm",
                        "capacity floor while lock-up is scheduled"));
  r.push_back(
      DL_SCALAR(torque_converter.lockup.kinetic_ratio, 0.9, 0.5, 1, "1", "slipping / static friction capacity"));
  {
    Spec s = DL_SCALAR(torque_converter.lockup.min_gear, 2, 1, config::max_gears, "gear",
                       "lock-up scheduled from this gear up");
    s.integer = true;
    r.push_back(s);
  }
  r.push_back(DL_SCALAR(torque_converter.lockup.min_speed_kph, 25, 0, 150, "km/h",
                        "lock-up scheduled above this vehicle speed"));

  r.push_back(DL_GEARS(transmission.ratios, 0.3, 8, "1", "gear ratios 1..10", 4.696, 2.985, 2.146, 1.769, 1.520, 1.275,
                       1.000, 0.854, 0.689, 0.636));
  r.push_back(DL_GEARS(transmission.stiffness_nm_per_deg, 5, 1500, "Nm/deg",
                       "equivalent torsional stiffness per gear, TIS plane", 150, 150, 150, 150, 150, 150, 150, 150,
                       150, 150));
  r.push_back(DL_GEARS(transmission.lash_deg, 0, 30, "deg", "gear-train lash per gear, TIS plane", 7.0, 4.6, 3.3, 2.7,
                       2.3, 1.95, 1.5, 1.3, 1.05, 0.95));
  r.push_back(DL_SCALAR(transmission.damping_ratio, 0.1, 0, 1, "1",
                        "damping ratio of the gear train's local mode (in contact)"));
  r.push_back(DL_SCALAR(transmission.output_inertia_kgm2, 0.04, 0.02, 0.08, "kg m^2",
                        "output shaft and output-side parts (TOS plane)"));
  r.push_back(DL_SCALAR(transmission.input_drag_nms_per_rad, 0.02, 0, 0.5, "Nm s/rad", "spin loss on the input side"));
  r.push_back(
      DL_SCALAR(transmission.output_drag_nms_per_rad, 0.01, 0, 0.5, "Nm s/rad", "spin loss on the output side"));

  r.push_back(DL_SCALAR(prop_shaft.inertia_kgm2, 0.035, 0.02, 0.05, "kg m^2", "propeller shaft with pinion"));
  r.push_back(
      DL_SCALAR(prop_shaft.stiffness_nm_per_rad, 25000, 5000, 100000, "Nm/rad", "torsional stiffness of the shaft"));
  r.push_back(DL_SCALAR(prop_shaft.spline_lash_deg, 1.5, 0, 10, "deg", "slip-yoke spline lash"));
  r.push_back(DL_SCALAR(prop_shaft.damping_ratio, 0.1, 0, 1, "1",
                        "damping ratio of the prop shaft's local mode (also the 4WD chain)"));
  r.push_back(DL_SCALAR(prop_shaft.drag_nms_per_rad, 0.005, 0, 0.5, "Nm s/rad", "bearing and seal drag"));

  r.push_back(DL_SCALAR(differential.ratio, 3.55, 2.5, 5.0, "1", "final drive ratio"));
  r.push_back(DL_SCALAR(differential.ring_inertia_kgm2, 0.15, 0.05, 0.5, "kg m^2",
                        "ring gear, carrier, side gears (axle plane)"));
  r.push_back(DL_SCALAR(differential.stiffness_nm_per_rad, 125000, 20000, 1000000, "Nm/rad",
                        "hypoid mesh + pinion drive-side stiffness, ring plane"));
  // 0.63, not fitted (tools/twin/calibrate_vehicle.sh says why): the ring-plane element lumps the
  // mesh with the pinion's support, and coast loads the convex flank and the smaller tail bearing.
  r.push_back(DL_SCALAR(differential.coast_stiffness_ratio, 0.63, 0.5, 1.0, "1",
                        "coast-side / drive-side hypoid mesh + pinion support stiffness (stiffness_asymmetry)"));
  r.push_back(DL_SCALAR(differential.lash_deg, 1.0, 0, 5, "deg", "ring-pinion and side-gear lash, ring plane"));
  r.push_back(DL_SCALAR(differential.damping_ratio, 0.1, 0, 1, "1",
                        "damping ratio of the mesh's local mode (also the front axle)"));

  r.push_back(DL_SCALAR(half_shaft.stiffness_nm_per_rad, 12000, 6000, 25000, "Nm/rad", "each rear half shaft"));
  r.push_back(DL_SCALAR(half_shaft.damping_ratio, 0.1, 0, 1, "1",
                        "damping ratio of the half shaft's local mode (also the front pair)"));
  r.push_back(DL_SCALAR(wheel.inertia_kgm2, 1.6, 1.2, 2.0, "kg m^2", "each wheel + tire + hub + rotor"));
  r.push_back(DL_SCALAR(tire.rolling_radius_m, 0.40, 0.30, 0.50, "m", "effective rolling radius"));
  r.push_back(DL_SCALAR(tire.slip_stiffness_n, 160000, 30000, 500000, "N",
                        "longitudinal slip stiffness per tire (force per unit slip)"));
  r.push_back(DL_SCALAR(tire.carcass_stiffness_n_per_m, 400000, 50000, 2000000, "N/m",
                        "longitudinal carcass stiffness per tire"));
  r.push_back(DL_SCALAR(tire.carcass_damping_ns_per_m, 300, 0, 10000, "N s/m", "carcass damping per tire"));
  r.push_back(DL_SCALAR(tire.min_speed_mps, 1.0, 0.1, 5, "m/s", "speed floor of the slip-damping law"));
  r.push_back(DL_SCALAR(tire.belt_inertia_fraction, 0, 0, 0.8, "1",
                        "model form: share of each rear wheel's inertia in the tire belt, turning on the "
                        "sidewall (rigid-ring tire); 0: wheel and tire one inertia"));
  r.push_back(DL_SCALAR(tire.sidewall_stiffness_nm_per_rad, 80000, 10000, 1000000, "Nm/rad",
                        "torsional stiffness rim to belt per tire (with belt_inertia_fraction > 0)"));
  r.push_back(DL_SCALAR(tire.sidewall_damping_ratio, 0.05, 0, 1, "1",
                        "damping ratio of the rim-belt local mode (with belt_inertia_fraction > 0)"));

  r.push_back(
      DL_SCALAR(body.mass_kg, 900, 200, 2000, "kg", "cab and bed on the body mounts (part of vehicle.mass_kg)"));
  r.push_back(DL_SCALAR(body.mount_stiffness_n_per_m, 27500, 1000, 1000000, "N/m",
                        "longitudinal body-on-frame stiffness (~1.1 Hz mode)"));
  r.push_back(DL_SCALAR(body.mount_damping_ns_per_m, 1500, 0, 50000, "N s/m", "longitudinal body-on-frame damping"));
  r.push_back(
      DL_SCALAR(axle.pitch_inertia_kgm2, 6, 1, 40, "kg m^2", "rear axle housing about the axle (differential pitch)"));
  r.push_back(DL_SCALAR(axle.windup_stiffness_nm_per_rad, 400000, 10000, 5000000, "Nm/rad",
                        "leaf-spring wind-up (~41 Hz mode)"));
  r.push_back(DL_SCALAR(axle.windup_damping_nms_per_rad, 300, 0, 20000, "Nm s/rad", "wind-up damping"));
  r.push_back(DL_SCALAR(axle.lever_arm_m, 0.30, 0.05, 1, "m", "pitch centre to suspension plane (Eq. 12)"));
  r.push_back(
      DL_SCALAR(powerplant.pitch_inertia_kgm2, 30, 5, 100, "kg m^2", "engine + transmission about the pitch axis"));
  r.push_back(DL_SCALAR(powerplant.mount_stiffness_nm_per_rad, 143000, 1000, 2000000, "Nm/rad",
                        "mount pitch stiffness (~11 Hz mode)"));
  r.push_back(DL_SCALAR(powerplant.mount_damping_nms_per_rad, 400, 0, 20000, "Nm s/rad", "mount pitch damping"));
  r.push_back(DL_SCALAR(powerplant.lever_arm_m, 0.35, 0.05, 1.5, "m", "output spline to upper mount (Eq. 13 l_Trns)"));
  r.push_back(DL_SCALAR(powerplant.nose_lever_ratio, 0.5, 0, 5, "1", "l_Tnose / l_Dnose of Eq. 13"));
  r.push_back(DL_SCALAR(payload.mass_kg, 225, 0, 1500, "kg", "bed payload (payload_mass)"));

  r.push_back(
      DL_SCALAR(awd.chain_lash_deg, 0.8, 0, 5, "deg", "transfer-case chain and front spline lash, front prop plane"));
  r.push_back(DL_SCALAR(awd.chain_stiffness_nm_per_rad, 4000, 2000, 200000, "Nm/rad",
                        "chain + front prop shaft, front prop plane"));
  r.push_back(DL_SCALAR(awd.front_prop_inertia_kgm2, 0.02, 0.005, 0.1, "kg m^2", "front prop shaft and pinion"));
  r.push_back(DL_SCALAR(awd.front_diff_ratio, 3.55, 2.5, 5.0, "1", "front final drive ratio"));
  r.push_back(DL_SCALAR(awd.front_ring_inertia_kgm2, 0.08, 0.02, 0.5, "kg m^2", "front ring gear and carrier"));
  r.push_back(DL_SCALAR(awd.front_diff_stiffness_nm_per_rad, 100000, 20000, 1000000, "Nm/rad",
                        "front hypoid drive-side stiffness, ring plane"));
  r.push_back(DL_SCALAR(awd.front_diff_lash_deg, 1.0, 0, 5, "deg", "front differential lash, ring plane"));
  r.push_back(
      DL_SCALAR(awd.front_half_shaft_stiffness_nm_per_rad, 6000, 4000, 25000, "Nm/rad", "each front CV half shaft"));
  r.push_back(DL_SCALAR(awd.front_wheel_inertia_kgm2, 1.6, 1.2, 2.0, "kg m^2", "each front wheel + tire"));

  add_sensors(r);

  r.push_back(DL_SCALAR(linearisation.speed_kph, 72, 10, 200, "km/h", "vehicle speed of the modal linearisation"));
  r.push_back(
      DL_SCALAR(linearisation.drive_torque_nm, 150, 5, 800, "Nm", "engine torque of the drive-contact (TI) point"));
  r.push_back(
      DL_SCALAR(linearisation.coast_torque_nm, -40, -300, -1, "Nm", "engine torque of the coast-contact (TO) point"));
  r.push_back(DL_SCALAR(integration.step_s, 5e-4, 1e-5, 2e-3, "s", "fixed RK4 step"));

  add_effects(r);
  return r;
}

#undef DL_SCALAR
#undef DL_GEARS

const std::vector<Spec>& registry() {
  static const std::vector<Spec> r = make_registry();
  return r;
}

const Spec* find_spec(std::string_view key) {
  for (const auto& s : registry()) {
    if (s.row.key == key) return &s;
  }
  return nullptr;
}

bool is_section(std::string_view path) {
  for (const auto& s : registry()) {
    if (s.row.key.size() > path.size() && s.row.key.substr(0, path.size()) == path && s.row.key[path.size()] == '.')
      return true;
  }
  return false;
}

// "a, b, c" built by appending (GCC 12 at -O3 misreports `const char* + std::string` under
// -Werror=restrict, which the release preset turns into an error).
void append_item(std::string& list, std::size_t index, const std::string& item) {
  if (index != 0) list.append(", ");
  list.append(item);
}

void load_scalar(const Spec& s, VehicleParams& p, const YAML::Node& node, const std::string& at,
                 std::vector<std::string>& problems) {
  double v = 0.0;
  if (!parse_number(node, v)) {
    problems.push_back(at + ": " + std::string(s.row.key) + ": expected a number (" + std::string(s.row.unit) + ")");
    return;
  }
  if (v < s.row.min || v > s.row.max) {
    problems.push_back(at + ": " + std::string(s.row.key) + ": " + format_number(v) + " outside " +
                       config::range_text(s.row));
    return;
  }
  if (s.integer && v != std::floor(v)) {
    problems.push_back(at + ": " + std::string(s.row.key) + ": expected a whole number");
    return;
  }
  s.scalar_ref(p) = v;
}

void load_gears(const Spec& s, VehicleParams& p, const YAML::Node& node, const std::string& at,
                const std::string& origin, std::vector<std::string>& problems) {
  const std::string key(s.row.key);
  GearArray values{};
  if (!node.IsSequence() || node.size() != values.size()) {
    problems.push_back(at + ": " + key + ": expected a list of " + std::to_string(values.size()) +
                       " numbers (gears 1.." + std::to_string(values.size()) + ")");
    return;
  }
  bool ok = true;
  for (std::size_t i = 0; i < values.size(); ++i) {
    double v = 0.0;
    const std::string elem = key + "[" + std::to_string(i + 1) + "]";
    if (!parse_number(node[i], v)) {
      problems.push_back(where(origin, node[i]) + ": " + elem + ": expected a number");
      ok = false;
    } else if (v < s.row.min || v > s.row.max) {
      problems.push_back(where(origin, node[i]) + ": " + elem + ": " + format_number(v) + " outside " +
                         config::range_text(s.row));
      ok = false;
    }
    values[i] = v;
  }
  if (ok) s.gears_ref(p) = values;
}

bool load_axis(const YAML::Node& seq, const std::string& name, const std::string& at, double lo, double hi,
               std::vector<double>& out, std::vector<std::string>& problems) {
  if (!seq.IsSequence() || seq.size() < 2 || seq.size() > Curve::capacity) {
    problems.push_back(at + ": " + name + ": expected a list of 2.." + std::to_string(Curve::capacity) + " numbers");
    return false;
  }
  for (std::size_t i = 0; i < seq.size(); ++i) {
    double v = 0.0;
    if (!parse_number(seq[i], v) || v < lo || v > hi) {
      problems.push_back(at + ": " + name + "[" + std::to_string(i) + "]: expected a number in [" + format_number(lo) +
                         ", " + format_number(hi) + "]");
      return false;
    }
    out.push_back(v);
  }
  return true;
}

void load_curve(const Spec& s, VehicleParams& p, const YAML::Node& node, const std::string& at,
                std::vector<std::string>& problems) {
  const std::string key(s.row.key);
  if (!node.IsMap()) {
    problems.push_back(at + ": " + key + ": expected a mapping with '" + std::string(s.x_name) + "' and '" +
                       std::string(s.y_name) + "' lists");
    return;
  }
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string k = it->first.as<std::string>();
    if (k != s.x_name && k != s.y_name) {
      problems.push_back(at + ": " + key + "." + k + ": unknown key (expected '" + std::string(s.x_name) + "' and '" +
                         std::string(s.y_name) + "')");
    }
  }
  const YAML::Node xs = node[std::string(s.x_name)];
  const YAML::Node ys = node[std::string(s.y_name)];
  std::vector<double> x, y;
  if (!xs || !ys) {
    problems.push_back(at + ": " + key + ": needs both '" + std::string(s.x_name) + "' and '" + std::string(s.y_name) +
                       "'");
    return;
  }
  const bool ok_x = load_axis(xs, key + "." + std::string(s.x_name), at, s.x_min, s.x_max, x, problems);
  const bool ok_y = load_axis(ys, key + "." + std::string(s.y_name), at, s.row.min, s.row.max, y, problems);
  if (!ok_x || !ok_y) return;
  if (x.size() != y.size()) {
    problems.push_back(at + ": " + key + ": '" + std::string(s.x_name) + "' and '" + std::string(s.y_name) +
                       "' differ in length");
    return;
  }
  for (std::size_t i = 1; i < x.size(); ++i) {
    if (!(x[i] > x[i - 1])) {
      problems.push_back(at + ": " + key + "." + std::string(s.x_name) + ": must be strictly increasing");
      return;
    }
  }
  Curve c;
  c.n = x.size();
  std::copy(x.begin(), x.end(), c.x.begin());
  std::copy(y.begin(), y.end(), c.y.begin());
  s.curve_ref(p) = c;
}

void load_flag(const Spec& s, VehicleParams& p, const YAML::Node& node, const std::string& at,
               std::vector<std::string>& problems) {
  if (node.IsScalar() && (node.Scalar() == "true" || node.Scalar() == "false")) {
    p.effects.*s.effect = node.Scalar() == "true";
    return;
  }
  problems.push_back(at + ": " + std::string(s.row.key) + ": expected true or false");
}

void load_choice(const Spec& s, VehicleParams& p, const YAML::Node& node, const std::string& at,
                 std::vector<std::string>& problems) {
  const bool may_inherit = s.method_def == SpeedMethod::inherit;
  for (std::size_t i = may_inherit ? 0 : 1; node.IsScalar() && i < speed_method_names.size(); ++i) {
    if (node.Scalar() == speed_method_names[i]) {
      s.method_ref(p) = static_cast<SpeedMethod>(i);
      return;
    }
  }
  problems.push_back(at + ": " + std::string(s.row.key) + ": expected " + (may_inherit ? "inherit, " : "") +
                     "edge_timed or count_per_cycle");
}

// The fields of one sensors.messages entry, with the ranges a real bus allows.
constexpr std::array<config::ParamRow, 3> message_rows{{
    {"cycle_s", "s", 1e-3, 10, "transmit cycle"},
    {"latency_s", "s", 0, 0.05, "delay from the cycle slot to transmission"},
    {"jitter_s", "s", 0, 0.01, "largest extra random delay"},
}};

std::optional<double>& message_field(MessageTiming& m, std::size_t i) {
  return i == 0 ? m.cycle_s : i == 1 ? m.latency_s : m.jitter_s;
}

void load_message(MessageTiming& m, const YAML::Node& node, const std::string& key, const std::string& origin,
                  std::vector<std::string>& problems) {
  if (!node.IsMap()) {
    problems.push_back(where(origin, node) + ": " + key + ": expected a mapping of cycle_s, latency_s, jitter_s");
    return;
  }
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string at = where(origin, it->first);
    const std::string field = it->first.IsScalar() ? it->first.Scalar() : "";
    const auto row = std::find_if(message_rows.begin(), message_rows.end(),
                                  [&](const config::ParamRow& r) { return r.key == field; });
    if (row == message_rows.end()) {
      problems.push_back(at + ": " + key + "." + field + ": unknown key (expected cycle_s, latency_s, jitter_s)");
      continue;
    }
    double v = 0.0;
    if (!parse_number(it->second, v) || !row->in_range(v)) {
      problems.push_back(at + ": " + key + "." + field + ": expected a number in " + config::range_text(*row));
      continue;
    }
    message_field(m, static_cast<std::size_t>(row - message_rows.begin())) = v;
  }
}

// Entries merge by message name, field by field, so an override can change one field of one message.
void load_messages(VehicleParams& p, const YAML::Node& node, const std::string& at, const std::string& origin,
                   std::vector<std::string>& problems) {
  if (node.IsNull()) return;
  if (!node.IsMap()) {
    problems.push_back(at + ": sensors.messages: expected a mapping of DBC message names");
    return;
  }
  std::set<std::string> seen;
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string name = it->first.IsScalar() ? it->first.Scalar() : "";
    const std::string key = "sensors.messages." + name;
    if (name.empty() || !seen.insert(name).second) {
      problems.push_back(where(origin, it->first) + ": " + key + ": " +
                         (name.empty() ? "expected a message name" : "duplicate key"));
      continue;
    }
    auto& list = p.sensors.messages;
    auto m = std::find_if(list.begin(), list.end(), [&](const MessageTiming& e) { return e.message == name; });
    if (m == list.end()) m = list.insert(list.end(), MessageTiming{name, {}, {}, {}, {}});
    m->origin = where(origin, it->first);
    load_message(*m, it->second, key, origin, problems);
  }
}

// "NAME: {cycle_s: 0.01, latency_s: 0.001}", the fields it sets.
// A string as a YAML double-quoted scalar, escaped by yaml-cpp: a vehicle or message name may hold
// quotes, '#', ': ' or line breaks (fuzz_vehicle_config found a name that broke the round trip).
std::string yaml_quoted(const std::string& text) {
  YAML::Emitter e;
  e << YAML::DoubleQuoted << text;
  return e.c_str();
}

std::string message_yaml(MessageTiming m) {
  std::string fields;
  std::size_t n = 0;
  for (std::size_t i = 0; i < message_rows.size(); ++i) {
    if (const auto& v = message_field(m, i))
      append_item(fields, n++, std::string(message_rows[i].key) + ": " + format_number(*v));
  }
  return yaml_quoted(m.message) + ": {" + fields + "}";
}

void load_leaf(const Spec& s, VehicleParams& p, const YAML::Node& node, const std::string& at,
               const std::string& origin, std::vector<std::string>& problems) {
  switch (s.kind) {
    case Kind::scalar:
      load_scalar(s, p, node, at, problems);
      break;
    case Kind::gears:
      load_gears(s, p, node, at, origin, problems);
      break;
    case Kind::curve:
      load_curve(s, p, node, at, problems);
      break;
    case Kind::flag:
      load_flag(s, p, node, at, problems);
      break;
    case Kind::text:
      if (node.IsScalar()) {
        s.text_ref(p) = node.Scalar();
      } else {
        problems.push_back(at + ": " + std::string(s.row.key) + ": expected text");
      }
      break;
    case Kind::choice:
      load_choice(s, p, node, at, problems);
      break;
    case Kind::messages:
      load_messages(p, node, at, origin, problems);
      break;
  }
}

void apply_mapping(VehicleParams& p, const YAML::Node& node, const std::string& prefix, const std::string& origin,
                   std::vector<std::string>& problems) {
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string at = where(origin, it->first);
    if (!it->first.IsScalar()) {
      problems.push_back(at + ": " + (prefix.empty() ? "<top>" : prefix) + ": keys must be plain names");
      continue;
    }
    const std::string name = it->first.Scalar();
    const std::string full = prefix.empty() ? name : prefix + "." + name;
    if (const Spec* s = find_spec(full)) {
      load_leaf(*s, p, it->second, at, origin, problems);
    } else if (is_section(full)) {
      if (it->second.IsMap()) {
        apply_mapping(p, it->second, full, origin, problems);
      } else if (!it->second.IsNull()) {
        problems.push_back(at + ": " + full + ": expected a mapping (a section of parameters)");
      }
    } else {
      problems.push_back(at + ": " + full + ": unknown key");
    }
  }
}

VehicleParams load_document(const YAML::Node& root, const std::string& origin) {
  VehicleParams p = default_params();
  std::vector<std::string> problems;
  // An empty file is a mistake (a file given is meant to say something), not "all defaults".
  if (root.IsNull()) {
    problems.push_back(origin +
                       ": the vehicle file is empty (it must be a mapping of sections; config/vehicle.yaml "
                       "lists every parameter)");
  } else {
    if (!root.IsMap()) {
      problems.push_back(where(origin, root) + ": the vehicle file must be a mapping of sections");
    } else {
      apply_mapping(p, root, "", origin, problems);
    }
  }
  if (problems.empty()) {
    for (auto& msg : validate(p)) problems.push_back(origin + ": " + msg);
  }
  if (!problems.empty()) throw ConfigError(std::move(problems));
  return p;
}

struct GearKey {
  const Spec* spec = nullptr;
  std::size_t index = 0;  // 0-based gear index, gears only
};

GearKey resolve(std::string_view key) {
  const auto open = key.find('[');
  if (open == std::string_view::npos) {
    const Spec* s = find_spec(key);
    if (s == nullptr || (s->kind != Kind::scalar && s->kind != Kind::flag)) {
      throw ConfigError({std::string(key) + ": unknown or non-numeric parameter"});
    }
    return {s, 0};
  }
  const Spec* s = find_spec(key.substr(0, open));
  unsigned gear = 0;
  const auto close = key.find(']', open);
  const auto res =
      std::from_chars(key.data() + open + 1, key.data() + (close == std::string_view::npos ? key.size() : close), gear);
  if (s == nullptr || s->kind != Kind::gears || close != key.size() - 1 || res.ec != std::errc{} || gear < 1 ||
      gear > static_cast<unsigned>(config::max_gears)) {
    throw ConfigError({std::string(key) + ": unknown parameter (per-gear keys are name[gear], gear 1.." +
                       std::to_string(config::max_gears) + ")"});
  }
  return {s, gear - 1};
}

}  // namespace

VehicleParams default_params() {
  VehicleParams p{};
  for (const auto& s : registry()) {
    switch (s.kind) {
      case Kind::scalar:
        s.scalar_ref(p) = s.def;
        break;
      case Kind::gears:
        s.gears_ref(p) = s.gear_def;
        break;
      case Kind::flag:
        p.effects.*s.effect = s.def != 0.0;
        break;
      case Kind::text:
        s.text_ref(p) = std::string(s.text_def);
        break;
      case Kind::choice:
        s.method_ref(p) = s.method_def;
        break;
      case Kind::messages:
        p.sensors.messages.clear();
        break;
      case Kind::curve: {
        Curve c;
        c.n = s.curve_x.size();
        std::copy(s.curve_x.begin(), s.curve_x.end(), c.x.begin());
        std::copy(s.curve_y.begin(), s.curve_y.end(), c.y.begin());
        s.curve_ref(p) = c;
        break;
      }
    }
  }
  return p;
}

VehicleParams load_vehicle_yaml_text(std::string_view text, const std::string& origin) {
  YAML::Node root;
  try {
    root = YAML::Load(std::string(text));
  } catch (const YAML::Exception& e) {
    throw ConfigError({origin + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax: " + e.msg});
  }
  config::require_plain_unique_keys(root, origin);
  return load_document(root, origin);
}

VehicleParams load_vehicle_yaml(const std::string& path) {
  const config::FileText file = config::read_file(path);
  if (!file.ok()) throw ConfigError({path + ": vehicle file: " + file.error});
  return load_vehicle_yaml_text(file.text, path);
}

void apply_yaml(VehicleParams& params, const YAML::Node& node, const std::string& origin,
                std::vector<std::string>& problems) {
  if (!node.IsMap()) {
    problems.push_back(where(origin, node) + ": overrides must be a mapping of vehicle sections");
    return;
  }
  apply_mapping(params, node, "", origin, problems);
}

std::vector<std::string> validate(const VehicleParams& p) {
  std::vector<std::string> problems;
  if (p.body.mass_kg > p.vehicle.mass_kg - 500) {
    problems.push_back("body.mass_kg: must leave at least 500 kg of vehicle.mass_kg for frame, axles and powertrain");
  }
  if (p.calibration.normal.lash_band_low_nm >= p.calibration.normal.lash_band_high_nm ||
      p.calibration.sport.lash_band_low_nm >= p.calibration.sport.lash_band_high_nm) {
    problems.push_back("calibration.*.lash_band_low_nm: must be below lash_band_high_nm");
  }
  const auto& k = p.torque_converter.k_factor;
  for (std::size_t i = 1; i < k.n; ++i) {
    if (k.y[i] < k.y[i - 1]) {
      problems.push_back("torque_converter.k_factor.rpm_per_sqrt_nm: must not decrease with speed ratio");
      break;
    }
  }
  if (p.engine.drag_torque.n == 0 || p.engine.max_torque.n == 0) problems.push_back("engine: torque curves missing");
  return problems;
}

std::string to_yaml(const VehicleParams& params, std::string_view header_comment) {
  VehicleParams p = params;  // accessors need a mutable object
  std::string out;
  if (!header_comment.empty()) {
    std::istringstream lines{std::string(header_comment)};
    for (std::string line; std::getline(lines, line);) out += "# " + line + "\n";
  }
  std::vector<std::string> open;  // current section path
  for (const auto& s : registry()) {
    std::vector<std::string> path;
    std::string_view rest = s.row.key;
    for (auto dot = rest.find('.'); dot != std::string_view::npos; dot = rest.find('.')) {
      path.emplace_back(rest.substr(0, dot));
      rest.remove_prefix(dot + 1);
    }
    std::size_t common = 0;
    while (common < open.size() && common < path.size() && open[common] == path[common]) ++common;
    open.resize(common);
    for (std::size_t i = common; i < path.size(); ++i) {
      if (i == 0) out += "\n";
      out += std::string(2 * i, ' ') + path[i] + ":\n";
      open.push_back(path[i]);
    }
    const std::string indent(2 * path.size(), ' ');
    const std::string leaf(rest);
    std::string comment = "  # ";
    if (!s.row.unit.empty()) comment += std::string(s.row.unit) + ", ";
    switch (s.kind) {
      case Kind::scalar:
        out +=
            indent + leaf + ": " + format_number(s.scalar_ref(p)) + "  # " + config::declaration_comment(s.row) + "\n";
        break;
      case Kind::flag:
        out += indent + leaf + ": " + (p.effects.*s.effect ? "true" : "false") + "  # " + std::string(s.row.meaning) +
               "\n";
        break;
      case Kind::text:
        out += indent + leaf + ": " + yaml_quoted(s.text_ref(p)) + "  # " + std::string(s.row.meaning) + "\n";
        break;
      case Kind::choice:
        out += indent + leaf + ": " + std::string(speed_method_names[static_cast<std::size_t>(s.method_ref(p))]) +
               "  # " + std::string(s.row.meaning) + "\n";
        break;
      case Kind::messages:
        out += indent + leaf + ":" + (p.sensors.messages.empty() ? " {}" : "") + "  # " + std::string(s.row.meaning) +
               "\n";
        for (const MessageTiming& m : p.sensors.messages) out += indent + "  " + message_yaml(m) + "\n";
        break;
      case Kind::gears: {
        out += indent + leaf + ": [";
        const auto& g = s.gears_ref(p);
        for (std::size_t i = 0; i < g.size(); ++i) append_item(out, i, format_number(g[i]));
        out += "]" + comment + "each in [" + format_number(s.row.min) + ", " + format_number(s.row.max) + "] " +
               std::string(s.row.meaning) + "\n";
        break;
      }
      case Kind::curve: {
        const Curve& c = s.curve_ref(p);
        out += indent + leaf + ":  # " + std::string(s.row.meaning) + "\n";
        std::string xs, ys;
        for (std::size_t i = 0; i < c.n; ++i) {
          append_item(xs, i, format_number(c.x[i]));
          append_item(ys, i, format_number(c.y[i]));
        }
        out += indent + "  " + std::string(s.x_name) + ": [" + xs + "]  # " + std::string(s.x_unit) + "\n";
        out += indent + "  " + std::string(s.y_name) + ": [" + ys + "]  # " + std::string(s.row.unit) + "\n";
        break;
      }
    }
  }
  return out;
}

double get_param(const VehicleParams& params, std::string_view key) {
  VehicleParams& p = const_cast<VehicleParams&>(params);  // accessors are shared with set_param
  const GearKey g = resolve(key);
  if (g.spec->kind == Kind::gears) return g.spec->gears_ref(p)[g.index];
  if (g.spec->kind == Kind::flag) return p.effects.*g.spec->effect ? 1.0 : 0.0;
  return g.spec->scalar_ref(p);
}

void set_param(VehicleParams& params, std::string_view key, double value) {
  const GearKey g = resolve(key);
  if (g.spec->kind == Kind::gears) {
    g.spec->gears_ref(params)[g.index] = value;
  } else if (g.spec->kind == Kind::flag) {
    params.effects.*g.spec->effect = value != 0.0;
  } else {
    g.spec->scalar_ref(params) = value;
  }
}

config::ParamRow param_range(std::string_view key) { return resolve(key).spec->row; }

const std::array<std::string_view, effect_count>& effect_names() {
  static const std::array<std::string_view, effect_count> names = [] {
    std::array<std::string_view, effect_count> n{};
    for (std::size_t i = 0; i < n.size(); ++i) n[i] = effect_table[i].name();
    return n;
  }();
  return names;
}

bool& effect_ref(Effects& e, std::string_view name) {
  for (const EffectRow& row : effect_table) {
    if (row.name() == name) return e.*row.member;
  }
  throw ConfigError({"effects." + std::string(name) + ": unknown effect"});
}

}  // namespace dl::twin
