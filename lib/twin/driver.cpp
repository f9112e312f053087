// driver.cpp — road-procedure state machine, profiles, and Eq. 8 event classification.
#include "twin/driver.hpp"

#include <algorithm>
#include <cmath>

namespace dl::twin {

namespace {
constexpr double pedal_threshold = 0.05;
constexpr double stab_window_s = 1.0;
constexpr double phase_timeout_s = 15.0;
}  // namespace

const char* event_name(EventType type) noexcept {
  switch (type) {
    case EventType::ti:
      return "TI";
    case EventType::to:
      return "TO";
    case EventType::sb:
      return "SB";
  }
  return "?";
}

double interpolate(const std::vector<double>& x, const std::vector<double>& y, double at) noexcept {
  if (x.empty()) return 0.0;
  if (at <= x.front()) return y.front();
  if (at >= x.back()) return y.back();
  const auto it = std::upper_bound(x.begin(), x.end(), at);
  const auto i = static_cast<std::size_t>(it - x.begin());
  const double w = (at - x[i - 1]) / (x[i] - x[i - 1]);
  return y[i - 1] + w * (y[i] - y[i - 1]);
}

Driver::Driver(const Scenario& scenario) : s_(scenario) { events_.reserve(max_events); }

double Driver::procedure_target(double t_s, double speed_kph) noexcept {
  const ProcedureSpec& p = *s_.procedure;
  const bool timeout = t_s - phase_start_s_ > phase_timeout_s;
  const auto go = [&](Phase next) {
    phase_ = next;
    phase_start_s_ = t_s;
  };
  switch (phase_) {
    case Phase::coast_to_centre:
      if (speed_kph <= p.centre_speed_kph || timeout) go(Phase::stab);
      break;
    case Phase::stab:
      if (t_s - phase_start_s_ >= p.stab_s) go(Phase::coast_down);
      break;
    case Phase::coast_down:
      if (speed_kph <= p.centre_speed_kph - p.band_kph || timeout) go(Phase::tip_in);
      break;
    case Phase::tip_in:
      if (speed_kph >= p.centre_speed_kph + p.band_kph || timeout) go(Phase::coast_to_centre);
      break;
  }
  if (phase_ == Phase::stab) return p.stab_pedal;
  if (phase_ == Phase::tip_in) return p.tip_in_pedal;
  return 0.0;
}

void Driver::push(EventType type, double t_s, int gear) noexcept {
  if (events_.size() < max_events) events_.push_back({type, t_s, gear});
}

void Driver::detect(double t_s, double value, double threshold, int gear) noexcept {
  if (pending_ && t_s - pending_t_s_ >= stab_window_s) {
    push(EventType::ti, pending_t_s_, pending_gear_);
    pending_ = false;
  }
  const bool above = value > threshold;
  if (above && !above_) {
    pending_ = true;
    pending_t_s_ = t_s;
    pending_gear_ = gear;
  } else if (!above && above_) {
    if (pending_) {
      push(EventType::sb, pending_t_s_, pending_gear_);  // in and out within a second: a stab
      pending_ = false;
    } else {
      push(EventType::to, t_s, gear);
    }
  }
  above_ = above;
}

void Driver::finish(double t_s) noexcept {
  if (pending_ && t_s - pending_t_s_ >= stab_window_s) push(EventType::ti, pending_t_s_, pending_gear_);
  pending_ = false;
}

DriverCommand Driver::update(double t_s, double dt_s, double speed_mps, double distance_m) noexcept {
  DriverCommand c;
  c.gear = s_.gear;
  for (const auto& g : s_.gear_schedule) {
    if (g.t_s <= t_s) c.gear = g.gear;
  }
  for (const auto& l : s_.lockup_schedule) {
    if (l.t_s <= t_s) c.lockup = l.applied ? LockupCommand::applied : LockupCommand::open;
  }
  if (s_.grade) {
    const double percent = interpolate(s_.grade->x, s_.grade->percent, s_.grade->by_distance ? distance_m : t_s);
    c.grade_rad = std::atan(percent / 100.0);
  }
  if (s_.profile && s_.profile->torque) {
    c.torque_mode = true;
    c.request_mode = s_.profile->request;
    c.torque_nm = interpolate(s_.profile->t_s, s_.profile->value, t_s);
    detect(t_s, c.torque_nm, 0.0, c.gear);
    return c;
  }
  const double target =
      s_.profile ? interpolate(s_.profile->t_s, s_.profile->value, t_s) : procedure_target(t_s, speed_mps * 3.6);
  const double max_move = s_.pedal_rate_per_s * dt_s;
  pedal_ += std::clamp(target - pedal_, -max_move, max_move);
  c.pedal = pedal_;
  detect(t_s, pedal_, pedal_threshold, c.gear);
  return c;
}

void apply_command(Simulator& sim, const DriverCommand& c) {
  if (c.gear != sim.model().gear()) sim.set_gear(c.gear);
  if (c.request_mode) {
    sim.set_torque_request(c.torque_nm);
  } else if (c.torque_mode) {
    sim.set_torque_demand(c.torque_nm);
  } else {
    sim.set_pedal(c.pedal);
  }
  sim.set_grade(c.grade_rad);
  sim.set_lockup_command(c.lockup);
}

}  // namespace dl::twin
