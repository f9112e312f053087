// modal.hpp — linearisation of the twin and its modes, per gear, in drive and coast contact.
//
// Design note. The operating point is the quasi-static state that carries a given engine torque
// at a given speed with the lock-up clutch locked: a drive torque puts every lash element in
// drive contact (TI), a coast torque in coast contact (TO). The state matrix is the central
// finite-difference Jacobian of the very force function the simulator integrates (so modes and
// time responses cannot drift apart), giving E dx/dt = A dx with E the diagonal inertia matrix.
// Eigen's GeneralizedEigenSolver solves (A, E); each complex pair λ gives
//   natural frequency |λ|/2π, damping ratio -Re λ/|λ|, damped frequency Im λ/2π,
// and a mode shape from the position part of the eigenvector, reflected to the TIS plane and
// normalised to a largest component of +1. The engine torque command is an input and enters as
// a constant. The damper's friction (effect damper_hysteresis), which the simulator holds over a
// step and updates by the Dahl law, enters with its small-amplitude tangent: a spring of the Dahl
// stiffness σ (hysteresis_stiffness_nm_per_deg) in parallel with the damper, and no damping (see
// linearise()). Leaving it out made the truth a vehicle the simulator does not integrate: the
// shuffle it recorded ran 1.5-4.5 % above its own linearisation.
//
// Mode identification uses each mode's kinetic-energy distribution: the body-on-frame mode is
// the one whose energy sits mostly in the body, the pitch modes in their pitching assembly, and
// the shuffle mode is the lowest mode whose energy sits mostly in the engine-side inertias
// (engine, piston, turbine, transmission output, prop shaft).
#pragma once

#include <Eigen/Dense>
#include <complex>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "twin/model.hpp"
#include "twin/params.hpp"

namespace dl::twin {

enum class ContactSide : std::uint8_t { drive, coast };

struct Linearisation {
  Eigen::MatrixXd a;  // dF/dx
  Eigen::MatrixXd e;  // diagonal inertia matrix
  StateVec x0{};
  Model model;
};

[[nodiscard]] Linearisation linearise(const VehicleParams& params, int gear, double speed_mps, double engine_torque_nm);

// The generalized eigen-problem A v = λ E v: every complex pair with Im λ > 0 (one of each pair),
// with its eigenvector. Throws std::runtime_error if the solver fails.
struct EigenPair {
  std::complex<double> lambda;
  Eigen::VectorXcd vector;
};
[[nodiscard]] std::vector<EigenPair> oscillatory_eigenpairs(const Eigen::MatrixXd& a, const Eigen::MatrixXd& e);

struct Mode {
  double freq_hz = 0.0;  // undamped natural frequency
  double damped_freq_hz = 0.0;
  double zeta = 0.0;
  std::array<double, dof_count> shape{};   // TIS-plane amplitude, signed, max +1
  std::array<double, dof_count> energy{};  // kinetic-energy share per DOF, sums to 1
  std::size_t dominant = 0;                // DOF with the largest energy share
};

// All oscillatory modes (Im λ > 0), lowest frequency first.
[[nodiscard]] std::vector<Mode> modes(const Linearisation& lin);

enum class ModeKind : std::uint8_t { shuffle, body, pp_pitch, diff_pitch };
// The mode of a kind, if present.
[[nodiscard]] std::optional<Mode> find_mode(const std::vector<Mode>& all, ModeKind kind);

struct GearModes {
  Mode ti;                                                    // shuffle in drive contact
  Mode to;                                                    // shuffle in coast contact
  std::optional<double> body_hz, pp_pitch_hz, diff_pitch_hz;  // damped, from the drive point
};

// Shuffle, body and pitch modes of one gear at params.linearisation (speed, drive and coast
// torque). Throws std::runtime_error when no shuffle mode is found.
[[nodiscard]] GearModes gear_modes(const VehicleParams& params, int gear);
[[nodiscard]] GearModes gear_modes(const VehicleParams& params, int gear, double speed_mps);

// {"gears": {"3": {"ti": {...}, "to": {...}, "body_hz": ..., "pp_pitch_hz": ..., "diff_pitch_hz": ...}}}
[[nodiscard]] nlohmann::ordered_json modes_json(const std::map<int, GearModes>& gears, const Model& reference);
[[nodiscard]] nlohmann::ordered_json mode_json(const Mode& m, const Model& model);

}  // namespace dl::twin
