// model.cpp — configuration and generalized forces of the twin's driveline.
#include "twin/model.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace dl::twin {

const char* dof_name(std::size_t dof) noexcept {
  static constexpr std::array<const char*, dof_count> names{
      "engine",   "piston",  "tis",  "tos",        "prop",       "diff",     "wheel_rl", "wheel_rr", "axle_pitch",
      "pp_pitch", "chassis", "body", "front_prop", "front_diff", "wheel_fl", "wheel_fr", "belt_rl",  "belt_rr"};
  return dof < dof_count ? names[dof] : "?";
}

const char* lash_name(std::size_t id) noexcept {
  static constexpr std::array<const char*, lash_count> names{"transmission", "prop_spline", "differential",
                                                             "transfer_chain", "front_differential"};
  return id < lash_count ? names[id] : "?";
}

namespace {

// Damping of an element joining inertias ja and jb (at its plane): a damping ratio of that local
// two-inertia mode.
double local_damping(double k, double zeta, double ja, double jb) {
  return 2.0 * zeta * std::sqrt(k * ja * jb / (ja + jb));
}
double local_rate(double k, double ja, double jb) { return std::sqrt(k * (ja + jb) / (ja * jb)); }

LashElement make_lash(double k, double zeta, double coast_ratio, double full_gap_rad, bool gap, double ja, double jb) {
  LashElement e;
  e.half_gap_rad = gap ? 0.5 * full_gap_rad : 0.0;
  e.k_drive = k;
  e.c_drive = local_damping(k, zeta, ja, jb);
  e.k_coast = k * coast_ratio;
  e.c_coast = local_damping(k * coast_ratio, zeta, ja, jb);
  e.has_gap = gap;
  return e;
}

}  // namespace

