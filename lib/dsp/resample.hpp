// resample.hpp — one channel's irregular samples onto the fixed analysis grid.
//
// Design note. CAN signals arrive on their own cycle (10 ms, 20 ms, 100 ms, with jitter and the
// odd lost frame); the analysis runs on one fixed grid (500 Hz by default). Each channel keeps its
// newest `resampler_history` samples in a fixed ring and answers "what was the value at grid time
// t?" by linear interpolation between the two samples around t (or by sample-and-hold for discrete
// signals such as the gear). Nothing is allocated after configure().
//
// Health, every loss counted (habit 8):
//  - a sample older than the newest one is *backwards* (dropped), one with the same timestamp is a
//    *duplicate* (dropped, the first wins), a NaN/inf value is *nonfinite* (dropped);
//  - an input interval longer than gap_cycles * cycle is a *gap* (the sample is kept);
//  - a value at t whose newest sample at or before t is older than stale_cycles * cycle is
//    *stale*: invalid, and counted each time it is asked for; estimators needing it pause.
// The cycle is the configured nominal one or, when that is 0, the median of the first
// `cycle_learning_intervals` input intervals; until it is known only exact-time values are valid.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace dl::dsp {

inline constexpr std::size_t resampler_history = 128;
inline constexpr std::size_t cycle_learning_intervals = 8;

enum class Interpolation : std::uint8_t { linear, hold };

struct ResamplerConfig {
  double nominal_cycle_s = 0.0;  // expected input period; 0 = learn it from the data
  double stale_cycles = 3.0;     // N: older than N cycles -> invalid
  double gap_cycles = 1.5;       // an interval above this many cycles counts as a gap
  Interpolation interpolation = Interpolation::linear;
};

struct ResamplerCounters {
  std::uint64_t accepted = 0;
  std::uint64_t gaps = 0;
  std::uint64_t duplicates = 0;
  std::uint64_t backwards = 0;
  std::uint64_t nonfinite = 0;
  std::uint64_t stale_outputs = 0;   // grid values reported invalid because the data were too old
  std::uint64_t history_misses = 0;  // grid time older than the ring holds (ring too short for the latency)
};

enum class SampleStatus : std::uint8_t {
  ok,       // interpolated between two samples (or exactly on one)
  held,     // after the newest sample but within the staleness limit: newest value held
  stale,    // newest sample at or before t is older than the staleness limit
  no_data,  // nothing received yet (or the cycle is not known yet)
  too_old,  // t is before the oldest sample in the ring
};

struct ResampledValue {
  double value = 0.0;
  SampleStatus status = SampleStatus::no_data;
  [[nodiscard]] bool valid() const noexcept { return status == SampleStatus::ok || status == SampleStatus::held; }
};

class ChannelResampler {
 public:
  void configure(const ResamplerConfig& config) noexcept;
  // Clears samples and the learned cycle; counters are kept.
  void clear() noexcept;

  void push(std::int64_t t_ns, double value) noexcept;
  [[nodiscard]] ResampledValue at(std::int64_t t_ns) noexcept;

  [[nodiscard]] bool empty() const noexcept { return size_ == 0; }
  [[nodiscard]] std::int64_t newest_ns() const noexcept;
  [[nodiscard]] double cycle_s() const noexcept { return cycle_s_; }  // 0 while unknown
  [[nodiscard]] std::int64_t stale_limit_ns() const noexcept { return stale_limit_ns_; }
  [[nodiscard]] const ResamplerCounters& counters() const noexcept { return counters_; }

 private:
  [[nodiscard]] std::size_t slot(std::size_t age) const noexcept;  // 0 = newest
  void learn_interval(std::int64_t dt_ns) noexcept;
  void set_cycle(double cycle_s) noexcept;

  ResamplerConfig config_{};
  std::array<std::int64_t, resampler_history> t_ns_{};
  std::array<double, resampler_history> v_{};
  std::size_t head_ = 0;  // index of the newest sample
  std::size_t size_ = 0;
  std::array<std::int64_t, cycle_learning_intervals> learned_{};
  std::size_t n_learned_ = 0;
  double cycle_s_ = 0.0;
  std::int64_t stale_limit_ns_ = 0;
  std::int64_t gap_limit_ns_ = 0;
  ResamplerCounters counters_{};
};

// Grid tick times: multiples of the period on the absolute time axis, so two runs over the same
// log produce the same grid whatever the first frame's time.
class AnalysisGrid {
 public:
  // False (and rate unchanged) unless 0 < rate_hz <= 1e6.
  bool configure(double rate_hz) noexcept;
  void restart() noexcept { started_ = false; }
  // The next tick; the first call starts the grid at the first multiple of the period >= t_ns.
  [[nodiscard]] std::int64_t peek(std::int64_t t_ns) noexcept;
  void advance() noexcept { ++k_; }
  [[nodiscard]] double rate_hz() const noexcept { return rate_hz_; }
  [[nodiscard]] double period_s() const noexcept { return 1.0 / rate_hz_; }

 private:
  double rate_hz_ = 500.0;
  double period_ns_ = 2e6;
  bool started_ = false;
  std::int64_t origin_ns_ = 0;  // first tick: a multiple of the (rounded) period
  std::int64_t k_ = 0;          // ticks emitted since the origin
};

}  // namespace dl::dsp
