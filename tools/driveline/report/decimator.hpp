// decimator.hpp — min/max per time bucket, for traces far longer than a screen has pixels.
//
// Design note. A plot of an hour at the 500 Hz grid would carry 1.8 million points per channel;
// a screen shows a few thousand. Per bucket the smallest and largest value survive, so a spike
// of one sample still shows (an average would hide it). The decimator runs in one pass over a
// stream whose length is not known in advance (the log may be standard input): it starts with
// narrow buckets and, when a sample falls past the last one, merges neighbours pairwise (the
// width doubles) until it fits. The bucket count therefore ends between max_buckets / 2 and
// max_buckets, and the memory is fixed at construction.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace dl::report {

struct MinMax {
  double min = 0.0;
  double max = 0.0;
  bool any = false;  // no valid sample fell in this bucket
  void add(double v) noexcept;
  void merge(const MinMax& o) noexcept;
};

class MinMaxDecimator {
 public:
  // `channels` traces; max_buckets even and >= 2; initial_width_s > 0. Throws std::invalid_argument.
  MinMaxDecimator(std::size_t channels, std::size_t max_buckets, double initial_width_s);

  // One sample time (seconds from the origin; negative ones go to the first bucket) with a value
  // per channel; a channel whose `valid` is false leaves its bucket as it is.
  void add(double t_s, std::span<const double> values, std::span<const bool> valid) noexcept;

  [[nodiscard]] std::size_t channels() const noexcept { return channels_; }
  [[nodiscard]] std::size_t buckets() const noexcept { return used_; }  // touched so far
  [[nodiscard]] double width_s() const noexcept { return width_s_; }
  [[nodiscard]] const MinMax& at(std::size_t bucket, std::size_t channel) const noexcept {
    return cells_[bucket * channels_ + channel];
  }

 private:
  void halve() noexcept;  // merge neighbours: half the buckets, twice the width
  std::size_t channels_;
  std::size_t max_buckets_;
  double width_s_;
  std::size_t used_ = 0;
  std::vector<MinMax> cells_;  // bucket-major
};

}  // namespace dl::report
