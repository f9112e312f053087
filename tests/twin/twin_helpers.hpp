// Shared helpers of the twin tests: the committed vehicle, tip-in/tip-out runs, a band-pass.
#pragma once

#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "twin/modal.hpp"
#include "twin/params.hpp"
#include "twin/response.hpp"
#include "twin/simulator.hpp"

namespace twin_test {

inline dl::twin::VehicleParams vehicle() {
  static const dl::twin::VehicleParams p =
      dl::twin::load_vehicle_yaml(std::string(DRIVELINE_SOURCE_DIR) + "/config/vehicle.yaml");
  return p;
}

struct Trace {
  std::vector<double> t_s;
  std::vector<double> twist_rate;  // TIS-plane relative speed, rad/s
  std::vector<double> seat_accel;
  std::vector<dl::twin::Observables> obs;  // only when asked for
  double relock_s = 0.0;                   // last slipping -> locked transition
};

// Steady at the linearisation speed and the opposite contact, then at t = 1 s a torque demand
// step to the linearisation's drive (tip-in) or coast (tip-out) torque, through the ECU's ramp
// limiter. Runs to `until_s`.
inline Trace tip(dl::twin::VehicleParams p, int gear, bool tip_in, double until_s = 4.0, bool keep_obs = false) {
  dl::twin::Simulator sim(p, gear);
  const double from = tip_in ? p.linearisation.coast_torque_nm : p.linearisation.drive_torque_nm;
  const double to = tip_in ? p.linearisation.drive_torque_nm : p.linearisation.coast_torque_nm;
  sim.initialise(p.linearisation.speed_kph / 3.6, from);
  Trace tr;
  bool slipping = false;
  while (sim.time_s() < until_s) {
    if (sim.time_s() >= 1.0) sim.set_torque_demand(to);
    sim.step();
    const dl::twin::Observables o = sim.observe();
    if (o.clutch == dl::twin::ClutchMode::slipping) {
      slipping = true;
    } else if (slipping) {
      slipping = false;
      tr.relock_s = o.t_s;
    }
    tr.t_s.push_back(o.t_s);
    tr.twist_rate.push_back(o.twist_rate_tis_rad_s);
    tr.seat_accel.push_back(o.seat_accel_mps2);
    if (keep_obs) tr.obs.push_back(o);
  }
  return tr;
}

// The shuffle in a tip trace: from just after the torque settles (or the clutch relocks).
inline dl::twin::Oscillation shuffle_of(const Trace& tr) {
  const double start = std::max(1.4, tr.relock_s + 0.02);
  return dl::twin::measure_oscillation(tr.t_s, tr.twist_rate, start, start + 3.0, 0.1);
}

// Gears 3-6, TI and TO: the shuffle measured from the time response of a torque step (zero
// crossings, independent of the eigen-solution) against the linearisation of the same vehicle.
inline void check_time_response_matches_modal(const dl::twin::VehicleParams& p) {
  for (int gear = 3; gear <= 6; ++gear) {
    const dl::twin::GearModes modal = dl::twin::gear_modes(p, gear);
    for (bool tip_in : {true, false}) {
      INFO("gear " << gear << (tip_in ? " TI" : " TO"));
      const dl::twin::Oscillation m = shuffle_of(tip(p, gear, tip_in));
      const dl::twin::Mode& mode = tip_in ? modal.ti : modal.to;
      REQUIRE(m.ok);
      INFO("time domain " << m.freq_hz << " Hz, modal " << mode.damped_freq_hz << " Hz");
      CHECK(std::abs(m.freq_hz / mode.damped_freq_hz - 1.0) < 0.02);
      CHECK(std::abs(m.zeta - mode.zeta) < 0.03);
    }
  }
}

// Second-order Butterworth sections (RBJ cookbook), direct form II transposed.
struct Biquad {
  double b0, b1, b2, a1, a2, z1 = 0.0, z2 = 0.0;
  double operator()(double x) {
    const double y = b0 * x + z1;
    z1 = b1 * x - a1 * y + z2;
    z2 = b2 * x - a2 * y;
    return y;
  }
  static Biquad make(bool high, double f0_hz, double fs_hz) {
    const double w = 2.0 * M_PI * f0_hz / fs_hz;
    const double alpha = std::sin(w) / std::sqrt(2.0);
    const double c = std::cos(w);
    const double a0 = 1.0 + alpha;
    const double g = high ? (1.0 + c) / 2.0 : (1.0 - c) / 2.0;
    const double m = high ? -(1.0 + c) : (1.0 - c);
    return {g / a0, m / a0, g / a0, -2.0 * c / a0, (1.0 - alpha) / a0};
  }
};

// Peak-to-peak of x band-passed to the shuffle band (2-10 Hz, 4th order) after t_begin_s.
inline double shuffle_band_pp(const std::vector<double>& t_s, const std::vector<double>& x, double t_begin_s) {
  const double fs = 1.0 / (t_s[1] - t_s[0]);
  Biquad h1 = Biquad::make(true, 2.0, fs), h2 = Biquad::make(true, 2.0, fs);
  Biquad l1 = Biquad::make(false, 10.0, fs), l2 = Biquad::make(false, 10.0, fs);
  double lo = 1e300, hi = -1e300;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double y = l2(l1(h2(h1(x[i]))));
    if (t_s[i] < t_begin_s) continue;
    lo = std::min(lo, y);
    hi = std::max(hi, y);
  }
  return hi - lo;
}

}  // namespace twin_test
