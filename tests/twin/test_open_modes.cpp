// The shuffle with the lock-up clutch open: an exactly decoupled converter against an independent
// chain model, the direction and bounds of the shift from the locked mode, a slipping clutch's
// first-order decoupling, and simulated open-converter tip-ins and tip-outs measured by a matrix
// pencil.
#include <catch2/catch.hpp>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <complex>
#include <cstdio>
#include <string>
#include <vector>

#include "twin/driver.hpp"
#include "twin/modal.hpp"
#include "twin/scenario.hpp"
#include "twin_helpers.hpp"

using namespace dl::twin;

namespace {

constexpr double two_pi = 6.283185307179586;

Curve flat(double x_last, double y) {
  Curve c;
  c.n = 2;
  c.x[0] = 0.0;
  c.x[1] = x_last;
  c.y[0] = c.y[1] = y;
  return c;
}

// The twin's rear driveline written out as an undamped chain at the TIS plane, from the
// parameters alone (not the twin's model): piston (engine too when `with_engine`), turbine,
// output shaft, prop shaft, ring, both wheels as one, the vehicle. Requires body coupling, tire
// slip and damper friction off, so each element is one spring. Its lowest non-rigid frequency.
double chain_hz(const VehicleParams& p, int gear, bool with_engine) {
  const double ig = p.transmission.ratios[static_cast<std::size_t>(gear - 1)];
  const double road = ig * p.differential.ratio;
  const double r = p.tire.rolling_radius_m;
  // Free-rolling front wheels add their rolling inertia to the vehicle's mass.
  const double mass = p.vehicle.mass_kg + 2.0 * p.awd.front_wheel_inertia_kgm2 / (r * r);
  const std::vector<double> j{p.torque_converter.piston_inertia_kgm2 + (with_engine ? p.engine.inertia_kgm2 : 0.0),
                              p.torque_converter.turbine_inertia_kgm2,
                              p.transmission.output_inertia_kgm2 / (ig * ig),
                              p.prop_shaft.inertia_kgm2 / (ig * ig),
                              p.differential.ring_inertia_kgm2 / (road * road),
                              2.0 * p.wheel.inertia_kgm2 / (road * road),
                              mass * r * r / (road * road)};
  const std::vector<double> k{p.torque_converter.damper.stage1_stiffness_nm_per_deg / rad_per_deg,
                              p.transmission.stiffness_nm_per_deg[static_cast<std::size_t>(gear - 1)] / rad_per_deg,
                              p.prop_shaft.stiffness_nm_per_rad / (ig * ig),
                              p.differential.stiffness_nm_per_rad / (road * road),
                              2.0 * p.half_shaft.stiffness_nm_per_rad / (road * road),
                              2.0 * p.tire.carcass_stiffness_n_per_m * r * r / (road * road)};
  const auto n = static_cast<Eigen::Index>(j.size());
  Eigen::MatrixXd km = Eigen::MatrixXd::Zero(n, n), mm = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index i = 0; i < n; ++i) mm(i, i) = j[static_cast<std::size_t>(i)];
  for (Eigen::Index i = 0; i + 1 < n; ++i) {
    const double ki = k[static_cast<std::size_t>(i)];
    km(i, i) += ki;
    km(i + 1, i + 1) += ki;
    km(i, i + 1) -= ki;
    km(i + 1, i) -= ki;
  }
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> s(km, mm);
  REQUIRE(s.info() == Eigen::Success);
  return std::sqrt(s.eigenvalues()[1]) / two_pi;  // [0] is the rigid-body zero
}

