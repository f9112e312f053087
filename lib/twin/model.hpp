// model.hpp — the lumped-parameter driveline of the digital twin (dissertation Ch. 5).
//
// Design note. The driveline is a chain of rotating inertias joined by springs, lash elements
// and a torque converter, driving a vehicle that is two masses (chassis and body) plus two
// pitching assemblies:
//
//   engine ─┬─ lock-up clutch ── piston ── damper (2 stages + hysteresis) ─┬─ turbine/TIS
//           └───────────── fluid coupling (K-factor, torque ratio) ────────┘
//   TIS ── transmission (ratio, per-gear stiffness, lash) ── TOS ── spline lash + prop ── pinion
//   pinion ── hypoid (lash, drive/coast stiffness; reacts on the axle housing) ── ring
//   ring ── 2 half shafts ── 2 wheels ── tire carcass + slip ── chassis ── body mounts ── body
//   TOS ── [4WD] chain lash ── front prop ── front hypoid ── front ring ── 2 front wheels ── tires
//
// A finer tire is a model-form option, not an effect (tire.belt_inertia_fraction > 0): each rear
// wheel splits into the rim (hub, rotor, rim and the sidewall's inner half: where the ABS ring
// turns) and the belt (tread ring), joined by the sidewall's torsional spring, and the contact
// patch acts on the belt (the rigid-ring tire model). At 0 both are one inertia and the belt DOFs
// stay idle at rest, so the lumped twin integrates exactly as before. It exists so that
// `explain` can be shown a recording from a finer driveline than the one it fits (issue 10's
// model-form control); nothing in the analysis path knows of it.
//
// Axle housing pitch (leaf-spring wind-up, ~41 Hz) is in series with the hypoid: the ring angle
// is measured relative to the housing, so the mesh torque winds the housing up. The powerplant
// pitch (~11 Hz) is driven by the wind-up torque through the prop-shaft plunge lever of Eq. 13.
// Each pitching assembly pushes the chassis with its recoil, (J/l) * angular acceleration (the
// dissertation's box D: reaction torque ∝ pitch inertia × angular acceleration, over its lever
// arm, Eq. 12–13); that is zero on average, so it shakes the vehicle without propelling it.
//
// The equations are written as generalized forces, E xdot = F(t, x), with E diagonal (1 for
// positions and first-order states, the inertia or mass for velocities). A locked lock-up clutch
// gives engine and piston the same row (force and inertia of the pair), which makes them move as
// one rigid body without changing the state layout. The integrator divides by E; the modal
// analysis hands (dF/dx, E) to Eigen's generalized eigen-solver.
//
// Units: rad, rad/s, m, m/s, N, Nm; each angle on its own shaft.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "twin/contact.hpp"
#include "twin/params.hpp"

