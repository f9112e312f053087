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
//
// Lock-up open (linearise_open, GearModes::ti_open / to_open). Real tip-ins often happen with the
// lock-up clutch open or slipping; the engine then reaches the turbine only through the fluid
// coupling, T_pump = C(s) n_pump^2 with C = 1/K^2 and s the speed ratio, T_turbine = TR(s) T_pump
// in drive (on overrun the turbine drives the pump with no multiplication). The operating point
// is again quasi-static, from the force function: the pump absorbs the engine torque (less what a
// slipping clutch carries), so the engine runs faster than the turbine on drive and slower on
// coast (bisection on engine speed, the pump torque being monotonic in it); the driveline carries
// the turbine torque plus the clutch's (a fixed-point iteration, because the tire slip that
// torque needs moves the turbine speed); the damper carries only the clutch torque, which puts it
// at its centre when open (a central difference there averages drive and coast slopes, which
// shapes only the piston's own ~85 Hz mode). The Jacobian is taken the same way, with the
// clutch's row split (E of the slipping clutch). Linearised, the coupling is a viscous link of
// impedance b = ∂T_pump/∂ω (12 Nm s/rad in 3rd at 72 km/h and 150 Nm, 140 rpm slip; 8 in 6th),
// comparable to the engine's J_e ω in the shuffle band (8 and 20): the engine is neither locked on
// nor decoupled. The shuffle mode keeps its stiffnesses but carries only part of the engine
// inertia, so its natural frequency rises above the locked one, bounded by that of the driveline
// with the engine removed (b -> 0), and the coupling's slip dissipates, so its damping ratio
// rises from ~0.1 to 0.3-0.5 (the dissertation: converter slip dominates shuffle damping;
// unlocked, a higher frequency for "decreased inertia and unchanged relative stiffness"). The
// damped frequency ω_n sqrt(1 - ζ^2) rises less, and in 3rd gear hardly at all. Unlike the
// locked mode the open one moves with speed, because the converter's point does (4th TI: 7.4 Hz
// at 40 km/h, 4.6 at 72, 4.4 at 110). The truth files carry damped frequencies, like the locked
// ones, at the mean speed driven in the gear.
//
// Identification with the converter open: the lowest oscillatory mode whose kinetic energy sits
// more in the engine, piston, turbine, transmission output and prop shaft together than in any
// other group (the axles: ring, wheels, a 4WD front driveline; the vehicle: chassis and body;
// each pitching assembly). The engine counts: through b it carries 65 % of the shuffle energy in
// 3rd, under 10 % in 6th coast, and having no spring of its own it cannot form an oscillatory
// mode without the driveline. Groups, not the largest single DOF, and not "more than half":
// the open shuffle rises to 8-12 Hz in the high gears and mixes with the powerplant-pitch mode
// (11 Hz). In 7th coast at 56 km/h its largest single share is the pitch (0.39) and its upstream
// share 0.49, while the next upstream-dominated mode is the prop shaft's at 64 Hz. The locked
// rule is left as it was, so the locked truth does not move.
//
// A slipping clutch (the simulator's ClutchMode::slipping) transmits kinetic_ratio × capacity
// with the sign of the slip, and the ECU sets the capacity from the torque request, not from the
// slip: to first order it adds no stiffness and no damping, so it decouples like an open one.
// linearise_open takes its torque: the structure is the open one, but the fluid then carries only
// the rest, at a smaller slip where b is smaller, and the mode moves further from the locked one
// (clutch carrying 120 of 150 Nm: 3rd TI at 33 rpm slip fn 3.83 Hz, ζ 0.43, against 3.68, 0.34
// open; 4th 6.34 Hz, 0.53 against 5.20, 0.46). "Open" in the truth is a clutch carrying nothing
// (lock-up not scheduled, or released). A slipping event is not that point: its clutch torque
// grows as the capacity builds, and the clutch relocks when the slip crosses zero.
//
// The ECU's torque loop (close_torque_loop). The linearisations above hold the engine torque
// command constant: an open-loop engine. On the pedal the twin never drives one: every ECU task
// requests map(pedal, engine speed), so where the map is steep (full load 350 -> 520 Nm from 1000
// to 1500 rpm) the engine speed's own oscillation feeds back into the torque, through the
// transport delay and the build-up lag. Linearised, the request is g dω_e with g = ∂map/∂ω_e at
// (pedal, engine speed), and it reaches the plant τ = (delay ticks + 1) ECU periods after the
// ECU sampled the speed: the delay line holds it delay-ticks periods, and the plant receives it as
// a ramp over the next period (a linear interpolation of the samples, which has no phase of its
// own beyond that period; its sinc² magnitude, 0.992 at 5 Hz and 10 ms, is left out, as is the
// aliasing of the 100 Hz sampling). The delay enters as a Padé approximant e^(-sτ) ≈ N(-τs)/N(τs)
// of order n, realised in controllable form in the time scale τ (entries ~ c_k/c_n/τ, a few
// thousand 1/s, instead of τ^-n) and appended to the state. Orders 1 to 6 move the 5th-gear
// tip-in at 35 km/h by less than 0.01 % (4.880 Hz against 5.002 open-loop); 4 is the default.
// A simulated pedal step there (120 -> 150 Nm, 33 km/h, 1180 rpm) rings at 4.840 Hz, the closed
// loop says 4.844 and the open loop 5.002 (tests/twin/test_torque_loop.cpp).
// The ramp limiter is transparent to small motions around its settled point, and a torque demand
// or request (profiles) bypasses the map: no loop (g = 0), and g = 0 returns the open-loop
// linearisation unchanged. A slipping clutch's capacity also follows the request (through the
// apply lag); that second path is left out.
//
// Limits: the converter curves are piecewise linear in the speed ratio, and the linearisation
// takes the slope of the segment it sits on. Near a breakpoint the result jumps with speed:
// 3rd-gear coast sits at ratio 0.9796 at 72 km/h, just under the 0.98 point, and past it at
// 73 km/h, where the open TO damped frequency goes from 3.42 to 4.06 Hz. The simulator integrates
// the same kinks, and a tip-out run at the speed of the point rings at its linearisation
// (tests/twin/test_open_modes.cpp), but a truth value so close to a breakpoint holds for that
// speed only and for small motions: a large shuffle swings across the kink.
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

