// vdv.cpp — sliding fourth-power sums, TOSSd and the torque-weighted dose.
#include "dsp/vdv.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace dl::dsp {

namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

double fourth(double v) noexcept {
  const double sq = v * v;
  return sq * sq;
}

bool vdv_config_valid(const VdvConfig& c) noexcept {
  return std::isfinite(c.sample_rate_hz) && c.sample_rate_hz > 0.0 && std::isfinite(c.window_s) && c.window_s > 0.0 &&
         c.overlap >= 0.0 && c.overlap < 1.0 && c.window_s * c.sample_rate_hz < 1e8;
}

}  // namespace

bool SlidingVdv::configure(const VdvConfig& config) {
  n_ = 0;
  ring_.clear();
  bad_.clear();
  if (!vdv_config_valid(config)) return false;
  const auto n = static_cast<std::size_t>(std::llround(config.window_s * config.sample_rate_hz));
  if (n == 0) return false;
  const auto hop = static_cast<std::size_t>(std::llround(static_cast<double>(n) * (1.0 - config.overlap)));
  n_ = n;
  hop_ = hop == 0 ? 1 : hop;
  fs_hz_ = config.sample_rate_hz;
  ring_.assign(n_, 0.0);
  bad_.assign(n_, 0);
  reset();
  return true;
}

void SlidingVdv::reset() noexcept {
  std::fill(ring_.begin(), ring_.end(), 0.0);
  std::fill(bad_.begin(), bad_.end(), std::uint8_t{0});
  pos_ = 0;
  count_ = 0;
  sum_ = 0.0;
  comp_ = 0.0;
  bad_in_window_ = 0;
  since_resum_ = 0;
  last_ = VdvWindow{};
}

void SlidingVdv::add(double v) noexcept {
  // Neumaier summation: the window sum is updated by +new and -old every sample.
  const double t = sum_ + v;
  comp_ += std::abs(sum_) >= std::abs(v) ? (sum_ - t) + v : (v - t) + sum_;
  sum_ = t;
}

void SlidingVdv::resum() noexcept {
  sum_ = 0.0;
  comp_ = 0.0;
  for (double q : ring_) add(q);
  since_resum_ = 0;
}

bool SlidingVdv::process(double a_w) noexcept {
  if (n_ == 0) return false;
  const bool bad = !std::isfinite(a_w);
  const double q = bad ? 0.0 : fourth(a_w);
  if (count_ >= n_) {
    add(-ring_[pos_]);
    bad_in_window_ -= bad_[pos_];
  }
  ring_[pos_] = q;
  bad_[pos_] = bad ? 1U : 0U;
  add(q);
  bad_in_window_ += bad ? 1U : 0U;
  pos_ = (pos_ + 1) % n_;
  ++count_;
  if (++since_resum_ >= n_) resum();
  if (count_ < n_ || (count_ - n_) % hop_ != 0) return false;
  const double total = std::max(0.0, sum_ + comp_);
  last_ = VdvWindow{count_ - n_, n_, std::sqrt(std::sqrt(total / fs_hz_)), bad_in_window_};
  return true;
}

bool TossdEstimator::configure(const TossdConfig& c) noexcept {
  gain_ = 0.0;
  primed_ = false;
  const bool ok = std::isfinite(c.sample_rate_hz) && c.sample_rate_hz > 0.0 && std::isfinite(c.tire_radius_m) &&
                  c.tire_radius_m > 0.0 && std::isfinite(c.final_drive_ratio) && c.final_drive_ratio > 0.0 &&
                  std::isfinite(c.efficiency) && c.efficiency > 0.0;
  if (!ok) return false;
  gain_ = 2.0 * std::numbers::pi * c.tire_radius_m * c.efficiency * c.sample_rate_hz / (60.0 * c.final_drive_ratio);
  return true;
}

double TossdEstimator::process_mps2(double toss_rpm) noexcept {
  if (!std::isfinite(toss_rpm)) {
    ++nonfinite_;
    primed_ = false;
    return 0.0;
  }
  const double d = primed_ ? toss_rpm - previous_rpm_ : 0.0;
  previous_rpm_ = toss_rpm;
  primed_ = true;
  return gain_ * d;
}

bool VdvMeter::configure(const VdvConfig& vdv, IsoWeighting weighting) {
  const bool w_ok = configure_weighting(weighting_, weighting, vdv.sample_rate_hz);
  return vdv_.configure(vdv) && w_ok;
}

void VdvMeter::reset() noexcept {
  weighting_.reset();
  vdv_.reset();
}

bool VdvMeter::process(double accel) noexcept {
  const double w = weighting_.process(accel);
  return vdv_.process(std::isfinite(accel) ? w : nan);
}

bool TwvdvMeter::configure(const TwvdvConfig& config) {
  config_ = config;
  diff_scale_ = config.torque_difference == TorqueDifference::per_second ? config.vdv.sample_rate_hz : 1.0;
  const bool wa = configure_weighting(weight_accel_, config.weighting, config.vdv.sample_rate_hz);
  const bool wt = configure_weighting(weight_torque_, config.weighting, config.vdv.sample_rate_hz);
  const bool va = vdv_accel_.configure(config.vdv);
  const bool vt = vdv_torque_.configure(config.vdv);
  reset();
  return wa && wt && va && vt;
}

void TwvdvMeter::reset() noexcept {
  weight_accel_.reset();
  weight_torque_.reset();
  vdv_accel_.reset();
  vdv_torque_.reset();
  torque_primed_ = false;
  previous_torque_ = 0.0;
  last_ = TwvdvWindow{};
}

bool TwvdvMeter::process(double accel, double torque_nm) noexcept {
  const double wa = weight_accel_.process(accel);
  double diff = nan;
  if (std::isfinite(torque_nm)) {
    diff = torque_primed_ ? (torque_nm - previous_torque_) * diff_scale_ : 0.0;
    previous_torque_ = torque_nm;
    torque_primed_ = true;
  } else {
    torque_primed_ = false;
  }
  const double wt = weight_torque_.process(diff);
  const bool done_a = vdv_accel_.process(std::isfinite(accel) ? wa : nan);
  const bool done_t = vdv_torque_.process(std::isfinite(diff) ? wt : nan);
  if (!(done_a && done_t)) return false;
  const VdvWindow& a = vdv_accel_.last();
  const VdvWindow& t = vdv_torque_.last();
  last_.first_sample = a.first_sample;
  last_.samples = a.samples;
  last_.vdv_accel = a.vdv;
  last_.vdv_torque = t.vdv;
  last_.twvdv_product = a.vdv * t.vdv;
  last_.twvdv_geometric = std::sqrt(a.vdv * t.vdv);
  last_.twvdv = config_.form == TwvdvForm::product_eq22 ? last_.twvdv_product : last_.twvdv_geometric;
  last_.valid = a.valid() && t.valid();
  return true;
}

}  // namespace dl::dsp
