// params.hpp — the digital twin's vehicle parameters, declared once, loaded from YAML.
//
// Design note. Every tunable of the twin is declared exactly once, in the registry in
// params.cpp, with its YAML key, default, allowed range, unit and a one-line description
// (PX4's parameter habit). The key is the member's path in VehicleParams, so
// `engine.inertia_kgm2` in YAML is `params.engine.inertia_kgm2` in C++. From that one table come
// the defaults (default_params()), the loader's validation (load_vehicle_yaml), the writer
// (to_yaml, used by `driveline calibrate`) and get/set by key (calibration, scenario overrides).
//
// Planes. Angles, stiffnesses and lash are at the transmission-input (TIS) plane unless the
// section says otherwise: a component section (prop_shaft, differential, half_shaft, tire, awd)
// gives them at that component's own shaft (the differential at its ring gear, i.e. the axle).
// The lock-up damper sits between engine and turbine, which share the TIS plane.
//
// Damping. Shafts and lash elements carry a damping ratio of their own local two-inertia mode,
// c = 2 zeta sqrt(k J_red) (J_red of the two inertias the element joins, at its plane): damping
// proportional to stiffness would put very fast real eigenvalues on the stiff, light elements.
//
// Effects. `effects:` switches physics off or to neutral so the mismatch explainer can run
// twins that omit it. The ten names are fixed (tests and tools use them).
//
// Errors. A bad file never loads silently: unknown keys, values of the wrong type, out-of-range
// values and malformed curves are all collected and thrown as one config::ConfigError whose
// message lists every problem as "file:line: key: what is wrong". Each registry row's key, unit,
// range and meaning are a config::ParamRow, the row type the analyzer's tunables use too.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "config/gears.hpp"
#include "config/param_table.hpp"

namespace YAML {
class Node;
}

