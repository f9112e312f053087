// simulator.cpp — RK4 stepping, the ECU task and the lock-up clutch state machine.
#include "twin/simulator.hpp"

#include "twin/rk4.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace dl::twin {

namespace {

std::size_t ticks_for(double delay_s, double period_s) {
  const auto n = static_cast<std::size_t>(std::lround(std::max(delay_s, 0.0) / period_s));
  return std::min(n, Simulator::max_delay_ticks);
}

double sign_of(double v) noexcept { return v >= 0.0 ? 1.0 : -1.0; }

}  // namespace

EcuTiming ecu_timing(const VehicleParams& params) noexcept {
  const double h = params.integration.step_s;
  EcuTiming t;
  t.period_s = h * static_cast<double>(std::max<long>(1, std::lround(params.ecu.period_s / h)));
  t.delay_ticks = params.effects.torque_delay ? ticks_for(params.engine.torque_delay_s, t.period_s) : 0;
  return t;
}

Simulator::Simulator(const VehicleParams& params, int gear, CalibrationKind calibration)
    : params_(params), calibration_(calibration) {
  model_.configure(params_, gear);
  h_ = params_.integration.step_s;
  check_step();
  steps_per_tick_ = std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(params_.ecu.period_s / h_)));
  const double period = ecu_period_s();
  delay_ticks_ = ecu_timing(params_).delay_ticks;
  can_ticks_ = ticks_for(params_.engine.can_torque_delay_s, period);
  initialise(20.0, 0.0);
}

void Simulator::check_step() const {
  const char* element = "";
  const double rate = model_.fastest_local_rate(&element);
  if (rate * h_ > max_step_rate) {
    throw std::invalid_argument("integration.step_s = " + std::to_string(h_) + " s is too large in gear " +
                                std::to_string(model_.gear()) + ": the " + element + " local mode is at " +
                                std::to_string(rate) + " rad/s, so the step must stay below " +
                                std::to_string(max_step_rate / rate) + " s");
  }
}

void Simulator::set_gear(int gear) {
  if (gear == model_.gear()) return;
  double d_old = 0.0, w_old = 0.0;
  model_.lash_deflection(lash_trans, x_, d_old, w_old);
  const LashElement old_lash = model_.lash(lash_trans);
  const double t_old = contact_torque(old_lash, d_old, 0.0);
  const Model previous = model_;
  model_.configure(params_, gear);
  try {
    check_step();
  } catch (...) {
    model_ = previous;
    throw;
  }
  const LashElement& nl = model_.lash(lash_trans);
  // Keep the torque the gear train carried (or the place in the gap) across the shift.
  double d_new = 0.0;
  if (contact_side(old_lash, d_old) != 0) {
    d_new = static_deflection(nl, t_old);
  } else if (old_lash.half_gap_rad > 0.0) {
    d_new = d_old / old_lash.half_gap_rad * nl.half_gap_rad;
  }
  const double ig = model_.gear_ratio();
  // The turbine keeps its angle (so do the piston and the damper's wind-up): the new gear train
  // meshes where the turbine is. Moving the turbine to ig * (d + TOS) instead would make it jump
  // by (ig_new - ig_old) * TOS angle, hundreds of radians into a drive, which its tone wheel
  // sees as a backward turn it must wait out (the frozen TIS after every upshift).
  model_.set_trans_reference(x_[dof_tis] - ig * (d_new + x_[dof_tos]));
  x_[vel(dof_tis)] = ig * x_[vel(dof_tos)];
  x_[vel(dof_piston)] = x_[vel(dof_tis)];
  if (params_.effects.tc_slip) {
    clutch_ = ClutchMode::slipping;
    slip_sign_ = sign_of(x_[vel(dof_engine)] - x_[vel(dof_piston)]);
  } else {
    x_[vel(dof_engine)] = x_[vel(dof_piston)];
  }
}

