// replay.hpp — a recording's measured inputs driven through the twin, both on one analysis grid.
//
// Design note. The explainer compares a recording with the twin "as the user believes the vehicle
// to be" (a vehicle file). The comparison is only fair when the twin is driven exactly as the
// vehicle was and both are read the same way, so the replay:
//   1. reads the recording with the analyzer's own path (pipeline::Pipeline: its DBC, channel
//      bindings, units, latencies and grid), taking every grid row it releases and its events;
//   2. builds a twin input from the measured inputs on that grid: the engine-torque request as a
//      `request` profile (past the twin's torque map and ramp limiter, whose work the recording
//      already shows; the twin's transport delay and build-up lag still act), or the pedal when
//      no torque is bound; the gear schedule and the lock-up state (open / applied) as recorded;
//      the start speed from a line through the first 0.2 s of the vehicle speed (of TOS when the
//      vehicle speed is counted too coarsely);
//   3. records the twin with the analyzer's DBC and the vehicle file's sensors with their noise
//      switched off (the expected measurement: tone-wheel counting, bridge and accelerometer
//      filters, message timing and quantisation stay), epoch at the recording's first frame, every
//      message sent on the recording's own slots (its first frame there, less the vehicle file's
//      bus latency, modulo its cycle: a sensor then samples when the vehicle's did; a different
//      phase alone leaves a speed residual twice the noise), and reads that through a second
//      Pipeline of the same configuration. Both grids then share
//      the time base tick for tick (the grid's ticks are multiples of its period), and every
//      sensor lag and binding latency is applied to both alike.
// Speeds are compared on the TIS plane (TOS x gear ratio, ring gear and wheels x gear ratio x
// final drive, each run with its own gear channel), torque at the prop shaft, the seat
// acceleration in m/s^2.
//
// Input alignment. The recorded request was sampled at some unknown phase of the ECU task that
// computed it, and the twin's ECU re-reads it at its own task input_advance_s ahead. A wrong
// phase is a timing error of up to one message cycle on every torque step, which alone leaves a
// speed residual several times the sensor noise; so by default the advance is fitted, as the
// one nuisance of the replay, over [0, one cycle of the input message] (five replays and a
// parabola, minimising the TIS, TOS and prop-torque NRMSE^2 over the events). Bounded to one
// cycle, it cannot stand in for a longer transport delay (torque_delay is 30 ms + 20 ms lag).
// Without events, or with fit_input_advance off, half a cycle (the unbiased guess).
//
// Limits (stated, not hidden): the twin encodes frames by its own DBC's signal names
// (twin/recorder.hpp), so a foreign DBC fails with the recorder's error naming the signal; the
// road grade is not measured and the replay drives a level road; a recording that starts from
// rest, or without a gear channel, is refused with a message saying so. Offline only: replay()
// allocates freely and takes no clock.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "can/can_frame.hpp"
#include "detect/event.hpp"
#include "pipeline/pipeline_config.hpp"
#include "twin/params.hpp"
#include "twin/scenario.hpp"

namespace dl::explain {

// The compared channels; speeds on the TIS plane.
enum class Trace : std::uint8_t { tis_rpm, tos_rpm, diff_rpm, wheel_rpm, engine_rpm, prop_torque_nm, seat_accel_mps2 };
inline constexpr std::size_t trace_count = 7;
[[nodiscard]] std::string_view trace_name(Trace t) noexcept;
[[nodiscard]] constexpr std::size_t index(Trace t) noexcept { return static_cast<std::size_t>(t); }

// One run's compared channels on the analysis grid: sample i is at t0_ns + i / rate_hz. NaN where
// the channel is not bound, was invalid (stale, gap) or could not be projected (no gear).
struct GridTraces {
  std::int64_t t0_ns = 0;
  double rate_hz = 0.0;
  std::array<std::vector<double>, trace_count> value;
  [[nodiscard]] std::size_t size() const noexcept { return value[0].size(); }
  [[nodiscard]] const std::vector<double>& operator[](Trace t) const noexcept { return value[index(t)]; }
  // The (fractional) sample index of recording time `t_ns`.
  [[nodiscard]] double row_of(std::int64_t t_ns) const noexcept {
    return static_cast<double>(t_ns - t0_ns) * 1e-9 * rate_hz;
  }
};

struct ReplayEvent {
  detect::EventType type = detect::EventType::ti;
  std::int64_t t_ns = 0;  // the analyzer's trigger time
  int gear = 0;
  detect::LockupState lockup = detect::LockupState::unknown;     // during the decay (Event::decay_lockup)
  double shuffle_hz = std::numeric_limits<double>::quiet_NaN();  // the analyzer's accepted estimate, else NaN
  double shuffle_zeta = std::numeric_limits<double>::quiet_NaN();
  double lash_deg = std::numeric_limits<double>::quiet_NaN();  // TIS plane
};

struct ReplayOptions {
  std::optional<double> input_advance_s;  // given: used as it is (see the note)
  bool fit_input_advance = true;          // else fitted in [0, one input cycle]; false: half a cycle
  std::uint64_t seed = 1;                 // bus phases of the simulated recording
  double tail_s = 0.5;                    // simulated past the recording's last row (the grid's wait)
  // For a recording whose DBC is not the twin's (twin_side.hpp): the twin's DBC its simulation is
  // written in, and the twin's sensors (the believed vehicle's), which place each channel of it in
  // time. Unused when the recording's DBC carries the twin's signals.
  std::string twin_dbc_path;
  twin::SensorsSection twin_sensors{};
};

struct Replay {
  twin::ScenarioRun input;    // the twin input built from the recording, over the given vehicle
  bool torque_input = false;  // the profile is the recorded torque request (else the pedal)
  double input_advance_s = 0.0;
  bool input_advance_fitted = false;
  std::int64_t input_origin_ns = 0;  // recording time of the input's t = 0 (its schedules' time base)
  GridTraces recorded;
  GridTraces simulated;                       // same t0_ns, rate and length as `recorded`
  std::vector<ReplayEvent> events;            // the analyzer's events on the recording
  std::vector<ReplayEvent> simulated_events;  // and on the simulated recording (torque-triggered
                                              // for a torque input: the twin's pedal rests)
  std::uint64_t recorded_frames = 0;
  std::uint64_t simulated_frames = 0;
};

// One simulation of the replayed input over a vehicle (Replayer::simulate).
struct Simulation {
  GridTraces traces;                // on the recording's grid, tick for tick
  std::vector<ReplayEvent> events;  // the analyzer's events on the simulated recording
  std::uint64_t frames = 0;
};

// A recording read once (its grid, events and bus slots), then simulated as often as a fit needs:
// every member is const and builds its own twin, recorder and pipeline, so simulations of one
// Replayer may run on several threads at once. Cheap to copy (the recording is shared).
class Replayer {
 public:
  // Reads the candump log (xz / gzip as the reader takes them); errors as replay_log's.
  [[nodiscard]] static Replayer from_log(const std::string& log_path, const pipeline::AnalyzerConfig& analyzer,
                                         const ReplayOptions& options = {});
  [[nodiscard]] static Replayer from_frames(std::span<const can::CanFrame> frames, const std::string& origin,
                                            const pipeline::AnalyzerConfig& analyzer,
                                            const ReplayOptions& options = {});

