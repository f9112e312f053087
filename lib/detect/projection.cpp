#include "detect/projection.hpp"

#include <cmath>

namespace dl::detect {

bool DrivelineRatios::valid() const noexcept {
  if (!(std::isfinite(final_drive) && final_drive > 0.0)) return false;
  bool any = false;
  for (const double r : gear) {
    if (!std::isfinite(r) || r < 0.0) return false;
    any = any || r > 0.0;
  }
  return any;
}

TisScale tis_scale(const DrivelineRatios& ratios, int gear) noexcept {
  const double i_gear = ratios.gear_ratio(gear);
  if (!(i_gear > 0.0) || !(ratios.final_drive > 0.0)) return {};
  return {i_gear, i_gear * ratios.final_drive};
}

int gear_from_speeds(const DrivelineRatios& ratios, double tis_rpm, double tos_rpm, double tolerance,
                     double min_tos_rpm) noexcept {
  if (!(std::isfinite(tis_rpm) && std::isfinite(tos_rpm)) || tos_rpm < min_tos_rpm) return 0;
  const double measured = tis_rpm / tos_rpm;
  int best = 0;
  double best_error = tolerance;
  for (int g = 1; g <= max_gears; ++g) {
    const double r = ratios.gear_ratio(g);
    if (!(r > 0.0)) continue;
    const double error = std::fabs(measured / r - 1.0);
    if (error <= best_error) {
      best_error = error;
      best = g;
    }
  }
  return best;
}

}  // namespace dl::detect
