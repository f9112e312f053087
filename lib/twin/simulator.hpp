// simulator.hpp — fixed-step time integration of the twin with its discrete controllers.
//
// Design note. Integration is classic RK4 at a fixed step (integration.step_s, default 0.5 ms)
// with the contact law evaluated at every stage. Why RK4 and not a stiff or event-locating
// solver: the contact law (contact.hpp) keeps every lash torque continuous in time, so the
// right-hand side is continuous and RK4 stays accurate through impacts at a step a few times
// below the fastest contact period (the stiffest local mode is ~1000 rad/s; ω·h = 0.5 at 0.5 ms,
// well inside RK4's stability limit of 2.8). A fixed step keeps the cost per simulated second
// constant and lets the sensor and ECU rates be exact multiples of it.
//
// Things that are genuinely discontinuous are handled between steps, never inside a stage:
//   - the lock-up clutch (stick/slip): a mode flag decides whether engine and piston share one
//     row; a locked clutch breaks loose when the torque it must carry exceeds its capacity, a
//     slipping one locks when its slip speed changes sign and the capacity can hold the pair
//     (speeds merged momentum-conserving);
//   - the damper's friction hysteresis (Dahl model), updated from the damper's angle change over
//     the step with the exact solution for monotone motion, so it is stable at any step;
//   - the ECU task (10 ms): torque map, two-stage ramp limiter (slow through lash, faster after,
//     Fig. 23 and 60), transport delay, lock-up schedule and capacity, the CAN torque estimate.
//     Its output reaches the plant as a ramp over the next task period, not as a staircase.
//
// step() allocates nothing, takes no lock and is noexcept. Everything it needs is sized when the
// Simulator is made.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "twin/model.hpp"
#include "twin/params.hpp"

namespace dl::twin {

enum class CalibrationKind : std::uint8_t { normal, sport };

// Who decides whether the lock-up clutch is applied: the TCM's own schedule (speed and gear), or
// an outside command (a recording's lock-up state replayed): open releases the capacity, applied
// commands it as the schedule would (the clutch may still slip when the torque exceeds it).
enum class LockupCommand : std::uint8_t { schedule, open, applied };

struct LashObservation {
  double deflection_deg = 0.0;  // relative angle across the element (its plane), 0 = gap centre
  double half_gap_deg = 0.0;
  std::int8_t contact = 0;  // -1 coast contact, 0 in the gap, +1 drive contact
};

struct Observables {
  double t_s = 0.0;
  int gear = 0;
  double engine_rpm = 0.0, tis_rpm = 0.0, tos_rpm = 0.0, prop_rpm = 0.0, diff_rpm = 0.0;
  double wheel_rl_rpm = 0.0, wheel_rr_rpm = 0.0, wheel_fl_rpm = 0.0, wheel_fr_rpm = 0.0;
  double vehicle_speed_mps = 0.0;
  double seat_accel_mps2 = 0.0;  // body (cab) longitudinal acceleration, +X forward
  double chassis_accel_mps2 = 0.0;
  double pedal = 0.0;
  double torque_request_nm = 0.0;     // ECU ramp-limiter output
  double engine_torque_nm = 0.0;      // delivered
  double can_engine_torque_nm = 0.0;  // the ECU's reported estimate
  double prop_torque_nm = 0.0;
  double damper_torque_nm = 0.0;
  double half_shaft_torque_nm = 0.0;
  double tire_force_n = 0.0;
  double slip_rpm = 0.0;  // engine - TIS (Eq. 16 engine flare)
  double lockup_capacity_nm = 0.0;
  bool lockup_scheduled = false;
  ClutchMode clutch = ClutchMode::locked;
  double grade_rad = 0.0;
  double twist_rate_tis_rad_s = 0.0;  // TIS speed - rear wheel speed reflected to TIS
  std::array<LashObservation, lash_count> lash{};
};

// The ECU task as the Simulator runs it: its period (a whole number of integration steps) and the
// transport delay of its torque request in whole periods (0 with effects.torque_delay off).
struct EcuTiming {
  double period_s = 0.01;
  std::size_t delay_ticks = 0;
};
[[nodiscard]] EcuTiming ecu_timing(const VehicleParams& params) noexcept;

class Simulator {
 public:
  static constexpr std::size_t max_delay_ticks = 63;

