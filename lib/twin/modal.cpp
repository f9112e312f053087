// modal.cpp — Jacobian of the twin's forces, generalized eigen-solution, mode identification.
#include "twin/modal.hpp"

#include "twin/simulator.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <complex>
#include <stdexcept>

namespace dl::twin {

namespace {

constexpr double two_pi = 6.283185307179586;

bool dof_active(const Model& m, std::size_t dof) {
  if (dof == dof_belt_rl || dof == dof_belt_rr) return m.tire_belt();
  if (dof >= dof_front_prop) return m.awd();
  if (dof == dof_axle_pitch || dof == dof_pp_pitch || dof == dof_body) return m.body_coupling();
  return true;
}

// The central finite-difference Jacobian of the force function at lin.x0, with the damper's
// friction entering by its small-amplitude tangent (see linearise()).
void jacobian(const VehicleParams& params, const StepInputs& in, Linearisation& lin) {
  // The simulator integrates the damper's friction as a torque it updates between steps by the
  // Dahl law dT/dθ = σ (1 - T/T_max sgn dθ). A small oscillation settles into a loop centred on
  // T = 0 (from any start, the loop's centre decays by e^(-2σa/T_max) per half cycle), where the
  // tangent is σ in both directions: the friction is a spring σ in parallel with the damper.
  // Its loop area grows as a³, faster than the elastic energy (a²), so at small amplitude it
  // adds no equivalent viscous damping. The tangent enters through the very force function.
  const auto& dmp = params.torque_converter.damper;
  const double sigma_nm_per_rad = params.effects.damper_hysteresis && dmp.hysteresis_torque_nm > 0.0
                                      ? dmp.hysteresis_stiffness_nm_per_deg / rad_per_deg
                                      : 0.0;
  const double damper0 = Model::damper_deflection(lin.x0);
  const auto forces_at = [&](const StateVec& x, StateVec& f) {
    StepInputs at = in;
    at.hysteresis_nm = sigma_nm_per_rad * (Model::damper_deflection(x) - damper0);
    lin.model.forces(0.0, x, at, f, nullptr);
  };
  const auto n = static_cast<Eigen::Index>(state_count);
  lin.a.resize(n, n);
  lin.e = Eigen::MatrixXd::Zero(n, n);
  const StateVec& e = lin.model.inertia(lin.clutch);
  StateVec fp, fm;
  for (std::size_t j = 0; j < state_count; ++j) {
    StateVec xp = lin.x0, xm = lin.x0;
    // Small enough to stay inside every contact (deflections are ~1e-3 rad), large enough for
    // double precision on states of order 100 (speeds).
    const double h = 1e-7 * std::max(1.0, std::abs(lin.x0[j]));
    xp[j] += h;
    xm[j] -= h;
    forces_at(xp, fp);
    forces_at(xm, fm);
    for (std::size_t i = 0; i < state_count; ++i) {
      lin.a(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = (fp[i] - fm[i]) / (2.0 * h);
    }
    lin.e(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(j)) = e[j];
  }
}

// Pump and turbine torque of the fluid coupling with the engine at we_rad_s and every other state
// as in x, from the force function itself (so the curves and the overrun law are the simulator's).
ConverterPoint converter_at(const Model& model, StateVec x, double we_rad_s, double clutch_torque_nm) {
  x[vel(dof_engine)] = we_rad_s;
  StepInputs in;
  in.cmd_start_nm = x[st_engine_torque];
  in.clutch = ClutchMode::slipping;
  in.clutch_torque_nm = clutch_torque_nm;
  StateVec f;
  ModelProbe probe;
  model.forces(0.0, x, in, f, &probe);
  ConverterPoint c;
  c.engine_rpm = we_rad_s * rpm_per_rad_s;
  c.turbine_rpm = x[vel(dof_tis)] * rpm_per_rad_s;
  c.pump_torque_nm = probe.pump_torque_nm;
  c.turbine_torque_nm = probe.turbine_torque_nm;
  c.clutch_torque_nm = clutch_torque_nm;
  return c;
}

// The engine speed at which the pump absorbs pump_nm with the turbine as in x: the pump torque
// rises monotonically with engine speed (drive: lower speed ratio, higher capacity and speed;
// overrun: speed ratio towards 1, capacity towards 0), so bisection finds it. None when even a
// stopped engine cannot absorb a coast torque that large.
std::optional<double> engine_speed_for(const Model& model, const StateVec& x, double pump_nm) {
  const double wt = std::max(x[vel(dof_tis)], 1e-3);
  double lo = 0.0, hi = wt;
  if (pump_nm >= 0.0) {
    lo = wt;
    hi = 2.0 * wt;
    for (int i = 0; i < 60 && converter_at(model, x, hi, 0.0).pump_torque_nm < pump_nm; ++i) hi *= 2.0;
    if (converter_at(model, x, hi, 0.0).pump_torque_nm < pump_nm) return std::nullopt;
  } else if (converter_at(model, x, 0.0, 0.0).pump_torque_nm > pump_nm) {
    return std::nullopt;
  }
  for (int i = 0; i < 200 && hi - lo > 1e-13 * wt; ++i) {
    const double mid = 0.5 * (lo + hi);
    (converter_at(model, x, mid, 0.0).pump_torque_nm < pump_nm ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

bool upstream(std::size_t d) {
  return d == dof_engine || d == dof_piston || d == dof_tis || d == dof_tos || d == dof_prop;
}

bool matches(const Mode& m, ModeKind kind) {
  switch (kind) {
    case ModeKind::shuffle:
      return upstream(m.dominant);
    case ModeKind::open_shuffle: {
      // Energy per group: upstream of the prop shaft's far end, the axles (ring, wheels, the
      // 4WD front driveline), the vehicle (chassis, body), each pitching assembly.
      std::array<double, 5> group{};
      for (std::size_t d = 0; d < dof_count; ++d) {
        const std::size_t gi = upstream(d)                         ? 0
                               : d == dof_chassis || d == dof_body ? 2
                               : d == dof_pp_pitch                 ? 3
                               : d == dof_axle_pitch               ? 4
                                                                   : 1;
        group[gi] += m.energy[d];
      }
      return std::max_element(group.begin(), group.end()) == group.begin();
    }
    case ModeKind::body:
      return m.dominant == dof_body;
    case ModeKind::pp_pitch:
      return m.dominant == dof_pp_pitch;
    case ModeKind::diff_pitch:
      return m.dominant == dof_axle_pitch;
  }
  return false;
}

std::optional<OpenShuffle> open_shuffle(const VehicleParams& params, int gear, double speed_mps, double torque_nm) {
  const std::optional<Linearisation> lin = linearise_open(params, gear, speed_mps, torque_nm);
  if (!lin) return std::nullopt;
  const std::optional<Mode> m = find_mode(modes(*lin), ModeKind::open_shuffle);
  if (!m) return std::nullopt;
  return OpenShuffle{*m, lin->converter};
}

nlohmann::ordered_json shape_json(const Mode& m, const Model& model, bool piston) {
  nlohmann::ordered_json shape = nlohmann::ordered_json::object();
  for (std::size_t d = 0; d < dof_count; ++d) {
    if (dof_active(model, d) && (piston || d != dof_piston)) shape[dof_name(d)] = std::round(m.shape[d] * 1e4) / 1e4;
  }
  return shape;
}

}  // namespace

Linearisation linearise(const VehicleParams& params, int gear, double speed_mps, double engine_torque_nm) {
  Linearisation lin;
  lin.model.configure(params, gear);
  lin.clutch = ClutchMode::locked;
  lin.x0 = lin.model.quasi_static(speed_mps, engine_torque_nm);
  lin.converter = converter_at(lin.model, lin.x0, lin.x0[vel(dof_engine)], 0.0);
  StepInputs in;
  in.cmd_start_nm = engine_torque_nm;
  in.clutch = ClutchMode::locked;
  jacobian(params, in, lin);
  return lin;
}

std::optional<Linearisation> linearise_open(const VehicleParams& params, int gear, double speed_mps,
                                            double engine_torque_nm, double clutch_torque_nm) {
  if (clutch_torque_nm * (engine_torque_nm - clutch_torque_nm) < 0.0) {
    throw std::invalid_argument("modal analysis: a slipping lock-up clutch carries part of the engine torque");
  }
  Linearisation lin;
  lin.model.configure(params, gear);
  lin.clutch = ClutchMode::slipping;
  const double pump_nm = engine_torque_nm - clutch_torque_nm;
  // The driveline carries the clutch's torque plus the turbine's (multiplied in drive); the tire
  // slip that torque needs moves the turbine speed a little, which moves the converter's point:
  // a fixed-point iteration on the transmission input torque, contracting by the tiny tire slip.
  double input_nm = engine_torque_nm;
  std::optional<double> we;
  for (int i = 0; i < 50; ++i) {
    lin.x0 = lin.model.quasi_static(speed_mps, input_nm);
    lin.x0[st_engine_torque] = engine_torque_nm;
    we = engine_speed_for(lin.model, lin.x0, pump_nm);
    if (!we) return std::nullopt;
    lin.converter = converter_at(lin.model, lin.x0, *we, clutch_torque_nm);
    const double next = clutch_torque_nm + lin.converter.turbine_torque_nm;
    const bool done = std::abs(next - input_nm) <= 1e-10 * std::max(1.0, std::abs(input_nm));
    input_nm = next;
    if (done) break;
  }
  lin.x0 = lin.model.quasi_static(speed_mps, input_nm);
  // The damper carries only the clutch's torque (its static deflection under that torque); the
  // engine's angle enters no force once the clutch slips.
  const StateVec under_clutch = lin.model.quasi_static(speed_mps, clutch_torque_nm);
  lin.x0[dof_piston] = lin.x0[dof_tis] + Model::damper_deflection(under_clutch);
  lin.x0[dof_engine] = lin.x0[dof_piston];
  lin.x0[vel(dof_engine)] = *we;
  lin.x0[st_engine_torque] = engine_torque_nm;
  lin.converter = converter_at(lin.model, lin.x0, *we, clutch_torque_nm);
  StepInputs in;
  in.cmd_start_nm = engine_torque_nm;
  in.clutch = ClutchMode::slipping;
  in.clutch_torque_nm = clutch_torque_nm;
  jacobian(params, in, lin);
  return lin;
}

TorqueLoop pedal_torque_loop(const VehicleParams& params, double pedal, double engine_rpm) {
  Model model;
  model.configure(params, 1);  // the map does not depend on the gear
  constexpr double h_rpm = 0.005;
  const double slope_nm_per_rpm =
      (model.torque_map_nm(pedal, engine_rpm + h_rpm) - model.torque_map_nm(pedal, engine_rpm - h_rpm)) / (2.0 * h_rpm);
  const EcuTiming ecu = ecu_timing(params);
  return {slope_nm_per_rpm * rpm_per_rad_s, static_cast<double>(ecu.delay_ticks + 1) * ecu.period_s};
}

Linearisation close_torque_loop(const Linearisation& lin, const TorqueLoop& loop, int pade_order) {
  if (pade_order < 1 || pade_order > 8) throw std::invalid_argument("modal analysis: Pade order outside 1..8");
  if (!(loop.delay_s >= 0.0)) throw std::invalid_argument("modal analysis: negative torque-loop delay");
  if (loop.gain_nm_s_per_rad == 0.0) return lin;
  // How the command enters the forces (the lag state's input, or the engine row without a lag):
  // the force function is affine in it, so one difference is exact.
  StepInputs in;
  in.cmd_start_nm = lin.x0[st_engine_torque];
  in.clutch = lin.clutch;
  in.clutch_torque_nm = lin.converter.clutch_torque_nm;
  StateVec f0, f1;
  lin.model.forces(0.0, lin.x0, in, f0, nullptr);
  in.cmd_start_nm += 1.0;
  lin.model.forces(0.0, lin.x0, in, f1, nullptr);
  const auto n = static_cast<Eigen::Index>(state_count);
  Eigen::VectorXd b(n);
  for (Eigen::Index i = 0; i < n; ++i) b[i] = f1[static_cast<std::size_t>(i)] - f0[static_cast<std::size_t>(i)];

  // Pade: N(σ) = Σ c_k (-σ)^k over D(σ) = Σ c_k σ^k, σ = τ s, c_k = (2n-k)! n! / ((2n)! k! (n-k)!).
  const int m = pade_order;
  std::vector<double> c(static_cast<std::size_t>(m) + 1, 1.0);
  for (int k = 1; k <= m; ++k) {
    c[static_cast<std::size_t>(k)] = c[static_cast<std::size_t>(k) - 1] * (m - k + 1) / (k * (2.0 * m - k + 1));
  }
  // Controllable form in σ: z_i' = z_(i+1), z_m' = -Σ a_k z_(k+1) + u (a_k = c_k / c_m), and
  // y = Σ (b_k - d a_k) z_(k+1) + d u, b_k = (-1)^k a_k, d = (-1)^m; d/dt = d/dσ / τ.
  const double tau = std::max(loop.delay_s, 1e-6);
  const double d = m % 2 == 0 ? 1.0 : -1.0;
  Linearisation out = lin;
  const Eigen::Index mm = m;
  out.a = Eigen::MatrixXd::Zero(n + mm, n + mm);
  out.e = Eigen::MatrixXd::Identity(n + mm, n + mm);
  out.a.topLeftCorner(n, n) = lin.a;
  out.e.topLeftCorner(n, n) = lin.e;
  const auto we = static_cast<Eigen::Index>(vel(dof_engine));
  const double g = loop.gain_nm_s_per_rad;
  for (Eigen::Index i = 0; i + 1 < mm; ++i) out.a(n + i, n + i + 1) = 1.0 / tau;
  for (Eigen::Index k = 0; k < mm; ++k) {
    const double a_k = c[static_cast<std::size_t>(k)] / c[static_cast<std::size_t>(m)];
    const double b_k = (k % 2 == 0 ? 1.0 : -1.0) * a_k;
    out.a(n + mm - 1, n + k) = -a_k / tau;
    out.a.col(n + k).head(n) += g * (b_k - d * a_k) * b;
  }
  out.a(n + mm - 1, we) += 1.0 / tau;
  out.a.col(we).head(n) += g * d * b;
  return out;
}

std::vector<EigenPair> oscillatory_eigenpairs(const Eigen::MatrixXd& a, const Eigen::MatrixXd& e) {
  Eigen::GeneralizedEigenSolver<Eigen::MatrixXd> solver(a, e, true);
  if (solver.info() != Eigen::Success) throw std::runtime_error("modal analysis: the eigen-solver did not converge");
  const Eigen::VectorXcd lambdas = solver.eigenvalues();
  const Eigen::MatrixXcd vectors = solver.eigenvectors();
  std::vector<EigenPair> out;
  for (Eigen::Index k = 0; k < lambdas.size(); ++k) {
    const std::complex<double> lam = lambdas[k];
    // Held states and rigid-body motion give zero or real eigenvalues; a singular E gives infinite ones.
    if (!std::isfinite(lam.real()) || !std::isfinite(lam.imag()) || lam.imag() < 1e-6 || std::abs(lam) < 1e-3) continue;
    out.push_back({lam, vectors.col(k)});
  }
  return out;
}

std::vector<Mode> modes(const Linearisation& lin) {
  const StateVec& e = lin.model.inertia(lin.clutch);
  const bool locked = lin.clutch == ClutchMode::locked;
  std::vector<Mode> out;
  for (const EigenPair& pair : oscillatory_eigenpairs(lin.a, lin.e)) {
    const std::complex<double> lam = pair.lambda;
    Mode m;
    m.freq_hz = std::abs(lam) / two_pi;
    m.damped_freq_hz = lam.imag() / two_pi;
    m.zeta = -lam.real() / std::abs(lam);
    double total = 0.0;
    std::array<std::complex<double>, dof_count> tis{};
    std::size_t peak = 0;
    for (std::size_t d = 0; d < dof_count; ++d) {
      const std::complex<double> pos = pair.vector[static_cast<Eigen::Index>(d)];
      // A locked clutch gives engine and piston one shared row; count the pair once.
      const double inertia = locked && d == dof_piston ? 0.0 : e[vel(d)];
      m.energy[d] = dof_active(lin.model, d) ? inertia * std::norm(pos) : 0.0;
      total += m.energy[d];
      tis[d] = dof_active(lin.model, d) ? pos * lin.model.tis_ratio(d) : 0.0;
      if (std::abs(tis[d]) > std::abs(tis[peak])) peak = d;
    }
    if (total <= 0.0) continue;
    for (auto& v : m.energy) v /= total;
    m.dominant = static_cast<std::size_t>(std::max_element(m.energy.begin(), m.energy.end()) - m.energy.begin());
    const std::complex<double> ref = tis[peak];
    for (std::size_t d = 0; d < dof_count; ++d) m.shape[d] = std::abs(ref) > 0.0 ? (tis[d] / ref).real() : 0.0;
    out.push_back(m);
  }
  std::sort(out.begin(), out.end(), [](const Mode& a, const Mode& b) { return a.freq_hz < b.freq_hz; });
  return out;
}

std::optional<Mode> find_mode(const std::vector<Mode>& all, ModeKind kind) {
  const Mode* best = nullptr;
  for (const Mode& m : all) {
    if (!matches(m, kind)) continue;
    // Shuffle: the lowest such mode. Others: the one most concentrated in its DOF.
    if (kind == ModeKind::shuffle || kind == ModeKind::open_shuffle) return m;
    if (best == nullptr || m.energy[m.dominant] > best->energy[best->dominant]) best = &m;
  }
  if (best == nullptr) return std::nullopt;
  return *best;
}

GearModes gear_modes(const VehicleParams& params, int gear) {
  return gear_modes(params, gear, params.linearisation.speed_kph / 3.6);
}

GearModes gear_modes(const VehicleParams& params, int gear, double speed_mps) {
  GearModes g;
  const auto drive = modes(linearise(params, gear, speed_mps, params.linearisation.drive_torque_nm));
  const auto coast = modes(linearise(params, gear, speed_mps, params.linearisation.coast_torque_nm));
  const auto ti = find_mode(drive, ModeKind::shuffle);
  const auto to = find_mode(coast, ModeKind::shuffle);
  if (!ti || !to) throw std::runtime_error("modal analysis: no shuffle mode in gear " + std::to_string(gear));
  g.ti = *ti;
  g.to = *to;
  g.ti_open = open_shuffle(params, gear, speed_mps, params.linearisation.drive_torque_nm);
  g.to_open = open_shuffle(params, gear, speed_mps, params.linearisation.coast_torque_nm);
  if (params.effects.body_coupling) {
    if (const auto m = find_mode(drive, ModeKind::body)) g.body_hz = m->damped_freq_hz;
    if (const auto m = find_mode(drive, ModeKind::pp_pitch)) g.pp_pitch_hz = m->damped_freq_hz;
    if (const auto m = find_mode(drive, ModeKind::diff_pitch)) g.diff_pitch_hz = m->damped_freq_hz;
  }
  return g;
}

std::optional<EventShuffle> event_shuffle(const VehicleParams& params, const EventPoint& at, int pade_order) {
  std::optional<Linearisation> lin;
  if (at.locked) {
    lin = linearise(params, at.gear, at.speed_mps, at.engine_torque_nm);
  } else {
    lin = linearise_open(params, at.gear, at.speed_mps, at.engine_torque_nm, at.clutch_torque_nm);
  }
  if (!lin) return std::nullopt;
  const double rpm = lin->x0[vel(dof_engine)] * rpm_per_rad_s;
  const TorqueLoop loop = at.on_pedal ? pedal_torque_loop(params, at.pedal, rpm) : TorqueLoop{};
  const std::optional<Mode> m = find_mode(modes(close_torque_loop(*lin, loop, pade_order)),
                                          at.locked ? ModeKind::shuffle : ModeKind::open_shuffle);
  if (!m) return std::nullopt;
  return EventShuffle{*m, loop, rpm};
}

nlohmann::ordered_json mode_json(const Mode& m, const Model& model) {
  return {{"freq_hz", m.freq_hz},
          {"damped_freq_hz", m.damped_freq_hz},
          {"zeta", m.zeta},
          {"shape", shape_json(m, model, false)}};
}

nlohmann::ordered_json open_mode_json(const std::optional<OpenShuffle>& m, const Model& model) {
  if (!m) return nullptr;
  const ConverterPoint& c = m->converter;
  return {{"freq_hz", m->mode.freq_hz}, {"damped_freq_hz", m->mode.damped_freq_hz},
          {"zeta", m->mode.zeta},       {"shape", shape_json(m->mode, model, true)},
          {"engine_rpm", c.engine_rpm}, {"turbine_rpm", c.turbine_rpm},
          {"slip_rpm", c.slip_rpm()},   {"turbine_torque_nm", c.turbine_torque_nm}};
}

nlohmann::ordered_json modes_json(const std::map<int, GearModes>& gears, const Model& reference) {
  nlohmann::ordered_json out = nlohmann::ordered_json::object();
  const auto opt = [](const std::optional<double>& v) {
    return v ? nlohmann::ordered_json(*v) : nlohmann::ordered_json(nullptr);
  };
  for (const auto& [gear, g] : gears) {
    out[std::to_string(gear)] = {{"ti", mode_json(g.ti, reference)},
                                 {"to", mode_json(g.to, reference)},
                                 {"ti_open", open_mode_json(g.ti_open, reference)},
                                 {"to_open", open_mode_json(g.to_open, reference)},
                                 {"body_hz", opt(g.body_hz)},
                                 {"pp_pitch_hz", opt(g.pp_pitch_hz)},
                                 {"diff_pitch_hz", opt(g.diff_pitch_hz)}};
  }
  return {{"gears", out}};
}

}  // namespace dl::twin
