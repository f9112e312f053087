// modal.cpp — Jacobian of the twin's forces, generalized eigen-solution, mode identification.
#include "twin/modal.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <complex>
#include <stdexcept>

namespace dl::twin {

namespace {

constexpr double two_pi = 6.283185307179586;

bool dof_active(const Model& m, std::size_t dof) {
  if (dof >= dof_front_prop) return m.awd();
  if (dof == dof_axle_pitch || dof == dof_pp_pitch || dof == dof_body) return m.body_coupling();
  return true;
}

}  // namespace

Linearisation linearise(const VehicleParams& params, int gear, double speed_mps, double engine_torque_nm) {
  Linearisation lin;
  lin.model.configure(params, gear);
  lin.x0 = lin.model.quasi_static(speed_mps, engine_torque_nm);
  StepInputs in;
  in.cmd_start_nm = engine_torque_nm;
  in.clutch = ClutchMode::locked;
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
  const StateVec& e = lin.model.inertia(ClutchMode::locked);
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
  return lin;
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
  const StateVec& e = lin.model.inertia(ClutchMode::locked);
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
      const double inertia = d == dof_piston ? 0.0 : e[vel(d)];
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
  const auto upstream = [](std::size_t d) {
    return d == dof_engine || d == dof_piston || d == dof_tis || d == dof_tos || d == dof_prop;
  };
  const Mode* best = nullptr;
  for (const Mode& m : all) {
    bool match = false;
    switch (kind) {
      case ModeKind::shuffle:
        match = upstream(m.dominant);
        break;
      case ModeKind::body:
        match = m.dominant == dof_body;
        break;
      case ModeKind::pp_pitch:
        match = m.dominant == dof_pp_pitch;
        break;
      case ModeKind::diff_pitch:
        match = m.dominant == dof_axle_pitch;
        break;
    }
    if (!match) continue;
    // Shuffle: the lowest such mode. Others: the one most concentrated in its DOF.
    if (kind == ModeKind::shuffle) return m;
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
  if (params.effects.body_coupling) {
    if (const auto m = find_mode(drive, ModeKind::body)) g.body_hz = m->damped_freq_hz;
    if (const auto m = find_mode(drive, ModeKind::pp_pitch)) g.pp_pitch_hz = m->damped_freq_hz;
    if (const auto m = find_mode(drive, ModeKind::diff_pitch)) g.diff_pitch_hz = m->damped_freq_hz;
  }
  return g;
}

nlohmann::ordered_json mode_json(const Mode& m, const Model& model) {
  nlohmann::ordered_json shape = nlohmann::ordered_json::object();
  for (std::size_t d = 0; d < dof_count; ++d) {
    if (dof_active(model, d) && d != dof_piston) shape[dof_name(d)] = std::round(m.shape[d] * 1e4) / 1e4;
  }
  return {{"freq_hz", m.freq_hz}, {"damped_freq_hz", m.damped_freq_hz}, {"zeta", m.zeta}, {"shape", shape}};
}

nlohmann::ordered_json modes_json(const std::map<int, GearModes>& gears, const Model& reference) {
  nlohmann::ordered_json out = nlohmann::ordered_json::object();
  const auto opt = [](const std::optional<double>& v) {
    return v ? nlohmann::ordered_json(*v) : nlohmann::ordered_json(nullptr);
  };
  for (const auto& [gear, g] : gears) {
    out[std::to_string(gear)] = {{"ti", mode_json(g.ti, reference)},
                                 {"to", mode_json(g.to, reference)},
                                 {"body_hz", opt(g.body_hz)},
                                 {"pp_pitch_hz", opt(g.pp_pitch_hz)},
                                 {"diff_pitch_hz", opt(g.diff_pitch_hz)}};
  }
  return {{"gears", out}};
}

}  // namespace dl::twin