// Matrix pencil (Hua & Sarkar 1990): the signal as a sum of `order` damped exponentials from
// equally spaced samples; returns the pole s (1/s) of the pair with the largest amplitude whose
// damped frequency lies in [lo_hz, hi_hz] and whose damping ratio is below 0.8 (a pole damped
// beyond that fits the step's non-exponential start, not a ring). Knows nothing of the twin.
std::complex<double> pencil_pole(const std::vector<double>& y, double dt_s, int order, double lo_hz, double hi_hz) {
  const auto n = static_cast<Eigen::Index>(y.size());
  const Eigen::Index l = n / 2;
  Eigen::MatrixXd hankel(n - l, l + 1);
  for (Eigen::Index i = 0; i < n - l; ++i) {
    for (Eigen::Index c = 0; c <= l; ++c) hankel(i, c) = y[static_cast<std::size_t>(i + c)];
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(hankel, Eigen::ComputeThinV);
  const Eigen::MatrixXd v = svd.matrixV().leftCols(order);
  const Eigen::MatrixXd shift = v.topRows(l).colPivHouseholderQr().solve(v.bottomRows(l));
  const Eigen::VectorXcd z = Eigen::EigenSolver<Eigen::MatrixXd>(shift).eigenvalues();
  Eigen::MatrixXcd vander(n, z.size());
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index m = 0; m < z.size(); ++m) vander(i, m) = std::pow(z[m], static_cast<double>(i));
  }
  Eigen::VectorXcd yc(n);
  for (Eigen::Index i = 0; i < n; ++i) yc[i] = y[static_cast<std::size_t>(i)];
  const Eigen::VectorXcd amp = vander.colPivHouseholderQr().solve(yc);
  std::complex<double> best{0.0, 0.0};
  double best_amp = -1.0;
  for (Eigen::Index m = 0; m < z.size(); ++m) {
    const std::complex<double> s = std::log(z[m]) / dt_s;
    const double f_hz = s.imag() / two_pi;
    if (f_hz < lo_hz || f_hz > hi_hz || -s.real() > 0.8 * std::abs(s) || std::abs(amp[m]) <= best_amp) continue;
    best = s;
    best_amp = std::abs(amp[m]);
  }
  return best;
}

std::complex<double> pole_of(const Mode& m) { return {-m.zeta * two_pi * m.freq_hz, two_pi * m.damped_freq_hz}; }

// A torque-step scenario in `gear` at 72 km/h: TO torque to 2 s, then the TI torque (tip-in), or
// the reverse (tip-out). The lock-up is scheduled only above 150 km/h (`open`), or held locked
// (effect tc_slip off).
ScenarioRun step_scenario(int gear, bool tip_in, bool open) {
  const std::string steps = tip_in ? "[-40, -40, 150, 150]" : "[150, 150, -40, -40]";
  const std::string text = "name: open_converter_step\nduration_s: 3.5\ngear: " + std::to_string(gear) +
                           "\nstart_speed_kph: 72\nseed: 1\n"
                           "profile: {type: torque, t_s: [0, 2, 2.01, 3.5], value: " +
                           steps + "}\n" +
                           (open ? "overrides: {torque_converter: {lockup: {min_speed_kph: 150}}}\n"
                                 : "overrides: {effects: {tc_slip: false}}\n");
  ScenarioRun run = load_scenario_text(text, "open_converter_step.yaml", twin_test::vehicle());
  REQUIRE(run.params.linearisation.drive_torque_nm == 150.0);
  REQUIRE(run.params.linearisation.coast_torque_nm == -40.0);
  return run;
}

struct StepRun {
  std::vector<double> tis_rpm;  // from the delivered torque settling, every `dt_s`
  double dt_s = 0.0;
  double mean_speed_mps = 0.0;
  bool open_throughout = true;  // clutch slipping with zero capacity over the window
};

