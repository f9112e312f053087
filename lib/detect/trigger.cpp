#include "detect/trigger.hpp"

namespace dl::detect {

void Trigger::configure(const DetectorConfig& config) {
  use_pedal_ = config.use_pedal;
  if (use_pedal_) {
    edge_.configure(config.pedal_on_pct, config.pedal_off_pct);
  } else {
    edge_.configure(config.torque_on_nm, config.torque_off_nm);
  }
  boxcar_.configure(grid_samples(config.torque_mean_s, config.sample_rate_hz));
  // The boxcar mean lags the torque by (m - 1) / 2 samples.
  lag_ns_ = static_cast<std::int64_t>(boxcar_.length() - 1) * grid_period_ns(config.sample_rate_hz) / 2;
}

TriggerStep Trigger::step(const DetectorRow& row) noexcept { return use_pedal_ ? pedal(row) : torque(row); }

TriggerStep Trigger::pedal(const DetectorRow& row) noexcept {
  const std::size_t p = index(WindowSignal::pedal_pct);
  if (!row.valid[p]) {
    edge_.interrupt();
    return {};
  }
  return {true, edge_.step(row.t_ns, row.value[p])};
}

TriggerStep Trigger::torque(const DetectorRow& row) noexcept {
  const std::size_t q = index(WindowSignal::engine_torque_nm);
  if (!row.valid[q]) {
    edge_.interrupt();
    boxcar_.reset();
    return {};
  }
  boxcar_.push(row.value[q]);
  if (!boxcar_.full()) return {true, {}};
  Edge e = edge_.step(row.t_ns, boxcar_.mean());
  if (e.direction != 0) e.t_ns -= lag_ns_;
  return {true, e};
}

}  // namespace dl::detect
