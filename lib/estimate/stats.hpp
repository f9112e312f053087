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
// Lash (issue 8) is kept differently: with tone-wheel noise the per-event scatter is 40-64 % of
// the value, and a screen on the first five values followed by a 2-sigma gate dropped good values
// (three of six clustered by chance; the figure moved from -2 % to -23 %). LashStats keeps the
// last `lash_capacity` accepted per-event values with their standard uncertainties in a fixed
// array and, at summary time, screens by median/MAD over ALL stored values (mad_screen below),
// then reports the inverse-variance weighted mean of the rest with a
// 95 % interval of half-width max(1.96 s_int, t(n-1) s_ext): s_int = 1 / sqrt(sum w) is what the
// per-event sigmas promise, s_ext = s_int * Birge ratio sqrt(chi2 / (n - 1)) what their scatter
// shows (the per-event model can understate correlated noise; the scatter then decides).
//
// Shuffle intervals: mean +- t(n-1) s / sqrt(n) over the last `history_capacity` values after
// the same median/MAD screen over all of them. Not over the gated values: the gate is centred on
// the running mean, so it keeps the warm-up mean's error (the accepted mean's error stays near
// sigma / sqrt(5) however many values follow; a t interval from the accepted values covered the
// centre of normal samples in 82 % of trials at n = 8 and 72 % at n = 30). A mean rather than an
// order-statistic interval for the median: with a handful of events the distribution-free
// interval jumps between ~93 % and ~99 % coverage, and the shuffle values are near-normal (the
// ROM's median and this mean agree to well inside the interval). One value has no interval.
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
  // The gate's and the warm-up screen's sigma are at least this fraction of |mean|, [0, 0.1]: with
  // clean sensors eleven tip-ins agreed within 0.12 % and a 2-sigma gate on that scatter rejected
  // six of them (a shuffle estimate resolves no better than a few 0.1 % on a 1.5 s span).
  double min_gate_rel = 0.002;
  // A ROM value whose 95 % half-width exceeds this fraction of it is reported not converged
  // (used by rom::RomStore::snapshot()), (0, 10].
  double max_lash_ci95_rel = 0.25;
  // ... or whose half-width is within this (deg): a lash near zero has no relative width, [0, 30].
  double lash_ci95_floor_deg = 0.5;
  double max_freq_ci95_rel = 0.05;
};

// The two-sided 95 % Student t quantile for `df` degrees of freedom (1.96 for df = 0: known sigma).
[[nodiscard]] double t975(std::uint64_t df) noexcept;

struct Interval {
  bool valid = false;
  double lo = 0.0, hi = 0.0;
  [[nodiscard]] double half_width() const noexcept { return 0.5 * (hi - lo); }
};

enum class AddResult : std::uint8_t {
  accepted,
  pending,    // stored in the warm-up array (screened when it is full)
  rejected,   // outlier by the k-sigma rule
  nonfinite,  // NaN/inf, ignored
};

// keep[i] for i < n: within max(k, n < 8 ? 8 : 5) robust sigmas (1.4826 MAD; the mean absolute
// deviation when over half are identical) of the median of x[0..n); nothing is screened below five
// values. The usual modified z-score 3.5 drops a good value from 9 % (n = 64) to 20 % (n = 5) of
// clean normal samples — a MAD of a few values is itself noisy — which is how good lash values
// were lost; 8 below eight values and 5 from there keep that under 5 % (simulated, 20000 samples
// per n), and a planted outlier of 10 sigma is still dropped wherever it sits.
// Sorts a copy in `scratch` (at least n long). Returns the count kept.
std::size_t mad_screen(const double* x, std::size_t n, double k, bool* keep, double* scratch) noexcept;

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
  Interval freq_ci95_hz;  // from the MAD-screened history (design note), invalid below two values
  Interval zeta_ci95;
};

// One estimate per event in; the frequency decides acceptance, damping and amplitude follow it.
// Only estimates with status ok should be added (the caller counts the others by status).
class ShuffleStats {
 public:
  static constexpr std::size_t history_capacity = 64;
  ShuffleStats() noexcept { configure({}); }
  void configure(const RobustStatsConfig& c) noexcept;
  AddResult add(double freq_hz, double zeta, double amplitude) noexcept;
  [[nodiscard]] ShuffleStatsSummary summary() const noexcept;

 private:
  detail::GatedStats<3> g_{};
  double screen_k_ = 2.0;
  std::array<std::array<double, history_capacity>, 2> h_{};  // freq, zeta; the last history_capacity
  std::size_t h_n_ = 0, h_next_ = 0;
};

struct LashStatsSummary {
  // n: values kept by the MAD screen; mean: their inverse-variance weighted mean (the ROM figure);
  // std / median: plain; rejected: stored values the screen drops now.
  StatsSummary lash_deg;
  StatsSummary k_drive_nm_per_deg;  // of the kept values (median is what the ROM reports)
  StatsSummary k_coast_nm_per_deg;
  Interval lash_ci95_deg;
  double internal_sigma_deg = 0.0;  // 1 / sqrt(sum w)
  double birge_ratio = 0.0;         // sqrt(chi2 / (n - 1)); 0 below two values
  std::uint64_t stored = 0;         // values in the array (the last lash_capacity)
  std::uint64_t evicted = 0;        // older values overwritten
};

struct LashEntry {
  double lash_deg = 0.0, sigma_deg = 0.0, k_drive_nm_per_deg = 0.0, k_coast_nm_per_deg = 0.0;
};

class LashStats {
 public:
  static constexpr std::size_t lash_capacity = 64;
  LashStats() noexcept { configure({}); }
  void configure(const RobustStatsConfig& c) noexcept;
  void reset() noexcept;
  // Stores the value (overwriting the oldest when full) unless it is non-finite or sigma <= 0;
  // the result says what the screen over everything stored makes of it now (pending below
  // min_count values, where a MAD means little).
  AddResult add(double lash_deg, double sigma_deg, double k_drive_nm_per_deg, double k_coast_nm_per_deg) noexcept;
  [[nodiscard]] LashStatsSummary summary() const noexcept;

 private:
  [[nodiscard]] std::size_t screen(std::array<bool, lash_capacity>& keep) const noexcept;
  RobustStatsConfig config_{};
  std::array<LashEntry, lash_capacity> v_{};
  std::size_t n_ = 0, next_ = 0;
  std::uint64_t evicted_ = 0, nonfinite_ = 0;
};

// The tables the pipeline keeps: shuffle per gear x {TI, TO} x {locked, open}, lash per gear
// (TI events; the lash is geometry, whatever the clutch does).
class EstimateTables {
 public:
  void configure(const RobustStatsConfig& c) noexcept;
  // False (nothing added) for a gear outside 1..config::max_gears.
  bool add_shuffle(int gear, EventKind kind, double freq_hz, double zeta, double amplitude, AddResult* result = nullptr,
                   Lockup lockup = Lockup::locked) noexcept;
  bool add_lash(int gear, double lash_deg, double sigma_deg, double k_drive_nm_per_deg, double k_coast_nm_per_deg,
                AddResult* result = nullptr) noexcept;
  // Empty summaries for a gear outside 1..config::max_gears.
  [[nodiscard]] ShuffleStatsSummary shuffle(int gear, EventKind kind, Lockup lockup = Lockup::locked) const noexcept;
  [[nodiscard]] LashStatsSummary lash(int gear) const noexcept;

 private:
  std::array<std::array<std::array<ShuffleStats, 2>, 2>, config::max_gears> shuffle_{};  // [gear][kind][lockup]
  std::array<LashStats, config::max_gears> lash_{};
};

}  // namespace dl::estimate
