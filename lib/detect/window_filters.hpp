// window_filters.hpp — the zero-phase filters the metrics run over a captured window.
//
// Design note. The metrics look at a window through two forward-backward IIR filters: the
// shuffle band-pass (peak-to-peak oscillation without the trend) and a torque low-pass (ramps,
// extremes and lash crossings without the strain-gauge noise). Zero phase keeps every index of
// the output aligned with the window, so a trigger or onset index means the same sample in both.
// configure() designs the filters and allocates the output and scratch buffers for the longest
// window; run() allocates nothing. The output stays valid until the next run().
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "detect/detector_config.hpp"
#include "dsp/sos.hpp"

namespace dl::detect {

class WindowFilters {
 public:
  // Throws std::invalid_argument when a filter cannot be designed.
  void configure(const DetectorConfig& config, std::size_t window_samples);
  // x through `sos` forward and backward; nullopt when the filter refuses it (++failures).
  [[nodiscard]] std::optional<std::span<const double>> run(const dsp::SosCoefficients& sos, std::span<const double> x,
                                                           std::uint64_t& failures) noexcept;
  [[nodiscard]] const dsp::SosCoefficients& band() const noexcept { return band_; }
  [[nodiscard]] const dsp::SosCoefficients& lowpass() const noexcept { return lowpass_; }

 private:
  dsp::SosCoefficients band_{};
  dsp::SosCoefficients lowpass_{};
  std::vector<double> scratch_;
  std::vector<double> out_;
};

}  // namespace dl::detect
