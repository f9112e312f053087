// hysteresis.hpp — a two-threshold (Schmitt) edge detector on a sampled signal, the one edge rule
// of both triggers (pedal, Eq. 8, and the torque boxcar mean of torqtrigz).
//
// Design note. The signal rises when it goes above `on_level` while low, and falls when it goes
// below `off_level` (<= on_level) while high; between the two it keeps its state, so noise around
// one threshold cannot chatter. The edge time is the linear interpolation of the crossing between
// the previous sample and this one. The first sample after a start or a gap has no previous one:
// it sets the state from its level (above on: high, below off: low) without an edge, so a gap is
// never bridged by interpolation and a signal that comes back high is not a new tip-in.
#pragma once

#include <cstdint>

namespace dl::detect {

struct Edge {
  int direction = 0;      // +1 rise, -1 fall, 0 none
  std::int64_t t_ns = 0;  // interpolated crossing (direction != 0 only)
};

class HysteresisEdge {
 public:
  void configure(double on_level, double off_level) noexcept;
  // The next sample (t_ns, value); its edge if it crossed the threshold of its state.
  Edge step(std::int64_t t_ns, double value) noexcept;
  // The signal is invalid: the next sample starts afresh (no interpolation across the gap).
  void interrupt() noexcept { have_previous_ = false; }

 private:
  double on_ = 0.0;
  double off_ = 0.0;
  bool above_ = false;
  bool have_previous_ = false;
  double previous_value_ = 0.0;
  std::int64_t previous_ns_ = 0;
};

// Time at which the segment (t0, v0) -> (t1, v1) crosses `level` (v0 and v1 on either side).
[[nodiscard]] std::int64_t crossing_ns(std::int64_t t0, double v0, std::int64_t t1, double v1, double level) noexcept;

}  // namespace dl::detect
