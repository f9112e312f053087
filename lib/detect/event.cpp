#include "detect/event.hpp"

namespace dl::detect {

std::string_view to_string(EventType t) noexcept {
  switch (t) {
    case EventType::ti:
      return "TI";
    case EventType::to:
      return "TO";
    case EventType::sb:
      return "SB";
  }
  return "?";
}

std::string_view to_string(TriggerSource s) noexcept { return s == TriggerSource::pedal ? "pedal" : "torque"; }

std::string_view to_string(TccClass c) noexcept {
  switch (c) {
    case TccClass::locked:
      return "locked";
    case TccClass::controlled_slip:
      return "controlled_slip";
    case TccClass::open:
      return "open";
    case TccClass::unknown:
      break;
  }
  return "unknown";
}

std::string_view to_string(LockupState s) noexcept {
  switch (s) {
    case LockupState::locked:
      return "locked";
    case LockupState::open:
      return "open";
    case LockupState::unknown:
      break;
  }
  return "unknown";
}

std::string_view to_string(ImpactSide s) noexcept {
  switch (s) {
    case ImpactSide::none:
      return "none";
    case ImpactSide::differential:
      return "differential";
    case ImpactSide::transmission:
      return "transmission";
    case ImpactSide::unknown:
      break;
  }
  return "unknown";
}

std::string_view to_string(WindowSignal s) noexcept {
  switch (s) {
    case WindowSignal::pedal_pct:
      return "pedal_pct";
    case WindowSignal::engine_torque_nm:
      return "engine_torque_nm";
    case WindowSignal::prop_torque_nm:
      return "prop_torque_nm";
    case WindowSignal::engine_rpm:
      return "engine_rpm";
    case WindowSignal::tis_rpm:
      return "tis_rpm";
    case WindowSignal::tos_rpm:
      return "tos_rpm";
    case WindowSignal::diff_rpm:
      return "diff_rpm";
    case WindowSignal::wheel_rpm:
      return "wheel_rpm";
    case WindowSignal::seat_g:
      return "seat_g";
    case WindowSignal::tcc_state:
      return "tcc_state";
  }
  return "?";
}

}  // namespace dl::detect
