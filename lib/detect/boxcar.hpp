// boxcar.hpp — the running mean of the last n samples (torqtrigz's moving average).
//
// Design note. A running sum over a ring: configure() allocates the ring, push() is O(1), never
// allocates and is noexcept. The mean is only defined once n samples are in (full()); reset()
// after a gap starts the count again, so a mean never spans the gap.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

namespace dl::detect {

class Boxcar {
 public:
  void configure(std::size_t n) {
    ring_.assign(std::max<std::size_t>(n, 1), 0.0);
    head_ = 0;
    reset();
  }
  void reset() noexcept {
    size_ = 0;
    sum_ = 0.0;
  }
  void push(double v) noexcept {
    const std::size_t m = ring_.size();
    if (size_ == m) sum_ -= ring_[head_];
    ring_[head_] = v;
    sum_ += v;
    head_ = (head_ + 1) % m;
    size_ = std::min(size_ + 1, m);
  }
  [[nodiscard]] bool full() const noexcept { return size_ == ring_.size(); }
  [[nodiscard]] double mean() const noexcept { return sum_ / static_cast<double>(ring_.size()); }
  [[nodiscard]] std::size_t length() const noexcept { return ring_.size(); }

 private:
  std::vector<double> ring_;
  std::size_t head_ = 0;  // next slot to write
  std::size_t size_ = 0;
  double sum_ = 0.0;
};

}  // namespace dl::detect
