#include "detect/detector_config.hpp"

#include "detect/text_format.hpp"

namespace dl::detect {
namespace {

void check_range(std::vector<std::string>& problems, const char* name, double v, double lo, double hi) {
  if (!(std::isfinite(v) && v >= lo && v <= hi))
    problems.push_back(text_format("{} = {} is outside [{}, {}]", name, v, lo, hi));
}

}  // namespace

std::vector<std::string> validate(const DetectorConfig& c) {
  std::vector<std::string> p;
  check_range(p, "sample_rate_hz", c.sample_rate_hz, 50.0, 20000.0);
  check_range(p, "pedal_on_pct", c.pedal_on_pct, 0.1, 90.0);
  check_range(p, "pedal_off_pct", c.pedal_off_pct, 0.0, 90.0);
  if (c.pedal_off_pct > c.pedal_on_pct) p.push_back("pedal_off_pct must not exceed pedal_on_pct");
  check_range(p, "sb_max_s", c.sb_max_s, 0.05, 5.0);
  check_range(p, "torque_on_nm", c.torque_on_nm, -500.0, 2000.0);
  check_range(p, "torque_off_nm", c.torque_off_nm, -500.0, 2000.0);
  if (c.torque_off_nm > c.torque_on_nm) p.push_back("torque_off_nm must not exceed torque_on_nm");
  check_range(p, "torque_mean_s", c.torque_mean_s, 0.0, 1.0);
  check_range(p, "shift_guard_s", c.shift_guard_s, 0.0, 10.0);
  check_range(p, "ratio_tolerance", c.ratio_tolerance, 0.001, 0.5);
  check_range(p, "ratio_mismatch_s", c.ratio_mismatch_s, 0.0, 5.0);
  check_range(p, "min_tos_rpm", c.min_tos_rpm, 0.0, 10000.0);
  check_range(p, "pre_s", c.pre_s, 0.0, 5.0);
  check_range(p, "post_s", c.post_s, 0.2, 10.0);
  if (c.post_s <= c.sb_max_s) p.push_back("post_s must exceed sb_max_s (a window fills only after its type is known)");
  check_range(p, "metric_window_s", c.metric_window_s, 0.1, c.post_s);
  if (c.max_captures < 1 || c.max_captures > 32) p.push_back("max_captures must be in [1, 32]");
  check_range(p, "shuffle_band_low_hz", c.shuffle_band_low_hz, 0.01, c.sample_rate_hz / 2.0);
  check_range(p, "shuffle_band_high_hz", c.shuffle_band_high_hz, c.shuffle_band_low_hz, c.sample_rate_hz / 2.0);
  if (c.shuffle_band_order < 1 || c.shuffle_band_order > 8) p.push_back("shuffle_band_order must be in [1, 8]");
  check_range(p, "torque_lowpass_hz", c.torque_lowpass_hz, 0.1, c.sample_rate_hz / 2.0);
  check_range(p, "ramp_base_s", c.ramp_base_s, 0.0, c.pre_s);
  check_range(p, "min_ramp_delta_nm", c.min_ramp_delta_nm, 0.0, 5000.0);
  check_range(p, "slip_locked_rpm_s", c.slip_locked_rpm_s, 0.0, 1000.0);
  check_range(p, "flare_open_fraction", c.flare_open_fraction, 0.0, 1.0);
  check_range(p, "settle_fraction", c.settle_fraction, 0.5, 1.0);
  check_range(p, "lock_flare_rpm", c.lock_flare_rpm, 0.0, 1000.0);
  check_range(p, "lock_hold_s", c.lock_hold_s, 0.0, 2.0);
  check_range(p, "onset_delay_s", c.onset_delay_s, 0.0, 2.0);
  check_range(p, "lash_band_nm", c.lash_band_nm, 0.0, 1000.0);
  check_range(p, "lash_exit_nm", c.lash_exit_nm, c.lash_band_nm, 1000.0);
  check_range(p, "lash_min_flat_s", c.lash_min_flat_s, 0.0, 1.0);
  if (c.gear_source == GearSource::ratio && !c.ratios.valid())
    p.push_back("gear_source ratio needs valid gear and final-drive ratios");
  return p;
}

}  // namespace dl::detect
