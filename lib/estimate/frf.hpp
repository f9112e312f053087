// frf.hpp — offline, per-gear averaged H1 frequency response (seat acceleration / prop-shaft
// torque) with coherence over TI windows (Fig. 38).
//
// Design note. Welch's method as scipy.signal.csd / welch / coherence compute it, with the
// averages pooled over every segment of every window added: each window is cut into segments of
// `segment_length` samples overlapping by `overlap_samples` (scipy's noverlap; default half), a
// segment has its mean removed (scipy's detrend='constant'), is multiplied by a periodic Hann
// window (scipy's get_window('hann', n)), and transformed (FFTW r2c). Sums over segments:
//   Sxx += |X|², Syy += |Y|², Sxy += conj(X) Y
// so that, with S the segment count and U = fs · sum(w²), the one-sided densities are
//   Pxx = 2 Sxx / (S U)  (no doubling at DC and, for even n, Nyquist), and likewise Pyy, Pxy;
// H1 = Pxy / Pxx (x the input torque, y the output acceleration) and the magnitude-squared
// coherence |Pxy|² / (Pxx Pyy). For a single window these are scipy's csd(x, y), welch and
// coherence with nperseg = segment_length, noverlap = overlap_samples, window 'hann'; with several
// windows the segments of all of them are averaged (scipy on one window is the golden test).
// A window shorter than a segment adds nothing (counted); a window with a non-finite sample adds
// nothing (counted). Offline: configure() and add() may allocate; not for the real-time path.
// Where Pxx (for H1) or Pxx·Pyy (for the coherence) is zero the value is reported as 0.
//
// Threads: FFTW's planner is not thread-safe, so configure(), the destructor and move-assignment
// (which create or destroy a plan) must not run concurrently with any other FFTW planning or plan
// destruction in the process. add() only executes the accumulator's own plan on its own
// buffers, so different accumulators may add() from different threads; one accumulator is
// single-threaded. Plans are made with FFTW_ESTIMATE (deterministic, no wisdom, no timing).
#pragma once

#include <array>
#include <complex>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string_view>
#include <vector>

namespace dl::estimate {

struct FrfConfig {
  double sample_rate_hz = 500.0;
  std::size_t segment_length = 512;   // nperseg, >= 8
  std::size_t overlap_samples = 256;  // noverlap, < segment_length
};

// Why add() refused a window (each cause is counted).
enum class FrfReject : std::uint8_t { none, not_configured, mismatched, too_short, nonfinite };
inline constexpr std::size_t frf_reject_count = 5;
[[nodiscard]] std::string_view to_string(FrfReject r) noexcept;  // "none", "not configured", ...

struct FrfResult {
  std::vector<double> freq_hz;  // segment_length / 2 + 1 bins
  std::vector<std::complex<double>> h1;
  std::vector<double> coherence;
  std::vector<double> pxx;  // input (torque) auto-spectral density, unit²/Hz
  std::vector<double> pyy;  // output (acceleration) auto-spectral density
  std::vector<std::complex<double>> pxy;
  std::uint64_t segments = 0;
  std::uint64_t windows = 0;
};

class FrfAccumulator {
 public:
  FrfAccumulator();
  ~FrfAccumulator();
  FrfAccumulator(FrfAccumulator&&) noexcept;
  FrfAccumulator& operator=(FrfAccumulator&&) noexcept;
  FrfAccumulator(const FrfAccumulator&) = delete;
  FrfAccumulator& operator=(const FrfAccumulator&) = delete;

  bool configure(const FrfConfig& config, std::string_view* error = nullptr);
  // One TI window of input torque x and output acceleration y (equal lengths). Returns the
  // number of segments it contributed (0: too short, mismatched or non-finite — counted).
  std::size_t add(std::span<const double> x, std::span<const double> y);
  [[nodiscard]] FrfResult result() const;
  void reset();

  [[nodiscard]] std::uint64_t rejected_windows() const noexcept { return rejected_; }
  [[nodiscard]] std::uint64_t rejected(FrfReject why) const noexcept {
    return rejected_by_[static_cast<std::size_t>(why)];
  }
  [[nodiscard]] FrfReject last_reject() const noexcept { return last_reject_; }  // of the latest add()
  [[nodiscard]] std::uint64_t windows() const noexcept { return windows_; }
  [[nodiscard]] std::uint64_t segments() const noexcept { return segments_; }
  [[nodiscard]] const FrfConfig& config() const noexcept { return config_; }

 private:
  struct Plan;
  FrfConfig config_{};
  std::unique_ptr<Plan> plan_;
  std::vector<double> sxx_, syy_;
  std::vector<std::complex<double>> sxy_;
  std::uint64_t segments_ = 0;
  std::uint64_t windows_ = 0;
  std::uint64_t rejected_ = 0;
  std::array<std::uint64_t, frf_reject_count> rejected_by_{};
  FrfReject last_reject_ = FrfReject::none;

  FrfReject check(std::span<const double> x, std::span<const double> y) const noexcept;
};

// Per gear (1..config::max_gears): one accumulator each, same configuration.
class FrfTable {
 public:
  bool configure(const FrfConfig& config, std::string_view* error = nullptr);
  // 0 for a gear outside 1..config::max_gears (counted) or a window the gear's accumulator refused.
  std::size_t add(int gear, std::span<const double> torque_nm, std::span<const double> accel);
  // nullptr for a gear outside 1..config::max_gears or before configure().
  [[nodiscard]] const FrfAccumulator* gear(int gear) const noexcept;
  [[nodiscard]] std::uint64_t rejected_gear() const noexcept { return rejected_gear_; }

 private:
  std::vector<FrfAccumulator> gears_;
  std::uint64_t rejected_gear_ = 0;
};

}  // namespace dl::estimate