// Runs the scenario as the recorder does (driver commands every ECU period) and keeps TIS speed
// for `window_s` after the delivered torque is within 0.5 Nm of the step's final torque.
StepRun run_step(const ScenarioRun& run, double window_s, int decimate) {
  const std::vector<double>& value = run.scenario.profile->value;
  Simulator sim(run.params, run.scenario.gear, run.scenario.calibration);
  sim.initialise(run.scenario.start_speed_mps(), value.front());
  Driver driver(run.scenario);
  const double x0 = sim.state()[dof_chassis];
  const auto per_tick = static_cast<int>(std::lround(sim.ecu_period_s() / sim.step_s()));
  StepRun out;
  out.dt_s = decimate * sim.step_s();
  double settled_s = -1.0, speed_sum = 0.0;
  for (int n = 0; sim.time_s() < run.scenario.duration_s; ++n) {
    if (n % per_tick == 0) {
      apply_command(sim, driver.update(sim.time_s(), sim.ecu_period_s(), sim.state()[vel(dof_chassis)],
                                       sim.state()[dof_chassis] - x0));
    }
    sim.step();
    const Observables o = sim.observe();
    if (settled_s < 0.0 && o.t_s > 2.0 && std::abs(o.engine_torque_nm - value.back()) < 0.5) settled_s = o.t_s;
    if (settled_s < 0.0 || o.t_s > settled_s + window_s || (n + 1) % decimate != 0) continue;
    out.tis_rpm.push_back(o.tis_rpm);
    speed_sum += o.vehicle_speed_mps;
    out.open_throughout = out.open_throughout && o.clutch == ClutchMode::slipping && o.lockup_capacity_nm == 0.0;
  }
  out.mean_speed_mps = out.tis_rpm.empty() ? 0.0 : speed_sum / static_cast<double>(out.tis_rpm.size());
  return out;
}

}  // namespace

TEST_CASE("a converter with flat curves decouples the engine: the open shuffle is the chain without it",
          "[twin][modal][open]") {
  // Constant K and torque ratio: the turbine torque no longer depends on turbine speed, so the
  // engine drives the driveline without being driven by it and the open shuffle must be the
  // driveline's own mode with the engine removed, which the chain gives independently.
  VehicleParams p = twin_test::vehicle();
  p.effects.body_coupling = false;
  p.effects.tire_slip = false;
  p.effects.damper_hysteresis = false;
  p.torque_converter.k_factor = flat(0.98, 400.0);
  p.torque_converter.torque_ratio = flat(1.0, 1.0);
  const double v = p.linearisation.speed_kph / 3.6;
  for (int gear = 3; gear <= 6; ++gear) {
    INFO("gear " << gear);
    const auto lin = linearise_open(p, gear, v, p.linearisation.drive_torque_nm);
    REQUIRE(lin);
    // On the flat part of the curve (the model closes it to zero capacity at ratio 1).
    REQUIRE(lin->converter.turbine_rpm / lin->converter.engine_rpm < 0.98);
    CHECK(lin->converter.pump_torque_nm == Approx(p.linearisation.drive_torque_nm).epsilon(1e-9));
    const auto open = find_mode(modes(*lin), ModeKind::open_shuffle);
    REQUIRE(open);
    const double free_hz = chain_hz(p, gear, false);
    INFO("open " << open->freq_hz << " Hz, chain without the engine " << free_hz << " Hz");
    CHECK(std::abs(open->freq_hz / free_hz - 1.0) < 0.005);  // the chain is undamped: 0.02 % here
    // The same chain with the engine on the piston reproduces the locked mode: the chain is right.
    const Mode locked = gear_modes(p, gear).ti;
    const double locked_hz = chain_hz(p, gear, true);
    INFO("locked " << locked.freq_hz << " Hz, chain with the engine " << locked_hz << " Hz");
    CHECK(std::abs(locked.freq_hz / locked_hz - 1.0) < 0.005);
    CHECK(open->freq_hz > 1.5 * locked.freq_hz);
  }
}

