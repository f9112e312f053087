// pipeline_config.hpp — the analyzer configuration file (config/analyzer.yaml) and its tunables.
//
// Design note. One YAML file tells the pipeline everything about a vehicle:
//
//   dbc: ../dbc/vehicle.dbc            # paths relative to this file
//   vehicle:                           # the analysed vehicle; every field but reverse_ratio required
//     gear_ratios: [4.696, 2.985, ...] # TIS/TOS of gears 1..N (N from 1 to 10), first gear first
//     reverse_ratio: 4.866             # optional
//     final_drive: 3.55                # ring gear / pinion
//     tire_rolling_radius_m: 0.40      # TOSSd (Eq. 21)
//   channels:                          # logical channel -> DBC message / signal
//     tiss_rpm: {message: TCM_ShaftSpeeds, signal: TransInputSpeed}
//     seat_accel_x_g: {message: DAQ_SeatTrackAccel, signal: SeatTrackAccelX}   # m/s^2 -> g by unit
//     diff_speed_rpm: {message: DAQ_DiffSpeedPropTorque, signal: DiffSpeed, latency_s: half_cycle}
//     tcc_locked: {message: TCM_Status, signal: TccState, values: {0: open, 1: locked}}
//   detector: {pedal_on_pct: 5, ...}   # tunables, grouped by stage
//
// A binding may declare its measurement latency (`latency_s`: seconds, or `half_cycle` for a
// speed counted over its message cycle, from the DBC's GenMsgCycleTime; a tone-wheel speed
// (engine, TIS, TOS, diff, rear wheels) without one is taken as half_cycle, 0 when its message
// has no cycle time; other channels default to 0) and, for the enumerated
// channels (tcc_locked, gear), a value map (`values`: {decoded value: label}, or `dbc` for the
// DBC's VAL_ labels; without one the DBC's labels are used when they name states, else the
// channel's own codes are expected). See channel_values.hpp and ChannelBinding.
//
// The vehicle block has one owner, this file: nothing is taken from the twin's vehicle file and
// nothing has a default, so a missing or bad field is an error naming file:line: vehicle.<key>.
// Its values go where the pipeline reads them (detector.ratios, tire_radius_m).
//
// Units: each channel has a unit (its name's suffix); when the DBC signal's unit differs and is a
// known one (m/s^2 vs g, rad/s vs rpm, m/s or mph vs km/h, fraction vs %), the conversion is
// applied; an explicit `scale`/`offset` in the binding overrides it.
//
// Tunables (STYLE habit 3): every one is listed once in tunables() with its key, range, unit and
// meaning; its default is the value the library struct is initialised with, so the two cannot
// drift. load_analyzer_config() validates each given value against that range and rejects
// unknown keys; every problem is reported as "file:line: key: what", all at once.
// analyzer_config_yaml() writes a complete file from the registry (config/analyzer.yaml is it).
#pragma once

#include <array>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "can/dbc.hpp"
#include "config/param_table.hpp"
#include "pipeline/pipeline.hpp"

namespace dl::pipeline {

enum class TunableKind : std::uint8_t { real, integer, flag, choice };

// A registry row: the shared declaration (key "detector.pedal_on_pct", unit, range, meaning)
// and how the value is read from and written into a PipelineConfig.
struct Tunable {
  config::ParamRow row;
  TunableKind kind = TunableKind::real;
  std::span<const std::string_view> choices;  // choice: the names, value = index
  double (*get)(const PipelineConfig&) = nullptr;
  void (*set)(PipelineConfig&, double) = nullptr;
};

[[nodiscard]] std::span<const Tunable> tunables() noexcept;

struct AnalyzerConfig {
  std::string origin;     // the file it came from
  std::string dbc_given;  // as written in the file
  std::string dbc_path;   // resolved against the file's folder
  // vehicle.reverse_ratio when given: written back by analyzer_config_yaml; the pipeline projects
  // forward gears only (the gear ratios and final drive are in pipeline.detector.ratios).
  std::optional<double> reverse_ratio;
  std::array<bool, dsp::channel_count> explicit_scale{};  // `scale:` given in the binding
  std::vector<std::string> notes;                         // not errors, worth telling (units taken as given, ...)
  PipelineConfig pipeline;
  can::Database dbc;  // parsed, with the cycle times already in pipeline.bank
};

// Reads, validates and resolves the file: parses the DBC, reads the vehicle block, binds the
// channels (a message or signal not in the DBC is an error naming the YAML key), fills the
// nominal cycles from GenMsgCycleTime. Throws config::ConfigError listing every problem.
[[nodiscard]] AnalyzerConfig load_analyzer_config(const std::string& path);
[[nodiscard]] AnalyzerConfig load_analyzer_config_text(std::string_view text, const std::string& origin,
                                                       const std::string& base_dir);

// The unit conversion from a DBC unit string to a channel's unit; false when unknown.
[[nodiscard]] bool unit_scale(dsp::Channel channel, std::string_view dbc_unit, double& scale) noexcept;

// A complete analyzer file: header, paths, the given channel map, every tunable with its value
// (from `config`), unit, range and meaning.
[[nodiscard]] std::string analyzer_config_yaml(const AnalyzerConfig& config, std::string_view header);

}  // namespace dl::pipeline
