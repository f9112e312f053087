// iso2631.hpp — ISO 2631-1:1997 frequency weightings Wk, Wd, Wf, Wc, We, Wj as digital biquads.
//
// Design note. Annex A of ISO 2631-1 defines each weighting as a product of analogue sections
// (p = j 2 pi f, w_i = 2 pi f_i):
//   band limiting  Hh = 1 / (1 + sqrt2 w1/p + (w1/p)^2)             high-pass, Q1 = 1/sqrt2
//                  Hl = 1 / (1 + sqrt2 p/w2 + (p/w2)^2)             low-pass,  Q2 = 1/sqrt2
//   a-v transition Ht = (1 + p/w3) / (1 + p/(Q4 w4) + (p/w4)^2)
//   upward step    Hs = (1 + p/(Q5 w5) + (p/w5)^2) / (1 + p/(Q6 w6) + (p/w6)^2) * (w5/w6)^2
// with the parameters of its Table A.2 (repeated in ISO 8041 Table 3.1). An infinite f3 removes the
// numerator of Ht, infinite f4 removes Ht, infinite f5/f6 remove Hs. Q6 is its own parameter even
// though every standard weighting has Q5 == Q6 (the dissertation's wviso uses one Q for both).
//
// Digital form. Plain bilinear maps f2 = 100 Hz badly at 250 Hz sampling (the 100 Hz low-pass is
// warped by more than 1.5 dB at 80 Hz), so each section is discretised on its own:
//  - sections whose numerator keeps the full degree (the band-limiting high-pass, the upward
//    step) use the bilinear transform prewarped at the section's own frequency; the high-pass thus
//    keeps its double zero at exactly z = 1, so DC is rejected exactly;
//  - sections that roll off (the low-pass, the a-v transition) keep their analogue poles exactly
//    (z = e^{sT}) and get the numerator whose squared magnitude is the weighted least-squares fit,
//    in relative terms, of the analogue magnitude over 0..min(85 Hz, 0.34 fs); the fitted squared
//    magnitude is factored into a minimum-phase biquad (Vicanek's "matched second order digital
//    filters" construction).
// Those minimum-phase numerators lead the analogue phase by about half a sample per section (the
// phase the analogue response gathers beyond Nyquist has no digital counterpart), so a delay is
// appended — whole samples plus a first-order Thiran all-pass for the fraction — cancelling the
// lead measured at sqrt(f1 f2). The weighted waveform then follows the analogue filter's, which
// matters for a fourth-power dose. Measured (tests/dsp/test_iso2631.cpp), up to 80 Hz: magnitude
// within 0.061 dB at 250 Hz sampling, 0.003 dB at 500 Hz, 0.0004 dB at 1000 Hz; group delay
// within 0.08, 0.03 and 0.01 samples (0.5-40 Hz; 0.05-2 Hz for Wf).
//
// Design runs at configure time (it allocates); filtering is an ordinary SosFilter.
#pragma once

#include <complex>
#include <cstdint>
#include <optional>
#include <string_view>

#include "dsp/sos.hpp"

namespace dl::dsp {

enum class IsoWeighting : std::uint8_t { wk, wd, wf, wc, we, wj };

[[nodiscard]] std::string_view to_string(IsoWeighting w) noexcept;
[[nodiscard]] std::optional<IsoWeighting> iso_weighting_from_name(std::string_view name) noexcept;  // "Wk", "k", ...

// Annex A parameters; infinity means "section absent" as in the standard's table.
struct IsoWeightingParams {
  double f1_hz, q1;  // band-limiting high-pass
  double f2_hz, q2;  // band-limiting low-pass
  double f3_hz;      // a-v transition numerator
  double f4_hz, q4;  // a-v transition denominator
  double f5_hz, q5;  // upward step numerator
  double f6_hz, q6;  // upward step denominator
  double gain = 1.0;
};

[[nodiscard]] IsoWeightingParams iso2631_params(IsoWeighting w) noexcept;

// Exact analogue response H(j 2 pi f) of the Annex A product.
[[nodiscard]] std::complex<double> iso2631_analog_response(const IsoWeightingParams& p, double f_hz) noexcept;

// Group delay -d(phase)/d(omega) of the analogue product, in seconds.
[[nodiscard]] double iso2631_analog_group_delay_s(const IsoWeightingParams& p, double f_hz) noexcept;
// Where the design measures the digital phase lead: sqrt(f1 f2), the middle of the band limits.
[[nodiscard]] double iso2631_reference_hz(const IsoWeightingParams& p) noexcept;

struct IsoDesign {
  SosCoefficients sos{};
  bool ok = false;  // false: parameters or sample rate invalid, or a section fit failed
};

[[nodiscard]] IsoDesign design_iso2631(const IsoWeightingParams& p, double sample_rate_hz);
[[nodiscard]] IsoDesign design_iso2631(IsoWeighting w, double sample_rate_hz);

// Designs and configures; a failed design leaves the filter pass-through (valid() == false).
bool configure_weighting(SosFilter& filter, IsoWeighting w, double sample_rate_hz);

}  // namespace dl::dsp