TEST_CASE("opening the lock-up raises the shuffle towards the engine-free mode and damps it", "[twin][modal][open]") {
  // The fluid coupling is a viscous link: the shuffle carries only part of the engine inertia
  // (natural frequency up, but no higher than with no engine inertia at all, to 0.5 %: where the
  // slip is large the two meet and the coupling's damping moves |λ| by 0.1 %) and the slip
  // dissipates (damping up). A near-massless engine follows the turbine so that the pump keeps
  // absorbing its torque: the turbine torque stays put, the engine is gone. Every gear, a range
  // of speeds: the identification must not jump to another mode (7th coast at 56 km/h once gave
  // the prop shaft's 64 Hz mode).
  const VehicleParams p = twin_test::vehicle();
  VehicleParams light = p;
  light.engine.inertia_kgm2 = 1e-4;
  int points = 0;
  for (double kph : {40.0, 56.0, 72.0, 88.0, 110.0}) {
    for (int gear = 1; gear <= 10; ++gear) {
      const GearModes g = gear_modes(p, gear, kph / 3.6);
      const GearModes free = gear_modes(light, gear, kph / 3.6);
      for (bool ti : {true, false}) {
        INFO(kph << " km/h, gear " << gear << (ti ? " TI" : " TO"));
        const Mode& locked = ti ? g.ti : g.to;
        const auto& open = ti ? g.ti_open : g.to_open;
        const auto& bound = ti ? free.ti_open : free.to_open;
        // Drive always has a point; coast not when the turbine is too slow to absorb 40 Nm.
        if (ti) REQUIRE(open);
        if (!open) continue;
        ++points;
        REQUIRE(bound);
        INFO("fn locked " << locked.freq_hz << " open " << open->mode.freq_hz << " engine-free "
                          << bound->mode.freq_hz);
        CHECK(open->mode.freq_hz > locked.freq_hz);
        CHECK(open->mode.freq_hz < 1.005 * bound->mode.freq_hz);
        CHECK(open->mode.freq_hz < 20.0);
        CHECK(open->mode.zeta > locked.zeta);
        // Drive: the engine runs ahead of the turbine; coast: the turbine overruns it.
        CHECK((ti ? open->converter.slip_rpm() > 0.0 : open->converter.slip_rpm() < 0.0));
        const double torque = ti ? p.linearisation.drive_torque_nm : p.linearisation.coast_torque_nm;
        CHECK(open->converter.pump_torque_nm == Approx(torque).epsilon(1e-6));
      }
    }
  }
  CHECK(points > 90);
}

TEST_CASE("a slipping lock-up clutch adds no stiffness or damping: it decouples like an open one",
          "[twin][modal][open]") {
  const VehicleParams p = twin_test::vehicle();
  const double v = p.linearisation.speed_kph / 3.6;
  const auto e = static_cast<Eigen::Index>(vel(dof_engine));
  const auto pq = static_cast<Eigen::Index>(dof_piston), pv = static_cast<Eigen::Index>(vel(dof_piston));
  const auto tv = static_cast<Eigen::Index>(vel(dof_tis));
  double previous_slip = 1e9;
  for (double clutch_nm : {0.0, 60.0, 120.0}) {
    INFO("clutch carries " << clutch_nm << " Nm");
    const auto lin = linearise_open(p, 4, v, 150.0, clutch_nm);
    REQUIRE(lin);
    // Engine and piston are joined by nothing but the clutch's constant torque...
    CHECK(lin->a(e, pq) == 0.0);
    CHECK(lin->a(e, pv) == 0.0);
    CHECK(lin->a(pv, e) == 0.0);
    // ...and the fluid couples the engine to the turbine both ways.
    CHECK(lin->a(e, tv) > 0.0);
    CHECK(lin->a(tv, e) > 0.0);
    CHECK(lin->converter.pump_torque_nm == Approx(150.0 - clutch_nm).epsilon(1e-6));
    // The more the clutch carries, the less the fluid must, at a smaller slip.
    CHECK(lin->converter.slip_rpm() > 0.0);
    CHECK(lin->converter.slip_rpm() < previous_slip);
    previous_slip = lin->converter.slip_rpm();
    REQUIRE(find_mode(modes(*lin), ModeKind::open_shuffle));
  }
  // Locked, engine and piston share a row.
  const Linearisation locked = linearise(p, 4, v, 150.0);
  CHECK(locked.a.row(e) == locked.a.row(pv));
  CHECK_THROWS_AS(linearise_open(p, 4, v, 150.0, 200.0), std::invalid_argument);
  CHECK_THROWS_AS(linearise_open(p, 4, v, 150.0, -10.0), std::invalid_argument);
}