void Simulator::initialise(double speed_mps, double engine_torque_nm) noexcept {
  x_ = model_.quasi_static(speed_mps, engine_torque_nm);
  clutch_ = ClutchMode::locked;
  hysteresis_nm_ = 0.0;
  const double rpm = x_[vel(dof_engine)] * rpm_per_rad_s;
  const double drag = params_.engine.drag_torque(rpm);
  const double full = params_.engine.max_torque(rpm);
  if (engine_torque_nm >= drag && engine_torque_nm <= full) {
    pedal_ = (engine_torque_nm - drag) / std::max(full - drag, 1e-9);
    demand_active_ = false;
    request_active_ = false;
  } else {
    pedal_ = 0.0;
    set_torque_demand(engine_torque_nm);
  }
  limited_nm_ = engine_torque_nm;
  hold_left_s_ = 0.0;
  const CalibrationMode& c =
      calibration_ == CalibrationKind::normal ? params_.calibration.normal : params_.calibration.sport;
  hold_done_ = engine_torque_nm >= c.hold_torque_nm;
  delay_line_.fill(engine_torque_nm);
  can_line_.fill(engine_torque_nm);
  can_nm_ = params_.engine.can_torque_gain * engine_torque_nm + params_.engine.can_torque_offset_nm;
  lockup_scheduled_ = true;
  capacity_nm_ = 0.0;
  update_lockup(1e9);  // settled capacity
  in_ = StepInputs{};
  in_.cmd_start_nm = engine_torque_nm;
  in_.cmd_t0_s = time_s();
  tick_countdown_ = 0;
}

double Simulator::ramp_limit(double request, double dt) noexcept {
  const CalibrationMode& c =
      calibration_ == CalibrationKind::normal ? params_.calibration.normal : params_.calibration.sport;
  const double lim = limited_nm_;
  const bool in_band = lim >= c.lash_band_low_nm && lim <= c.lash_band_high_nm;
  if (request < c.hold_torque_nm) {
    hold_done_ = false;
    hold_left_s_ = 0.0;
  }
  double next = lim;
  if (request > lim) {
    if (hold_left_s_ > 0.0) {
      hold_left_s_ -= dt;
      return lim;
    }
    next = lim + std::min(request - lim, (in_band ? c.lash_rate_nm_per_s : c.rise_rate_nm_per_s) * dt);
    if (lim < c.lash_band_low_nm && next > c.lash_band_low_nm) next = c.lash_band_low_nm;  // enter the band slowly
    if (c.hold_time_s > 0.0 && !hold_done_ && lim < c.hold_torque_nm && next >= c.hold_torque_nm) {
      next = c.hold_torque_nm;
      hold_left_s_ = c.hold_time_s;
      hold_done_ = true;
    }
  } else if (request < lim) {
    next = lim - std::min(lim - request, (in_band ? c.lash_rate_nm_per_s : c.fall_rate_nm_per_s) * dt);
    if (lim > c.lash_band_high_nm && next < c.lash_band_high_nm) next = c.lash_band_high_nm;
  }
  return next;
}

void Simulator::update_lockup(double dt) noexcept {
  const auto& lu = params_.torque_converter.lockup;
  const double kph = x_[vel(dof_chassis)] * 3.6;
  // 3 km/h of hysteresis keeps the schedule from chattering at the threshold.
  if (lockup_scheduled_ && kph < lu.min_speed_kph - 3.0) lockup_scheduled_ = false;
  if (!lockup_scheduled_ && kph >= lu.min_speed_kph) lockup_scheduled_ = true;
  const bool scheduled = lockup_command_ == LockupCommand::schedule
                             ? lockup_scheduled_ && model_.gear() >= static_cast<int>(lu.min_gear)
                             : lockup_command_ == LockupCommand::applied;
  const double target =
      scheduled ? std::min(lu.capacity_max_nm,
                           lu.capacity_margin * std::max(std::abs(limited_nm_), std::abs(in_.cmd_start_nm)) +
                               lu.capacity_min_nm)
                : 0.0;
  const CalibrationMode& c =
      calibration_ == CalibrationKind::normal ? params_.calibration.normal : params_.calibration.sport;
  if (target > capacity_nm_) {
    capacity_nm_ += (target - capacity_nm_) * (1.0 - std::exp(-dt / c.lockup_apply_time_s));
  } else {
    capacity_nm_ = target;  // releasing pressure is fast
  }
}

