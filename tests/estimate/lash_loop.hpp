// lash_loop.hpp — the synthetic lash loop of test_lash.cpp, test_lash_uncertainty.cpp and test_stats_intervals.cpp:
// a piecewise-linear contact law (12 deg, 30 / 20 Nm/deg) driven through a tip-in-like
// displacement with white speed noise of known rms on each shaft.
#pragma once

#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <vector>

#include "estimate/lash.hpp"

namespace lash_loop {

using namespace dl::estimate;

inline constexpr double fs = 500.0;
inline constexpr double lash_true_deg = 12.0;

// The contact law and the drive through it (defaults: 12 deg, 30 / 20 Nm/deg, -40 -> 150 Nm).
struct Law {
  double lash_deg = lash_true_deg, k_drive = 30.0, k_coast = 20.0;  // Nm/deg
  double pre_nm = -40.0, final_nm = 150.0;
  double offset_nm = 0.0, torque_noise_nm = 0.0, speed_noise_rpm = 0.0;
};

struct Synthetic {
  std::vector<double> up, down, torque;
  std::size_t trigger = 0;
};

inline double torque_of(const Law& l, double d) {
  const double h = l.lash_deg / 2.0;
  return d > h ? l.k_drive * (d - h) : (d < -h ? l.k_coast * (d + h) : 0.0);
}

// d(t): steady in coast contact, then from t = 0.6 s the step response of a second-order system
// (1.5 Hz, zeta 0.4: a lash crossing of ~0.1 s, as the twin's) to the displacement that carries
// final_nm in drive contact; the torque follows the contact law. Upstream 3000 rpm plus a ramp;
// downstream = upstream - d'(t) (rpm = deg/s / 6). White noise of the given rms on each speed and
// on the torque (a noise of 0 draws nothing, so each noise's stream depends on the seed alone).
inline Synthetic synthetic(const Law& l, std::uint64_t seed = 1) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  const double d0 = -l.lash_deg / 2.0 + l.pre_nm / l.k_coast, d1 = l.lash_deg / 2.0 + l.final_nm / l.k_drive;
  const double w = 2.0 * M_PI * 1.5, sigma = 0.4 * w, wd = std::sqrt(w * w - sigma * sigma);
  const auto d = [&](double t) {
    if (t < 0.6) return d0;
    const double u = t - 0.6;
    return d1 - (d1 - d0) * std::exp(-sigma * u) * (std::cos(wd * u) + sigma / wd * std::sin(wd * u));
  };
  Synthetic s;
  s.trigger = static_cast<std::size_t>(0.55 * fs);
  for (std::size_t i = 0; i < 1500; ++i) {
    const double t = static_cast<double>(i) / fs, dt = 1e-4;
    const double rate_deg_s = (d(t + dt) - d(t - dt)) / (2.0 * dt);
    const double up = 3000.0 + 40.0 * t;
    s.up.push_back(up + l.speed_noise_rpm * n(rng));
    s.down.push_back(up - rate_deg_s / 6.0 + l.speed_noise_rpm * n(rng));
    const double torque_noise = l.torque_noise_nm != 0.0 ? l.torque_noise_nm * n(rng) : 0.0;
    s.torque.push_back(torque_of(l, d(t)) + l.offset_nm + torque_noise);
  }
  return s;
}

// The default law with white speed noise of speed_noise_rpm rms on each shaft.
inline Synthetic synthetic(double speed_noise_rpm, std::uint64_t seed) {
  Law l;
  l.speed_noise_rpm = speed_noise_rpm;
  return synthetic(l, seed);
}

struct Trials {
  std::vector<double> lash, sigma;
  std::size_t not_ok = 0;
};

inline Trials run(double speed_noise_rpm, std::size_t trials, const LashConfig& c = {}) {
  LashEstimator est;
  REQUIRE(est.configure(c));
  Trials t;
  for (std::uint64_t seed = 1; seed <= trials; ++seed) {
    const Synthetic s = synthetic(speed_noise_rpm, seed);
    const LashEstimate e = est.estimate({s.up, s.down, s.torque, s.trigger});
    if (!e.ok()) {
      ++t.not_ok;
      continue;
    }
    t.lash.push_back(e.lash_deg);
    t.sigma.push_back(e.lash_sigma_deg);
  }
  return t;
}

inline double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

inline double stddev(const std::vector<double>& v) {
  const double m = mean(v);
  double s = 0.0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

}  // namespace lash_loop
