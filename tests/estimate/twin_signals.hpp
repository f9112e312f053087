// Signals with known truth for the estimator tests: twin tip-ins / tip-outs on the 500 Hz
// analysis grid, both exact (the simulator's state) and measured the way the CAN recording does
// (tone-wheel edge timing sampled every 10 ms, DBC resolution, the strain bridge's low-pass and
// noise, then linear interpolation onto the grid as the channel bank does).
#pragma once

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "twin/modal.hpp"
#include "twin/model.hpp"
#include "twin/params.hpp"
#include "twin/simulator.hpp"

namespace est_test {

inline constexpr double grid_hz = 500.0;
inline constexpr double rpm_per_rad_s = 60.0 / (2.0 * 3.14159265358979323846);

inline double quantise(double v, double step) { return step * std::round(v / step); }

inline dl::twin::VehicleParams vehicle() {
  static const dl::twin::VehicleParams p =
      dl::twin::load_vehicle_yaml(std::string(DRIVELINE_SOURCE_DIR) + "/config/vehicle.yaml");
  return p;
}

// The assumptions of the modal truth: lock-up clutch locked, no damper friction (as the twin's
// own modal-versus-time test).
inline dl::twin::VehicleParams locked_vehicle() {
  dl::twin::VehicleParams p = vehicle();
  p.effects.tc_slip = false;
  p.effects.damper_hysteresis = false;
  return p;
}

struct Channels {
  std::vector<double> tis_rpm, tos_rpm, diff_rpm, prop_nm;  // diff at the ring; others their own shaft
};

struct TipRun {
  int gear = 0;
  bool tip_in = true;
  double ratio = 0.0, final_drive = 0.0;
  std::size_t trigger = 0;  // grid index of the torque demand step
  Channels exact, measured;
  double lash_tis_deg = 0.0;  // twin total lash reflected to the TIS plane
  // Static series stiffness TIS -> ring of the contact elements (transmission, spline + prop
  // shaft, hypoid, axle wind-up), torque and angle at the TIS plane, drive and coast sides.
  double k_drive_tis_nm_per_deg = 0.0, k_coast_tis_nm_per_deg = 0.0;
  // Downstream speed (ring) projected to the TIS plane.
  [[nodiscard]] std::vector<double> diff_at_tis(const Channels& c) const {
    std::vector<double> v(c.diff_rpm.size());
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = c.diff_rpm[i] * ratio * final_drive;
    return v;
  }
};

// The twin's sensor defaults (params.cpp, sensors.*): tone-wheel teeth, edge time-stamp
// resolution, tooth pitch error, strain-bridge noise and bandwidth.
struct SensorModel {
  int tis_teeth = 36, tos_teeth = 48, diff_teeth = 40;
  double timer_s = 1e-6;
  double pitch_error = 5e-4;
  double bridge_noise_nm = 4.0;
  double bridge_bandwidth_hz = 40.0;
};

// A speed pickup as a transmission or ABS controller has it: every tooth edge is time-stamped
// (timer resolution), and at each message slot the speed is the edges since the previous slot
// times the nominal pitch over the time between the two slots' last edges, quantised to the DBC
// resolution. The shaft angle moves linearly within a simulation step.
class ToneWheel {
 public:
  ToneWheel(int teeth, double timer_s, double pitch_error, double resolution_rpm, std::mt19937_64& rng)
      : pitch_(2.0 * 3.14159265358979323846 / teeth),
        timer_(timer_s),
        res_(resolution_rpm),
        error_(static_cast<std::size_t>(teeth)) {
    std::normal_distribution<double> n(0.0, pitch_error);
    for (double& e : error_) e = n(rng);
  }
  void reset(double t, double angle, double speed) {
    next_ = static_cast<long>(std::floor(angle / pitch_)) + 1;
    while (edge(next_) <= angle) ++next_;
    ref_t_ = last_t_ = t;
    edges_ = 0;
    speed_rpm_ = speed * rpm_per_rad_s;
  }
  void update(double t0, double a0, double t1, double a1) {
    while (a1 > a0 && edge(next_) <= a1) {
      const double t = t0 + (edge(next_) - a0) / (a1 - a0) * (t1 - t0);
      last_t_ = timer_ * std::round(t / timer_);
      ++edges_;
      ++next_;
    }
  }
  double sample() {
    if (edges_ > 0 && last_t_ > ref_t_) {
      speed_rpm_ = quantise(static_cast<double>(edges_) * pitch_ / (last_t_ - ref_t_) * rpm_per_rad_s, res_);
      ref_t_ = last_t_;
      edges_ = 0;
    }
    return speed_rpm_;
  }

