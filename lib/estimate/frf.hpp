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
#pragma once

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
  std::size_t segment_length = 512;  // nperseg, >= 8
  std::size_t overlap_samples = 256; // noverlap, < segment_length
};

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
};

// Per gear (1..10): one accumulator each, same configuration.
class FrfTable {
 public:
  bool configure(const FrfConfig& config, std::string_view* error = nullptr);
  // 0 for a gear outside 1..10.
  std::size_t add(int gear, std::span<const double> torque_nm, std::span<const double> accel);
  [[nodiscard]] const FrfAccumulator* gear(int gear) const noexcept;

 private:
  std::vector<FrfAccumulator> gears_;
};

}  // namespace dl::estimate
