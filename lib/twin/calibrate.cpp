// calibrate.cpp — Levenberg-Marquardt fit of twin parameters to mode frequencies.
#include "twin/calibrate.hpp"

#include <unsupported/Eigen/NonLinearOptimization>
#include <unsupported/Eigen/NumericalDiff>

#include <cmath>
#include <map>
#include <stdexcept>

#include "twin/modal.hpp"

namespace dl::twin {

namespace {

struct Bounds {
  double lo;
  double hi;
};

double logistic(double u) { return 1.0 / (1.0 + std::exp(-u)); }

double to_param(double u, const Bounds& b) {
  return std::exp(std::log(b.lo) + logistic(u) * (std::log(b.hi) - std::log(b.lo)));
}

double to_free(double p, const Bounds& b) {
  double s = (std::log(p) - std::log(b.lo)) / (std::log(b.hi) - std::log(b.lo));
  s = std::clamp(s, 1e-6, 1.0 - 1e-6);
  return std::log(s / (1.0 - s));
}

double frequency_from(const GearModes& g, FitTarget::Kind kind) {
  switch (kind) {
    case FitTarget::Kind::ti:
      return g.ti.damped_freq_hz;
    case FitTarget::Kind::to:
      return g.to.damped_freq_hz;
    case FitTarget::Kind::body:
      return g.body_hz.value_or(0.0);
    case FitTarget::Kind::pp_pitch:
      return g.pp_pitch_hz.value_or(0.0);
    case FitTarget::Kind::diff_pitch:
      return g.diff_pitch_hz.value_or(0.0);
  }
  return 0.0;
}

struct FitFunctor {
  using Scalar = double;
  enum { InputsAtCompileTime = Eigen::Dynamic, ValuesAtCompileTime = Eigen::Dynamic };
  using InputType = Eigen::VectorXd;
  using ValueType = Eigen::VectorXd;
  using JacobianType = Eigen::MatrixXd;

  const VehicleParams* base = nullptr;
  const std::vector<std::string>* keys = nullptr;
  const std::vector<FitTarget>* targets = nullptr;
  std::vector<Bounds> bounds;
  std::vector<double> start;
  double prior_weight = 0.0;

  [[nodiscard]] int inputs() const { return static_cast<int>(keys->size()); }
  [[nodiscard]] int values() const {
    return static_cast<int>(targets->size() + (prior_weight > 0.0 ? keys->size() : 0));
  }

  [[nodiscard]] VehicleParams apply(const Eigen::VectorXd& u) const {
    VehicleParams p = *base;
    for (std::size_t i = 0; i < keys->size(); ++i)
      set_param(p, (*keys)[i], to_param(u[static_cast<Eigen::Index>(i)], bounds[i]));
    return p;
  }

  int operator()(const Eigen::VectorXd& u, Eigen::VectorXd& r) const {
    const VehicleParams p = apply(u);
    std::map<int, GearModes> cache;
    for (std::size_t i = 0; i < targets->size(); ++i) {
      const FitTarget& t = (*targets)[i];
      auto it = cache.find(t.gear);
      if (it == cache.end()) it = cache.emplace(t.gear, gear_modes(p, t.gear)).first;
      const double f = frequency_from(it->second, t.kind);
      r[static_cast<Eigen::Index>(i)] = f > 0.0 ? f / t.freq_hz - 1.0 : 1.0;
    }
    if (prior_weight > 0.0) {
      for (std::size_t j = 0; j < keys->size(); ++j) {
        const double pj = to_param(u[static_cast<Eigen::Index>(j)], bounds[j]);
        r[static_cast<Eigen::Index>(targets->size() + j)] = prior_weight * std::log(pj / start[j]);
      }
    }
    return 0;
  }
};

}  // namespace

double model_frequency(const VehicleParams& params, const FitTarget& target) {
  return frequency_from(gear_modes(params, target.gear), target.kind);
}

FitResult calibrate(VehicleParams& params, const std::vector<std::string>& keys, const std::vector<FitTarget>& targets,
                    double prior_weight) {
  if (keys.empty() || targets.size() < keys.size()) {
    throw std::invalid_argument("calibrate: need at least one parameter and no fewer targets than parameters");
  }
  FitFunctor fn;
  fn.base = &params;
  fn.keys = &keys;
  fn.targets = &targets;
  fn.prior_weight = prior_weight;
  FitResult result;
  Eigen::VectorXd u(static_cast<Eigen::Index>(keys.size()));
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const config::ParamRow range = param_range(keys[i]);
    if (!(range.min > 0.0)) throw std::invalid_argument("calibrate: " + keys[i] + " has a non-positive lower bound");
    fn.bounds.push_back({range.min, range.max});
    const double start = get_param(params, keys[i]);
    result.start.push_back(start);
    fn.start.push_back(start);
    u[static_cast<Eigen::Index>(i)] = to_free(start, fn.bounds.back());
  }
  for (const auto& t : targets) {
    if (!(t.freq_hz > 0.0)) throw std::invalid_argument("calibrate: target frequencies must be positive");
  }
  // Forward-difference step 1e-4 in u: the modal frequencies carry ~1e-9 relative noise from
  // their own finite-difference Jacobian, far below what this step resolves.
  Eigen::NumericalDiff<FitFunctor> numeric(fn, 1e-8);
  Eigen::LevenbergMarquardt<Eigen::NumericalDiff<FitFunctor>> lm(numeric);
  lm.parameters.maxfev = 4000;
  lm.parameters.xtol = 1e-10;
  lm.parameters.ftol = 1e-12;
  result.status = static_cast<int>(lm.minimize(u));
  result.evaluations = static_cast<int>(lm.nfev);

  params = fn.apply(u);
  for (std::size_t i = 0; i < keys.size(); ++i) {
    result.fitted.push_back(get_param(params, keys[i]));
    const double s = logistic(u[static_cast<Eigen::Index>(i)]);
    result.at_bound.push_back(s < 1e-3 || s > 1.0 - 1e-3);
  }
  double sum = 0.0;
  for (const auto& t : targets) {
    const double f = model_frequency(params, t);
    result.model_hz.push_back(f);
    result.error_pct.push_back((f / t.freq_hz - 1.0) * 100.0);
    sum += result.error_pct.back() * result.error_pct.back();
  }
  result.rms_error_pct = std::sqrt(sum / static_cast<double>(targets.size()));
  return result;
}

}  // namespace dl::twin
