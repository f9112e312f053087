// lash_loop.hpp — the synthetic lash loop of test_lash_uncertainty.cpp and test_stats_intervals.cpp:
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
inline constexpr double lash_true_deg = 12.0, k_drive = 30.0, k_coast = 20.0, pre_nm = -40.0, final_nm = 150.0;

inline double torque_of(double d) {
  const double h = lash_true_deg / 2.0;
  return d > h ? k_drive * (d - h) : (d < -h ? k_coast * (d + h) : 0.0);
}

struct Synthetic {
  std::vector<double> up, down, torque;
  std::size_t trigger = 0;
};

// As test_lash.cpp: steady coast contact, then from 0.6 s a 1.5 Hz, zeta 0.4 step response to the
// displacement that carries final_nm; white noise of speed_noise_rpm rms on each speed.
inline Synthetic synthetic(double speed_noise_rpm, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  const double d0 = -lash_true_deg / 2.0 + pre_nm / k_coast, d1 = lash_true_deg / 2.0 + final_nm / k_drive;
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
    s.up.push_back(up + speed_noise_rpm * n(rng));
    s.down.push_back(up - rate_deg_s / 6.0 + speed_noise_rpm * n(rng));
    s.torque.push_back(torque_of(d(t)));
  }
  return s;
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