  // The replay as replay_log gives it: the input advance given, fitted or half a cycle (the note).
  [[nodiscard]] Replay replay(const twin::VehicleParams& vehicle) const;
  // One simulation with the input read `advance_s` ahead, on a road of constant `grade_pct` (the
  // recording does not measure the grade; 0 drives the level road the replay assumes).
  // `with_events` false: the simulated recording's events are neither detected nor estimated
  // (Simulation::events stays empty; a fit needs the traces alone, a third faster).
  [[nodiscard]] Simulation simulate(const twin::VehicleParams& vehicle, double advance_s, double grade_pct = 0.0,
                                    bool with_events = true) const;
  // The same from an input built by input() (built once when the caller keeps it too).
  [[nodiscard]] Simulation simulate(const twin::ScenarioRun& input, bool with_events = true) const;
  [[nodiscard]] twin::ScenarioRun input(const twin::VehicleParams& vehicle, double advance_s,
                                        double grade_pct = 0.0) const;

  // The input message's cycle (the DBC's GenMsgCycleTime; 0 without one): the range of the advance.
  [[nodiscard]] double input_cycle_s() const noexcept;
  [[nodiscard]] const GridTraces& recorded() const noexcept;
  [[nodiscard]] const std::vector<ReplayEvent>& events() const noexcept;
  [[nodiscard]] const std::string& origin() const noexcept;
  [[nodiscard]] const pipeline::AnalyzerConfig& analyzer() const noexcept;
  // How the simulation is written and read: analyzer() itself, or the twin side (twin_side.hpp).
  [[nodiscard]] const pipeline::AnalyzerConfig& simulation_side() const noexcept;
  [[nodiscard]] bool foreign_dbc() const noexcept;  // true: the twin side

  struct State;

 private:
  explicit Replayer(std::shared_ptr<const State> state) : state_(std::move(state)) {}
  std::shared_ptr<const State> state_;
};

// Replays the candump log at `log_path` (xz / gzip as the reader takes them). Throws
// std::runtime_error naming the file for an unreadable log or one without the needed channels,
// config::ConfigError for a twin DBC (options.twin_dbc_path) that is not the twin's, and, for a
// recording in another DBC, std::runtime_error when no twin DBC is given; std::invalid_argument for a bad
// analyzer configuration (as the pipeline does).
[[nodiscard]] Replay replay_log(const std::string& log_path, const pipeline::AnalyzerConfig& analyzer,
                                const twin::VehicleParams& vehicle, const ReplayOptions& options = {});
// The same from frames in memory, in time order; `origin` names them in messages.
[[nodiscard]] Replay replay_frames(std::span<const can::CanFrame> frames, const std::string& origin,
                                   const pipeline::AnalyzerConfig& analyzer, const twin::VehicleParams& vehicle,
                                   const ReplayOptions& options = {});

// How well the simulated traces follow the recorded ones over the events' windows
// [t - pre_s, t + post_s] (overlapping windows merged). In each merged window the residual
// r = recorded - simulated and the recorded signal x are taken less their own mean (an offset
// is the open-loop replay's slow speed drift, reported apart), then
//   nrmse = sqrt(sum r^2 / sum x^2)   (0: perfect, 1: no better than the window mean)
//   rms_residual = sqrt(sum r^2 / n)  (in the trace's unit, to set against its sensor noise)
struct WindowSpec {
  double pre_s = 0.5;
  double post_s = 3.0;
};
struct TraceFit {
  double nrmse = 0.0;
  double rms_residual = 0.0;
  double rms_signal = 0.0;  // sqrt(sum x^2 / n)
  double rms_offset = 0.0;  // rms over windows of the residual's mean
  std::size_t samples = 0;  // pairs with both values finite; 0: no pairs, every figure NaN
  std::size_t windows = 0;
};
[[nodiscard]] std::array<TraceFit, trace_count> fit_over_events(const Replay& replay,
                                                                std::optional<detect::EventType> only = {},
                                                                const WindowSpec& window = {});

}  // namespace dl::explain