namespace dl::twin {

// Second-order degrees of freedom.
enum Dof : std::size_t {
  dof_engine,
  dof_piston,
  dof_tis,
  dof_tos,
  dof_prop,
  dof_ring,
  dof_wheel_rl,
  dof_wheel_rr,
  dof_axle_pitch,
  dof_pp_pitch,
  dof_chassis,
  dof_body,
  dof_front_prop,
  dof_front_ring,
  dof_wheel_fl,
  dof_wheel_fr,
  dof_belt_rl,  // tire belts of the rear wheels (idle unless tire.belt_inertia_fraction > 0)
  dof_belt_rr,
  dof_count
};

// State layout: positions [0, dof_count), velocities [dof_count, 2 dof_count), then these.
enum FirstOrderState : std::size_t {
  st_tire_rl = 2 * dof_count,  // tire carcass deflections (m)
  st_tire_rr,
  st_tire_fl,
  st_tire_fr,
  st_engine_torque,  // delivered engine torque (Nm), when the torque lag is on
  state_count
};

inline constexpr std::size_t vel(std::size_t dof) noexcept { return dof_count + dof; }

using StateVec = std::array<double, state_count>;

[[nodiscard]] const char* dof_name(std::size_t dof) noexcept;

enum class ClutchMode : std::uint8_t { locked, slipping };

// Inputs held over one integration step. The engine torque command is a ramp in time so that
// the ECU's 10 ms staircase reaches the plant as the ramp it stands for.
struct StepInputs {
  double cmd_start_nm = 0.0;
  double cmd_slope_nm_per_s = 0.0;
  double cmd_t0_s = 0.0;
  ClutchMode clutch = ClutchMode::locked;
  double clutch_torque_nm = 0.0;  // slipping: transmitted friction torque (signed)
  double hysteresis_nm = 0.0;     // damper friction torque (frozen over the step)
  double grade_rad = 0.0;
  double sin_grade = 0.0;  // sin(grade_rad), computed once per step
  [[nodiscard]] double command_at(double t_s) const noexcept {
    return cmd_start_nm + cmd_slope_nm_per_s * (t_s - cmd_t0_s);
  }
};

// Internal torques of one evaluation, for observation (not needed to integrate).
struct ModelProbe {
  double engine_torque_nm = 0.0;
  double pump_torque_nm = 0.0;
  double turbine_torque_nm = 0.0;
  double damper_torque_nm = 0.0;
  double trans_torque_nm = 0.0;       // output plane
  double prop_torque_nm = 0.0;        // spline/prop element
  double diff_torque_nm = 0.0;        // ring plane
  double half_shaft_torque_nm = 0.0;  // sum of the rear pair
  double chain_torque_nm = 0.0;
  double front_diff_torque_nm = 0.0;
  double tire_force_n = 0.0;  // sum over driven tires
  double body_mount_force_n = 0.0;
  double pitch_force_n = 0.0;            // recoil of the two pitching assemblies on the chassis
  double locked_clutch_demand_nm = 0.0;  // torque the locked clutch must carry
};

// The lash elements, in driveline order.
enum LashId : std::size_t { lash_trans, lash_spline, lash_diff, lash_chain, lash_front_diff, lash_count };
[[nodiscard]] const char* lash_name(std::size_t id) noexcept;

class Model {
 public:
  // Computes every per-gear constant. gear is 1..config::max_gears. Throws std::invalid_argument otherwise.
  void configure(const VehicleParams& params, int gear);

  // Generalized forces F(t, x). `probe` may be null.
  void forces(double t_s, const StateVec& x, const StepInputs& in, StateVec& f, ModelProbe* probe) const noexcept;
  // The torque a locked lock-up clutch would have to carry in state x (cheap; for the stick/slip
  // decision between steps).
  [[nodiscard]] double locked_clutch_demand(double t_s, const StateVec& x, const StepInputs& in) const noexcept;
  // 1/E for the given clutch mode.
  [[nodiscard]] const StateVec& inverse_inertia(ClutchMode mode) const noexcept {
    return mode == ClutchMode::locked ? inv_e_locked_ : inv_e_slipping_;
  }
  [[nodiscard]] const StateVec& inertia(ClutchMode mode) const noexcept {
    return mode == ClutchMode::locked ? e_locked_ : e_slipping_;
  }

  // A state that carries `engine_torque_nm` through the locked driveline at vehicle speed
  // `speed_mps`, quasi-statically (every element at its static deflection, no acceleration).
  [[nodiscard]] StateVec quasi_static(double speed_mps, double engine_torque_nm) const noexcept;

  // Turbine angle (TIS plane, rad) at which the gear train of the current gear sits at its gap
  // centre with the output shaft at zero. A shift re-meshes the gear train without moving the
  // turbine: the turbine angle stays continuous (its tone wheel counts the teeth that really
  // pass), only this reference moves. configure() resets it to 0.
  void set_trans_reference(double tis_rad) noexcept { tis_ref_ = tis_rad; }
  [[nodiscard]] double trans_reference() const noexcept { return tis_ref_; }

  // Relative angle and rate across a lash element (its own plane).
  void lash_deflection(std::size_t id, const StateVec& x, double& d, double& w) const noexcept;
  [[nodiscard]] const LashElement& lash(std::size_t id) const noexcept { return lash_[id]; }
  // Relative angle across the lock-up damper (piston - turbine).
  [[nodiscard]] static double damper_deflection(const StateVec& x) noexcept { return x[dof_piston] - x[dof_tis]; }

  // Ratios from a DOF's shaft to the TIS plane (angle_tis = angle_dof * ratio); translational
  // DOFs use the rolling radius (x / r * overall ratio).
  [[nodiscard]] double tis_ratio(std::size_t dof) const noexcept { return to_tis_[dof]; }