void Model::configure(const VehicleParams& params, int gear) {
  if (gear < 1 || gear > config::max_gears) {
    throw std::invalid_argument("gear " + std::to_string(gear) + " outside 1.." + std::to_string(config::max_gears));
  }
  p_ = params;
  gear_ = gear;
  const Effects& fx = p_.effects;
  const auto g = static_cast<std::size_t>(gear - 1);
  ig_ = p_.transmission.ratios[g];
  inv_ig_ = 1.0 / ig_;
  ifd_ = p_.differential.ratio;
  inv_ifd_ = 1.0 / ifd_;
  ifd_f_ = p_.awd.front_diff_ratio;
  inv_ifd_f_ = 1.0 / ifd_f_;
  r_ = p_.tire.rolling_radius_m;
  tis_ref_ = 0.0;
  awd_ = fx.awd_split;
  body_ = fx.body_coupling;
  slip_ = fx.tire_slip;
  torque_lag_ = fx.torque_delay && p_.engine.torque_lag_s > 0.0;
  belt_ = p_.tire.belt_inertia_fraction > 0.0;
  inv_lag_s_ = torque_lag_ ? 1.0 / p_.engine.torque_lag_s : 0.0;

  const bool asym = fx.stiffness_asymmetry;
  const bool gap = fx.lash;
  const double j_tis = p_.torque_converter.turbine_inertia_kgm2;
  const double j_tos = p_.transmission.output_inertia_kgm2;
  const double j_prop = p_.prop_shaft.inertia_kgm2;
  const double j_ring = p_.differential.ring_inertia_kgm2;
  const double j_fprop = p_.awd.front_prop_inertia_kgm2;
  const double j_fring = p_.awd.front_ring_inertia_kgm2;
  // The transmission element works at the output plane: k_out = k_tis * i^2, gap_out = gap_tis / i.
  const double k_tr_out = p_.transmission.stiffness_nm_per_deg[g] / rad_per_deg * ig_ * ig_;
  lash_[lash_trans] = make_lash(k_tr_out, p_.transmission.damping_ratio, 1.0,
                                p_.transmission.lash_deg[g] * rad_per_deg / ig_, gap, j_tis * ig_ * ig_, j_tos);
  lash_[lash_spline] = make_lash(p_.prop_shaft.stiffness_nm_per_rad, p_.prop_shaft.damping_ratio, 1.0,
                                 p_.prop_shaft.spline_lash_deg * rad_per_deg, gap, j_tos, j_prop);
  const double diff_coast = asym ? p_.differential.coast_stiffness_ratio : 1.0;
  lash_[lash_diff] = make_lash(p_.differential.stiffness_nm_per_rad, p_.differential.damping_ratio, diff_coast,
                               p_.differential.lash_deg * rad_per_deg, gap, j_prop * ifd_ * ifd_, j_ring);
  lash_[lash_chain] = make_lash(p_.awd.chain_stiffness_nm_per_rad, p_.prop_shaft.damping_ratio, 1.0,
                                p_.awd.chain_lash_deg * rad_per_deg, gap, j_tos, j_fprop);
  lash_[lash_front_diff] = make_lash(p_.awd.front_diff_stiffness_nm_per_rad, p_.differential.damping_ratio, diff_coast,
                                     p_.awd.front_diff_lash_deg * rad_per_deg, gap, j_fprop * ifd_f_ * ifd_f_, j_fring);

  local_rate_[lash_trans] = local_rate(k_tr_out, j_tis * ig_ * ig_, j_tos);
  local_rate_[lash_spline] = local_rate(p_.prop_shaft.stiffness_nm_per_rad, j_tos, j_prop);
  local_rate_[lash_diff] = local_rate(p_.differential.stiffness_nm_per_rad, j_prop * ifd_ * ifd_, j_ring);
  local_rate_[lash_chain] = local_rate(p_.awd.chain_stiffness_nm_per_rad, j_tos, j_fprop);
  local_rate_[lash_front_diff] = local_rate(p_.awd.front_diff_stiffness_nm_per_rad, j_fprop * ifd_f_ * ifd_f_, j_fring);
  const double j_rim = (1.0 - p_.tire.belt_inertia_fraction) * p_.wheel.inertia_kgm2;
  const double j_belt = p_.tire.belt_inertia_fraction * p_.wheel.inertia_kgm2;
  local_rate_[lash_count] = local_rate(p_.half_shaft.stiffness_nm_per_rad, 0.5 * j_ring, j_rim);
  local_rate_[lash_count + 1] =
      local_rate(p_.awd.front_half_shaft_stiffness_nm_per_rad, 0.5 * j_fring, p_.awd.front_wheel_inertia_kgm2);
  if (!awd_) local_rate_[lash_chain] = local_rate_[lash_front_diff] = local_rate_[lash_count + 1] = 0.0;
  k_sw_ = belt_ ? p_.tire.sidewall_stiffness_nm_per_rad : 0.0;
  c_sw_ = belt_ ? local_damping(k_sw_, p_.tire.sidewall_damping_ratio, j_rim, j_belt) : 0.0;
  // The rim also hangs on its half shaft: the sidewall's rate with that spring added on the rim
  // (an upper bound of the rim-belt mode, which is what the step-size check needs).
  local_rate_[lash_count + 2] =
      belt_ ? std::sqrt((p_.half_shaft.stiffness_nm_per_rad + k_sw_) / j_rim + k_sw_ / j_belt) : 0.0;

  const auto& dmp = p_.torque_converter.damper;
  const double damper_coast = asym ? dmp.coast_stiffness_ratio : 1.0;
  dk1_drive_ = dmp.stage1_stiffness_nm_per_deg / rad_per_deg;
  dk2_drive_ = dmp.stage2_stiffness_nm_per_deg / rad_per_deg;
  dk1_coast_ = dk1_drive_ * damper_coast;
  dk2_coast_ = dk2_drive_ * damper_coast;
  d_angle1_ = dmp.stage1_angle_deg * rad_per_deg;
  d_c_ = dmp.damping_beta_s * dk1_drive_;

  // Capacity 1/K^2 (Nm/rpm^2); the coupling point (ratio 1) carries no torque.
  const Curve& k = p_.torque_converter.k_factor;
  capacity_ = Curve{};
  capacity_.n = std::min(k.n, Curve::capacity - 1) + 1;
  for (std::size_t i = 0; i + 1 < capacity_.n; ++i) {
    capacity_.x[i] = k.x[i];
    capacity_.y[i] = 1.0 / (k.y[i] * k.y[i]);
  }
  capacity_.x[capacity_.n - 1] = 1.0;
  capacity_.y[capacity_.n - 1] = 0.0;

  k_hs_ = p_.half_shaft.stiffness_nm_per_rad;
  // With the belt on, the shaft keeps the damper coefficient of the lumped wheel (a property of the
  // shaft, not of how the wheel is modelled).
  c_hs_ = local_damping(k_hs_, p_.half_shaft.damping_ratio, 0.5 * j_ring, p_.wheel.inertia_kgm2);
  k_fhs_ = p_.awd.front_half_shaft_stiffness_nm_per_rad;
  c_fhs_ = local_damping(k_fhs_, p_.half_shaft.damping_ratio, 0.5 * j_fring, p_.awd.front_wheel_inertia_kgm2);
  drag_in_ = p_.transmission.input_drag_nms_per_rad;
  drag_out_ = p_.transmission.output_drag_nms_per_rad;
  drag_prop_ = p_.prop_shaft.drag_nms_per_rad;

  kc_ = p_.tire.carcass_stiffness_n_per_m;
  dc_ = p_.tire.carcass_damping_ns_per_m;
  cx_ = p_.tire.slip_stiffness_n;
  vmin_ = p_.tire.min_speed_mps;
  m_body_ = p_.body.mass_kg + (fx.payload_mass ? p_.payload.mass_kg : 0.0);
  // Free-rolling front wheels (2WD) only add their rolling inertia to the chassis.
  m_chassis_ = p_.vehicle.mass_kg - p_.body.mass_kg + (awd_ ? 0.0 : 2.0 * p_.awd.front_wheel_inertia_kgm2 / (r_ * r_));
  f0_ = p_.vehicle.road_load_f0_n;
  f1_ = p_.vehicle.road_load_f1_n_per_mps;
  f2_ = p_.vehicle.road_load_f2_n_per_mps2;
  k_bm_ = p_.body.mount_stiffness_n_per_m;
  c_bm_ = p_.body.mount_damping_ns_per_m;
  k_ax_ = p_.axle.windup_stiffness_nm_per_rad;
  c_ax_ = p_.axle.windup_damping_nms_per_rad;
  l_ax_ = p_.axle.lever_arm_m;
  j_ax_ = p_.axle.pitch_inertia_kgm2;
  k_pp_ = p_.powerplant.mount_stiffness_nm_per_rad;
  c_pp_ = p_.powerplant.mount_damping_nms_per_rad;
  l_pp_ = p_.powerplant.lever_arm_m;
  j_pp_ = p_.powerplant.pitch_inertia_kgm2;
  nose_ = p_.powerplant.nose_lever_ratio;
  set_inertias();

  const double road = ig_ * ifd_;
  to_tis_ = {1.0, 1.0,       1.0,       ig_, ig_,          road,         road,         road, road,
             1.0, road / r_, road / r_, ig_, ig_ * ifd_f_, ig_ * ifd_f_, ig_ * ifd_f_, road, road};
}

