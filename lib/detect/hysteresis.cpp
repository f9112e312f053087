#include "detect/hysteresis.hpp"

#include <algorithm>
#include <cmath>

namespace dl::detect {

std::int64_t crossing_ns(std::int64_t t0, double v0, std::int64_t t1, double v1, double level) noexcept {
  const double dv = v1 - v0;
  const double w = dv != 0.0 ? std::clamp((level - v0) / dv, 0.0, 1.0) : 1.0;
  return t0 + static_cast<std::int64_t>(std::llround(w * static_cast<double>(t1 - t0)));
}

void HysteresisEdge::configure(double on_level, double off_level) noexcept {
  on_ = on_level;
  off_ = off_level;
  above_ = have_previous_ = false;
  previous_value_ = 0.0;
  previous_ns_ = 0;
}

Edge HysteresisEdge::step(std::int64_t t_ns, double value) noexcept {
  Edge e;
  if (have_previous_) {
    if (!above_ && value > on_) {
      e = {1, crossing_ns(previous_ns_, previous_value_, t_ns, value, on_)};
    } else if (above_ && value < off_) {
      e = {-1, crossing_ns(previous_ns_, previous_value_, t_ns, value, off_)};
    }
  }
  if (e.direction > 0 || (!have_previous_ && value > on_)) above_ = true;
  if (e.direction < 0 || (!have_previous_ && value < off_)) above_ = false;
  have_previous_ = true;
  previous_value_ = value;
  previous_ns_ = t_ns;
  return e;
}

}  // namespace dl::detect