 private:
  [[nodiscard]] double edge(long k) const {
    const auto n = static_cast<long>(error_.size());
    return (static_cast<double>(k) + error_[static_cast<std::size_t>(((k % n) + n) % n)]) * pitch_;
  }
  double pitch_, timer_, res_;
  std::vector<double> error_;
  long next_ = 0, edges_ = 0;
  double ref_t_ = 0.0, last_t_ = 0.0, speed_rpm_ = 0.0;
};

// The strain bridge: first-order low-pass, Gaussian noise and rounding at each sample.
class Bridge {
 public:
  Bridge(double bandwidth_hz, double noise_nm, double resolution_nm)
      : tau_(1.0 / (2.0 * 3.14159265358979323846 * bandwidth_hz)), noise_(noise_nm), res_(resolution_nm) {}
  void reset(double v) { y_ = v; }
  void update(double v, double dt) { y_ += (v - y_) * (1.0 - std::exp(-dt / tau_)); }
  double sample(std::mt19937_64& rng) { return quantise(y_ + noise_ * normal_(rng), res_); }

 private:
  double tau_, noise_, res_, y_ = 0.0;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

// Linear interpolation of (t_k, v_k) onto the grid times.
inline std::vector<double> to_grid(const std::vector<double>& t, const std::vector<double>& v,
                                   const std::vector<double>& grid) {
  std::vector<double> out(grid.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < grid.size(); ++i) {
    while (k + 2 < t.size() && t[k + 1] < grid[i]) ++k;
    const double a = std::clamp((grid[i] - t[k]) / (t[k + 1] - t[k]), 0.0, 1.0);
    out[i] = v[k] + a * (v[k + 1] - v[k]);
  }
  return out;
}

// Steady at the linearisation speed in the opposite contact; at t = 1 s a torque demand step to
// the linearisation's drive (TI) or coast (TO) torque through the ECU's ramp limiter. Grid rows
// from t = 0.5 s to `until_s`; `trigger` is the row at 1 s.
inline TipRun tip(const dl::twin::VehicleParams& p, int gear, bool tip_in, std::uint64_t seed = 1, double until_s = 5.0,
                  const SensorModel& sensors = {}) {
  using namespace dl::twin;
  Simulator sim(p, gear);
  const double from = tip_in ? p.linearisation.coast_torque_nm : p.linearisation.drive_torque_nm;
  const double to = tip_in ? p.linearisation.drive_torque_nm : p.linearisation.coast_torque_nm;
  sim.initialise(p.linearisation.speed_kph / 3.6, from);
  TipRun run;
  run.gear = gear;
  run.tip_in = tip_in;
  run.ratio = p.transmission.ratios[static_cast<std::size_t>(gear - 1)];
  run.final_drive = p.differential.ratio;
  run.lash_tis_deg = sim.model().total_lash_tis_rad() * 180.0 / 3.14159265358979323846;
  {
    const Model& m = sim.model();
    const double ig = m.gear_ratio(), ifd = m.final_drive(), rad_per_deg = 3.14159265358979323846 / 180.0;
    const auto series = [&](bool drive) {
      const auto k = [&](std::size_t id) { return drive ? m.lash(id).k_drive : m.lash(id).k_coast; };
      // The transmission element sits at the output plane, the hypoid at the ring; the axle
      // housing's wind-up is in series with the hypoid (the ring speed is absolute).
      const double windup = m.body_coupling() ? 1.0 / m.params().axle.windup_stiffness_nm_per_rad : 0.0;
      return rad_per_deg /
             (ig * ig / k(lash_trans) + ig * ig / k(lash_spline) + ig * ig * ifd * ifd * (1.0 / k(lash_diff) + windup));
    };
    run.k_drive_tis_nm_per_deg = series(true);
    run.k_coast_tis_nm_per_deg = series(false);
  }
  std::mt19937_64 rng(seed);
  // DBC resolutions: TransInputSpeed / TransOutputSpeed 0.25 rpm, DiffSpeed 0.1 rpm, PropShaftTorque 0.2 Nm.
  ToneWheel tis(sensors.tis_teeth, sensors.timer_s, sensors.pitch_error, 0.25, rng),
      tos(sensors.tos_teeth, sensors.timer_s, sensors.pitch_error, 0.25, rng),
      diff(sensors.diff_teeth, sensors.timer_s, sensors.pitch_error, 0.1, rng);
  Bridge bridge(sensors.bridge_bandwidth_hz, sensors.bridge_noise_nm, 0.2);
  const StateVec& x = sim.state();
  const double t_start = 0.5;
  const double h = sim.step_s();
  const auto steps_per_row = static_cast<long>(std::lround(1.0 / (grid_hz * h)));
  const auto steps_per_slot = static_cast<long>(std::lround(0.01 / h));
  const auto slot_phase = static_cast<long>(std::lround(0.0031 / h));
  tis.reset(0.0, x[dof_tis], x[vel(dof_tis)]);
  tos.reset(0.0, x[dof_tos], x[vel(dof_tos)]);
  diff.reset(0.0, x[dof_ring], x[vel(dof_ring)]);
  bridge.reset(sim.observe().prop_torque_nm);
  std::vector<double> slot_t, s_tis, s_tos, s_diff, s_prop, grid;
  for (long k = 1; sim.time_s() < until_s; ++k) {
    if (sim.time_s() >= 1.0) sim.set_torque_demand(to);
    const double t0 = sim.time_s();
    const double a_tis = x[dof_tis], a_tos = x[dof_tos], a_ring = x[dof_ring];
    sim.step();
    const double t1 = sim.time_s();
    tis.update(t0, a_tis, t1, x[dof_tis]);
    tos.update(t0, a_tos, t1, x[dof_tos]);
    diff.update(t0, a_ring, t1, x[dof_ring]);
    const Observables o = sim.observe();
    bridge.update(o.prop_torque_nm, h);
    if (k % steps_per_slot == slot_phase) {
      slot_t.push_back(t1);
      s_tis.push_back(tis.sample());
      s_tos.push_back(tos.sample());
      s_diff.push_back(diff.sample());
      s_prop.push_back(bridge.sample(rng));
    }
    if (k % steps_per_row == 0 && t1 >= t_start - 1e-9) {
      if (run.trigger == 0 && t1 >= 1.0 - 1e-9) run.trigger = grid.size();
      grid.push_back(t1);
      run.exact.tis_rpm.push_back(o.tis_rpm);
      run.exact.tos_rpm.push_back(o.tos_rpm);
      run.exact.diff_rpm.push_back(o.diff_rpm);
      run.exact.prop_nm.push_back(o.prop_torque_nm);
    }
  }
  run.measured.tis_rpm = to_grid(slot_t, s_tis, grid);
  run.measured.tos_rpm = to_grid(slot_t, s_tos, grid);
  run.measured.diff_rpm = to_grid(slot_t, s_diff, grid);
  run.measured.prop_nm = to_grid(slot_t, s_prop, grid);
  return run;
}

// The samples from the trigger on (what the pipeline hands the shuffle estimator).
inline std::vector<double> after_trigger(const std::vector<double>& v, std::size_t trigger) {
  return {v.begin() + static_cast<std::ptrdiff_t>(trigger), v.end()};
}

}  // namespace est_test
