// response.hpp — frequency and damping of a recorded decaying oscillation, from the time domain.
//
// Design note. This is the independent check of the modal analysis: it looks only at a signal
// (for example the TIS-plane relative speed after a tip-in, which oscillates about zero once
// the torque is constant), never at the model. Zero crossings are located by linear
// interpolation between samples; the frequency is the number of half periods over the time
// between the first and last crossing. Damping is the mean logarithmic decrement of successive
// half-cycle peaks, zeta = delta / sqrt(4 pi^2 + delta^2) with delta per full cycle. The signal
// must oscillate about zero; nothing is detrended, because removing a fitted trend from a
// decaying oscillation biases its crossings. Counting stops at the first half cycle whose peak
// is below `floor_fraction` of the largest peak so far, so a decayed tail (where slower modes
// or numerical noise take over) cannot dilute the result.
#pragma once

#include <span>

namespace dl::twin {

struct Oscillation {
  bool ok = false;  // at least three zero crossings in the window
  double freq_hz = 0.0;
  double zeta = 0.0;
  int half_cycles = 0;
  double first_crossing_s = 0.0;
  double last_crossing_s = 0.0;
};

// Samples t_s (increasing) and y of equal length; only samples in [t_begin_s, t_end_s] count.
[[nodiscard]] Oscillation measure_oscillation(std::span<const double> t_s, std::span<const double> y, double t_begin_s,
                                              double t_end_s, double floor_fraction = 0.02) noexcept;

}  // namespace dl::twin