  // The largest step * (fastest local mode rate) accepted; RK4's own limit is 2.8.
  static constexpr double max_step_rate = 2.0;

  // Throws std::invalid_argument for a gear outside 1..config::max_gears, or when integration.step_s is too
  // large for the stiffest element of that gear (the message names both).
  explicit Simulator(const VehicleParams& params, int gear = 3, CalibrationKind calibration = CalibrationKind::normal);

  // Changes gear at the next step: the turbine side is re-synchronised to the output shaft at
  // the lash position it had (a shift's clutch work is not modelled). Throws on a bad gear.
  void set_gear(int gear);
  void set_calibration(CalibrationKind calibration) noexcept { calibration_ = calibration; }

  // Steady driving at `speed_mps` with the driveline carrying `engine_torque_nm`, lock-up locked,
  // ECU settled there (pedal chosen to request that torque, or a torque demand when none can).
  void initialise(double speed_mps, double engine_torque_nm) noexcept;

  // Driver pedal in [0, 1], read at the next ECU task; ends a torque demand or request.
  void set_pedal(double pedal) noexcept {
    pedal_ = pedal;
    demand_active_ = false;
    request_active_ = false;
  }
  // Bypasses the torque map: the ECU requests this torque (still ramp-limited and delayed).
  void set_torque_demand(double nm) noexcept {
    demand_nm_ = nm;
    demand_active_ = true;
    request_active_ = false;
  }
  void clear_torque_demand() noexcept { demand_active_ = false; }
  // Bypasses the torque map and the ramp limiter: this is the limiter's output (a recorded ECU
  // request, which already shows the vehicle's own driveability calibration); the transport
  // delay and build-up lag still apply. Ends with set_pedal or set_torque_demand.
  void set_torque_request(double nm) noexcept {
    request_nm_ = nm;
    request_active_ = true;
    demand_active_ = false;
  }
  void set_lockup_command(LockupCommand command) noexcept { lockup_command_ = command; }
  void set_grade(double rad) noexcept;

  void step() noexcept;
  void advance(double duration_s) noexcept;

  [[nodiscard]] Observables observe() const noexcept;
  [[nodiscard]] double time_s() const noexcept { return static_cast<double>(step_index_) * h_; }
  [[nodiscard]] double step_s() const noexcept { return h_; }
  [[nodiscard]] double ecu_period_s() const noexcept { return h_ * static_cast<double>(steps_per_tick_); }
  [[nodiscard]] const Model& model() const noexcept { return model_; }
  [[nodiscard]] const StateVec& state() const noexcept { return x_; }
  [[nodiscard]] ClutchMode clutch() const noexcept { return clutch_; }

 private:
  void check_step() const;
  void ecu_tick() noexcept;
  [[nodiscard]] double ramp_limit(double request, double dt) noexcept;
  void update_lockup(double dt) noexcept;
  void update_clutch() noexcept;
  void derivative(double t, const StateVec& x, StateVec& dx) const noexcept;
  [[nodiscard]] StepInputs inputs() const noexcept;

  Model model_;
  VehicleParams params_;
  CalibrationKind calibration_;
  double h_ = 5e-4;
  std::size_t steps_per_tick_ = 20;
  std::uint64_t step_index_ = 0;
  std::size_t tick_countdown_ = 0;  // steps to the next ECU task
  StateVec x_{};
  StepInputs in_{};
  ClutchMode clutch_ = ClutchMode::locked;
  double slip_sign_ = 1.0;
  double hysteresis_nm_ = 0.0;
  double grade_rad_ = 0.0;
  double sin_grade_ = 0.0;

  // ECU
  double pedal_ = 0.0;
  double demand_nm_ = 0.0;
  bool demand_active_ = false;
  double request_nm_ = 0.0;
  bool request_active_ = false;
  LockupCommand lockup_command_ = LockupCommand::schedule;
  double limited_nm_ = 0.0;
  double hold_left_s_ = 0.0;
  bool hold_done_ = false;
  std::array<double, max_delay_ticks + 1> delay_line_{};
  std::array<double, max_delay_ticks + 1> can_line_{};
  std::size_t line_head_ = 0;
  std::size_t delay_ticks_ = 0;
  std::size_t can_ticks_ = 0;
  double can_nm_ = 0.0;
  double capacity_nm_ = 0.0;
  bool lockup_scheduled_ = true;
};

}  // namespace dl::twin
