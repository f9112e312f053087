// contact.hpp — the backlash contact law shared by every lash element of the twin.
//
// Design note. This is Modelica's Rotational.Components.ElastoBacklash law: with the relative
// angle d measured from the centre of a gap of total width 2*half_gap,
//   in the gap (|d| <= half_gap)  torque = 0;
//   in contact (d > half_gap)     tau_c = k*(d - half_gap), tau_d = c*w,
//                                 torque = 0                      if tau_c + tau_d <= 0
//                                        = tau_c + min(tau_c, tau_d) otherwise
// (mirrored for the coast side). The damping torque is limited to the spring torque, so the
// contact torque is continuous at the instant of contact (no damping impulse on impact) and the
// damper can never pull the two faces together: a separating contact releases at zero torque.
// Drive (d > 0) and coast (d < 0) sides have their own stiffness and damping (hypoid gears and
// dampers are asymmetric). With the gap switched off the element is a plain spring-damper.
#pragma once

#include <algorithm>
#include <cstdint>

namespace dl::twin {

struct LashElement {
  double half_gap_rad = 0.0;
  double k_drive = 0.0;  // Nm/rad at the element's plane
  double c_drive = 0.0;  // Nm s/rad
  double k_coast = 0.0;
  double c_coast = 0.0;
  bool has_gap = true;
};

[[nodiscard]] inline double contact_torque(const LashElement& e, double d, double w) noexcept {
  if (!e.has_gap) return d >= 0.0 ? e.k_drive * d + e.c_drive * w : e.k_coast * d + e.c_coast * w;
  if (d > e.half_gap_rad) {
    const double tau_c = e.k_drive * (d - e.half_gap_rad);
    const double tau_d = e.c_drive * w;
    return tau_c + tau_d <= 0.0 ? 0.0 : tau_c + std::min(tau_c, tau_d);
  }
  if (d < -e.half_gap_rad) {
    const double tau_c = e.k_coast * (d + e.half_gap_rad);
    const double tau_d = e.c_coast * w;
    return tau_c + tau_d >= 0.0 ? 0.0 : tau_c + std::max(tau_c, tau_d);
  }
  return 0.0;
}

// -1 coast contact, 0 in the gap, +1 drive contact (an element without gap is always in contact).
[[nodiscard]] inline std::int8_t contact_side(const LashElement& e, double d) noexcept {
  if (d > e.half_gap_rad) return 1;
  if (d < -e.half_gap_rad) return -1;
  if (!e.has_gap) return d >= 0.0 ? 1 : -1;
  return 0;
}

// The relative angle at which the element carries `torque` statically (inverse of the law).
[[nodiscard]] inline double static_deflection(const LashElement& e, double torque) noexcept {
  const double gap = e.has_gap ? e.half_gap_rad : 0.0;
  return torque >= 0.0 ? gap + torque / e.k_drive : -gap + torque / e.k_coast;
}

}  // namespace dl::twin