// The torque converter at an operating point.
struct ConverterPoint {
  double engine_rpm = 0.0;
  double turbine_rpm = 0.0;
  double pump_torque_nm = 0.0;     // absorbed by the fluid from the engine
  double turbine_torque_nm = 0.0;  // delivered by the fluid to the turbine
  double clutch_torque_nm = 0.0;   // carried by a slipping lock-up clutch (open: 0)
  [[nodiscard]] double slip_rpm() const noexcept { return engine_rpm - turbine_rpm; }
};

struct Linearisation {
  Eigen::MatrixXd a;  // dF/dx
  Eigen::MatrixXd e;  // diagonal inertia matrix
  StateVec x0{};
  Model model;
  ClutchMode clutch = ClutchMode::locked;
  ConverterPoint converter{};
};

// Lock-up clutch locked.
[[nodiscard]] Linearisation linearise(const VehicleParams& params, int gear, double speed_mps, double engine_torque_nm);
// Lock-up clutch open (clutch_torque_nm = 0) or slipping with that friction torque: the converter
// slips until its pump absorbs the rest of the engine torque. None when no engine speed >= 0
// does (a coast torque beyond what the overrunning converter can take at this turbine speed).
// Throws std::invalid_argument unless the clutch torque is a part of the engine torque (same
// sign, no larger).
[[nodiscard]] std::optional<Linearisation> linearise_open(const VehicleParams& params, int gear, double speed_mps,
                                                          double engine_torque_nm, double clutch_torque_nm = 0.0);

