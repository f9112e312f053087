// lag.hpp — the residual lag between the speeds and the torque, from the data (issue 8, time
// alignment of channels): a check of the declared latencies, never a correction.
//
// Design note. While the lash is closed the driveline between the upstream speed (TIS) and the
// downstream one (ring gear or rear wheels, projected to the same plane) is a spring: the torque it
// carries is T = k * relative angle, so dT/dt = k * relative speed. A speed measured tau later than
// the torque (a tooth count describes the middle of its message cycle; a bridge filter delays the
// torque the other way) shifts the recorded relative speed against dT/dt by tau. Around a torque
// reversal and in the shuffle ringing after it both are large, and tau is the lag that maximises
// their normalised cross-correlation:
//
//   1. both signals pass one zero-phase Butterworth low-pass (the same filter on both: it moves
//      neither against the other), which keeps the derivative's noise down. For each trial lag
//      L the speed's own traverse lies L after the torque's, and that stretch of the speed is
//      first replaced by a straight line between its ends: the free travel is a pulse several
//      times the contact signal, and the low-pass would spread it into the contact beside it;
//   2. dT/dt by central differences (zero phase too);
//   3. the in-contact mask: the analysed span less the lash traverse and `guard_s` either side of
//      it (there the relative speed is the free travel while the torque sits near zero, no
//      spring). The caller gives the traverse: the pipeline takes it from the lash fit (from the
//      coast contact's end to the drive contact's start);
//   4. c(L): Pearson's correlation of v[i+L] with d[i] over the i in contact whose partner lies in
//      the analysed span, for |L| <= max_lag_s (a slip or sensor bias in the speed is no lag);
//   5. the largest c (positive: in contact the torque rises while the upstream side advances),
//      refined by a parabola through it and its neighbours. Positive lag: the speeds late.
// Not usable (status, counted by the caller): too little contact, no motion, a peak below
// min_correlation (no spring seen: a slipping tyre, a shift), or a peak at the search range's edge
// (the lag may lie outside).
//
// What it cannot tell from a latency: anything that makes dT/dt differ from k * v in contact.
// A contact damper c leads the torque by about c / k (read as speeds late by that); inertias
// between the torque sensor and the speed pickups, and lash elements closing one after another,
// make the loading right after the traverse something other than one spring. On the twin's road
// procedure (4th gear, 14 tip-ins, an instant bridge) the estimate moves by 6.0 ms when the speeds'
// 5 ms compensation is removed, about as it should, but sits at -4.4 ms with the correct
// latencies, and at -6.8 ms with 2 ms message cycles and their 1 ms declared: a model bias of the
// twin's ElastoBacklash contacts and shaft inertias, not a latency (its tip-ins ring little in
// contact, so the loading pulse decides). With its lash switched off (plain spring-dampers) it is
// -2.5 ms: about half of it is the contacts, half the chain's inertias. That is why the estimate
// only reports.
//
// Pooling (LagStats): per recording, the last `capacity` usable events; a median/MAD screen over
// all of them (stats.hpp mad_screen), the median of the kept ones, and a 95 % interval of
// +- t(n-1) sqrt(pi / 2) s / sqrt(n): the normal-sample standard error of a median, from the
// per-event spread.
//
// configure() allocates the window-sized buffers; estimate() allocates nothing and is noexcept.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string_view>

#include "estimate/stats.hpp"

namespace dl::estimate {

enum class LagStatus : std::uint8_t {
  ok,
  not_configured,
  size_mismatch,  // relative speed and torque differ in length
  too_long,       // the window exceeds max_window_s, or is too short to filter
  nonfinite_input,
  too_little_contact,  // fewer than min_contact_s of in-contact samples
  no_motion,           // no variance in the relative speed or dT/dt where in contact
  weak_correlation,    // the peak is below min_correlation
  at_search_edge,      // the peak is at +-max_lag_s
};
[[nodiscard]] std::string_view to_string(LagStatus s) noexcept;

struct LagConfig {
  double sample_rate_hz = 500.0;
  double max_window_s = 4.0;
  double max_lag_s = 0.03;   // the search range, +- (the longest plausible latency mismatch)
  double lowpass_hz = 20.0;  // above the shuffle (2-10 Hz), below where dT/dt is mostly noise
  int lowpass_order = 2;
  double guard_s = 0.01;         // excluded either side of the traverse (its ends pass the low-pass too)
  double min_contact_s = 0.5;    // in-contact samples needed
  double min_correlation = 0.7;  // the peak must reach this
};

struct LagWindow {
  std::span<const double> relative_rpm;  // upstream minus downstream speed, at one plane
  std::span<const double> torque_nm;     // the torque carried between them (any plane: the scale drops out)
  std::size_t begin = 0;                 // analysed span [begin, end); end 0: to the window's end
  std::size_t end = 0;
  std::size_t traverse_begin = 0;  // the lash traverse [traverse_begin, traverse_end), excluded
  std::size_t traverse_end = 0;    // (equal: none)
};

struct LagEstimate {
  LagStatus status = LagStatus::not_configured;
  double lag_s = 0.0;        // the speeds' lag behind dT/dt (s), valid when ok
  double correlation = 0.0;  // the normalised cross-correlation at the peak (interpolated)
  std::size_t contact_samples = 0;
  [[nodiscard]] bool ok() const noexcept { return status == LagStatus::ok; }
};

class LagEstimator {
 public:
  LagEstimator();
  ~LagEstimator();
  LagEstimator(LagEstimator&&) noexcept;
  LagEstimator& operator=(LagEstimator&&) noexcept;
  LagEstimator(const LagEstimator&) = delete;
  LagEstimator& operator=(const LagEstimator&) = delete;

  bool configure(const LagConfig& config, std::string_view* error = nullptr);
  [[nodiscard]] const LagConfig& config() const noexcept { return config_; }
  [[nodiscard]] bool configured() const noexcept { return configured_; }
  [[nodiscard]] LagEstimate estimate(const LagWindow& window) noexcept;

 private:
  struct Workspace;
  [[nodiscard]] std::size_t build_mask(const LagWindow& w, std::size_t n) noexcept;
  [[nodiscard]] bool filter_speed(const LagWindow& w, long lag) noexcept;
  [[nodiscard]] bool moving() const noexcept;
  [[nodiscard]] double correlation(const LagWindow& w, long lag) noexcept;
  void peak(const LagWindow& w, LagEstimate& e) noexcept;
  LagConfig config_{};
  bool configured_ = false;
  std::unique_ptr<Workspace> ws_;
};

struct LagSummary {
  std::uint64_t stored = 0;  // usable events held (the last LagStats::capacity)
  std::uint64_t used = 0;    // of those, kept by the MAD screen
  double median_s = 0.0;
  double std_s = 0.0;  // of the kept values
  Interval ci95_s;     // invalid below min_events kept
};

class LagStats {
 public:
  static constexpr std::size_t capacity = 64;
  void reset() noexcept { *this = LagStats{}; }
  // Stores a usable event's lag (non-finite values are ignored: false).
  bool add(double lag_s) noexcept;
  [[nodiscard]] LagSummary summary(std::size_t min_events) const noexcept;

 private:
  std::array<double, capacity> v_{};
  std::size_t n_ = 0, next_ = 0;
};

}  // namespace dl::estimate