void Simulator::ecu_tick() noexcept {
  const double period = ecu_period_s();
  const double t = time_s();
  const double rpm = x_[vel(dof_engine)] * rpm_per_rad_s;
  const double request = demand_active_ ? demand_nm_ : model_.torque_map_nm(pedal_, rpm);
  limited_nm_ = request_active_ ? request_nm_ : ramp_limit(request, period);

  line_head_ = (line_head_ + 1) % delay_line_.size();
  delay_line_[line_head_] = limited_nm_;
  const double commanded = delay_line_[(line_head_ + delay_line_.size() - delay_ticks_) % delay_line_.size()];
  const double now = in_.command_at(t);
  in_.cmd_start_nm = now;
  in_.cmd_slope_nm_per_s = (commanded - now) / period;
  in_.cmd_t0_s = t;

  // The CAN estimate: an aged, smoothed, biased copy of what the engine delivers.
  const double delivered =
      model_.params().effects.torque_delay && params_.engine.torque_lag_s > 0.0 ? x_[st_engine_torque] : now;
  can_line_[line_head_] = delivered;
  const double aged = can_line_[(line_head_ + can_line_.size() - can_ticks_) % can_line_.size()];
  const double target = params_.engine.can_torque_gain * aged + params_.engine.can_torque_offset_nm;
  const double lag = params_.engine.can_torque_lag_s;
  can_nm_ = lag > 0.0 ? can_nm_ + (target - can_nm_) * (1.0 - std::exp(-period / lag)) : target;
  update_lockup(period);
}

StepInputs Simulator::inputs() const noexcept {
  StepInputs in = in_;
  in.clutch = clutch_;
  in.clutch_torque_nm = params_.torque_converter.lockup.kinetic_ratio * capacity_nm_ * slip_sign_;
  in.hysteresis_nm = params_.effects.damper_hysteresis ? hysteresis_nm_ : 0.0;
  in.grade_rad = params_.effects.road_grade ? grade_rad_ : 0.0;
  in.sin_grade = params_.effects.road_grade ? sin_grade_ : 0.0;
  return in;
}

void Simulator::set_grade(double rad) noexcept {
  if (rad == grade_rad_) return;
  grade_rad_ = rad;
  sin_grade_ = std::sin(rad);
}

void Simulator::derivative(double t, const StateVec& x, StateVec& dx) const noexcept {
  model_.forces(t, x, in_, dx, nullptr);
  // Only the velocity rows carry an inertia; positions and first-order states have E = 1.
  const StateVec& inv = model_.inverse_inertia(in_.clutch);
  for (std::size_t i = dof_count; i < 2 * dof_count; ++i) dx[i] *= inv[i];
}

void Simulator::step() noexcept {
  if (tick_countdown_ == 0) {  // a countdown, not a modulo: this runs 2000 times per simulated second
    ecu_tick();
    tick_countdown_ = steps_per_tick_;
  }
  --tick_countdown_;
  in_ = inputs();
  const double t = time_s();
  const double d0 = Model::damper_deflection(x_);
  rk4_step([this](double ts, const StateVec& xs, StateVec& dx) { derivative(ts, xs, dx); }, t, x_, h_);
  ++step_index_;

  // Dahl friction: dT/dθ = σ (1 - T/T_max sgn(dθ)), solved exactly over the step's angle change.
  const auto& dmp = params_.torque_converter.damper;
  const double dtheta = Model::damper_deflection(x_) - d0;
  if (params_.effects.damper_hysteresis && dmp.hysteresis_torque_nm > 0.0 && dtheta != 0.0) {
    const double s = sign_of(dtheta) * dmp.hysteresis_torque_nm;
    const double sigma = dmp.hysteresis_stiffness_nm_per_deg / rad_per_deg;
    hysteresis_nm_ = s + (hysteresis_nm_ - s) * std::exp(-sigma * std::abs(dtheta) / dmp.hysteresis_torque_nm);
  }
  update_clutch();
}