void Model::set_inertias() {
  StateVec e;
  e.fill(1.0);
  e[vel(dof_engine)] = p_.engine.inertia_kgm2;
  e[vel(dof_piston)] = p_.torque_converter.piston_inertia_kgm2;
  e[vel(dof_tis)] = p_.torque_converter.turbine_inertia_kgm2;
  e[vel(dof_tos)] = p_.transmission.output_inertia_kgm2;
  e[vel(dof_prop)] = p_.prop_shaft.inertia_kgm2;
  e[vel(dof_ring)] = p_.differential.ring_inertia_kgm2;
  e[vel(dof_wheel_rl)] = p_.wheel.inertia_kgm2;
  e[vel(dof_wheel_rr)] = p_.wheel.inertia_kgm2;
  if (belt_) {
    const double j_belt = p_.tire.belt_inertia_fraction * p_.wheel.inertia_kgm2;
    e[vel(dof_wheel_rl)] = e[vel(dof_wheel_rr)] = p_.wheel.inertia_kgm2 - j_belt;
    e[vel(dof_belt_rl)] = e[vel(dof_belt_rr)] = j_belt;
  }
  if (body_) {
    e[vel(dof_axle_pitch)] = j_ax_;
    e[vel(dof_pp_pitch)] = j_pp_;
    e[vel(dof_chassis)] = m_chassis_;
    e[vel(dof_body)] = m_body_;
  } else {
    e[vel(dof_chassis)] = m_chassis_ + m_body_;
    e[vel(dof_body)] = m_chassis_ + m_body_;
  }
  if (awd_) {
    e[vel(dof_front_prop)] = p_.awd.front_prop_inertia_kgm2;
    e[vel(dof_front_ring)] = p_.awd.front_ring_inertia_kgm2;
    e[vel(dof_wheel_fl)] = p_.awd.front_wheel_inertia_kgm2;
    e[vel(dof_wheel_fr)] = p_.awd.front_wheel_inertia_kgm2;
  }
  e_slipping_ = e;
  e_locked_ = e;
  e_locked_[vel(dof_engine)] = e[vel(dof_engine)] + e[vel(dof_piston)];
  e_locked_[vel(dof_piston)] = e_locked_[vel(dof_engine)];
  for (std::size_t i = 0; i < state_count; ++i) {
    inv_e_locked_[i] = 1.0 / e_locked_[i];
    inv_e_slipping_[i] = 1.0 / e_slipping_[i];
  }
}

