#include "event_plots.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Dense>

#include "dsp/iir_design.hpp"
#include "dsp/sos.hpp"

namespace dl::report {
namespace {

std::size_t stride_for(std::size_t n, std::size_t max_points) {
  return max_points == 0 ? 1 : std::max<std::size_t>(1, (n + max_points - 1) / max_points);
}

}  // namespace

ShuffleTrace shuffle_trace(std::span<const double> x, double rate_hz, const estimate::ShuffleEstimate& e,
                           std::size_t max_points) {
  ShuffleTrace out;
  if (!e.ok() || !(rate_hz > 0.0) || !(e.zeta >= 0.0 && e.zeta < 1.0) || !(e.freq_hz > 0.0)) return out;
  const auto begin = static_cast<std::size_t>(std::lround(e.start_s * rate_hz));
  const auto n = static_cast<std::size_t>(std::lround(e.span_s * rate_hz));
  if (n < 8 || begin + n > x.size()) return out;
  // zeta = sigma / |s| (shuffle_pencil.cpp), freq_hz the damped frequency: sigma = zeta omega / sqrt(1 - zeta^2).
  const double omega = 2.0 * std::numbers::pi * e.freq_hz;
  const double sigma = e.zeta * omega / std::sqrt(1.0 - e.zeta * e.zeta);
  dsp::FilterSpec spec;
  spec.band = dsp::FilterBand::bandpass;
  spec.sample_rate_hz = rate_hz;
  spec.edge_hz = 0.6 * e.freq_hz;
  spec.edge_high_hz = std::min(1.6 * e.freq_hz, 0.45 * rate_hz);
  const dsp::DesignResult design = dsp::design_iir(spec);
  std::vector<double> bp;
  if (!design.ok() || dsp::sosfiltfilt(design.sos, x, bp) != dsp::FiltfiltStatus::ok) return out;
  Eigen::MatrixXd a(static_cast<Eigen::Index>(n), 3);
  Eigen::VectorXd y(static_cast<Eigen::Index>(n));
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / rate_hz;
    const double env = std::exp(-sigma * t);
    const auto r = static_cast<Eigen::Index>(i);
    a.row(r) << 1.0, env * std::cos(omega * t), env * std::sin(omega * t);
    y(r) = bp[begin + i];
  }
  const Eigen::VectorXd p = a.colPivHouseholderQr().solve(y);
  if (!p.allFinite()) return out;
  const std::size_t stride = stride_for(n, max_points);
  for (std::size_t i = 0; i < n; i += stride) {
    const auto r = static_cast<Eigen::Index>(i);
    out.bandpassed.push_back(y(r));
    out.fit.push_back(p(0) + p(1) * a(r, 1) + p(2) * a(r, 2));
  }
  out.valid = true;
  out.t0_s = static_cast<double>(begin) / rate_hz;
  out.dt_s = static_cast<double>(stride) / rate_hz;
  out.amplitude = std::hypot(p(1), p(2));
  out.sigma_1_s = sigma;
  out.band_low_hz = spec.edge_hz;
  out.band_high_hz = spec.edge_high_hz;
  return out;
}

LashTrace lash_trace(const estimate::LashEstimate& e, std::span<const double> displacement_deg,
                     std::span<const double> filtered_torque_nm, std::size_t max_points) {
  LashTrace out;
  const std::size_t n = std::min(displacement_deg.size(), filtered_torque_nm.size());
  if (e.coast.size() == 0 || e.drive.size() == 0 || e.range_end > n || e.range_begin >= e.range_end) return out;
  const auto line = [&](const estimate::LashRegion& r) {
    LashLine l{r.slope_deg_per_nm, r.intercept_deg, 0.0, 0.0};
    const auto [lo, hi] = std::minmax_element(filtered_torque_nm.begin() + static_cast<std::ptrdiff_t>(r.begin),
                                              filtered_torque_nm.begin() + static_cast<std::ptrdiff_t>(r.end));
    l.torque_lo_nm = *lo - e.torque_offset_nm;
    l.torque_hi_nm = *hi - e.torque_offset_nm;
    return l;
  };
  if (e.coast.end > n || e.drive.end > n) return out;
  out.coast = line(e.coast);
  out.drive = line(e.drive);
  const std::size_t stride = stride_for(e.range_end - e.range_begin, max_points);
  for (std::size_t i = e.range_begin; i < e.range_end; i += stride) {
    out.torque_nm.push_back(filtered_torque_nm[i] - e.torque_offset_nm);
    out.displacement_deg.push_back(displacement_deg[i]);
  }
  out.valid = true;
  return out;
}

}  // namespace dl::report
