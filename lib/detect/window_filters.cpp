#include "detect/window_filters.hpp"

#include <algorithm>
#include <stdexcept>

#include "detect/text_format.hpp"
#include "dsp/iir_design.hpp"

namespace dl::detect {
namespace {

dsp::SosCoefficients design_or_throw(const dsp::FilterSpec& spec, const char* what) {
  const dsp::DesignResult r = dsp::design_iir(spec);
  if (!r.ok()) throw std::invalid_argument(text_format("detector: {} filter: {}", what, dsp::to_string(r.error)));
  return r.sos;
}

}  // namespace

void WindowFilters::configure(const DetectorConfig& config, std::size_t window_samples) {
  const double fs = config.sample_rate_hz;
  band_ = design_or_throw({dsp::FilterFamily::butterworth, dsp::FilterBand::bandpass, config.shuffle_band_order, fs,
                           config.shuffle_band_low_hz, config.shuffle_band_high_hz, 40.0},
                          "shuffle band-pass");
  lowpass_ = design_or_throw(
      {dsp::FilterFamily::butterworth, dsp::FilterBand::lowpass, 2, fs, config.torque_lowpass_hz, 0.0, 40.0},
      "torque low-pass");
  const std::size_t pad = std::max(dsp::sosfiltfilt_default_padlen(band_), dsp::sosfiltfilt_default_padlen(lowpass_));
  scratch_.assign(dsp::sosfiltfilt_scratch_size(window_samples, pad), 0.0);
  out_.assign(window_samples, 0.0);
}

std::optional<std::span<const double>> WindowFilters::run(const dsp::SosCoefficients& sos, std::span<const double> x,
                                                          std::uint64_t& failures) noexcept {
  const std::span<double> y(out_.data(), x.size());
  if (dsp::sosfiltfilt(sos, x, y, scratch_) != dsp::FiltfiltStatus::ok) {
    ++failures;
    return std::nullopt;
  }
  return y;
}

}  // namespace dl::detect