double Model::damper_spring(double d) const noexcept {
  const bool drive = d >= 0.0;
  const double a = std::abs(d);
  const double k1 = drive ? dk1_drive_ : dk1_coast_;
  const double k2 = drive ? dk2_drive_ : dk2_coast_;
  const double t = a <= d_angle1_ ? k1 * a : k1 * d_angle1_ + k2 * (a - d_angle1_);
  return drive ? t : -t;
}

double Model::damper_spring_inverse(double torque) const noexcept {
  const bool drive = torque >= 0.0;
  const double a = std::abs(torque);
  const double k1 = drive ? dk1_drive_ : dk1_coast_;
  const double k2 = drive ? dk2_drive_ : dk2_coast_;
  const double t1 = k1 * d_angle1_;
  const double d = a <= t1 ? a / k1 : d_angle1_ + (a - t1) / k2;
  return drive ? d : -d;
}

void Model::fluid_coupling(double w_pump, double w_turbine, double& t_pump, double& t_turbine) const noexcept {
  const double wp = std::max(w_pump, 0.0);
  const double wt = std::max(w_turbine, 0.0);
  if (wp >= wt) {
    if (wp < 1e-6) {
      t_pump = t_turbine = 0.0;
      return;
    }
    const double sr = wt / wp;
    const double n_rpm = wp * rpm_per_rad_s;
    t_pump = capacity_(sr) * n_rpm * n_rpm;
    t_turbine = p_.torque_converter.torque_ratio(sr) * t_pump;
  } else {
    // Overrun: the turbine drives the pump through the reversed flow, no torque multiplication.
    const double sr = wp / wt;
    const double n_rpm = wt * rpm_per_rad_s;
    t_pump = -p_.torque_converter.overrun_capacity_ratio * capacity_(sr) * n_rpm * n_rpm;
    t_turbine = t_pump;
  }
}

// First-order tire: the carcass spring (kc, dc) in series with the contact-patch slip, whose
// damping C_x/|v| falls with speed (linear slip model with relaxation length C_x/kc).
void Model::tire(double xc, double w_wheel, double v, double cs, double& force, double& rate) const noexcept {
  const double v_rel = r_ * w_wheel - v;
  if (slip_) {
    rate = (cs * v_rel - kc_ * xc) / (cs + dc_);
  } else {
    rate = v_rel;
  }
  force = kc_ * xc + dc_ * rate;
}

