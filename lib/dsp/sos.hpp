// sos.hpp — second-order sections: coefficients, responses, the streaming filter, filtfilt.
//
// Design note. Every IIR filter in drivelined (Butterworth and Chebyshev II designs, the ISO 2631-1
// weightings) is a cascade of biquads in scipy's `sos` layout with a0 == 1, run in transposed
// direct form II exactly as scipy.signal.sosfilt does, so a golden vector made with scipy compares
// sample for sample. The coefficients live in a fixed-capacity array: a filter is a plain value,
// configure() computes once, process() only runs the recurrence, never allocates and is noexcept.
//
// States and health (habit 5 of STYLE.md):
//  - an invalid setting (bad design, unstable or non-finite coefficients) leaves the filter
//    *pass-through*: process(x) returns x and valid() is false;
//  - reset() does not zero the state: the next sample primes it to the steady state for that
//    sample (scipy's sosfilt_zi * x0), so a constant input gives the constant response from the
//    first sample on instead of a start-up transient;
//  - a non-finite input is not fed to the recurrence: it is counted and the last output is held,
//    so NaN never reaches downstream and the state is intact when finite samples resume;
//  - should the state itself become non-finite (an overflow), it is re-primed and counted.
//
// Delay: the streaming path is causal; group_delay_s(f) reports the delay of the designed cascade
// at a frequency (computed from the coefficients, not assumed), so a consumer can align events.
// The zero-phase path sosfiltfilt() mirrors scipy.signal.sosfiltfilt including its default odd
// extension; it works on a window the caller owns and takes a caller-provided scratch buffer so it
// too allocates nothing.
#pragma once

#include <array>
#include <complex>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace dl::dsp {

// One section: H(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2).
struct Biquad {
  double b0 = 1.0, b1 = 0.0, b2 = 0.0;
  double a1 = 0.0, a2 = 0.0;
  friend bool operator==(const Biquad&, const Biquad&) = default;
};

// Capacity: a low/high-pass of order 64 or a band-pass of order 32.
inline constexpr std::size_t max_sections = 32;

struct SosCoefficients {
  std::array<Biquad, max_sections> sections{};
  std::size_t count = 0;

  [[nodiscard]] std::span<const Biquad> view() const noexcept { return {sections.data(), count}; }
  // Appends a section; false (and no change) when the capacity is used up.
  bool push(const Biquad& s) noexcept;
};

// Frequency response of the cascade at f_hz for sample rate fs_hz.
[[nodiscard]] std::complex<double> sos_response(const SosCoefficients& sos, double f_hz, double fs_hz) noexcept;
// Group delay in samples at f_hz: the sum over sections of -d(phase)/d(omega).
[[nodiscard]] double sos_group_delay_samples(const SosCoefficients& sos, double f_hz, double fs_hz) noexcept;
// True when every coefficient is finite and every section's poles lie strictly inside |z| = 1.
[[nodiscard]] bool sos_is_stable(const SosCoefficients& sos) noexcept;

// Per-section DF2T state for a unit step in steady state (scipy.signal.sosfilt_zi).
using SosState = std::array<std::array<double, 2>, max_sections>;
[[nodiscard]] SosState sos_steady_state(const SosCoefficients& sos) noexcept;

// Runs the cascade over buf in place from `state`, which is updated (scipy.signal.sosfilt with zi;
// a value-initialised state is scipy's zero initial condition).
void sosfilt(const SosCoefficients& sos, std::span<double> buf, SosState& state) noexcept;

struct FilterHealth {
  bool valid = false;                  // false: pass-through because the configuration was invalid
  std::uint64_t nonfinite_inputs = 0;  // samples that were NaN/inf and were replaced by the held output
  std::uint64_t state_faults = 0;      // times the state overflowed and was re-primed
};

class SosFilter {
 public:
  // Takes a designed cascade; false (pass-through) when it is empty, non-finite or unstable, or
  // the sample rate is not positive.
  bool configure(const SosCoefficients& sos, double sample_rate_hz);

  [[nodiscard]] double process(double x) noexcept;
  void process(std::span<const double> in, std::span<double> out) noexcept;
  // The next sample primes the state (steady state for that sample); the counters are kept.
  void reset() noexcept { primed_ = false; }

  [[nodiscard]] bool valid() const noexcept { return valid_; }
  [[nodiscard]] FilterHealth health() const noexcept { return {valid_, nonfinite_inputs_, state_faults_}; }
  [[nodiscard]] const SosCoefficients& coefficients() const noexcept { return sos_; }
  [[nodiscard]] double sample_rate_hz() const noexcept { return fs_hz_; }
  [[nodiscard]] std::complex<double> response(double f_hz) const noexcept;
  // Group delay of the causal path at f_hz, in seconds (0 for a pass-through filter).
  [[nodiscard]] double group_delay_s(double f_hz) const noexcept;

 private:
  void prime(double x) noexcept;
  [[nodiscard]] double run(double x) noexcept;

  SosCoefficients sos_{};
  SosState zi_unit_{};
  SosState state_{};
  double fs_hz_ = 0.0;
  double last_output_ = 0.0;
  bool valid_ = false;
  bool primed_ = false;
  std::uint64_t nonfinite_inputs_ = 0;
  std::uint64_t state_faults_ = 0;
};

// ---- zero-phase filtering over a window (scipy.signal.sosfiltfilt, padtype='odd') ----

enum class FiltfiltStatus : std::uint8_t {
  ok,
  bad_filter,         // empty, non-finite or unstable coefficients
  too_short,          // x.size() <= padlen (scipy raises ValueError here)
  size_mismatch,      // y.size() != x.size()
  scratch_too_small,  // scratch.size() < sosfiltfilt_scratch_size(...)
  nonfinite_input,    // x holds NaN/inf; y is zero-filled
};

// scipy's default: 3 * (2 * n_sections + 1 - min(#sections with b2 == 0, #sections with a2 == 0)).
[[nodiscard]] std::size_t sosfiltfilt_default_padlen(const SosCoefficients& sos) noexcept;
[[nodiscard]] constexpr std::size_t sosfiltfilt_scratch_size(std::size_t n, std::size_t padlen) noexcept {
  return n + 2 * padlen;
}
// Forward-backward filter x into y with odd extension of padlen samples at each end.
FiltfiltStatus sosfiltfilt(const SosCoefficients& sos, std::span<const double> x, std::span<double> y,
                           std::span<double> scratch, std::size_t padlen) noexcept;
// Same with scipy's default padlen.
FiltfiltStatus sosfiltfilt(const SosCoefficients& sos, std::span<const double> x, std::span<double> y,
                           std::span<double> scratch) noexcept;
// Offline convenience that owns its buffers (allocates; not for the real-time path).
[[nodiscard]] FiltfiltStatus sosfiltfilt(const SosCoefficients& sos, std::span<const double> x, std::vector<double>& y);

}  // namespace dl::dsp