  // The fastest local mode of the configured driveline (rad/s) and the element it belongs to.
  // The fixed-step RK4 needs step * rate well below its stability limit of 2.8.
  [[nodiscard]] double fastest_local_rate(const char** element) const noexcept;

  [[nodiscard]] int gear() const noexcept { return gear_; }
  [[nodiscard]] double gear_ratio() const noexcept { return ig_; }
  [[nodiscard]] double final_drive() const noexcept { return ifd_; }
  [[nodiscard]] double rolling_radius_m() const noexcept { return r_; }
  [[nodiscard]] bool awd() const noexcept { return awd_; }
  [[nodiscard]] bool body_coupling() const noexcept { return body_; }
  [[nodiscard]] bool tire_belt() const noexcept { return belt_; }
  // Total lash of the rear path reflected to the TIS plane (rad).
  [[nodiscard]] double total_lash_tis_rad() const noexcept;
  [[nodiscard]] const VehicleParams& params() const noexcept { return p_; }

  // Engine speed (rpm) -> torque for a pedal in [0, 1] through the torque map.
  [[nodiscard]] double torque_map_nm(double pedal, double engine_rpm) const noexcept;

 private:
  void fluid_coupling(double w_pump, double w_turbine, double& t_pump, double& t_turbine) const noexcept;
  [[nodiscard]] double damper_spring(double d) const noexcept;
  [[nodiscard]] double damper_spring_inverse(double torque) const noexcept;
  // cs: slip damping C_x / max(|v|, v_min) of this evaluation (shared by all tires).
  void tire(double xc, double w_wheel, double v, double cs, double& force, double& rate) const noexcept;
  void set_inertias();

  VehicleParams p_{};
  int gear_ = 3;
  double ig_ = 1.0, inv_ig_ = 1.0, ifd_ = 1.0, inv_ifd_ = 1.0, ifd_f_ = 1.0, inv_ifd_f_ = 1.0;
  double r_ = 0.4;
  double tis_ref_ = 0.0;
  bool awd_ = false, body_ = true, slip_ = true, torque_lag_ = true, belt_ = false;
  double inv_lag_s_ = 0.0;
  std::array<LashElement, lash_count> lash_{};
  // lash elements, half shafts, front half shafts, tire sidewalls
  std::array<double, lash_count + 3> local_rate_{};
  // damper
  double dk1_drive_ = 0.0, dk1_coast_ = 0.0, dk2_drive_ = 0.0, dk2_coast_ = 0.0, d_angle1_ = 0.0, d_c_ = 0.0;
  Curve capacity_{};  // 1/K^2 in Nm/rpm^2 vs speed ratio, ending at (1, 0)
  // shafts and losses
  double k_hs_ = 0.0, c_hs_ = 0.0, k_fhs_ = 0.0, c_fhs_ = 0.0;
  double k_sw_ = 0.0, c_sw_ = 0.0;  // rear tire sidewalls (rim to belt), when the belt is on
  double drag_in_ = 0.0, drag_out_ = 0.0, drag_prop_ = 0.0;
  // tires and vehicle
  double kc_ = 0.0, dc_ = 0.0, cx_ = 0.0, vmin_ = 1.0;
  double m_chassis_ = 0.0, m_body_ = 0.0;
  double f0_ = 0.0, f1_ = 0.0, f2_ = 0.0;
  double k_bm_ = 0.0, c_bm_ = 0.0;
  double k_ax_ = 0.0, c_ax_ = 0.0, l_ax_ = 1.0, k_pp_ = 0.0, c_pp_ = 0.0, l_pp_ = 1.0, nose_ = 0.0;
  double j_ax_ = 1.0, j_pp_ = 1.0;
  StateVec e_locked_{}, e_slipping_{}, inv_e_locked_{}, inv_e_slipping_{};
  std::array<double, dof_count> to_tis_{};
};

inline constexpr double rad_per_deg = 0.017453292519943295;
inline constexpr double rpm_per_rad_s = 9.549296585513721;
inline constexpr double gravity_mps2 = 9.80665;

}  // namespace dl::twin