void Model::forces(double t_s, const StateVec& x, const StepInputs& in, StateVec& f, ModelProbe* probe) const noexcept {
  const double* q = x.data();
  const double* v = x.data() + dof_count;
  for (std::size_t i = 0; i < dof_count; ++i) f[i] = v[i];

  const double cmd = in.command_at(t_s);
  double t_eng = cmd;
  if (torque_lag_) {
    t_eng = x[st_engine_torque];
    f[st_engine_torque] = (cmd - t_eng) * inv_lag_s_;
  } else {
    f[st_engine_torque] = 0.0;
  }
  double t_pump = 0.0, t_turb = 0.0;
  fluid_coupling(v[dof_engine], v[dof_tis], t_pump, t_turb);
  const double t_dmp =
      damper_spring(q[dof_piston] - q[dof_tis]) + d_c_ * (v[dof_piston] - v[dof_tis]) + in.hysteresis_nm;
  const double f_pair = t_eng - t_pump - t_dmp;
  if (in.clutch == ClutchMode::locked) {
    f[vel(dof_engine)] = f_pair;
    f[vel(dof_piston)] = f_pair;
  } else {
    f[vel(dof_engine)] = t_eng - t_pump - in.clutch_torque_nm;
    f[vel(dof_piston)] = in.clutch_torque_nm - t_dmp;
  }

  const double t_tr = contact_torque(lash_[lash_trans], (q[dof_tis] - tis_ref_) * inv_ig_ - q[dof_tos],
                                     v[dof_tis] * inv_ig_ - v[dof_tos]);
  f[vel(dof_tis)] = t_dmp + t_turb - t_tr * inv_ig_ - drag_in_ * v[dof_tis];
  const double t_sp = contact_torque(lash_[lash_spline], q[dof_tos] - q[dof_prop], v[dof_tos] - v[dof_prop]);
  const double t_ch =
      awd_ ? contact_torque(lash_[lash_chain], q[dof_tos] - q[dof_front_prop], v[dof_tos] - v[dof_front_prop]) : 0.0;
  f[vel(dof_tos)] = t_tr - t_sp - t_ch - drag_out_ * v[dof_tos];

  // The ring turns relative to the axle housing, so the mesh torque winds the housing up.
  const double housing = body_ ? q[dof_axle_pitch] : 0.0;
  const double w_housing = body_ ? v[dof_axle_pitch] : 0.0;
  const double t_df = contact_torque(lash_[lash_diff], q[dof_prop] * inv_ifd_ - (q[dof_ring] - housing),
                                     v[dof_prop] * inv_ifd_ - (v[dof_ring] - w_housing));
  f[vel(dof_prop)] = t_sp - t_df * inv_ifd_ - drag_prop_ * v[dof_prop];
  const double t_hl = k_hs_ * (q[dof_ring] - q[dof_wheel_rl]) + c_hs_ * (v[dof_ring] - v[dof_wheel_rl]);
  const double t_hr = k_hs_ * (q[dof_ring] - q[dof_wheel_rr]) + c_hs_ * (v[dof_ring] - v[dof_wheel_rr]);
  f[vel(dof_ring)] = t_df - t_hl - t_hr;

  const double v_c = v[dof_chassis];
  const double cs = slip_ ? cx_ / std::max(std::abs(v_c), vmin_) : 0.0;
  double f_rl = 0.0, f_rr = 0.0;
  if (belt_) {
    const double t_sl = k_sw_ * (q[dof_wheel_rl] - q[dof_belt_rl]) + c_sw_ * (v[dof_wheel_rl] - v[dof_belt_rl]);
    const double t_sr = k_sw_ * (q[dof_wheel_rr] - q[dof_belt_rr]) + c_sw_ * (v[dof_wheel_rr] - v[dof_belt_rr]);
    tire(x[st_tire_rl], v[dof_belt_rl], v_c, cs, f_rl, f[st_tire_rl]);
    tire(x[st_tire_rr], v[dof_belt_rr], v_c, cs, f_rr, f[st_tire_rr]);
    f[vel(dof_wheel_rl)] = t_hl - t_sl;
    f[vel(dof_wheel_rr)] = t_hr - t_sr;
    f[vel(dof_belt_rl)] = t_sl - r_ * f_rl;
    f[vel(dof_belt_rr)] = t_sr - r_ * f_rr;
  } else {
    tire(x[st_tire_rl], v[dof_wheel_rl], v_c, cs, f_rl, f[st_tire_rl]);
    tire(x[st_tire_rr], v[dof_wheel_rr], v_c, cs, f_rr, f[st_tire_rr]);
    f[vel(dof_wheel_rl)] = t_hl - r_ * f_rl;
    f[vel(dof_wheel_rr)] = t_hr - r_ * f_rr;
    f[vel(dof_belt_rl)] = f[vel(dof_belt_rr)] = 0.0;
  }
  double f_tires = f_rl + f_rr;

  double t_fd = 0.0;
  if (awd_) {
    t_fd = contact_torque(lash_[lash_front_diff], q[dof_front_prop] * inv_ifd_f_ - q[dof_front_ring],
                          v[dof_front_prop] * inv_ifd_f_ - v[dof_front_ring]);
    f[vel(dof_front_prop)] = t_ch - t_fd * inv_ifd_f_;
    const double t_fl = k_fhs_ * (q[dof_front_ring] - q[dof_wheel_fl]) + c_fhs_ * (v[dof_front_ring] - v[dof_wheel_fl]);
    const double t_fr = k_fhs_ * (q[dof_front_ring] - q[dof_wheel_fr]) + c_fhs_ * (v[dof_front_ring] - v[dof_wheel_fr]);
    f[vel(dof_front_ring)] = t_fd - t_fl - t_fr;
    double f_fl = 0.0, f_fr = 0.0;
    tire(x[st_tire_fl], v[dof_wheel_fl], v_c, cs, f_fl, f[st_tire_fl]);
    tire(x[st_tire_fr], v[dof_wheel_fr], v_c, cs, f_fr, f[st_tire_fr]);
    f[vel(dof_wheel_fl)] = t_fl - r_ * f_fl;
    f[vel(dof_wheel_fr)] = t_fr - r_ * f_fr;
    f_tires += f_fl + f_fr;
  } else {
    f[vel(dof_front_prop)] = f[vel(dof_front_ring)] = f[vel(dof_wheel_fl)] = f[vel(dof_wheel_fr)] = 0.0;
    f[st_tire_fl] = f[st_tire_fr] = 0.0;
  }

  const double sin_grade = in.sin_grade;
  const double f_road = f0_ * std::clamp(v_c / 0.5, -1.0, 1.0) + f1_ * v_c + f2_ * v_c * std::abs(v_c);
  double f_mount = 0.0, f_pitch = 0.0;
  if (body_) {
    const double t_windup = -(k_ax_ * q[dof_axle_pitch] + c_ax_ * v[dof_axle_pitch]);  // > 0 in drive
    const double f_axle = t_windup - t_df;
    const double f_pp = nose_ * t_windup - k_pp_ * q[dof_pp_pitch] - c_pp_ * v[dof_pp_pitch];
    f[vel(dof_axle_pitch)] = f_axle;
    f[vel(dof_pp_pitch)] = f_pp;
    // Recoil of each pitching assembly, (J/l) * angular acceleration = generalized force / l.
    f_pitch = -f_axle / l_ax_ + f_pp / l_pp_;
    f_mount = k_bm_ * (q[dof_chassis] - q[dof_body]) + c_bm_ * (v_c - v[dof_body]);
    f[vel(dof_chassis)] = f_tires - f_road - f_mount - m_chassis_ * gravity_mps2 * sin_grade + f_pitch;
    f[vel(dof_body)] = f_mount - m_body_ * gravity_mps2 * sin_grade;
  } else {
    f[vel(dof_axle_pitch)] = f[vel(dof_pp_pitch)] = 0.0;
    const double f_vehicle = f_tires - f_road - (m_chassis_ + m_body_) * gravity_mps2 * sin_grade;
    f[vel(dof_chassis)] = f_vehicle;
    f[vel(dof_body)] = f_vehicle;
  }

  if (probe != nullptr) {
    probe->engine_torque_nm = t_eng;
    probe->pump_torque_nm = t_pump;
    probe->turbine_torque_nm = t_turb;
    probe->damper_torque_nm = t_dmp;
    probe->trans_torque_nm = t_tr;
    probe->prop_torque_nm = t_sp;
    probe->diff_torque_nm = t_df;
    probe->half_shaft_torque_nm = t_hl + t_hr;
    probe->chain_torque_nm = t_ch;
    probe->front_diff_torque_nm = t_fd;
    probe->tire_force_n = f_tires;
    probe->body_mount_force_n = f_mount;
    probe->pitch_force_n = f_pitch;
    const double j_pd = p_.torque_converter.piston_inertia_kgm2;
    probe->locked_clutch_demand_nm = j_pd * f_pair / (p_.engine.inertia_kgm2 + j_pd) + t_dmp;
  }
}