// An engine-speed change reaches the ECU's torque command as gain x change, delay_s later.
struct TorqueLoop {
  double gain_nm_s_per_rad = 0.0;  // ∂ map / ∂ engine speed at the operating point
  double delay_s = 0.0;            // the ECU samples the speed -> the command reaches the plant
};
// The loop on the pedal at (pedal, engine speed): the map's slope there (a central difference
// across 0.01 rpm, so the slope of the segment it sits on) and the ECU's delay (see above).
[[nodiscard]] TorqueLoop pedal_torque_loop(const VehicleParams& params, double pedal, double engine_rpm);
// lin with that loop closed: A and E gain pade_order states of the delay's Padé approximant,
// appended after the model's state (modes() reads only the model's part of each eigenvector).
// Throws std::invalid_argument for an order outside 1..8 or a negative delay.
[[nodiscard]] Linearisation close_torque_loop(const Linearisation& lin, const TorqueLoop& loop, int pade_order = 4);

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

// open_shuffle: the shuffle of an open-converter linearisation (see the design note).
enum class ModeKind : std::uint8_t { shuffle, open_shuffle, body, pp_pitch, diff_pitch };
// The mode of a kind, if present.
[[nodiscard]] std::optional<Mode> find_mode(const std::vector<Mode>& all, ModeKind kind);

struct OpenShuffle {
  Mode mode;
  ConverterPoint converter;  // the operating point it was linearised at
};

struct GearModes {
  Mode ti;                                                    // shuffle in drive contact
  Mode to;                                                    // shuffle in coast contact
  std::optional<OpenShuffle> ti_open, to_open;                // lock-up open; none: no such point or mode
  std::optional<double> body_hz, pp_pitch_hz, diff_pitch_hz;  // damped, from the drive point
};

// Shuffle, body and pitch modes of one gear at params.linearisation (speed, drive and coast
// torque), lock-up locked, and the shuffle with the lock-up open at the same speed and torques.
// Throws std::runtime_error when no locked shuffle mode is found.
[[nodiscard]] GearModes gear_modes(const VehicleParams& params, int gear);
[[nodiscard]] GearModes gear_modes(const VehicleParams& params, int gear, double speed_mps);

// One event's operating point: the steady state just after its pedal change (recorder.cpp).
struct EventPoint {
  int gear = 3;
  double speed_mps = 0.0;
  double engine_torque_nm = 0.0;  // the settled request
  double pedal = 0.0;
  bool on_pedal = true;           // false: a torque demand or request, no map in the loop
  bool locked = true;             // the lock-up state the analyzer files the event under
  double clutch_torque_nm = 0.0;  // not locked: what a slipping clutch carries (0: open)
};
struct EventShuffle {
  Mode mode;          // locked: ModeKind::shuffle, else ModeKind::open_shuffle
  TorqueLoop loop;    // the loop closed (gain 0 off the pedal)
  double engine_rpm;  // at the linearisation point
};
// The shuffle at that point with the ECU's torque loop closed. None when the open point or its
// shuffle does not exist (see linearise_open, find_mode).
[[nodiscard]] std::optional<EventShuffle> event_shuffle(const VehicleParams& params, const EventPoint& at,
                                                        int pade_order = 4);

// {"gears": {"3": {"ti": {...}, "to": {...}, "ti_open": {...}, "to_open": {...}, "body_hz": ...,
//  "pp_pitch_hz": ..., "diff_pitch_hz": ...}}}; a mode is {"freq_hz", "damped_freq_hz", "zeta",
// "shape"}, an open one adds {"engine_rpm", "turbine_rpm", "slip_rpm", "turbine_torque_nm"} and
// shows the piston in its shape; an open mode that does not exist is null.
[[nodiscard]] nlohmann::ordered_json modes_json(const std::map<int, GearModes>& gears, const Model& reference);
[[nodiscard]] nlohmann::ordered_json mode_json(const Mode& m, const Model& model);
[[nodiscard]] nlohmann::ordered_json open_mode_json(const std::optional<OpenShuffle>& m, const Model& model);

}  // namespace dl::twin
