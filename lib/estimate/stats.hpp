// stats.hpp — incremental per-gear, per-event-type statistics with online 2-sigma rejection.
//
// Design note. The dissertation averages all events of a gear "while rejecting any outlier
// greater than two standard deviations" (Ch. 3.2) — offline, over stored results. Online, with no
// stored history, the rule becomes:
//
//   - warm-up: the first `min_count` values are kept in a small fixed array (min_count <= 16).
//     When it is full they are screened robustly: median m and MAD-based sigma s = 1.4826 MAD;
//     a value with |x - m| > max(reject_sigma, 3.5) * s is rejected (counted; 3.5 is the usual
//     modified z-score limit, as a MAD of a handful of values is itself noisy), the rest seed
//     Welford's mean/variance. (Without this, one outlier among the first values inflates sigma and the gate
//     stays open for it and its kind.)
//   - afterwards: a new value x is rejected (counted, not added) when
//         |x - mean| > reject_sigma * sigma_gate,
//     else it is added with Welford's update. sigma_gate is the running standard deviation of the
//     accepted values divided by sqrt(v(k)), v(k) = 1 - 2 k phi(k) / (2 Phi(k) - 1) the variance
//     ratio of a normal truncated at ±k sigma: the accepted values are a truncated sample, and
//     gating on their raw std would tighten the gate on every pass (a fixed point near 1.4 sigma,
//     ~16 % of good data rejected, instead of ~4.6 % at k = 2).
//   - a non-finite value is counted and ignored.
//
// `std` reported is the plain sample std of the accepted values (what the dissertation tabulates).
// The median comes from the P² algorithm (Jain & Chlamtac 1985): five markers, O(1) memory, over
// the accepted values, since the accuracy criterion is on the median.
//
// Everything is a fixed-size value type; add() allocates nothing and is noexcept.
#pragma once

#include "config/gears.hpp"

#include <array>
#include <cstddef>
#include <cstdint>

namespace dl::estimate {

// Welford's running mean and variance.
class Welford {
 public:
  void add(double x) noexcept;
  void reset() noexcept { *this = Welford{}; }
  [[nodiscard]] std::uint64_t count() const noexcept { return n_; }
  [[nodiscard]] double mean() const noexcept { return mean_; }
  [[nodiscard]] double variance() const noexcept;  // sample variance (n - 1); 0 below 2 values
  [[nodiscard]] double stddev() const noexcept;

 private:
  std::uint64_t n_ = 0;
  double mean_ = 0.0;
  double m2_ = 0.0;
};

// The P² estimate of one quantile p in (0, 1). Exact (sorted) for the first five values.
class P2Quantile {
 public:
  P2Quantile() noexcept : P2Quantile(0.5) {}
  explicit P2Quantile(double p) noexcept;
  void add(double x) noexcept;
  [[nodiscard]] double value() const noexcept;  // 0 when empty
  [[nodiscard]] std::uint64_t count() const noexcept { return n_; }

 private:
  double p_;
  std::uint64_t n_ = 0;
  std::array<double, 5> q_{};     // marker heights
  std::array<double, 5> pos_{};   // actual positions (1-based)
  std::array<double, 5> want_{};  // desired positions
  std::array<double, 5> inc_{};   // desired position increments
};

struct RobustStatsConfig {
  double reject_sigma = 2.0;    // k of the 2-sigma rule, [1, 10]
  std::uint32_t min_count = 5;  // warm-up size, [3, 16]
};

enum class AddResult : std::uint8_t {
  accepted,
  pending,    // stored in the warm-up array (screened when it is full)
  rejected,   // outlier by the k-sigma rule
  nonfinite,  // NaN/inf, ignored
};

struct StatsSummary {
  std::uint64_t n = 0;  // accepted values
  double mean = 0.0;
  double std = 0.0;            // sample std of the accepted values
  double median = 0.0;         // P² median of the accepted values
  std::uint64_t rejected = 0;  // outliers
  std::uint64_t nonfinite = 0;
};

namespace detail {

// N values per entry; entry component 0 decides acceptance, the others follow it.
template <std::size_t N>
class GatedStats {
 public:
  using Entry = std::array<double, N>;
  bool configure(const RobustStatsConfig& c) noexcept;
  void reset() noexcept;
  AddResult add(const Entry& x) noexcept;
  [[nodiscard]] AddResult test(double x0) const noexcept;
  [[nodiscard]] StatsSummary summary(std::size_t component) const noexcept;
  [[nodiscard]] double gate_sigma() const noexcept;

