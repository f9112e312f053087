#include "decimator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace dl::report {

void MinMax::add(double v) noexcept {
  if (!std::isfinite(v)) return;
  if (!any) {
    min = max = v;
    any = true;
    return;
  }
  min = std::min(min, v);
  max = std::max(max, v);
}

void MinMax::merge(const MinMax& o) noexcept {
  if (!o.any) return;
  add(o.min);
  add(o.max);
}

MinMaxDecimator::MinMaxDecimator(std::size_t channels, std::size_t max_buckets, double initial_width_s)
    : channels_(channels), max_buckets_(max_buckets), width_s_(initial_width_s) {
  if (channels == 0 || max_buckets < 2 || max_buckets % 2 != 0 || !(initial_width_s > 0.0) ||
      !std::isfinite(initial_width_s))
    throw std::invalid_argument("decimator: channels > 0, an even max_buckets >= 2 and a positive width");
  cells_.assign(channels * max_buckets, MinMax{});
}

void MinMaxDecimator::halve() noexcept {
  const std::size_t half = (used_ + 1) / 2;
  for (std::size_t b = 0; b < half; ++b) {
    for (std::size_t c = 0; c < channels_; ++c) {
      MinMax m = cells_[2 * b * channels_ + c];
      if (2 * b + 1 < used_) m.merge(cells_[(2 * b + 1) * channels_ + c]);
      cells_[b * channels_ + c] = m;
    }
  }
  std::fill(cells_.begin() + static_cast<std::ptrdiff_t>(half * channels_), cells_.end(), MinMax{});
  used_ = half;
  width_s_ *= 2.0;
}

void MinMaxDecimator::add(double t_s, std::span<const double> values, std::span<const bool> valid) noexcept {
  if (!std::isfinite(t_s)) return;
  // Far past the end (a clock jump): halve until it fits, at most ~2000 times for any double.
  while (t_s / width_s_ >= static_cast<double>(max_buckets_)) halve();
  const auto b = static_cast<std::size_t>(std::max(0.0, t_s / width_s_));
  used_ = std::max(used_, b + 1);
  const std::size_t n = std::min({channels_, values.size(), valid.size()});
  for (std::size_t c = 0; c < n; ++c) {
    if (valid[c]) cells_[b * channels_ + c].add(values[c]);
  }
}

}  // namespace dl::report
