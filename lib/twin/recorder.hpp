// recorder.hpp — runs a scenario on the twin and turns it into a CAN recording and its truth.
//
// Design note. Every message of the DBC with a GenMsgCycleTime (or a cycle_s in the vehicle's
// sensors.messages) is transmitted at that cycle, each node with its own (seeded) phase. Its
// sensors are sampled at the cycle slot; the frame leaves latency_s after it plus a random delay
// up to jitter_s (sensors.bus_latency_s / bus_jitter_s, or the message's own), so the bus
// interleaves like a vehicle's and the data is as old as a real ECU's. The messages the daemon reads carry the sensors
// (sensors.hpp); the rest is background traffic with plausible, slowly varying contents (steering, yaw, temperatures,
// odometer, radar targets, network management) so the recording has the frame rate and mix of
// a real powertrain bus. Signals are bound to sources by name once, at construction; values
// outside a signal's DBC range are clamped (and counted) before the project's codec encodes
// them. Frames reach the sink in timestamp order.
//
// The truth is what the twin knows and a test wants to compare an analyser against:
//   {"vehicle": name, "effects": {...}, "overrides": {...}, "gears": {"3": {"ti_freq_hz", "to_freq_hz", "ti_zeta",
//    "to_zeta", "lash_deg", "ti_open_freq_hz", "to_open_freq_hz", "ti_open_zeta", "to_open_zeta"}},
//    "events": [{"type": "TI"|"TO"|"SB", "t_s", "gear", "lockup", "point_t_s", "speed_kph", "pedal",
//                "engine_torque_nm", "clutch_torque_nm", "engine_rpm", "map_gain_nm_per_rpm",
//                "shuffle_freq_hz", "shuffle_zeta"}]}
// with damped frequencies and damping from the linearisation at the mean speed driven in that gear
// (params.linearisation torques; lock-up locked, and for the *_open keys lock-up open with the
// converter slipping, null if that point has no shuffle mode, see modal.hpp) and the total
// rear-path lash reflected to the TIS plane. The open keys describe the vehicle whether or not
// the scenario ever opens its clutch. "effects" are the effective switches (the vehicle file's, with
// the scenario's overrides), "overrides" what the scenario set (ScenarioRun::overrides). Event times are seconds from
// the start of the recording (the first frame's timestamp is the epoch). Each event also carries
// its own operating point, the steady state just after its pedal change (point_t_s: the first ECU
// task at which the pedal has stopped and the ramp limiter reached the request, + 0.1 s, then the
// clutch's relock if it slips there and locks within 1.5 s, as the analyzer's free decay waits
// for), the lock-up state there ("locked" | "open": open or slipping), its own damped shuffle frequency
// and damping at that point with the ECU's torque loop closed (modal.hpp, event_shuffle); null
// where that mode does not exist.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "can/can_frame.hpp"
#include "can/dbc.hpp"
#include "twin/scenario.hpp"

namespace dl::twin {

// A message's first frame as seen in some recording (s after t = 0). Given, the recorder sends
// that message on the same slots (first frame less the message's latency, modulo its cycle)
// instead of a seeded phase: a replay of a recording then samples its sensors when the vehicle's
// did (explain/replay.hpp).
struct FirstFrame {
  std::uint32_t id = 0;
  bool extended = false;
  double t_s = 0.0;
};

struct RecorderOptions {
  double epoch_s = 1700000000.0;  // timestamp of t = 0
  std::vector<FirstFrame> first_frames;
};

struct RecordingStats {
  std::uint64_t frames = 0;
  double duration_s = 0.0;
  std::uint64_t clamped_values = 0;   // values outside a signal's DBC range, clamped before encoding
  std::uint64_t unbound_signals = 0;  // DBC signals the recorder has no source for (sent as 0)
  [[nodiscard]] double frames_per_s() const noexcept {
    return duration_s > 0.0 ? static_cast<double>(frames) / duration_s : 0.0;
  }
};

// The signals a DBC must carry, each in some cyclic message, for the recorder to write in it.
[[nodiscard]] std::span<const std::string_view> recorder_required_signals() noexcept;
// The timing the recorder gives DBC message `m`: sensors.messages by name over the general values.
[[nodiscard]] MessageTiming recorder_message_timing(const can::Message& m, const SensorsSection& sensors);
// Those of recorder_required_signals() no message cyclic under that timing carries (the
// constructor refuses the DBC for them).
[[nodiscard]] std::vector<std::string> recorder_missing_signals(const can::Database& db, const SensorsSection& sensors);

class Recorder {
 public:
  using Sink = std::function<void(const can::CanFrame&)>;
  // Throws config::ConfigError when the DBC lacks a message the recorder needs (named), when
  // sensors.messages names a message the DBC does not have (file:line and name), or when the
  // scenario's gears cannot be simulated at the configured step.
  Recorder(const ScenarioRun& run, const can::Database& dbc, RecorderOptions options = {});
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  // Runs the whole scenario. Frames go to `sink` in time order.
  RecordingStats run(const Sink& sink);
  // Valid after run(). Computes the linearisation of every gear used.
  [[nodiscard]] nlohmann::ordered_json truth() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dl::twin
