// scenario.hpp — what the twin drives: the road procedure, profiles, grade and vehicle set-up.
//
// Design note. A scenario is a YAML file (config/scenarios/*.yaml). Either a `procedure` (the
// dissertation's road test, Table 2 and Fig. 3-4: in a fixed gear around a centre speed, coast
// down to centre - band, tip in until centre + band, tip out, coast to the centre, a throttle
// stab shorter than 1 s, coast again, repeat) or a `profile` (pedal or engine-torque demand
// against time, piecewise linear; `type: request` is an ECU torque request, e.g. a recorded one,
// that bypasses the torque map and ramp limiter). Optional: a gear schedule, a lock-up schedule, a grade profile
// (percent against time or distance), the calibration (normal/sport), a seed for sensor noise and bus timing, and
// `overrides`: any subset of the vehicle file (parameters and effects), validated exactly like the vehicle file.
// Unknown keys and bad values are errors naming file:line and the key.
//
// One owner per physical switch: the vehicle file owns the vehicle, and a scenario changes it
// only through `overrides`. `drive: 4wd|2wd` and `payload: true|false` are shorthands for
// overrides.effects.awd_split / payload_mass, applied only when the scenario writes them (a
// scenario without `payload:` runs the vehicle file's payload); writing both a shorthand and its
// override is an error. ScenarioRun::overrides lists what the scenario set, for the truth file.
//
//   name: road_g3_56
//   duration_s: 60
//   gear: 3
//   calibration: normal        # normal | sport
//   drive: 2wd                 # 2wd | 4wd: shorthand for overrides.effects.awd_split
//   payload: false             # shorthand for overrides.effects.payload_mass
//   seed: 1
//   procedure: {centre_speed_kph: 56, band_kph: 6, tip_in_pedal: 0.35, stab_pedal: 0.5, stab_s: 0.5}
//   grade: {t_s: [0, 30, 60], percent: [0, 2, 0]}
//   lockup_schedule: [{t_s: 0, applied: true}, {t_s: 12.5, applied: false}]
//   overrides: {effects: {tc_slip: false}, engine: {torque_delay_s: 0.05}}
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "twin/params.hpp"
#include "twin/simulator.hpp"

namespace dl::twin {

struct ProcedureSpec {
  double centre_speed_kph = 56.0;
  double band_kph = 6.0;
  double tip_in_pedal = 0.35;
  double stab_pedal = 0.5;
  double stab_s = 0.5;
};

struct ProfileSpec {
  bool torque = false;   // false: pedal in [0, 1]; true: engine torque in Nm
  bool request = false;  // torque only (`type: request`): the ECU's limited request, past the
                         // torque map and ramp limiter (a recorded one); else a demand they shape
  std::vector<double> t_s;
  std::vector<double> value;
};

struct GradeSpec {
  bool by_distance = false;
  std::vector<double> x;  // t_s or distance_m
  std::vector<double> percent;
};

struct GearChange {
  double t_s = 0.0;
  int gear = 3;
};

// From t_s on the lock-up clutch is commanded open or applied instead of following the TCM's
// schedule (a recording's lock-up state replayed); before the first change the schedule rules.
struct LockupChange {
  double t_s = 0.0;
  bool applied = true;
};

struct Scenario {
  std::string name;
  std::string origin;  // file it came from
  double duration_s = 60.0;
  int gear = 3;
  std::vector<GearChange> gear_schedule;      // after t = 0, increasing times
  std::vector<LockupChange> lockup_schedule;  // increasing times; empty: the TCM's own schedule
  CalibrationKind calibration = CalibrationKind::normal;
  std::uint64_t seed = 1;
  double start_speed_kph = 0.0;   // 0: the procedure's centre speed + band (or 50 km/h)
  double pedal_rate_per_s = 4.0;  // how fast the driver moves the pedal
  std::optional<ProcedureSpec> procedure;
  std::optional<ProfileSpec> profile;
  std::optional<GradeSpec> grade;

  [[nodiscard]] double start_speed_mps() const noexcept;
  // The speed the truth file's linearisation uses: the centre speed, else the start speed.
  [[nodiscard]] double reference_speed_mps() const noexcept;
  [[nodiscard]] std::vector<int> gears_used() const;
};

struct ScenarioRun {
  Scenario scenario;
  VehicleParams params;  // the vehicle file with the scenario's overrides (and shorthands) applied
  // What the scenario set, as dotted vehicle-file keys with the values written ("effects.payload_mass":
  // false, "sensors.tis_teeth": 36, "transmission.lash_deg": [...]); empty when it changed nothing.
  nlohmann::ordered_json overrides = nlohmann::ordered_json::object();
};

// Loads a scenario over `vehicle`. Throws config::ConfigError listing every problem ("file:line: key: ...").
[[nodiscard]] ScenarioRun load_scenario(const std::string& path, const VehicleParams& vehicle);
[[nodiscard]] ScenarioRun load_scenario_text(const std::string& text, const std::string& origin,
                                             const VehicleParams& vehicle);

}  // namespace dl::twin
