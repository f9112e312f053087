// event.hpp — what the event detector hands on: the event's metrics and its captured window.
//
// Design note. An event is a tip-in (TI), tip-out (TO) or throttle stab (SB = a TI followed by a
// TO within 1 s, Eq. 8). Its window holds every analysis signal from `pre` samples before the
// trigger to `post` samples after it, unfiltered and with the speeds already on the TIS plane,
// because the estimators want the raw data (band-pass filtering before a damping fit biases it).
// A metric that cannot be computed (its channel is absent or the window holds invalid samples)
// is flagged `valid == false` instead of being NaN (STYLE habit 5).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace dl::detect {

enum class EventType : std::uint8_t { ti, to, sb };
enum class TriggerSource : std::uint8_t { pedal, torque };
enum class TccClass : std::uint8_t { unknown, locked, controlled_slip, open };
enum class ImpactSide : std::uint8_t { unknown, none, differential, transmission };
// The lock-up clutch during the free decay: locked couples the engine inertia into the shuffle
// mode; open or slipping decouples it (a slipping friction clutch passes a torque that does not
// depend on the slip speed to first order), which is another mode.
enum class LockupState : std::uint8_t { unknown, locked, open };

[[nodiscard]] std::string_view to_string(EventType t) noexcept;      // "TI", "TO", "SB"
[[nodiscard]] std::string_view to_string(TriggerSource s) noexcept;  // "pedal", "torque"
[[nodiscard]] std::string_view to_string(TccClass c) noexcept;       // "locked", "controlled_slip", "open", "unknown"
[[nodiscard]] std::string_view to_string(ImpactSide s) noexcept;
[[nodiscard]] std::string_view to_string(
    LockupState s) noexcept;  // "locked", "open", "unknown"  // "differential", "transmission", "none", "unknown"

// The signals captured in every event window (speeds on the TIS plane).
enum class WindowSignal : std::uint8_t {
  pedal_pct,
  engine_torque_nm,  // CAN torque (request/estimate): the "requested" torque of Fig. 23-24
  prop_torque_nm,    // measured prop-shaft torque (strain bridge): the "measured" torque
  engine_rpm,
  tis_rpm,
  tos_rpm,    // TOS x i_gear (Eq. 4)
  diff_rpm,   // ring gear x i_gear x i_fd (Eq. 3)
  wheel_rpm,  // mean of the rear wheels x i_gear x i_fd
  seat_g,
  tcc_state,  // the TCM's lock-up state, 0 open, 1 slipping, 2 locked (after the binding's value map)
};
inline constexpr std::size_t window_signal_count = 10;
[[nodiscard]] constexpr std::size_t index(WindowSignal s) noexcept { return static_cast<std::size_t>(s); }
[[nodiscard]] std::string_view to_string(WindowSignal s) noexcept;

// The speed channels whose peak-to-peak shuffle oscillation is reported (Fig. 25).
enum class SpeedChannel : std::uint8_t { engine, tis, tos, diff };
inline constexpr std::size_t speed_channel_count = 4;

struct Metric {
  double value = 0.0;
  bool valid = false;
};

// A read-only view of one captured window; valid until the detector's next process() call.
struct EventWindow {
  double sample_rate_hz = 0.0;
  std::int64_t t0_ns = 0;      // time of sample 0
  std::size_t size = 0;        // samples captured
  std::size_t trigger = 0;     // index of the first sample at or after the trigger time
  std::size_t sb_release = 0;  // SB only: index of the first sample at or after the TO crossing
  // Where the free decay can begin: the CAN torque has settled (settle_fraction of its change
  // after the trigger, or after an SB's release) and the lock-up clutch has closed again.
  std::size_t onset = 0;
  std::array<std::span<const double>, window_signal_count> signal{};
  // Samples that were invalid (stale, no data) on the grid; they hold the last valid value.
  std::array<std::uint32_t, window_signal_count> invalid{};
  std::array<bool, window_signal_count> present{};  // channel bound at all

  [[nodiscard]] std::span<const double> operator[](WindowSignal s) const noexcept { return signal[index(s)]; }
  // Present and without a single invalid sample.
  [[nodiscard]] bool clean(WindowSignal s) const noexcept { return present[index(s)] && invalid[index(s)] == 0; }
  [[nodiscard]] double time_s(std::size_t i) const noexcept {
    return static_cast<double>(t0_ns) * 1e-9 + static_cast<double>(i) / sample_rate_hz;
  }
};

struct Event {
  std::uint64_t id = 0;  // 1, 2, ... in trigger order (rejected triggers use numbers too)
  EventType type = EventType::ti;
  TriggerSource source = TriggerSource::pedal;
  std::int64_t t_ns = 0;        // trigger: the interpolated threshold crossing
  std::int64_t release_ns = 0;  // SB: the TO crossing that made it a stab
  int gear = 0;
  std::int64_t onset_ns = 0;   // see EventWindow::onset
  bool relocked = false;       // the lock-up clutch closed again inside the window
  bool truncated = false;      // the input ended before the window was full
  Metric requested_ramp_nm_s;  // 10-90 % slope of the CAN torque (signed: TI > 0, TO < 0)
  Metric measured_ramp_nm_s;   // same for the prop-shaft torque
  Metric peak_torque_nm;       // prop-shaft extreme after the trigger (max for TI/SB, min for TO)
  Metric peak_engine_torque_nm;
  Metric slip_factor_rpm_s;  // Eq. 10: integral of (engine - TIS) over the metric window
  Metric peak_flare_rpm;     // Eq. 16: largest engine - TIS
  TccClass tcc = TccClass::unknown;
  // The lock-up state from the onset on (see onset_metric): from the TCM's state when bound,
  // else from the engine-TIS flare (relocked or not).
  LockupState decay_lockup = LockupState::unknown;
  std::array<Metric, speed_channel_count> pp_rpm{};  // band-passed peak-to-peak, TIS plane
  Metric pp_seat_g;
  int lash_crossings = -1;                       // full torque reversals through a flat near-zero region; -1 unknown
  int lash_entries = -1;                         // flat regions left on the side they were entered (no crossing)
  ImpactSide impact_side = ImpactSide::unknown;  // of the first crossing (Fig. 14-15)
};

}  // namespace dl::detect