double Model::locked_clutch_demand(double t_s, const StateVec& x, const StepInputs& in) const noexcept {
  const double t_eng = torque_lag_ ? x[st_engine_torque] : in.command_at(t_s);
  double t_pump = 0.0, t_turb = 0.0;
  fluid_coupling(x[vel(dof_engine)], x[vel(dof_tis)], t_pump, t_turb);
  const double t_dmp =
      damper_spring(x[dof_piston] - x[dof_tis]) + d_c_ * (x[vel(dof_piston)] - x[vel(dof_tis)]) + in.hysteresis_nm;
  const double j_pd = p_.torque_converter.piston_inertia_kgm2;
  return j_pd * (t_eng - t_pump - t_dmp) / (p_.engine.inertia_kgm2 + j_pd) + t_dmp;
}

void Model::lash_deflection(std::size_t id, const StateVec& x, double& d, double& w) const noexcept {
  const double* q = x.data();
  const double* v = x.data() + dof_count;
  switch (id) {
    case lash_trans:
      d = (q[dof_tis] - tis_ref_) * inv_ig_ - q[dof_tos];
      w = v[dof_tis] * inv_ig_ - v[dof_tos];
      break;
    case lash_spline:
      d = q[dof_tos] - q[dof_prop];
      w = v[dof_tos] - v[dof_prop];
      break;
    case lash_diff: {
      const double h = body_ ? q[dof_axle_pitch] : 0.0;
      const double wh = body_ ? v[dof_axle_pitch] : 0.0;
      d = q[dof_prop] * inv_ifd_ - (q[dof_ring] - h);
      w = v[dof_prop] * inv_ifd_ - (v[dof_ring] - wh);
      break;
    }
    case lash_chain:
      d = q[dof_tos] - q[dof_front_prop];
      w = v[dof_tos] - v[dof_front_prop];
      break;
    case lash_front_diff:
      d = q[dof_front_prop] * inv_ifd_f_ - q[dof_front_ring];
      w = v[dof_front_prop] * inv_ifd_f_ - v[dof_front_ring];
      break;
    default:
      d = w = 0.0;
      break;
  }
}

