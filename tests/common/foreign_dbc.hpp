// foreign_dbc.hpp — twin recordings re-encoded into a DBC that is not the twin's
// (tests/explain/data/foreign_logger.dbc, bound by foreign_logger.yaml): other ids, names, byte
// orders, factors and units, the same physics and the same frame times. What a recording from
// another logger looks like to the explainer, with a truth to hold it against.
#pragma once

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "can/can_frame.hpp"
#include "can/codec.hpp"
#include "can/dbc.hpp"

namespace foreign {

inline std::string dbc_path() { return std::string(DRIVELINE_SOURCE_DIR) + "/tests/explain/data/foreign_logger.dbc"; }
inline std::string analyzer_path() {
  return std::string(DRIVELINE_SOURCE_DIR) + "/tests/explain/data/foreign_logger.yaml";
}

struct Route {
  const char* twin_message;
  const char* twin_signal;
  const char* message;
  const char* signal;
  double scale;  // foreign physical = scale * twin physical
};

inline constexpr double rpm_to_radps = 2.0 * std::numbers::pi / 60.0;
inline constexpr Route routes[] = {
    {"ECM_EngineSpeedTorque", "EngineSpeed", "PCM_Drive", "Eng_N", 1.0},
    {"ECM_EngineSpeedTorque", "EngineTorqueRequest", "PCM_Drive", "Eng_TqReq", 1.0},
    {"ECM_Pedal", "AccelPedalPosition", "PCM_Pedal", "Pdl_Pos", 1.0},
    {"TCM_ShaftSpeeds", "TransInputSpeed", "TCU_Speeds", "W_In", rpm_to_radps},
    {"TCM_ShaftSpeeds", "TransOutputSpeed", "TCU_Speeds", "W_Out", rpm_to_radps},
    {"TCM_Status", "GearEngaged", "TCU_State", "Gear_Act", 1.0},
    {"TCM_Status", "TccState", "TCU_State", "Lockup_St", 1.0},
    {"TCM_Status", "DriveMode", "TCU_State", "Mode_Sport", 1.0},
    {"ABS_WheelSpeeds", "WheelSpeedRL", "ESC_Wheels", "N_RL", 1.0},
    {"ABS_WheelSpeeds", "WheelSpeedRR", "ESC_Wheels", "N_RR", 1.0},
    {"ABS_VehicleSpeed", "VehicleSpeed", "ESC_Speed", "V_Veh", 1.0 / 3.6},
    {"DAQ_DiffSpeedPropTorque", "DiffSpeed", "LOG_Driveline", "N_Axle", 1.0},
    {"DAQ_DiffSpeedPropTorque", "PropShaftTorque", "LOG_Driveline", "T_Prop", 1.0},
    {"DAQ_SeatTrackAccel", "SeatTrackAccelX", "LOG_Seat", "Acc_Seat", 1.0},
};

inline dl::can::Database parse(const std::string& path) {
  dl::can::DbcParseResult r = dl::can::parse_dbc_file(path);
  if (!r.ok()) throw std::runtime_error(path + ": does not parse");
  return std::move(*r.database);
}

// One foreign frame for every twin frame of a routed message, at its time; the rest dropped.
inline std::vector<dl::can::CanFrame> reencode(const std::vector<dl::can::CanFrame>& twin_frames,
                                               const dl::can::Database& twin_db) {
  static const dl::can::Database foreign_db = parse(dbc_path());
  const dl::can::Codec twin_codec(twin_db);
  const dl::can::Codec foreign_codec(foreign_db);
  std::vector<dl::can::CanFrame> out;
  std::vector<dl::can::SignalValue> values;
  for (const dl::can::CanFrame& f : twin_frames) {
    const dl::can::MessageCodec* in = twin_codec.find(f);
    if (in == nullptr) continue;
    const dl::can::MessageCodec* to = nullptr;
    for (const Route& r : routes) {
      if (in->name() != r.twin_message) continue;
      const dl::can::Message* m = foreign_db.find_message(r.message);
      to = foreign_codec.find(m->id, m->extended);
    }
    if (to == nullptr) continue;
    values.resize(in->signal_count());
    in->decode(f, values);
    dl::can::CanFrame g = f;
    to->init_frame(g);
    g.timestamp_ns = f.timestamp_ns;
    for (const Route& r : routes) {
      if (in->name() != r.twin_message) continue;
      const auto i = in->signal_index(r.twin_signal);
      const auto k = to->signal_index(r.signal);
      if (i < 0 || k < 0) throw std::runtime_error(std::string("foreign route ") + r.signal + ": no such signal");
      const double v = r.scale * values[static_cast<std::size_t>(i)].value;
      if (!to->set_physical(g, static_cast<std::size_t>(k), v))
        throw std::runtime_error(std::string("foreign route ") + r.signal + ": " + std::to_string(v) + " out of range");
    }
    out.push_back(g);
  }
  return out;
}

}  // namespace foreign