namespace dl::twin {

using GearArray = std::array<double, config::max_gears>;  // index 0 is gear 1

// A piecewise-linear curve y(x) with a fixed capacity (no allocation when evaluated). Outside
// [x.front(), x.back()] it holds the end values.
struct Curve {
  static constexpr std::size_t capacity = 16;
  std::array<double, capacity> x{};
  std::array<double, capacity> y{};
  std::size_t n = 0;
  // Inline: the converter curves are read several times per integration stage.
  [[nodiscard]] double operator()(double at) const noexcept {
    if (n == 0) return 0.0;
    if (at <= x[0]) return y[0];
    if (at >= x[n - 1]) return y[n - 1];
    // The twin evaluates its converter curves near speed ratio 1 almost always: look there first.
    std::size_t i = n - 1;
    if (at < x[n - 2]) {
      i = 1;
      while (i < n - 1 && x[i] < at) ++i;
    }
    const double w = (at - x[i - 1]) / (x[i] - x[i - 1]);
    return y[i - 1] + w * (y[i] - y[i - 1]);
  }
};

struct Effects {
  bool stiffness_asymmetry = true;  // drive/coast contact stiffness differ (hypoid, damper)
  bool lash = true;                 // backlash gaps in transmission, spline, differential(s)
  bool tc_slip = true;              // lock-up clutch may slip/open; off: always locked
  bool damper_hysteresis = true;    // friction hysteresis of the lock-up damper
  bool body_coupling = true;        // body-on-frame mode and the two pitch reactions
  bool road_grade = true;           // scenario grade profile; off: level road
  bool torque_delay = true;         // engine torque transport delay and build-up lag
  bool payload_mass = false;        // payload.mass_kg in the bed
  bool awd_split = false;           // 4WD engaged: transfer case, front prop, front axle
  bool tire_slip = true;            // tire longitudinal slip (speed-dependent slip damping)
};

struct VehicleSection {
  std::string name;
  double mass_kg;
  double road_load_f0_n;
  double road_load_f1_n_per_mps;
  double road_load_f2_n_per_mps2;
};

struct EngineSection {
  double inertia_kgm2;  // engine + flexplate + converter cover and pump
  Curve max_torque;     // full-load torque vs engine speed (x rpm, y Nm)
  Curve drag_torque;    // closed-pedal (fuel cut) torque vs engine speed (x rpm, y Nm)
  double torque_lag_s;
  double torque_delay_s;
  double can_torque_gain;
  double can_torque_offset_nm;
  double can_torque_delay_s;
  double can_torque_lag_s;
};

struct EcuSection {
  double period_s;
};

// One driveability calibration (the dissertation's Normal and Sport modes, Fig. 23 and 60).
struct CalibrationMode {
  double lash_band_low_nm;   // the slow "lash" ramp applies while the torque is in
  double lash_band_high_nm;  //   [low, high] (engine plane)
  double lash_rate_nm_per_s;
  double rise_rate_nm_per_s;   // after the lash band
  double fall_rate_nm_per_s;   // tip-out outside the lash band
  double hold_torque_nm;       // a rising ramp pauses here for hold_time_s (Fig. 60 A)
  double hold_time_s;          //   0 disables the pause
  double lockup_apply_time_s;  // time constant of the lock-up capacity build-up
};

struct CalibrationSection {
  CalibrationMode normal;
  CalibrationMode sport;
};

struct DamperSection {
  double stage1_stiffness_nm_per_deg;
  double stage1_angle_deg;
  double stage2_stiffness_nm_per_deg;
  double coast_stiffness_ratio;
  double damping_beta_s;
  double hysteresis_torque_nm;
  double hysteresis_stiffness_nm_per_deg;
};

struct LockupSection {
  double capacity_max_nm;
  double capacity_margin;
  double capacity_min_nm;
  double kinetic_ratio;
  double min_gear;
  double min_speed_kph;
};

struct TorqueConverterSection {
  double piston_inertia_kgm2;
  double turbine_inertia_kgm2;
  Curve k_factor;      // x speed ratio, y rpm/sqrt(Nm); capacity 1/K^2 falls to 0 at ratio 1
  Curve torque_ratio;  // x speed ratio, y turbine/pump torque
  double overrun_capacity_ratio;
  DamperSection damper;
  LockupSection lockup;
};

struct TransmissionSection {
  GearArray ratios;
  GearArray stiffness_nm_per_deg;  // TIS plane
  GearArray lash_deg;              // TIS plane
  double damping_ratio;
  double output_inertia_kgm2;
  double input_drag_nms_per_rad;
  double output_drag_nms_per_rad;
};

struct PropShaftSection {
  double inertia_kgm2;
  double stiffness_nm_per_rad;
  double spline_lash_deg;
  double damping_ratio;
  double drag_nms_per_rad;
};

struct DifferentialSection {
  double ratio;
  double ring_inertia_kgm2;
  double stiffness_nm_per_rad;  // drive contact, ring plane
  double coast_stiffness_ratio;
  double lash_deg;  // ring plane
  double damping_ratio;
};

struct HalfShaftSection {
  double stiffness_nm_per_rad;
  double damping_ratio;
};

struct WheelSection {
  double inertia_kgm2;
};

struct TireSection {
  double rolling_radius_m;
  double slip_stiffness_n;
  double carcass_stiffness_n_per_m;
  double carcass_damping_ns_per_m;
  double min_speed_mps;
  // Model form (see model.hpp): the rear tires' belt as its own inertia on the sidewall spring.
  double belt_inertia_fraction;  // share of wheel.inertia_kgm2 in the belt; 0: one rigid wheel
  double sidewall_stiffness_nm_per_rad;
  double sidewall_damping_ratio;
};

struct BodySection {
  double mass_kg;
  double mount_stiffness_n_per_m;
  double mount_damping_ns_per_m;
};

struct AxleSection {
  double pitch_inertia_kgm2;
  double windup_stiffness_nm_per_rad;
  double windup_damping_nms_per_rad;
  double lever_arm_m;
};

struct PowerplantSection {
  double pitch_inertia_kgm2;
  double mount_stiffness_nm_per_rad;
  double mount_damping_nms_per_rad;
  double lever_arm_m;
  double nose_lever_ratio;
};

struct PayloadSection {
  double mass_kg;
};

struct AwdSection {
  double chain_lash_deg;
  double chain_stiffness_nm_per_rad;
  double front_prop_inertia_kgm2;
  double front_diff_ratio;
  double front_ring_inertia_kgm2;
  double front_diff_stiffness_nm_per_rad;
  double front_diff_lash_deg;
  double front_half_shaft_stiffness_nm_per_rad;
  double front_wheel_inertia_kgm2;
};

// How a controller turns tone-wheel edges into a speed (sensors.hpp says what each does).
// `inherit` is only for a wheel's own key: take sensors.speed_method.
enum class SpeedMethod : std::uint8_t { inherit, edge_timed, count_per_cycle };
inline constexpr std::array<std::string_view, 3> speed_method_names{"inherit", "edge_timed", "count_per_cycle"};

// Transmit timing of one DBC message, by its name; an absent field keeps the general value
// (cycle: the DBC's GenMsgCycleTime; latency and jitter: sensors.bus_latency_s, bus_jitter_s).
struct MessageTiming {
  std::string message;
  std::optional<double> cycle_s;
  std::optional<double> latency_s;
  std::optional<double> jitter_s;
  std::string origin;  // "file:line" of its entry, for errors found against the DBC
};

// The instrumentation: toothed-wheel speed pickups, the prop-shaft strain bridge, the
// seat-track and ABS accelerometers, the pedal sensor and the bus. Per wheel: teeth, the rms
// of its fixed tooth-edge position error pattern and its speed method. Cycle times come from
// the DBC unless `messages` gives one.
struct SensorsSection {
  double engine_teeth;
  double tis_teeth;
  double tos_teeth;
  double diff_teeth;
  double wheel_teeth;
  double engine_pitch_error_rms;
  double tis_pitch_error_rms;
  double tos_pitch_error_rms;
  double diff_pitch_error_rms;
  double wheel_pitch_error_rms;
  SpeedMethod speed_method;
  SpeedMethod engine_speed_method;
  SpeedMethod tis_speed_method;
  SpeedMethod tos_speed_method;
  SpeedMethod diff_speed_method;
  SpeedMethod wheel_speed_method;
  double timer_resolution_s;
  double prop_torque_noise_nm;
  double prop_torque_bandwidth_hz;  // 0: instant (no filter)
  double prop_torque_resolution_nm;
  double seat_accel_noise_mps2;
  double seat_accel_bandwidth_hz;
  double seat_accel_resolution_mps2;
  double long_accel_noise_mps2;
  double long_accel_resolution_mps2;  // 0: only the DBC signal's factor
  double pedal_resolution_pct;
  double bus_latency_s;
  double bus_jitter_s;
  std::vector<MessageTiming> messages;
  // A wheel's own method, or the general one when it inherits.
  [[nodiscard]] SpeedMethod method(SpeedMethod wheel) const noexcept {
    return wheel == SpeedMethod::inherit ? speed_method : wheel;
  }
};

struct LinearisationSection {
  double speed_kph;
  double drive_torque_nm;
  double coast_torque_nm;
};

struct IntegrationSection {
  double step_s;
};

struct VehicleParams {
  VehicleSection vehicle;
  EngineSection engine;
  EcuSection ecu;
  CalibrationSection calibration;
  TorqueConverterSection torque_converter;
  TransmissionSection transmission;
  PropShaftSection prop_shaft;
  DifferentialSection differential;
  HalfShaftSection half_shaft;
  WheelSection wheel;
  TireSection tire;
  BodySection body;
  AxleSection axle;
  PowerplantSection powerplant;
  PayloadSection payload;
  AwdSection awd;
  SensorsSection sensors;
  LinearisationSection linearisation;
  IntegrationSection integration;
  Effects effects;
};

// The registry's defaults: the uncalibrated starting point (config/vehicle.yaml holds the
// calibrated vehicle).
[[nodiscard]] VehicleParams default_params();

// Loads `path` over the defaults. Throws config::ConfigError (every problem, each "file:line: key: ...").
[[nodiscard]] VehicleParams load_vehicle_yaml(const std::string& path);
// Same, from text; `origin` names the source in messages.
[[nodiscard]] VehicleParams load_vehicle_yaml_text(std::string_view text, const std::string& origin);

// Applies a YAML mapping (same keys as the vehicle file, any subset) onto `params`. Used for
// scenario overrides. Problems are appended to `problems` as "origin:line: key: ...". Repeated
// keys are not looked for here: the document was checked by config::require_plain_unique_keys.
void apply_yaml(VehicleParams& params, const YAML::Node& node, const std::string& origin,
                std::vector<std::string>& problems);

// Checks cross-parameter consistency (e.g. body lighter than the vehicle). Empty when valid.
[[nodiscard]] std::vector<std::string> validate(const VehicleParams& params);

// The whole parameter set as commented YAML that load_vehicle_yaml reads back unchanged.
[[nodiscard]] std::string to_yaml(const VehicleParams& params, std::string_view header_comment = {});

// Scalar access by key: "engine.inertia_kgm2", per-gear "transmission.stiffness_nm_per_deg[3]"
// (gear number, 1-based), effects as 0/1. Throws config::ConfigError for an unknown key.
[[nodiscard]] double get_param(const VehicleParams& params, std::string_view key);
void set_param(VehicleParams& params, std::string_view key, double value);
// The declaration of a settable key (a per-gear key: its list's row, whose range is per element).
[[nodiscard]] config::ParamRow param_range(std::string_view key);

// Effect names in their fixed order (Effects' members), for tools.
inline constexpr std::size_t effect_count = 10;
[[nodiscard]] const std::array<std::string_view, effect_count>& effect_names();
[[nodiscard]] bool& effect_ref(Effects& effects, std::string_view name);  // throws on unknown

}  // namespace dl::twin
