// resample.cpp — per-channel ring, interpolation, staleness and the grid clock.
#include "dsp/resample.hpp"

#include <algorithm>
#include <cmath>

namespace dl::dsp {

namespace {

std::int64_t to_ns(double s) noexcept { return static_cast<std::int64_t>(std::llround(s * 1e9)); }

}  // namespace

void ChannelResampler::configure(const ResamplerConfig& config) noexcept {
  config_ = config;
  if (!(config_.stale_cycles > 0.0)) config_.stale_cycles = 3.0;
  if (!(config_.gap_cycles > 0.0)) config_.gap_cycles = 1.5;
  clear();
}

void ChannelResampler::clear() noexcept {
  head_ = 0;
  size_ = 0;
  n_learned_ = 0;
  cycle_s_ = 0.0;
  stale_limit_ns_ = 0;
  gap_limit_ns_ = 0;
  if (config_.nominal_cycle_s > 0.0 && std::isfinite(config_.nominal_cycle_s)) set_cycle(config_.nominal_cycle_s);
}

void ChannelResampler::set_cycle(double cycle_s) noexcept {
  cycle_s_ = cycle_s;
  stale_limit_ns_ = to_ns(config_.stale_cycles * cycle_s);
  gap_limit_ns_ = to_ns(config_.gap_cycles * cycle_s);
}

std::size_t ChannelResampler::slot(std::size_t age) const noexcept {
  return (head_ + resampler_history - age) % resampler_history;
}

std::int64_t ChannelResampler::newest_ns() const noexcept { return size_ == 0 ? 0 : t_ns_[head_]; }

void ChannelResampler::learn_interval(std::int64_t dt_ns) noexcept {
  learned_[n_learned_++] = dt_ns;
  if (n_learned_ < cycle_learning_intervals) return;
  // The median ignores the odd lost frame (a double interval) among the first few.
  std::array<std::int64_t, cycle_learning_intervals> sorted = learned_;
  std::sort(sorted.begin(), sorted.end());
  set_cycle(static_cast<double>(sorted[cycle_learning_intervals / 2]) * 1e-9);
}

void ChannelResampler::push(std::int64_t t_ns, double value) noexcept {
  if (!std::isfinite(value)) {
    ++counters_.nonfinite;
    return;
  }
  if (size_ > 0) {
    const std::int64_t dt = t_ns - t_ns_[head_];
    if (dt < 0) {
      ++counters_.backwards;
      return;
    }
    if (dt == 0) {
      ++counters_.duplicates;
      return;
    }
    if (cycle_s_ > 0.0) {
      if (dt > gap_limit_ns_) ++counters_.gaps;
    } else {
      learn_interval(dt);
    }
    head_ = (head_ + 1) % resampler_history;
  }
  t_ns_[head_] = t_ns;
  v_[head_] = value;
  size_ = std::min(size_ + 1, resampler_history);
  ++counters_.accepted;
}

ResampledValue ChannelResampler::at(std::int64_t t_ns) noexcept {
  if (size_ == 0) return {0.0, SampleStatus::no_data};
  // Newest sample at or before t (the ring is short and t is usually near the newest end).
  std::size_t age = 0;
  while (age < size_ && t_ns_[slot(age)] > t_ns) ++age;
  if (age == size_) {
    ++counters_.history_misses;
    return {0.0, SampleStatus::too_old};
  }
  const std::size_t a = slot(age);
  const std::int64_t since = t_ns - t_ns_[a];
  if (since == 0) return {v_[a], SampleStatus::ok};
  if (cycle_s_ <= 0.0) return {0.0, SampleStatus::no_data};
  if (since > stale_limit_ns_) {
    ++counters_.stale_outputs;
    return {v_[a], SampleStatus::stale};
  }
  if (age == 0) return {v_[a], SampleStatus::held};
  if (config_.interpolation == Interpolation::hold) return {v_[a], SampleStatus::ok};
  const std::size_t b = slot(age - 1);
  const double frac = static_cast<double>(since) / static_cast<double>(t_ns_[b] - t_ns_[a]);
  return {v_[a] + (v_[b] - v_[a]) * frac, SampleStatus::ok};
}

bool AnalysisGrid::configure(double rate_hz) noexcept {
  if (!(rate_hz > 0.0 && rate_hz <= 1e6)) return false;
  rate_hz_ = rate_hz;
  period_ns_ = 1e9 / rate_hz;
  started_ = false;
  return true;
}

std::int64_t AnalysisGrid::peek(std::int64_t t_ns) noexcept {
  if (!started_) {
    const auto p = std::max<std::int64_t>(1, std::llround(period_ns_));
    const std::int64_t q = t_ns / p;
    origin_ns_ = (q * p >= t_ns) ? q * p : (q + 1) * p;
    k_ = 0;
    started_ = true;
  }
  return origin_ns_ + static_cast<std::int64_t>(std::llround(static_cast<double>(k_) * period_ns_));
}

}  // namespace dl::dsp
