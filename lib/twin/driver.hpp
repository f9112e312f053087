// driver.hpp — the test driver: follows a scenario's procedure or profile, and logs the events.
//
// Design note. The road procedure (Table 2, Fig. 3-4) is a small state machine on vehicle speed:
// coast to the centre, stab (pedal pulse shorter than 1 s), coast to centre - band, tip in until
// centre + band, tip out, and round again; a phase that cannot finish (an uphill the pedal cannot
// climb) gives up after 15 s so the run goes on. The pedal moves at a finite rate, as a foot
// does. Events are classified from the pedal actually applied with the dissertation's Eq. 8:
// crossing 5 % upwards starts a tip-in, downwards a tip-out, and a tip-in followed by a tip-out
// within one second is a single throttle stab. A torque profile uses 0 Nm as the threshold.
// update() allocates nothing (the event list is reserved up front).
#pragma once

#include <cstdint>
#include <vector>

#include "twin/scenario.hpp"
#include "twin/simulator.hpp"

namespace dl::twin {

enum class EventType : std::uint8_t { ti, to, sb };
[[nodiscard]] const char* event_name(EventType type) noexcept;

struct DriveEvent {
  EventType type = EventType::ti;
  double t_s = 0.0;  // when the applied pedal (or torque demand) crossed the threshold
  int gear = 0;
};

struct DriverCommand {
  double pedal = 0.0;
  bool torque_mode = false;
  bool request_mode = false;  // torque_nm is the ECU's limited request (ProfileSpec::request)
  double torque_nm = 0.0;
  LockupCommand lockup = LockupCommand::schedule;
  int gear = 3;
  double grade_rad = 0.0;
};

class Driver {
 public:
  static constexpr std::size_t max_events = 4096;
  explicit Driver(const Scenario& scenario);
  // Called every ECU period (dt_s) with the vehicle's speed and distance travelled.
  [[nodiscard]] DriverCommand update(double t_s, double dt_s, double speed_mps, double distance_m) noexcept;
  [[nodiscard]] const std::vector<DriveEvent>& events() const noexcept { return events_; }
  // Emits a tip-in still waiting for its one-second classification (call at the end of a run).
  void finish(double t_s) noexcept;

 private:
  enum class Phase : std::uint8_t { coast_to_centre, stab, coast_down, tip_in };
  [[nodiscard]] double procedure_target(double t_s, double speed_kph) noexcept;
  void detect(double t_s, double value, double threshold, int gear) noexcept;
  void push(EventType type, double t_s, int gear) noexcept;

  Scenario s_;
  Phase phase_ = Phase::coast_to_centre;
  double phase_start_s_ = 0.0;
  double pedal_ = 0.0;
  bool above_ = false;
  bool pending_ = false;
  double pending_t_s_ = 0.0;
  int pending_gear_ = 0;
  std::vector<DriveEvent> events_;
};

[[nodiscard]] double interpolate(const std::vector<double>& x, const std::vector<double>& y, double at) noexcept;

// Applies one ECU period's command to the simulator: gear, pedal or torque demand, grade.
void apply_command(Simulator& sim, const DriverCommand& c);

}  // namespace dl::twin
