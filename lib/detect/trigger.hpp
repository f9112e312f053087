// trigger.hpp — the event trigger: pedal edges (Eq. 8), or the torqtrigz torque boxcar without a
// pedal.
//
// Design note. With a pedal, the pedal rising through `pedal_on_pct` is a rise (a TI candidate)
// and falling through `pedal_off_pct` (< on, the hysteresis) a fall; the crossing time is
// interpolated between grid rows. Without a pedal channel the torque trigger of the
// dissertation's `torqtrigz` takes over: a boxcar mean of the CAN torque over `torque_mean_s`
// crossing `torque_on_nm` / `torque_off_nm` (torqtrigz compares 50-sample means with a 15 Nm
// threshold); the time is the crossing of the mean minus half the boxcar (the mean's delay). Both
// use the one HysteresisEdge; which of TI, TO or SB an edge makes is the stab rule's business
// (stab.hpp), not the trigger's.
#pragma once

#include <cstdint>

#include "detect/boxcar.hpp"
#include "detect/detector_config.hpp"
#include "detect/detector_row.hpp"
#include "detect/hysteresis.hpp"

namespace dl::detect {

struct TriggerStep {
  bool ok = false;  // false: the trigger signal is invalid on this row
  Edge edge{};
};

class Trigger {
 public:
  void configure(const DetectorConfig& config);  // allocates the boxcar
  [[nodiscard]] TriggerStep step(const DetectorRow& row) noexcept;
  // A new time segment: no edge is interpolated and no mean carried across it.
  void restart() noexcept {
    edge_.interrupt();
    boxcar_.reset();
  }
  [[nodiscard]] TriggerSource source() const noexcept {
    return use_pedal_ ? TriggerSource::pedal : TriggerSource::torque;
  }

 private:
  TriggerStep pedal(const DetectorRow& row) noexcept;
  TriggerStep torque(const DetectorRow& row) noexcept;

  bool use_pedal_ = true;
  HysteresisEdge edge_;
  Boxcar boxcar_;
  std::int64_t lag_ns_ = 0;  // of the boxcar mean behind the torque
};

}  // namespace dl::detect