void Simulator::update_clutch() noexcept {
  if (!params_.effects.tc_slip) {
    clutch_ = ClutchMode::locked;
    return;
  }
  const double t = time_s();
  if (clutch_ == ClutchMode::locked) {
    const double demand = model_.locked_clutch_demand(t, x_, in_);
    if (std::abs(demand) > capacity_nm_) {
      clutch_ = ClutchMode::slipping;
      slip_sign_ = sign_of(demand);
    }
    return;
  }
  const double slip = x_[vel(dof_engine)] - x_[vel(dof_piston)];
  if (slip * slip_sign_ > 0.0) return;
  if (std::abs(model_.locked_clutch_demand(t, x_, in_)) <= capacity_nm_) {
    const double je = params_.engine.inertia_kgm2;
    const double jp = params_.torque_converter.piston_inertia_kgm2;
    const double w = (je * x_[vel(dof_engine)] + jp * x_[vel(dof_piston)]) / (je + jp);
    x_[vel(dof_engine)] = x_[vel(dof_piston)] = w;
    clutch_ = ClutchMode::locked;
  } else {
    slip_sign_ = -slip_sign_;
  }
}

void Simulator::advance(double duration_s) noexcept {
  const auto n = static_cast<std::uint64_t>(std::llround(duration_s / h_));
  for (std::uint64_t i = 0; i < n; ++i) step();
}

Observables Simulator::observe() const noexcept {
  Observables o;
  StateVec f;
  ModelProbe probe;
  const StepInputs in = inputs();
  model_.forces(time_s(), x_, in, f, &probe);
  const StateVec& inv = model_.inverse_inertia(in.clutch);
  const double* v = x_.data() + dof_count;
  o.t_s = time_s();
  o.gear = model_.gear();
  o.engine_rpm = v[dof_engine] * rpm_per_rad_s;
  o.tis_rpm = v[dof_tis] * rpm_per_rad_s;
  o.tos_rpm = v[dof_tos] * rpm_per_rad_s;
  o.prop_rpm = v[dof_prop] * rpm_per_rad_s;
  o.diff_rpm = v[dof_ring] * rpm_per_rad_s;
  o.wheel_rl_rpm = v[dof_wheel_rl] * rpm_per_rad_s;
  o.wheel_rr_rpm = v[dof_wheel_rr] * rpm_per_rad_s;
  const bool awd = model_.awd();
  o.wheel_fl_rpm = (awd ? v[dof_wheel_fl] : v[dof_chassis] / model_.rolling_radius_m()) * rpm_per_rad_s;
  o.wheel_fr_rpm = (awd ? v[dof_wheel_fr] : v[dof_chassis] / model_.rolling_radius_m()) * rpm_per_rad_s;
  o.vehicle_speed_mps = v[dof_chassis];
  o.seat_accel_mps2 = f[vel(dof_body)] * inv[vel(dof_body)];
  o.chassis_accel_mps2 = f[vel(dof_chassis)] * inv[vel(dof_chassis)];
  o.pedal = demand_active_ || request_active_ ? 0.0 : pedal_;
  o.torque_request_nm = limited_nm_;
  o.engine_torque_nm = probe.engine_torque_nm;
  o.can_engine_torque_nm = can_nm_;
  o.prop_torque_nm = probe.prop_torque_nm;
  o.damper_torque_nm = probe.damper_torque_nm;
  o.half_shaft_torque_nm = probe.half_shaft_torque_nm;
  o.tire_force_n = probe.tire_force_n;
  o.slip_rpm = (v[dof_engine] - v[dof_tis]) * rpm_per_rad_s;
  o.lockup_capacity_nm = params_.effects.tc_slip ? capacity_nm_ : params_.torque_converter.lockup.capacity_max_nm;
  o.lockup_scheduled = lockup_scheduled_;
  o.clutch = clutch_;
  o.grade_rad = in.grade_rad;
  o.twist_rate_tis_rad_s = v[dof_tis] - 0.5 * (v[dof_wheel_rl] + v[dof_wheel_rr]) * model_.tis_ratio(dof_wheel_rl);
  for (std::size_t i = 0; i < lash_count; ++i) {
    double d = 0.0, w = 0.0;
    model_.lash_deflection(i, x_, d, w);
    o.lash[i].deflection_deg = d / rad_per_deg;
    o.lash[i].half_gap_deg = model_.lash(i).half_gap_rad / rad_per_deg;
    o.lash[i].contact = contact_side(model_.lash(i), d);
  }
  return o;
}

}  // namespace dl::twin