TEST_CASE("an open converter has no coast point when even a stopped engine cannot absorb the torque",
          "[twin][modal][open]") {
  // At 10 km/h in 6th the turbine turns ~300 rpm; overrunning, the converter absorbs at most
  // overrun_capacity_ratio * n^2 / K(0)^2, a few Nm, not 40.
  const VehicleParams p = twin_test::vehicle();
  CHECK_FALSE(linearise_open(p, 6, 10.0 / 3.6, p.linearisation.coast_torque_nm));
  CHECK(linearise_open(p, 6, 10.0 / 3.6, p.linearisation.drive_torque_nm));
  const GearModes g = gear_modes(p, 6, 10.0 / 3.6);
  CHECK_FALSE(g.to_open);
}

TEST_CASE("an open-converter tip-in or tip-out rings at the open linearisation, not the locked one",
          "[twin][sim][open]") {
  // A torque-step scenario with the lock-up never scheduled; the TIS speed after the torque
  // settles is fitted by a matrix pencil (order 16 on 4 ms samples over 1 s: the shuffle, body
  // and pitch pairs, the converter's and the vehicle's real poles, room for the rest). The
  // same run with the lock-up held locked is the control: the same estimator finds the locked
  // mode there, so it is not pulled towards the open one. Truth: the linearisation at the mean
  // speed of the window, as the truth file takes the mean speed driven in a gear.
  std::printf("open-converter steps | measured fd zeta | open linearised fd zeta | locked: measured fd | linearised\n");
  for (bool tip_in : {true, false}) {
    for (int gear = 3; gear <= 6; ++gear) {
      INFO("gear " << gear << (tip_in ? " TI" : " TO"));
      const ScenarioRun open_scenario = step_scenario(gear, tip_in, true);
      const ScenarioRun locked_scenario = step_scenario(gear, tip_in, false);
      const StepRun open_run = run_step(open_scenario, 1.0, 8);
      const StepRun locked_run = run_step(locked_scenario, 1.0, 8);
      REQUIRE(open_run.tis_rpm.size() > 200);
      CHECK(open_run.open_throughout);
      const GearModes g = gear_modes(open_scenario.params, gear, open_run.mean_speed_mps);
      const GearModes gl = gear_modes(locked_scenario.params, gear, locked_run.mean_speed_mps);
      const auto& open = tip_in ? g.ti_open : g.to_open;
      REQUIRE(open);
      const Mode& locked = tip_in ? g.ti : g.to;
      const Mode& locked_control = tip_in ? gl.ti : gl.to;
      const std::complex<double> measured = pencil_pole(open_run.tis_rpm, open_run.dt_s, 16, 2.0, 20.0);
      const std::complex<double> measured_locked = pencil_pole(locked_run.tis_rpm, locked_run.dt_s, 16, 2.0, 20.0);
      const double fd = measured.imag() / two_pi, zeta = -measured.real() / std::abs(measured);
      const double fd_locked = measured_locked.imag() / two_pi;
      std::printf("%4d %s | %6.3f Hz %5.3f | %6.3f Hz %5.3f | %6.3f Hz | %6.3f Hz\n", gear, tip_in ? "TI" : "TO", fd,
                  zeta, open->mode.damped_freq_hz, open->mode.zeta, fd_locked, locked_control.damped_freq_hz);
      INFO("open: measured " << fd << " Hz zeta " << zeta << ", linearised " << open->mode.damped_freq_hz << " Hz zeta "
                             << open->mode.zeta << "; locked linearised " << locked.damped_freq_hz << " Hz zeta "
                             << locked.zeta);
      CHECK(std::abs(fd / open->mode.damped_freq_hz - 1.0) < 0.03);
      CHECK(std::abs(zeta - open->mode.zeta) < 0.05);
      // In the complex plane the measured pole sits by the open pole, far from the locked one
      // (in 3rd TI the damped frequencies nearly coincide; the damping tells them apart).
      CHECK(std::abs(measured - pole_of(open->mode)) < 0.25 * std::abs(measured - pole_of(locked)));
      INFO("locked control: measured " << fd_locked << " Hz, linearised " << locked_control.damped_freq_hz << " Hz");
      CHECK(std::abs(fd_locked / locked_control.damped_freq_hz - 1.0) < 0.03);
    }
  }
}
