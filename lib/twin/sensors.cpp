// sensors.cpp — tone-wheel edge timing or counting, and low-passed analog channels.
#include "twin/sensors.hpp"

#include <algorithm>
#include <cmath>

namespace dl::twin {

void ToothedWheel::configure(int teeth, double timer_resolution_s, double pitch_error_rms, Rng& rng,
                             SpeedMethod method) {
  teeth_ = std::clamp(teeth, 1, max_teeth);
  method_ = method == SpeedMethod::count_per_cycle ? method : SpeedMethod::edge_timed;
  pitch_ = 6.283185307179586 / teeth_;
  timer_ = timer_resolution_s;
  inv_timer_ = 1.0 / timer_resolution_s;
  // Unit draws scaled here rather than a distribution of that rms: the same numbers as
  // normal_distribution(0, rms) gives (it scales the same unit draw), and rms 0 is allowed.
  std::normal_distribution<double> normal(0.0, 1.0);
  double mean = 0.0;
  for (int i = 0; i < teeth_; ++i) mean += error_[static_cast<std::size_t>(i)] = normal(rng) * pitch_error_rms;
  mean /= teeth_;
  for (int i = 0; i < teeth_; ++i) error_[static_cast<std::size_t>(i)] -= mean;  // a wheel closes on itself
}

double ToothedWheel::edge_angle(std::int64_t k) const noexcept {
  const auto tooth = static_cast<std::size_t>(((k % teeth_) + teeth_) % teeth_);
  return (static_cast<double>(k) + error_[tooth]) * pitch_;
}

void ToothedWheel::reset(double t_s, double angle_rad, double speed_rad_s) noexcept {
  next_edge_ = static_cast<std::int64_t>(std::floor(angle_rad / pitch_)) + 1;
  while (edge_angle(next_edge_ - 1) > angle_rad) --next_edge_;
  while (edge_angle(next_edge_) <= angle_rad) ++next_edge_;
  next_angle_ = edge_angle(next_edge_);
  next_tooth_ = static_cast<int>(((next_edge_ % teeth_) + teeth_) % teeth_);
  edges_ = 0;
  have_ref_ = false;
  last_edge_t_ = ref_edge_t_ = t_s;
  speed_ = speed_rad_s;
  counted_ = counted_at_slot_ = 0;
  slot_t_ = t_s;
}

void ToothedWheel::update(double t0_s, double a0_rad, double t1_s, double a1_rad) noexcept {
  if (a1_rad <= a0_rad || next_angle_ > a1_rad) return;  // no edge in this step (or turning back)
  if (method_ == SpeedMethod::count_per_cycle) {
    count_edges(t0_s, a0_rad, (t1_s - t0_s) / (a1_rad - a0_rad), a1_rad);
    return;
  }
  // Edges in between are only counted; the window's end is the step's last edge. Walk forward
  // from the next edge (a few per step at most) keeping the tooth index without a division.
  std::int64_t last = next_edge_;
  int tooth = next_tooth_;
  double last_angle = next_angle_;
  for (;;) {
    const int t_next = tooth + 1 == teeth_ ? 0 : tooth + 1;
    const double a_next = (static_cast<double>(last + 1) + error_[static_cast<std::size_t>(t_next)]) * pitch_;
    if (a_next > a1_rad) break;
    ++last;
    tooth = t_next;
    last_angle = a_next;
  }
  const double scale = (t1_s - t0_s) / (a1_rad - a0_rad);
  const auto stamp = [this](double t) { return timer_ * std::floor(t * inv_timer_ + 0.5); };
  if (!have_ref_) {  // the first edge ever seen opens the first window
    ref_edge_t_ = stamp(t0_s + (next_angle_ - a0_rad) * scale);
    have_ref_ = true;
    edges_ += last - next_edge_;
  } else {
    edges_ += last - next_edge_ + 1;
  }
  last_edge_t_ = stamp(t0_s + (last_angle - a0_rad) * scale);
  next_edge_ = last + 1;
  next_tooth_ = tooth + 1 == teeth_ ? 0 : tooth + 1;
  next_angle_ = (static_cast<double>(next_edge_) + error_[static_cast<std::size_t>(next_tooth_)]) * pitch_;
}

// Every edge stamped, because the slot that closes a cycle may fall inside this step.
void ToothedWheel::count_edges(double t0_s, double a0_rad, double scale_s_per_rad, double a1_rad) noexcept {
  while (next_angle_ <= a1_rad) {
    const double t = t0_s + (next_angle_ - a0_rad) * scale_s_per_rad;
    recent_t_[static_cast<std::size_t>(counted_) % recent_edges] = timer_ * std::floor(t * inv_timer_ + 0.5);
    ++counted_;
    ++next_edge_;
    next_tooth_ = next_tooth_ + 1 == teeth_ ? 0 : next_tooth_ + 1;
    next_angle_ = (static_cast<double>(next_edge_) + error_[static_cast<std::size_t>(next_tooth_)]) * pitch_;
  }
}

// Edges stamped up to the slot, over the cycle since the previous slot; later ones open the next.
double ToothedWheel::sample_count(double t_s) noexcept {
  if (t_s <= slot_t_) return speed_;
  std::int64_t upto = counted_;
  while (upto > counted_at_slot_ && counted_ - upto < static_cast<std::int64_t>(recent_edges) &&
         recent_t_[static_cast<std::size_t>(upto - 1) % recent_edges] > t_s) {
    --upto;
  }
  speed_ = static_cast<double>(upto - counted_at_slot_) * pitch_ / (t_s - slot_t_);
  counted_at_slot_ = upto;
  slot_t_ = t_s;
  return speed_;
}

double ToothedWheel::sample(double t_s) noexcept {
  if (method_ == SpeedMethod::count_per_cycle) return sample_count(t_s);
  if (edges_ > 0 && last_edge_t_ > ref_edge_t_) {
    speed_ = static_cast<double>(edges_) * pitch_ / (last_edge_t_ - ref_edge_t_);
    ref_edge_t_ = last_edge_t_;
    edges_ = 0;
  }
  return speed_;
}

void AnalogChannel::configure(double bandwidth_hz, double noise_rms, double resolution) noexcept {
  instant_ = !(bandwidth_hz > 0.0);
  tau_s_ = instant_ ? 0.0 : 1.0 / (6.283185307179586 * bandwidth_hz);
  noise_ = noise_rms;
  resolution_ = resolution;
}

void AnalogChannel::update(double value, double dt_s) noexcept {
  if (instant_) {  // y + (value - y) * 1 need not round to value
    y_ = value;
    return;
  }
  if (dt_s != alpha_dt_s_) {  // the recorder updates at a fixed interval: one exp, then reuse
    alpha_dt_s_ = dt_s;
    alpha_ = 1.0 - std::exp(-dt_s / tau_s_);
  }
  y_ += (value - y_) * alpha_;
}

double AnalogChannel::sample(Rng& rng) noexcept { return quantise(y_ + noise_ * normal_(rng), resolution_); }

}  // namespace dl::twin
