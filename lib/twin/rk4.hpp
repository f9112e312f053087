// rk4.hpp — the classic fourth-order Runge-Kutta step the twin integrates with.
//
// Design note. One template for every fixed-size state so the simulator and the closed-form tests
// run the very same arithmetic. `f(t, x, dx)` writes the derivative; nothing is allocated.
#pragma once

#include <array>
#include <cstddef>

namespace dl::twin {

template <std::size_t N, typename F>
void rk4_step(F&& f, double t, std::array<double, N>& x, double h) noexcept {
  std::array<double, N> k1, k2, k3, k4, xs;
  f(t, x, k1);
  for (std::size_t i = 0; i < N; ++i) xs[i] = x[i] + 0.5 * h * k1[i];
  f(t + 0.5 * h, xs, k2);
  for (std::size_t i = 0; i < N; ++i) xs[i] = x[i] + 0.5 * h * k2[i];
  f(t + 0.5 * h, xs, k3);
  for (std::size_t i = 0; i < N; ++i) xs[i] = x[i] + h * k3[i];
  f(t + h, xs, k4);
  for (std::size_t i = 0; i < N; ++i) x[i] += h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
}

}  // namespace dl::twin
