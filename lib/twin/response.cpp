// response.cpp — zero-crossing frequency and log-decrement damping of a sampled oscillation.
#include "twin/response.hpp"

#include <algorithm>
#include <cmath>

namespace dl::twin {

Oscillation measure_oscillation(std::span<const double> t_s, std::span<const double> y, double t_begin_s,
                                double t_end_s, double floor_fraction) noexcept {
  Oscillation out;
  const std::size_t n = std::min(t_s.size(), y.size());
  double first = 0.0, last = 0.0;
  int crossings = 0;
  double peak = 0.0;  // largest |y| since the previous crossing
  double prev_peak = 0.0;
  double max_peak = 0.0;
  double log_dec_sum = 0.0;
  int log_dec_count = 0;
  for (std::size_t i = 1; i < n; ++i) {
    if (t_s[i - 1] < t_begin_s || t_s[i] > t_end_s) continue;
    peak = std::max(peak, std::abs(y[i - 1]));
    const bool cross = (y[i - 1] < 0.0 && y[i] >= 0.0) || (y[i - 1] > 0.0 && y[i] <= 0.0);
    if (!cross) continue;
    // A half cycle that has decayed into the floor ends the measurement at its start crossing.
    if (crossings >= 1 && peak < floor_fraction * max_peak) break;
    max_peak = std::max(max_peak, crossings >= 1 ? peak : 0.0);
    const double tc = t_s[i - 1] + (t_s[i] - t_s[i - 1]) * y[i - 1] / (y[i - 1] - y[i]);
    if (crossings == 0) first = tc;
    last = tc;
    if (crossings >= 2 && prev_peak > 0.0 && peak > 0.0) {
      log_dec_sum += std::log(prev_peak / peak);
      ++log_dec_count;
    }
    if (crossings >= 1) prev_peak = peak;
    peak = 0.0;
    ++crossings;
  }
  if (crossings < 3 || last <= first) return out;
  constexpr double two_pi = 6.283185307179586;
  out.ok = true;
  out.half_cycles = crossings - 1;
  out.first_crossing_s = first;
  out.last_crossing_s = last;
  out.freq_hz = 0.5 * static_cast<double>(out.half_cycles) / (last - first);
  if (log_dec_count > 0) {
    const double delta = 2.0 * log_dec_sum / static_cast<double>(log_dec_count);  // per full cycle
    out.zeta = delta / std::sqrt(two_pi * two_pi + delta * delta);
  }
  return out;
}

}  // namespace dl::twin
