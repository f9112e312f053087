// calibrate.hpp — fitting chosen twin parameters to target mode frequencies.
//
// Design note. Calibration is a tool, not hand-tuning: the caller names the parameters (by
// registry key) and the targets (damped shuffle frequency of a gear in drive or coast contact,
// or the body-on-frame and pitch modes), and Eigen's Levenberg-Marquardt (unsupported module,
// forward-difference Jacobian) minimises the relative frequency errors. Every parameter stays
// inside its declared range through a smooth bounded transform,
//   p = exp(log lo + s (log hi - log lo)),  s = 1 / (1 + e^-u),
// so the solver works unconstrained in u and can never leave the plausible range; a result that
// ends next to a bound is reported as such. An optional prior adds, per parameter, the residual
// prior_weight * ln(p / p_start): a weight of 0.01 makes doubling a parameter cost as much as a
// 0.7 % frequency error, which keeps a fit from buying the last fraction of a percent with
// implausible values.
#pragma once

#include <string>
#include <vector>

#include "twin/params.hpp"

namespace dl::twin {

struct FitTarget {
  enum class Kind { ti, to, body, pp_pitch, diff_pitch };
  Kind kind = Kind::ti;
  int gear = 3;  // body and pitch modes are taken from this gear's drive linearisation
  double freq_hz = 0.0;
};

struct FitResult {
  std::vector<double> start;
  std::vector<double> fitted;
  std::vector<bool> at_bound;
  std::vector<double> model_hz;   // per target, after the fit
  std::vector<double> error_pct;  // per target, (model / target - 1) * 100
  double rms_error_pct = 0.0;
  int evaluations = 0;
  int status = 0;  // Eigen::LevenbergMarquardtSpace::Status
};

// The model's frequency for one target (damped frequency of the identified mode).
[[nodiscard]] double model_frequency(const VehicleParams& params, const FitTarget& target);

// Fits `keys` (get_param/set_param keys) so the model meets `targets`, writing the result into
// `params`. Needs at least as many targets as keys. Throws config::ConfigError for unknown keys or
// std::invalid_argument for an ill-posed fit.
FitResult calibrate(VehicleParams& params, const std::vector<std::string>& keys, const std::vector<FitTarget>& targets,
                    double prior_weight = 0.0);

}  // namespace dl::twin