double Model::fastest_local_rate(const char** element) const noexcept {
  std::size_t best = 0;
  for (std::size_t i = 1; i < local_rate_.size(); ++i) {
    if (local_rate_[i] > local_rate_[best]) best = i;
  }
  if (element != nullptr) {
    static constexpr std::array<const char*, 3> shafts{"half_shaft", "front_half_shaft", "tire_sidewall"};
    *element = best < lash_count ? lash_name(best) : shafts[best - lash_count];
  }
  return local_rate_[best];
}

double Model::total_lash_tis_rad() const noexcept {
  return 2.0 * (lash_[lash_trans].half_gap_rad * ig_ + lash_[lash_spline].half_gap_rad * ig_ +
                lash_[lash_diff].half_gap_rad * ig_ * ifd_);
}

double Model::torque_map_nm(double pedal, double engine_rpm) const noexcept {
  const double drag = p_.engine.drag_torque(engine_rpm);
  const double full = p_.engine.max_torque(engine_rpm);
  return drag + std::clamp(pedal, 0.0, 1.0) * (full - drag);
}

StateVec Model::quasi_static(double speed_mps, double engine_torque_nm) const noexcept {
  StateVec x{};
  double* q = x.data();
  double* v = x.data() + dof_count;
  const double t_out = engine_torque_nm * ig_;
  const double cs = cx_ / std::max(std::abs(speed_mps), vmin_);
  // Tire force per tire and the output-shaft speed. With 4WD locked the split between the axles
  // follows from the tires: the wheel speeds are tied to the output shaft, so each tire slips as
  // its axle's ratio dictates and carries cs times that slip (equal ratios: equal shares).
  double f_rear = 0.0, f_front = 0.0, w_tos = 0.0;
  if (!awd_) {
    f_rear = 0.5 * t_out * ifd_ / r_;
    w_tos = (speed_mps + (slip_ ? f_rear / cs : 0.0)) / r_ * ifd_;
  } else if (slip_) {
    w_tos = (t_out / (2.0 * r_ * cs) + speed_mps * (inv_ifd_ + inv_ifd_f_)) /
            (r_ * (inv_ifd_ * inv_ifd_ + inv_ifd_f_ * inv_ifd_f_));
    f_rear = cs * (r_ * w_tos * inv_ifd_ - speed_mps);
    f_front = cs * (r_ * w_tos * inv_ifd_f_ - speed_mps);
  } else {
    f_rear = f_front = 0.5 * t_out / (r_ * (inv_ifd_ + inv_ifd_f_));
    w_tos = speed_mps / r_ * ifd_;
  }
  const double t_half = f_rear * r_;
  const double t_ring = 2.0 * t_half;
  const double t_spline = t_ring * inv_ifd_;

  q[dof_ring] = t_half / k_hs_;
  const double housing = body_ ? -t_ring / k_ax_ : 0.0;
  q[dof_axle_pitch] = housing;
  q[dof_pp_pitch] = body_ ? nose_ * t_ring / k_pp_ : 0.0;
  q[dof_prop] = ifd_ * (static_deflection(lash_[lash_diff], t_ring) + q[dof_ring] - housing);
  q[dof_tos] = q[dof_prop] + static_deflection(lash_[lash_spline], t_spline);
  q[dof_tis] = tis_ref_ + ig_ * (static_deflection(lash_[lash_trans], t_out) + q[dof_tos]);
  q[dof_piston] = q[dof_tis] + damper_spring_inverse(engine_torque_nm);
  q[dof_engine] = q[dof_piston];
  x[st_tire_rl] = x[st_tire_rr] = f_rear / kc_;
  if (belt_) q[dof_belt_rl] = q[dof_belt_rr] = -t_half / k_sw_;

  v[dof_prop] = v[dof_tos] = w_tos;
  v[dof_wheel_rl] = v[dof_wheel_rr] = v[dof_ring] = w_tos * inv_ifd_;
  if (belt_) v[dof_belt_rl] = v[dof_belt_rr] = v[dof_wheel_rl];
  v[dof_tis] = v[dof_piston] = v[dof_engine] = w_tos * ig_;
  v[dof_chassis] = v[dof_body] = speed_mps;
  if (awd_) {
    const double t_front_half = f_front * r_;
    const double t_front_ring = 2.0 * t_front_half;
    q[dof_front_prop] = q[dof_tos] - static_deflection(lash_[lash_chain], t_front_ring * inv_ifd_f_);
    q[dof_front_ring] = q[dof_front_prop] * inv_ifd_f_ - static_deflection(lash_[lash_front_diff], t_front_ring);
    q[dof_wheel_fl] = q[dof_wheel_fr] = q[dof_front_ring] - t_front_half / k_fhs_;
    v[dof_front_prop] = w_tos;
    v[dof_front_ring] = v[dof_wheel_fl] = v[dof_wheel_fr] = w_tos * inv_ifd_f_;
    x[st_tire_fl] = x[st_tire_fr] = f_front / kc_;
  }
  x[st_engine_torque] = engine_torque_nm;
  return x;
}

}  // namespace dl::twin
