// detector_config.hpp — the event detector's settings, declared once and validated before use.
//
// Design note. Every part of the detector (trigger, stab rule, gear tracker, capture ring,
// metrics) is configured from this one struct; the parts keep only what they derive from it, so
// a setting has a single owner. The grid helpers at the bottom turn seconds into grid samples or
// nanoseconds the same way everywhere, so two parts never round one setting differently.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "detect/projection.hpp"

namespace dl::detect {

enum class GearSource : std::uint8_t { channel, ratio, automatic };  // automatic: channel, else ratio

struct DetectorConfig {
  double sample_rate_hz = 500.0;
  // Trigger (Eq. 8).
  double pedal_on_pct = 5.0;   // TI when the pedal rises above this
  double pedal_off_pct = 4.0;  // TO when it falls below this (hysteresis)
  double sb_max_s = 1.0;       // TI then TO within this is a stab
  double torque_on_nm = 15.0;  // fallback trigger without a pedal (torqtrigz threshold)
  double torque_off_nm = 5.0;
  double torque_mean_s = 0.1;  // boxcar of the torque trigger (torqtrigz: 50 samples)
  bool use_pedal = true;       // false: torque trigger (set by the pipeline when no pedal)
  // Gear tracking.
  GearSource gear_source = GearSource::automatic;
  double shift_guard_s = 0.5;      // a trigger this soon after a gear change is rejected
  double ratio_tolerance = 0.08;   // TIS/TOS vs the gear ratio, relative
  double ratio_mismatch_s = 0.15;  // a mismatch this long inside a window rejects it
  double min_tos_rpm = 150.0;      // below this the ratio is not checked
  // Window.
  double pre_s = 0.5;
  double post_s = 2.5;
  double metric_window_s = 1.5;  // the dissertation's truncation after the trigger
  std::size_t max_captures = 4;
  std::size_t max_invalid_samples = 0;  // per signal; more makes that signal's metrics invalid
  // Metrics.
  double shuffle_band_low_hz = 1.0;
  double shuffle_band_high_hz = 12.0;
  int shuffle_band_order = 2;
  double torque_lowpass_hz = 25.0;
  double ramp_base_s = 0.1;  // pre-trigger torque level: mean over this long
  double min_ramp_delta_nm = 10.0;
  double slip_locked_rpm_s = 3.0;     // slip factor (Eq. 10) at most this: locked
  double flare_open_fraction = 0.05;  // peak flare above this fraction of TIS: open (the 5 % agreement)
  double settle_fraction = 0.97;      // the torque has settled once this fraction of its change is done
  double lock_flare_rpm = 15.0;       // |engine - TIS| below this ...
  double lock_hold_s = 0.05;          // ... for this long: the lock-up clutch has closed
  double onset_delay_s = 0.0;         // added to the onset (skips what follows an impact)
  double lash_band_nm = 15.0;         // |prop torque| below this is the flat lash region
  double lash_exit_nm = 25.0;         // a contact side is known once |torque| exceeds this
  double lash_min_flat_s = 0.015;
  DrivelineRatios ratios{};
};

// Human-readable problems with a configuration (empty when valid).
[[nodiscard]] std::vector<std::string> validate(const DetectorConfig& config);

// Grid samples in `seconds` at `rate_hz`, rounded to the nearest.
[[nodiscard]] inline std::size_t grid_samples(double seconds, double rate_hz) noexcept {
  return static_cast<std::size_t>(std::llround(seconds * rate_hz));
}

// `seconds` in nanoseconds, rounded to the nearest.
[[nodiscard]] inline std::int64_t duration_ns(double seconds) noexcept { return std::llround(seconds * 1e9); }

// The grid period at `rate_hz`, rounded to the nearest nanosecond.
[[nodiscard]] inline std::int64_t grid_period_ns(double rate_hz) noexcept { return std::llround(1e9 / rate_hz); }

}  // namespace dl::detect
