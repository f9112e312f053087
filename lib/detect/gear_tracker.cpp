#include "detect/gear_tracker.hpp"

#include <cmath>

namespace dl::detect {

void GearTracker::configure(const DetectorConfig& config) noexcept {
  source_ = config.gear_source;
  ratios_ = config.ratios;
  ratio_tolerance_ = config.ratio_tolerance;
  min_tos_rpm_ = config.min_tos_rpm;
  ratio_mismatch_s_ = config.ratio_mismatch_s;
  sample_rate_hz_ = config.sample_rate_hz;
  shift_guard_ns_ = duration_ns(config.shift_guard_s);
  gear_ = 0;
  gear_ever_ = false;
  changed_ns_ = no_time;
  ratio_checked_ = ratio_mismatch_ = false;
}

void GearTracker::project(DetectorRow& row) const noexcept {
  const bool reported = row.gear_channel_valid && row.gear_channel >= 1 && row.gear_channel <= max_gears;
  const TisScale k = tis_scale(ratios_, reported ? row.gear_channel : gear_);
  const auto scale = [&](WindowSignal s, double factor, bool ok) {
    const std::size_t i = index(s);
    row.valid[i] = row.valid[i] && ok;
    if (row.valid[i]) row.value[i] *= factor;
  };
  scale(WindowSignal::tos_rpm, k.tos, k.tos > 0.0);
  scale(WindowSignal::diff_rpm, k.road, k.road > 0.0);
  scale(WindowSignal::wheel_rpm, k.road, k.valid());
}

int GearTracker::gear_of(const DetectorRow& row, DetectorCounters& counters) const noexcept {
  // A gear reported (including 0, neutral) is taken, unless automatic prefers what TIS/TOS say
  // over a reported neutral.
  const bool channel_ok = row.gear_channel_valid && row.gear_channel >= 0 && row.gear_channel <= max_gears;
  const std::size_t tos = index(WindowSignal::tos_rpm);
  const bool speeds_ok = row.valid[tos] && row.valid[index(WindowSignal::tis_rpm)];
  if (row.gear_channel_valid && !channel_ok) ++counters.gear_out_of_range_rows;
  if (source_ != GearSource::ratio && channel_ok &&
      (row.gear_channel > 0 || source_ == GearSource::channel || !speeds_ok)) {
    if (row.gear_channel > 0) ++counters.gear_reported_rows;
    return row.gear_channel;
  }
  if (source_ != GearSource::channel && speeds_ok) {
    const int g = gear_from_speeds(ratios_, row.value[index(WindowSignal::tis_rpm)], row.value[tos], ratio_tolerance_,
                                   min_tos_rpm_);
    if (g > 0) ++counters.gear_inferred_rows;
    return g;
  }
  ++counters.gear_unknown_rows;
  return gear_;
}

void GearTracker::track(const DetectorRow& row, DetectorCounters& counters) noexcept {
  const int g = gear_of(row, counters);
  if (g != gear_) {
    if (gear_ever_) {
      ++counters.gear_changes;
      changed_ns_ = row.t_ns;
    }
    gear_ = g;
  }
  gear_ever_ = true;
  check_ratio(row);
}

void GearTracker::check_ratio(const DetectorRow& row) noexcept {
  const double ratio = ratios_.gear_ratio(gear_);
  const std::size_t tis = index(WindowSignal::tis_rpm);
  const std::size_t tos = index(WindowSignal::tos_rpm);
  ratio_checked_ = ratio > 0.0 && row.valid[tos] && row.valid[tis] && row.value[tos] >= min_tos_rpm_;
  ratio_mismatch_ = ratio_checked_ && std::fabs(row.value[tis] / (row.value[tos] * ratio) - 1.0) > ratio_tolerance_;
}

bool GearTracker::accepts(std::int64_t t_ns, DetectorCounters& counters) const noexcept {
  if (gear_ == 0) {
    ++counters.rejected_no_gear;
    return false;
  }
  if (changed_ns_ != no_time && t_ns - changed_ns_ < shift_guard_ns_) {
    ++counters.rejected_shift;
    return false;
  }
  return true;
}

bool GearTracker::holds(int window_gear, std::size_t& mismatch_run, DetectorCounters& counters) const noexcept {
  if (gear_ != window_gear) {
    ++counters.rejected_shift;
    return false;
  }
  if (!ratio_checked_) return true;
  mismatch_run = ratio_mismatch_ ? mismatch_run + 1 : 0;
  if (static_cast<double>(mismatch_run) / sample_rate_hz_ > ratio_mismatch_s_) {
    ++counters.rejected_ratio;
    return false;
  }
  return true;
}

}  // namespace dl::detect
