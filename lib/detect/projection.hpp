// projection.hpp — shaft speeds reflected onto the transmission-input (TIS) plane (Eq. 2-5).
//
// Design note. Comparing rotating components needs them on one plane (Ch. 2.3, Fig. 6): the
// transmission output speed is multiplied by the engaged gear's ratio (Eq. 4); the road-plane
// speeds (differential ring gear, wheels) by the gear ratio times the final-drive ratio. Eq. 3 is
// printed as a sum `(i_transmission + i_final drive ratio)`; the kinematics (and Fig. 6, where the
// projected traces lie on top of each other) need the product, which is what we use. Engine speed
// is already on the TIS plane when the lock-up clutch is closed; its difference to TIS is the
// converter slip (Eq. 16), so it is never scaled.
//
// A gear outside 1..max_gears (neutral, park, a shift in progress reported as 0, or an absent
// gear channel) has no ratio: projected values are then invalid, never a guess.
#pragma once

#include <array>
#include <cstddef>

#include "config/gears.hpp"

namespace dl::detect {

using config::max_gears;  // the one constant (lib/config); named here for the detector's code

struct DrivelineRatios {
  std::array<double, max_gears> gear{};  // gear[g - 1]: TIS / TOS in gear g; 0 = not fitted
  double final_drive = 0.0;              // ring gear / pinion (TOS plane -> road plane)

  // Ratio TIS/TOS of gear g, or 0 when g has none.
  [[nodiscard]] double gear_ratio(int g) const noexcept {
    return (g >= 1 && g <= max_gears) ? gear[static_cast<std::size_t>(g - 1)] : 0.0;
  }
  // True when every fitted gear ratio and the final drive are finite and positive.
  [[nodiscard]] bool valid() const noexcept;
};

// Multipliers from each measured plane to the TIS plane for one gear (0 = cannot project).
struct TisScale {
  double tos = 0.0;   // Eq. 4: i_gear
  double road = 0.0;  // Eq. 3 (as a product): i_gear * i_final_drive
  [[nodiscard]] bool valid() const noexcept { return tos > 0.0 && road > 0.0; }
};

[[nodiscard]] TisScale tis_scale(const DrivelineRatios& ratios, int gear) noexcept;

// The gear whose ratio is closest to tis_rpm / tos_rpm, when it lies within `tolerance`
// (relative); 0 otherwise (slipping shift, clutch open, standstill below min_tos_rpm).
[[nodiscard]] int gear_from_speeds(const DrivelineRatios& ratios, double tis_rpm, double tos_rpm, double tolerance,
                                   double min_tos_rpm) noexcept;

}  // namespace dl::detect