 private:
  void screen_warmup() noexcept;
  void accept(const Entry& x) noexcept;
  RobustStatsConfig config_{};
  double truncation_std_ratio_ = 1.0;  // sqrt(v(k))
  std::array<Entry, 16> warm_{};
  std::uint32_t warm_n_ = 0;
  bool warmed_ = false;
  std::array<Welford, N> w_{};
  std::array<P2Quantile, N> median_{};
  std::uint64_t rejected_ = 0;
  std::uint64_t nonfinite_ = 0;
};

extern template class GatedStats<1>;
extern template class GatedStats<3>;

}  // namespace detail

class RobustStats {
 public:
  RobustStats() noexcept { configure({}); }
  explicit RobustStats(const RobustStatsConfig& c) noexcept { configure(c); }
  // Out-of-range settings are clamped into range (and reported false).
  bool configure(const RobustStatsConfig& c) noexcept { return g_.configure(c); }
  void reset() noexcept { g_.reset(); }

  AddResult add(double x) noexcept { return g_.add({x}); }
  // Would add() accept x now? (pending while warming up.)
  [[nodiscard]] AddResult test(double x) const noexcept { return g_.test(x); }

  // n, mean, std and median include the warm-up values while it is still filling.
  [[nodiscard]] StatsSummary summary() const noexcept { return g_.summary(0); }
  [[nodiscard]] double gate_sigma() const noexcept { return g_.gate_sigma(); }  // truncation-corrected

 private:
  detail::GatedStats<1> g_{};
};

// ---- per gear and event type ----

enum class EventKind : std::uint8_t { tip_in, tip_out };
// The lock-up clutch during the decay: a shuffle mode of its own (the engine coupled or not).
enum class Lockup : std::uint8_t { locked, open };

struct ShuffleStatsSummary {
  StatsSummary freq_hz;  // gates the event (the dissertation rejects on frequency)
  StatsSummary zeta;     // of the events accepted on frequency
  StatsSummary amplitude;
};

// One estimate per event in; the frequency decides acceptance, damping and amplitude follow it.
// Only estimates with status ok should be added (the caller counts the others by status).
class ShuffleStats {
 public:
  ShuffleStats() noexcept { configure({}); }
  void configure(const RobustStatsConfig& c) noexcept { g_.configure(c); }
  AddResult add(double freq_hz, double zeta, double amplitude) noexcept { return g_.add({freq_hz, zeta, amplitude}); }
  [[nodiscard]] ShuffleStatsSummary summary() const noexcept { return {g_.summary(0), g_.summary(1), g_.summary(2)}; }

 private:
  detail::GatedStats<3> g_{};
};

struct LashStatsSummary {
  StatsSummary lash_deg;  // gates the event
  StatsSummary k_drive_nm_per_deg;
  StatsSummary k_coast_nm_per_deg;
};

class LashStats {
 public:
  LashStats() noexcept { configure({}); }
  void configure(const RobustStatsConfig& c) noexcept { g_.configure(c); }
  AddResult add(double lash_deg, double k_drive_nm_per_deg, double k_coast_nm_per_deg) noexcept {
    return g_.add({lash_deg, k_drive_nm_per_deg, k_coast_nm_per_deg});
  }
  [[nodiscard]] LashStatsSummary summary() const noexcept { return {g_.summary(0), g_.summary(1), g_.summary(2)}; }

 private:
  detail::GatedStats<3> g_{};
};

// The tables the pipeline keeps: shuffle per gear x {TI, TO} x {locked, open}, lash per gear
// (TI events; the lash is geometry, whatever the clutch does).
class EstimateTables {
 public:
  void configure(const RobustStatsConfig& c) noexcept;
  // False (nothing added) for a gear outside 1..config::max_gears.
  bool add_shuffle(int gear, EventKind kind, double freq_hz, double zeta, double amplitude, AddResult* result = nullptr,
                   Lockup lockup = Lockup::locked) noexcept;
  bool add_lash(int gear, double lash_deg, double k_drive_nm_per_deg, double k_coast_nm_per_deg,
                AddResult* result = nullptr) noexcept;
  // Empty summaries for a gear outside 1..config::max_gears.
  [[nodiscard]] ShuffleStatsSummary shuffle(int gear, EventKind kind, Lockup lockup = Lockup::locked) const noexcept;
  [[nodiscard]] LashStatsSummary lash(int gear) const noexcept;

 private:
  std::array<std::array<std::array<ShuffleStats, 2>, 2>, config::max_gears> shuffle_{};  // [gear][kind][lockup]
  std::array<LashStats, config::max_gears> lash_{};
};

}  // namespace dl::estimate
