// iir_design.hpp — Butterworth and Chebyshev II low/high/band-pass designs as second-order sections.
//
// Design note. This is scipy.signal.iirfilter(N, Wn, rs, btype, ftype, output='sos', fs=fs)
// rewritten step for step so that golden vectors from scipy (Debian python3-scipy 1.10) compare to
// round-off: analogue prototype (buttap / cheb2ap) -> frequency transform with the bilinear
// prewarp (lp2lp_zpk / lp2hp_zpk / lp2bp_zpk on 2*fs*tan(pi*Wn/fs)) -> bilinear_zpk -> zpk2sos with
// 'nearest' pairing (scipy's default for digital filters), which orders the sections so that the
// poles closest to the unit circle come last and puts the overall gain in the first section.
//
// Meanings follow scipy: a Butterworth edge is the -3 dB frequency; a Chebyshev II edge is where
// the stop band begins, i.e. where the attenuation first reaches stopband_atten_db. A band-pass of
// order N has 2N poles (N sections).
//
// design_iir() runs at configure time and may allocate; the result is a plain SosCoefficients.
#pragma once

#include <cstdint>
#include <string_view>

#include "dsp/sos.hpp"

namespace dl::dsp {

enum class FilterFamily : std::uint8_t { butterworth, chebyshev2 };
enum class FilterBand : std::uint8_t { lowpass, highpass, bandpass };

struct FilterSpec {
  FilterFamily family = FilterFamily::butterworth;
  FilterBand band = FilterBand::lowpass;
  int order = 2;                    // 1..64 (low/high-pass), 1..32 (band-pass)
  double sample_rate_hz = 500.0;    // > 0
  double edge_hz = 10.0;            // low/high-pass edge, or band-pass lower edge; 0 < edge < fs/2
  double edge_high_hz = 0.0;        // band-pass upper edge; edge_hz < edge_high_hz < fs/2
  double stopband_atten_db = 40.0;  // Chebyshev II only; > 0
};

enum class DesignError : std::uint8_t {
  none,
  bad_order,
  bad_sample_rate,
  bad_edge,         // an edge is not inside (0, fs/2), or band-pass edges are not increasing
  bad_attenuation,  // Chebyshev II stop-band attenuation not > 0
  numerical,        // the transforms produced a non-finite or unstable cascade
};

[[nodiscard]] std::string_view to_string(DesignError e) noexcept;

struct DesignResult {
  SosCoefficients sos{};
  DesignError error = DesignError::none;
  [[nodiscard]] bool ok() const noexcept { return error == DesignError::none; }
};

[[nodiscard]] DesignResult design_iir(const FilterSpec& spec);

// The frequency at which a design's delay is best quoted: 0 Hz for a low-pass (the delay of slow
// trends), the geometric centre of the pass band for a band-pass, and the geometric mean of the
// edge and fs/2 for a high-pass.
[[nodiscard]] double passband_centre_hz(const FilterSpec& spec) noexcept;

// Designs and configures in one step; a failed design leaves the filter pass-through.
DesignError configure_filter(SosFilter& filter, const FilterSpec& spec);

}  // namespace dl::dsp
