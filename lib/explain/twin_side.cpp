#include "explain/twin_side.hpp"

#include <array>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <optional>

#include <yaml-cpp/yaml.h>

#include "config/param_table.hpp"
#include "twin/recorder.hpp"

namespace dl::explain {
namespace {

using dsp::Channel;

struct TwinSignal {
  Channel channel;
  const char* signal;  // in the twin's DBC (twin/recorder.cpp writes it)
};

// The twin's own channel map: what config/analyzer.yaml binds, owned here because the twin's
// signal names are fixed by its recorder, not by a user's file.
constexpr std::array<TwinSignal, dsp::channel_count> twin_signals = {{
    {Channel::pedal_pct, "AccelPedalPosition"},
    {Channel::engine_torque_nm, "EngineTorqueRequest"},
    {Channel::engine_speed_rpm, "EngineSpeed"},
    {Channel::tiss_rpm, "TransInputSpeed"},
    {Channel::toss_rpm, "TransOutputSpeed"},
    {Channel::diff_speed_rpm, "DiffSpeed"},
    {Channel::wheel_rl_rpm, "WheelSpeedRL"},
    {Channel::wheel_rr_rpm, "WheelSpeedRR"},
    {Channel::prop_torque_nm, "PropShaftTorque"},
    {Channel::gear, "GearEngaged"},
    {Channel::tcc_locked, "TccState"},
    {Channel::seat_accel_x_g, "SeatTrackAccelX"},
    {Channel::vehicle_speed_kph, "VehicleSpeed"},
    {Channel::drive_mode, "DriveMode"},
}};

// The twin always needs these to project and to trigger, measured on the vehicle or not.
bool always_bound(Channel c) {
  return c == Channel::gear || c == Channel::tcc_locked || c == Channel::engine_torque_nm;
}

std::optional<twin::SpeedMethod> speed_method(Channel c, const twin::SensorsSection& s) {
  switch (c) {
    case Channel::engine_speed_rpm:
      return s.method(s.engine_speed_method);
    case Channel::tiss_rpm:
      return s.method(s.tis_speed_method);
    case Channel::toss_rpm:
      return s.method(s.tos_speed_method);
    case Channel::diff_speed_rpm:
      return s.method(s.diff_speed_method);
    case Channel::wheel_rl_rpm:
    case Channel::wheel_rr_rpm:
      return s.method(s.wheel_speed_method);
    default:
      return std::nullopt;
  }
}

double first_order_delay_s(double bandwidth_hz) {
  return bandwidth_hz > 0.0 ? 1.0 / (2.0 * std::numbers::pi * bandwidth_hz) : 0.0;
}

// How long before its frame the twin measured the value (the frame goes out bus latency after the
// cycle slot it sampled at); `half` set: a count over the cycle, half the message's cycle on top.
double sensor_latency_s(Channel c, const can::Message& message, const twin::SensorsSection& s, bool& half) {
  const double bus_s = *twin::recorder_message_timing(message, s).latency_s;
  const auto method = speed_method(c, s);
  half = method && *method == twin::SpeedMethod::count_per_cycle;
  if (c == Channel::prop_torque_nm) return bus_s + first_order_delay_s(s.prop_torque_bandwidth_hz);
  if (c == Channel::seat_accel_x_g) return bus_s + first_order_delay_s(s.seat_accel_bandwidth_hz);
  return bus_s;
}

}  // namespace

std::vector<std::string> missing_twin_signals(const can::Database& dbc, const twin::SensorsSection& sensors) {
  return twin::recorder_missing_signals(dbc, sensors);
}

pipeline::AnalyzerConfig twin_side_config(const pipeline::AnalyzerConfig& recording_side,
                                          const std::string& twin_dbc_path, const twin::SensorsSection& sensors) {
  const std::string path = std::filesystem::absolute(twin_dbc_path).string();
  can::DbcParseResult parsed = can::parse_dbc_file(path);
  if (!parsed.ok()) {
    std::vector<std::string> problems;
    for (const auto& d : parsed.diagnostics) problems.push_back(d.to_string());
    if (problems.empty()) problems.push_back(path + ": cannot read the twin's DBC");
    throw config::ConfigError(std::move(problems));
  }
  if (const auto missing = missing_twin_signals(*parsed.database, sensors); !missing.empty()) {
    std::string list;
    for (const auto& m : missing) list += (list.empty() ? "" : ", ") + m;
    throw config::ConfigError({path + ": not the twin's DBC: no cyclic message carries " + list});
  }
  YAML::Node channels(YAML::NodeType::Map);
  for (const TwinSignal& t : twin_signals) {
    if (!recording_side.pipeline.channels[dsp::index(t.channel)] && !always_bound(t.channel)) continue;
    const can::Message* carrier = nullptr;
    for (const can::Message& m : parsed.database->messages) {
      if (m.find_signal(t.signal) != nullptr && (carrier == nullptr || m.cycle_time_ms > 0)) carrier = &m;
    }
    if (carrier == nullptr) continue;  // an optional signal the twin's DBC lacks: not compared
    bool half = false;
    const double latency_s = sensor_latency_s(t.channel, *carrier, sensors, half);
    YAML::Node b;
    b["message"] = carrier->name;
    b["signal"] = t.signal;
    if (half && carrier->cycle_time_ms > 0) {
      b["latency_s"] = 0.5e-3 * carrier->cycle_time_ms + latency_s;
    } else {
      b["latency_s"] = latency_s;
    }
    channels[std::string(dsp::channel_name(t.channel))] = b;
  }
  YAML::Node root = YAML::Load(pipeline::analyzer_config_yaml(recording_side, "# the twin side of a replay"));
  root["dbc"] = path;
  root["channels"] = channels;
  YAML::Emitter out;
  out << root;
  return pipeline::load_analyzer_config_text(out.c_str(), "the twin's frames (" + path + ")", "");
}

}  // namespace dl::explain
