// select.cpp — misfit, model fits and greedy forward selection (select.hpp).
#include "explain/select.hpp"

#include "explain/locate.hpp"

#include <unsupported/Eigen/NonLinearOptimization>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <thread>

namespace dl::explain {

namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

// Runs fn(0..n-1) on up to `threads` threads.
void parallel_for(std::size_t n, unsigned threads, const std::function<void(std::size_t)>& fn) {
  const unsigned t = std::max(1U, std::min<unsigned>(threads, static_cast<unsigned>(n)));
  if (t <= 1) {
    for (std::size_t i = 0; i < n; ++i) fn(i);
    return;
  }
  std::atomic<std::size_t> next{0};
  std::vector<std::thread> pool;
  for (unsigned k = 0; k < t; ++k) {
    pool.emplace_back([&] {
      for (std::size_t i = next++; i < n; i = next++) fn(i);
    });
  }
  for (auto& th : pool) th.join();
}

// ---- the misfit ---------------------------------------------------------------------------------

struct Window {
  std::size_t begin = 0, end = 0;  // grid rows
  bool heldout = false;
  std::size_t event = 0;  // index into Replayer::events()
};

// One window per event, ending at post_s or 0.5 s before the next trigger; alternate halves.
std::vector<Window> event_windows(const Replayer& r, const SelectOptions& o) {
  const GridTraces& g = r.recorded();
  const std::vector<ReplayEvent>& ev = r.events();
  std::vector<Window> out;
  for (std::size_t i = 0; i < ev.size(); ++i) {
    const double at = g.row_of(ev[i].t_ns);
    double stop = at + o.post_s * g.rate_hz;
    if (i + 1 < ev.size()) stop = std::min(stop, g.row_of(ev[i + 1].t_ns) - o.pre_s * g.rate_hz);
    const double lo = std::max(0.0, std::floor(at - o.pre_s * g.rate_hz));
    const double hi = std::min(static_cast<double>(g.size()), std::ceil(stop));
    if (hi - lo < g.rate_hz) continue;  // under a second: not a decay
    out.push_back({static_cast<std::size_t>(lo), static_cast<std::size_t>(hi), out.size() % 2 == 1, i});
  }
  return out;
}

struct Misfit {
  const GridTraces* recorded = nullptr;
  std::vector<Window> windows;
  std::size_t stride = 1;
  std::array<double, trace_count> weight{};  // 1 / the base model's rms residual; 0: not compared
  std::size_t train_size = 0;                // residual vector length

  // Residuals of `sim` over the windows of one half, into `out` (sized by residual_count): one per
  // block of `stride` grid rows, their mean (a boxcar before decimating: a tooth count's and a
  // DBC scale's quantisation would otherwise alias into a misfit that is rough in every parameter).
  void residuals(const GridTraces& sim, bool heldout, double* out) const {
    std::size_t k = 0;
    for (const Window& w : windows) {
      if (w.heldout != heldout) continue;
      for (std::size_t c = 0; c < trace_count; ++c) {
        if (weight[c] == 0.0) continue;
        const std::vector<double>& x = recorded->value[c];
        const std::vector<double>& y = sim.value[c];
        const std::size_t first = k;
        double sum = 0.0;
        std::size_t blocks = 0;
        for (std::size_t b = w.begin; b < w.end; b += stride) {
          double s = 0.0;
          std::size_t n = 0;
          for (std::size_t i = b; i < std::min(b + stride, w.end); ++i) {
            if (!std::isfinite(x[i]) || !std::isfinite(y[i])) continue;
            s += x[i] - y[i];
            ++n;
          }
          out[k++] = n > 0 ? s / static_cast<double>(n) : nan;
          if (n > 0) {
            sum += out[k - 1];
            ++blocks;
          }
        }
        const double mean = blocks > 0 ? sum / static_cast<double>(blocks) : 0.0;
        for (std::size_t j = first; j < k; ++j) out[j] = std::isfinite(out[j]) ? (out[j] - mean) * weight[c] : 0.0;
      }
    }
  }
  [[nodiscard]] std::size_t residual_count(bool heldout) const {
    std::size_t channels = 0;
    for (double w : weight) channels += w != 0.0 ? 1 : 0;
    std::size_t n = 0;
    for (const Window& w : windows) {
      if (w.heldout == heldout) n += (w.end - w.begin + stride - 1) / stride;
    }
    return n * channels;
  }
  [[nodiscard]] double cost(const GridTraces& sim, bool heldout) const {
    std::vector<double> r(residual_count(heldout));
    residuals(sim, heldout, r.data());
    double s = 0.0;
    for (double v : r) s += v * v;
    return s;
  }
};

// The weights: each compared channel's rms residual under the base model, over all windows,
// measured as the misfit measures it (block means less the window mean).
void set_weights(Misfit& m, const GridTraces& base) {
  for (std::size_t c = 0; c < trace_count; ++c) {
    Misfit one = m;
    one.weight.fill(0.0);
    one.weight[c] = 1.0;
    double s2 = 0.0;
    std::size_t n = 0;
    for (bool half : {false, true}) {
      std::vector<double> r(one.residual_count(half));
      one.residuals(base, half, r.data());
      for (double v : r) {
        s2 += v * v;
        n += v != 0.0 ? 1 : 0;
      }
    }
    const double rms = n > 10 ? std::sqrt(s2 / static_cast<double>(n)) : 0.0;
    m.weight[c] = rms > 0.0 && std::isfinite(rms) ? 1.0 / rms : 0.0;
  }
}

// ---- a model: effects and nuisances over the believed vehicle -----------------------------------

struct Slot {
  ApplyFn apply = nullptr;
  std::size_t first = 0;  // of the apply's parameters in the model's vector
  std::size_t count = 0;
  const Effect* effect = nullptr;  // nullptr: a nuisance
};

struct Model {
  const Replayer* replayer = nullptr;
  const twin::VehicleParams* believed = nullptr;
  std::vector<const Effect*> effects;
  std::vector<Nuisance> nuisance;
  std::vector<ParamSpec> specs;  // effects' parameters, then the nuisances
  std::vector<Slot> slots;
  std::vector<bool> pinned;  // held at the spec's start (the input phase under a torque delay)

  void build() {
    specs.clear();
    slots.clear();
    pinned.clear();
    const bool pin_phase =
        std::any_of(effects.begin(), effects.end(), [](const Effect* e) { return e->pins_input_phase; });
    for (const Effect* e : effects) {
      slots.push_back({e->apply, specs.size(), e->param_count, e});
      for (const ParamSpec& p : e->parameters()) specs.push_back(p);
    }
    pinned.assign(specs.size(), false);
    for (const Nuisance& n : nuisance) {
      slots.push_back({n.apply, specs.size(), 1, nullptr});
      specs.push_back(n.spec);
      pinned.push_back(pin_phase && n.spec.name == "input_advance_s");
    }
  }
  [[nodiscard]] std::size_t effect_param_count() const {
    std::size_t n = 0;
    for (const Effect* e : effects) n += e->param_count;
    return n;
  }
  [[nodiscard]] Simulation simulate(const std::vector<double>& x) const {
    twin::VehicleParams v = *believed;
    InputChange in;
    for (const Slot& s : slots) s.apply(v, in, std::span<const double>(x.data() + s.first, s.count));
    return replayer->simulate(v, in.advance_s, in.grade_pct, false);
  }
};

double logistic(double u) { return 1.0 / (1.0 + std::exp(-u)); }
double to_value(double u, const ParamSpec& p) { return p.lo + (p.hi - p.lo) * logistic(u); }
double to_free(double x, const ParamSpec& p) {
  const double s = std::clamp((x - p.lo) / (p.hi - p.lo), 1e-4, 1.0 - 1e-4);
  return std::log(s / (1.0 - s));
}

// Levenberg-Marquardt over the free parameters `free` of a model (the others held at `base_x`),
// in logistic free variables so every replay stays inside the prior ranges.
struct FitFunctor {
  using Scalar = double;
  enum { InputsAtCompileTime = Eigen::Dynamic, ValuesAtCompileTime = Eigen::Dynamic };
  using InputType = Eigen::VectorXd;
  using ValueType = Eigen::VectorXd;
  using JacobianType = Eigen::MatrixXd;

  const Model* model = nullptr;
  const Misfit* misfit = nullptr;
  std::vector<double> base_x;
  std::vector<std::size_t> free;
  unsigned threads = 1;
  double step_u = 0.25;  // forward step in the free variable, ~6 % of the range at mid-range: the
                         // misfit is rough on a finer scale (contact timing), its trend is what counts
  int budget = 1 << 30;  // replays; past it the fit stops at its last accepted step
  mutable std::atomic<int> evaluations{0};
  mutable Eigen::VectorXd last_u, last_r;  // Eigen asks df at the point it has just evaluated

  [[nodiscard]] int inputs() const { return static_cast<int>(free.size()); }
  [[nodiscard]] int values() const { return static_cast<int>(misfit->train_size); }

  [[nodiscard]] std::vector<double> values_of(const Eigen::VectorXd& u) const {
    std::vector<double> x = base_x;
    for (std::size_t i = 0; i < free.size(); ++i)
      x[free[i]] = to_value(u[static_cast<Eigen::Index>(i)], model->specs[free[i]]);
    return x;
  }
  [[nodiscard]] Eigen::VectorXd free_of(const std::vector<double>& x) const {
    Eigen::VectorXd u(static_cast<Eigen::Index>(free.size()));
    for (std::size_t i = 0; i < free.size(); ++i)
      u[static_cast<Eigen::Index>(i)] = to_free(x[free[i]], model->specs[free[i]]);
    return u;
  }
  // A failed replay (a parameter set the twin refuses) is a large, flat misfit, not a crash.
  void eval(const Eigen::VectorXd& u, double* r) const {
    ++evaluations;
    try {
      const Simulation s = model->simulate(values_of(u));
      misfit->residuals(s.traces, false, r);
    } catch (const std::exception&) {
      std::fill(r, r + misfit->train_size, 1e3);
    }
  }
  int operator()(const Eigen::VectorXd& u, Eigen::VectorXd& r) const {
    if (evaluations >= budget) return -1;
    eval(u, r.data());
    last_u = u;
    last_r = r;
    return 0;
  }
  int df(const Eigen::VectorXd& u, Eigen::MatrixXd& jac) const {
    if (evaluations + inputs() > budget) return -1;
    Eigen::VectorXd f0;
    if (last_u.size() == u.size() && last_u == u) {
      f0 = last_r;
    } else {
      f0.resize(values());
      eval(u, f0.data());
    }
    parallel_for(free.size(), threads, [&](std::size_t j) {
      Eigen::VectorXd uj = u;
      const auto col = static_cast<Eigen::Index>(j);
      const double h = u[col] > 0.0 ? -step_u : step_u;  // toward mid-range, away from the bound
      uj[col] += h;
      Eigen::VectorXd fj(values());
      eval(uj, fj.data());
      jac.col(col) = (fj - f0) / h;
    });
    return 0;
  }
};

struct FitOutcome {
  std::vector<double> x;
  std::vector<double> sigma;  // per model parameter; 0 for the held ones
  Simulation sim;
  double train_cost = 0.0, heldout_cost = 0.0;
  int evaluations = 0;
  bool ok = false;
  std::string error;
};

// 1-sigma of the free parameters: s^2 (J^T J)^-1 in value space, s^2 = cost / (n_eff - k).
void set_sigma(const FitFunctor& fn, const Eigen::VectorXd& u, double cost, double n_eff, FitOutcome& out) {
  const auto k = static_cast<Eigen::Index>(fn.free.size());
  Eigen::MatrixXd jac(fn.values(), k);
  (void)fn.df(u, jac);
  for (Eigen::Index j = 0; j < k; ++j) {  // d value / d u = (hi - lo) s (1 - s)
    const ParamSpec& p = fn.model->specs[fn.free[static_cast<std::size_t>(j)]];
    const double s = logistic(u[j]);
    jac.col(j) /= (p.hi - p.lo) * s * (1.0 - s);
  }
  const double s2 = cost / std::max(1.0, n_eff - static_cast<double>(k));
  // n_eff: the residuals are not independent; scale the information the count of them carries.
  const double scale = n_eff / static_cast<double>(std::max<Eigen::Index>(1, jac.rows()));
  const Eigen::MatrixXd info = scale * jac.transpose() * jac;
  const Eigen::MatrixXd cov = s2 * info.completeOrthogonalDecomposition().pseudoInverse();
  for (Eigen::Index j = 0; j < k; ++j)
    out.sigma[fn.free[static_cast<std::size_t>(j)]] = std::sqrt(std::max(0.0, cov(j, j)));
}

double effective_n(const Misfit& m, const SelectOptions& o, std::size_t n) {
  const double rate = m.recorded->rate_hz / static_cast<double>(m.stride);
  return static_cast<double>(n) * std::min(1.0, 2.0 * o.info_bandwidth_hz / rate);
}

FitOutcome fit(const Model& model, const Misfit& misfit, const std::vector<double>& start,
               const std::vector<std::size_t>& free, unsigned threads, const SelectOptions& o, bool sigma) {
  FitFunctor fn;
  fn.model = &model;
  fn.misfit = &misfit;
  fn.base_x = start;
  fn.free = free;
  fn.threads = threads;
  fn.budget = o.max_evaluations;
  FitOutcome out;
  out.x = start;
  out.sigma.assign(start.size(), 0.0);
  Eigen::VectorXd u = fn.free_of(start);
  if (!free.empty()) {
    Eigen::LevenbergMarquardt<FitFunctor> lm(fn);
    lm.parameters.maxfev = 10 * o.max_evaluations;  // the functor's budget stops it first
    lm.parameters.xtol = 1e-12;                     // Eigen's test is relative to |u|, and a mid-range start is u = 0
    lm.parameters.ftol = 1e-5;
    (void)lm.minimize(u);
    out.x = fn.values_of(u);
  }
  try {
    out.sim = model.simulate(out.x);
    out.ok = true;
  } catch (const std::exception& e) {
    out.error = e.what();
    out.evaluations = fn.evaluations;
    return out;
  }
  out.train_cost = misfit.cost(out.sim.traces, false);
  out.heldout_cost = misfit.cost(out.sim.traces, true);
  fn.budget = 1 << 30;
  if (sigma && !free.empty()) set_sigma(fn, u, out.train_cost, effective_n(misfit, o, misfit.train_size), out);
  out.evaluations = fn.evaluations;
  return out;
}

// ---- the search ---------------------------------------------------------------------------------

struct Search {
  const Replayer* replayer = nullptr;
  const twin::VehicleParams* believed = nullptr;
  SelectOptions o;
  Misfit misfit;
  NuisanceSet nuisance;
  unsigned threads = 1;
  std::atomic<int> evaluations{0};

  [[nodiscard]] Model model(const std::vector<const Effect*>& effects) const {
    Model m{replayer, believed, effects, {}, {}, {}, {}};
    for (const Nuisance& n : nuisance.list()) m.nuisance.push_back(n);
    m.build();
    return m;
  }
  [[nodiscard]] double bic(double cost, std::size_t n, std::size_t k) const {
    const double n_eff = effective_n(misfit, o, n);
    return n_eff * std::log(std::max(cost, 1e-300) / static_cast<double>(n)) + static_cast<double>(k) * std::log(n_eff);
  }
};

// Start values: what `prev` fitted for the parameters both models share, else each one's start.
std::vector<double> start_of(const Model& m, const Model* prev_model, const std::vector<double>* prev_x,
                             const twin::VehicleParams& believed) {
  std::vector<double> x;
  for (const ParamSpec& p : m.specs) x.push_back(start_value(p, believed));
  if (prev_model == nullptr) return x;
  for (std::size_t i = 0; i < m.specs.size(); ++i) {
    for (std::size_t j = 0; j < prev_model->specs.size(); ++j) {
      if (m.specs[i].name == prev_model->specs[j].name && !m.pinned[i]) x[i] = (*prev_x)[j];
    }
  }
  return x;
}

// The parameters a fit moves: all but the pinned ones.
std::vector<std::size_t> all_of(const Model& m) {
  std::vector<std::size_t> v;
  for (std::size_t i = 0; i < m.specs.size(); ++i) {
    if (!m.pinned[i]) v.push_back(i);
  }
  return v;
}

FittedParam fitted(const ParamSpec& p, double x, double sigma) {
  const double margin = 1e-3 * (p.hi - p.lo);
  return {std::string(p.name), x, sigma, p.lo, p.hi, x - p.lo < margin || p.hi - x < margin};
}

ModelFit to_model_fit(const Search& s, const Model& m, const FitOutcome& f) {
  ModelFit out;
  for (const Effect* e : m.effects) out.effects.emplace_back(e->name);
  const std::size_t ne = m.effect_param_count();
  for (std::size_t i = 0; i < m.specs.size(); ++i)
    (i < ne ? out.params : out.nuisance).push_back(fitted(m.specs[i], f.x[i], f.sigma[i]));
  out.train_cost = f.train_cost;
  out.heldout_cost = f.heldout_cost;
  out.train_n = s.misfit.train_size;
  out.heldout_n = s.misfit.residual_count(true);
  out.bic = s.bic(f.train_cost, out.train_n, m.specs.size());
  out.evaluations = f.evaluations;
  out.ok = f.ok;
  out.error = f.error;
  return out;
}

// Parameter i of `x` moved to the best of five points across its range (or kept), the other
// parameters held: a replay's misfit is not convex in a delay, a phase or a stiffness ratio far
// from its optimum, and Levenberg-Marquardt only finds the nearest valley.
int scan_start(const Misfit& misfit, const Model& m, std::vector<double>& x, std::size_t i, unsigned threads) {
  const ParamSpec& p = m.specs[i];
  std::array<double, 6> at{}, cost{};
  for (std::size_t k = 0; k < 5; ++k)
    at[k] = p.lo + (p.hi - p.lo) * std::clamp(0.25 * static_cast<double>(k), 0.02, 0.98);
  at[5] = x[i];
  parallel_for(at.size(), threads, [&](std::size_t k) {
    std::vector<double> trial = x;
    trial[i] = at[k];
    try {
      cost[k] = misfit.cost(m.simulate(trial).traces, false);
    } catch (const std::exception&) {
      cost[k] = std::numeric_limits<double>::infinity();
    }
  });
  const auto best = static_cast<std::size_t>(std::min_element(cost.begin(), cost.end()) - cost.begin());
  x[i] = at[best];
  return static_cast<int>(at.size());
}

// The model `effects` fitted from the previous model's values, the newest effect's first
// parameter (or, for the base model, the input phase) started from a scan.
// `only_new`: the effects `prev` already had stay at its values (scoring a candidate: the
// winner alone is then refitted whole, refit()); else every parameter moves.
FitOutcome fit_model(Search& s, const Model& m, const Model* prev, const std::vector<double>* prev_x, unsigned threads,
                     bool only_new = false) {
  std::vector<double> x = start_of(m, prev, prev_x, *s.believed);
  const std::size_t ne = m.effect_param_count();
  const std::size_t prev_ne = prev != nullptr ? prev->effect_param_count() : 0;
  int scans = 0;
  if (ne > prev_ne) scans += scan_start(s.misfit, m, x, prev_ne, threads);
  if (prev == nullptr) {
    for (std::size_t i = ne; i < m.specs.size(); ++i) {
      if (m.specs[i].name == "input_advance_s") scans += scan_start(s.misfit, m, x, i, threads);
    }
  }
  std::vector<std::size_t> free = all_of(m);
  if (only_new) std::erase_if(free, [&](std::size_t i) { return i < prev_ne; });
  FitOutcome f = fit(m, s.misfit, x, free, threads, s.o, false);
  f.evaluations += scans;
  s.evaluations += f.evaluations;
  return f;
}

// The model refitted whole from `f`'s values (after a round's winner was scored with the earlier
// effects held); the better of the two is kept.
FitOutcome refit(Search& s, const Model& m, const FitOutcome& f) {
  FitOutcome g = fit(m, s.misfit, f.x, all_of(m), s.threads, s.o, false);
  s.evaluations += g.evaluations;
  return g.ok && g.train_cost < f.train_cost ? g : f;
}

bool above_floor(const Model& m, const std::vector<double>& x, std::size_t from) {
  const std::size_t ne = m.effect_param_count();
  if (from >= ne) return true;  // a switch without parameters: the switch is the effect
  for (std::size_t i = from; i < ne; ++i) {
    const ParamSpec& p = m.specs[i];
    if (std::isnan(p.neutral) || std::abs(x[i] - p.neutral) >= p.floor) return true;
  }
  return false;
}

struct Current {
  Model model;
  FitOutcome fit;
};

CandidateScore score(const Search& s, const Current& cur, const Model& m, const FitOutcome& f) {
  CandidateScore c;
  c.effect = std::string(m.effects.back()->name);
  c.fit = to_model_fit(s, m, f);
  const double cur_bic = s.bic(cur.fit.train_cost, s.misfit.train_size, cur.model.specs.size());
  c.delta_bic = f.ok ? c.fit.bic - cur_bic : std::numeric_limits<double>::infinity();
  c.validation_gain = f.ok && cur.fit.heldout_cost > 0.0 ? 1.0 - f.heldout_cost / cur.fit.heldout_cost : 0.0;
  c.above_floor = f.ok && above_floor(m, f.x, cur.model.effect_param_count());
  const double n_eff = effective_n(s.misfit, s.o, s.misfit.residual_count(true));
  c.heldout_delta = f.ok && cur.fit.heldout_cost > 0.0 && f.heldout_cost > 0.0
                        ? n_eff * std::log(f.heldout_cost / cur.fit.heldout_cost)
                        : std::numeric_limits<double>::infinity();
  c.passes = c.delta_bic < s.o.max_delta_bic && c.heldout_delta < s.o.max_heldout_delta && c.above_floor;
  return c;
}

// One round: every remaining candidate fitted on top of `cur` (in parallel); the winner (or a
// pair, see the note) becomes the new `cur`.
Round run_round(Search& s, Current& cur, std::vector<const Effect*>& remaining) {
  std::vector<Model> models;
  for (const Effect* e : remaining) {
    std::vector<const Effect*> with = cur.model.effects;
    with.push_back(e);
    models.push_back(s.model(with));
  }
  std::vector<FitOutcome> fits(models.size());
  parallel_for(models.size(), s.threads,
               [&](std::size_t i) { fits[i] = fit_model(s, models[i], &cur.model, &cur.fit.x, 1, true); });
  Round round;
  std::vector<std::size_t> order(models.size());
  for (std::size_t i = 0; i < models.size(); ++i) {
    order[i] = i;
    round.candidates.push_back(score(s, cur, models[i], fits[i]));
  }
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return round.candidates[a].validation_gain > round.candidates[b].validation_gain;
  });
  std::vector<CandidateScore> ranked;
  for (std::size_t i : order) ranked.push_back(round.candidates[i]);
  round.candidates = ranked;
  std::vector<std::size_t> passing;  // ranked positions
  for (std::size_t k = 0; k < ranked.size(); ++k) {
    if (ranked[k].passes) passing.push_back(k);
  }
  if (passing.empty()) return round;
  const std::size_t top = order[passing[0]];
  Current next{models[top], fits[top]};
  round.added.emplace_back(remaining[top]->name);
  if (passing.size() > 1) {
    const std::size_t rival = order[passing[1]];
    const double g_top = ranked[passing[0]].validation_gain;
    const double g_rival = ranked[passing[1]].validation_gain;
    if (g_top - g_rival < s.o.min_margin * g_top) {
      std::vector<const Effect*> pair = models[top].effects;
      pair.push_back(remaining[rival]);
      const Model both = s.model(pair);
      const FitOutcome f = fit_model(s, both, &models[top], &fits[top].x, s.threads, true);
      const Current top_cur{models[top], fits[top]};
      const CandidateScore sc = score(s, top_cur, both, f);
      if (sc.passes) {
        next = Current{both, f};
        round.added.emplace_back(remaining[rival]->name);
      } else {
        round.rival = std::string(remaining[rival]->name);
      }
    }
  }
  std::erase_if(remaining, [&](const Effect* e) {
    return std::find(round.added.begin(), round.added.end(), e->name) != round.added.end();
  });
  if (next.model.effects.size() > 1) next.fit = refit(s, next.model, next.fit);
  cur = std::move(next);
  return round;
}

// ---- consistency across event classes and gears --------------------------------------------------

struct Subset {
  std::string name;
  std::vector<std::size_t> windows;  // into misfit.windows
};

std::vector<Subset> subsets(const Misfit& m, const std::vector<ReplayEvent>& events) {
  std::vector<Subset> out{{"TI", {}}, {"TO", {}}};
  for (std::size_t w = 0; w < m.windows.size(); ++w) {
    const ReplayEvent& e = events[m.windows[w].event];
    if (e.type == detect::EventType::ti) out[0].windows.push_back(w);
    if (e.type == detect::EventType::to) out[1].windows.push_back(w);
    const std::string g = "gear " + std::to_string(e.gear);
    auto it = std::find_if(out.begin(), out.end(), [&](const Subset& s) { return s.name == g; });
    if (it == out.end()) {
      out.push_back({g, {}});
      it = out.end() - 1;
    }
    it->windows.push_back(w);
  }
  std::erase_if(out, [&](const Subset& s) { return s.windows.size() < 2 || s.windows.size() == m.windows.size(); });
  return out;
}

// Each effect parameter refitted alone on each subset, the others held; the fits are independent,
// so they run in parallel (one-parameter fits are serial inside).
void check_consistency(Search& s, const Current& cur, Selection& sel) {
  const std::size_t ne = cur.model.effect_param_count();
  const std::vector<Subset> subs = subsets(s.misfit, s.replayer->events());
  std::vector<Misfit> misfits(subs.size(), s.misfit);
  for (std::size_t k = 0; k < subs.size(); ++k) {
    Misfit& m = misfits[k];
    m.windows.clear();
    for (std::size_t w : subs[k].windows) {
      m.windows.push_back(s.misfit.windows[w]);
      m.windows.back().heldout = false;
    }
    m.train_size = m.residual_count(false);
  }
  SelectOptions o = s.o;
  o.max_evaluations = 15;
  struct Refit {
    double value = nan, sigma = nan;
    int evaluations = 0;
    bool ok = false;
  };
  std::vector<Refit> fits(subs.size() * ne);  // not the FitOutcomes: each holds a whole simulation
  parallel_for(fits.size(), s.threads, [&](std::size_t j) {
    const FitOutcome f = fit(cur.model, misfits[j / ne], cur.fit.x, {j % ne}, 1, o, true);
    fits[j] = {f.x[j % ne], f.sigma[j % ne], f.evaluations, f.ok};
  });
  for (std::size_t j = 0; j < fits.size(); ++j) {
    const Refit& f = fits[j];
    const std::size_t i = j % ne;
    s.evaluations += f.evaluations;
    if (!f.ok) continue;
    const Effect* e = nullptr;
    for (const Slot& slot : cur.model.slots) {
      if (i >= slot.first && i < slot.first + slot.count) e = slot.effect;
    }
    const Subset& sub = subs[j / ne];
    sel.drift.push_back({e != nullptr ? std::string(e->name) : "", std::string(cur.model.specs[i].name), sub.name,
                         f.value, f.sigma, sub.windows.size()});
  }
  for (std::size_t i = 0; i < ne; ++i) {
    const ParamSpec& p = cur.model.specs[i];
    const double v = cur.fit.x[i];
    const double scale = std::max(std::isnan(p.neutral) ? std::abs(v) : std::abs(v - p.neutral), p.floor);
    bool drifts = false;
    for (const Consistency& a : sel.drift) {
      for (const Consistency& b : sel.drift) {
        if (a.param != p.name || b.param != p.name) continue;
        const double d = std::abs(a.value - b.value);
        drifts |= d > s.o.drift_tolerance * scale && d > 3.0 * std::hypot(a.sigma, b.sigma);
      }
    }
    if (drifts) sel.drifting.emplace_back(p.name);
  }
}

// Band energy of recorded - simulated over the held-out windows of one event type, less the
// noise floor per window (locate's, from the steady segments), over the channel's signal energy.
double heldout_excess(const Replayer& r, const Selection& sel, const GridTraces& sim, const Cell& cell,
                      const ChannelEnergy& energy) {
  const GridTraces& g = r.recorded();
  const std::vector<double>& x = g.value[index(cell.channel)];
  const std::vector<double>& y = sim.value[index(cell.channel)];
  const WindowSpec w;
  double sum = 0.0;
  for (std::size_t i = 0; i < r.events().size(); ++i) {
    const ReplayEvent& e = r.events()[i];
    if (!sel.heldout_event[i] || event_class_name(cell.event) != detect::to_string(e.type)) continue;
    const double at = g.row_of(e.t_ns);
    const auto lo = static_cast<std::ptrdiff_t>(std::floor(at - w.pre_s * g.rate_hz));
    const auto hi = static_cast<std::ptrdiff_t>(std::ceil(at + w.post_s * g.rate_hz));
    if (lo < 0 || hi > static_cast<std::ptrdiff_t>(g.size())) continue;
    std::vector<double> d;
    for (auto k = static_cast<std::size_t>(lo); k < static_cast<std::size_t>(hi); ++k) {
      if (std::isfinite(x[k] - y[k])) d.push_back(x[k] - y[k]);
    }
    if (d.size() < static_cast<std::size_t>(0.9 * static_cast<double>(hi - lo))) continue;
    sum += band_energy(d, g.rate_hz).band[static_cast<std::size_t>(cell.band)] -
           energy.noise_floor[static_cast<std::size_t>(cell.band)];
  }
  return energy.signal_energy > 0.0 ? std::max(0.0, sum) / energy.signal_energy : 0.0;
}

// The worst cell of the base model (Selection::worst_cell): located over all events (so the steady
// segments and their noise floor are the recording's own), measured on the held-out ones.
Selection::Cell worst_cell(const Replayer& r, const Selection& sel) {
  Replay tmp;
  tmp.recorded = r.recorded();
  tmp.events = r.events();
  tmp.simulated = sel.before.traces;
  const Location before = locate(tmp);
  Selection::Cell out;
  for (const Cell& c : before.cells) {
    const bool event = c.event == EventClass::ti || c.event == EventClass::to || c.event == EventClass::sb;
    // The driveline's bands: below them is the open-loop drift, above them tooth and sensor noise.
    const bool physics = c.band == Band::body || c.band == Band::shuffle || c.band == Band::pitch;
    if (!c.pooled() || !event || !physics || !(c.excess > 0.0)) continue;
    const ChannelEnergy& energy = before.channels[index(c.channel)];
    out = {c.channel,
           std::string(event_class_name(c.event)),
           std::string(band_name(c.band)),
           std::sqrt(heldout_excess(r, sel, sel.before.traces, c, energy)),
           std::sqrt(heldout_excess(r, sel, sel.after.traces, c, energy)),
           true};
    break;
  }
  return out;
}

void prepare(Search& s, const Replayer& r, const twin::VehicleParams& believed, const SelectOptions& options) {
  s.replayer = &r;
  s.believed = &believed;
  s.o = options;
  s.threads = options.threads > 0 ? options.threads : std::max(1U, std::thread::hardware_concurrency());
  s.misfit.recorded = &r.recorded();
  s.misfit.windows = event_windows(r, s.o);
  std::size_t held = 0;
  for (const Window& w : s.misfit.windows) held += w.heldout ? 1 : 0;
  if (held == 0)
    throw std::runtime_error(r.origin() + ": explain: " + std::to_string(r.events().size()) +
                             " event(s) with a window of a second or more; at least two are needed, one to hold out");
  s.misfit.stride =
      std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(r.recorded().rate_hz / s.o.sample_rate_hz)));
  const std::vector<double>& seat = r.recorded()[Trace::seat_accel_mps2];
  const bool seat_bound = std::any_of(seat.begin(), seat.end(), [](double x) { return std::isfinite(x); });
  s.nuisance = nuisances(r.input_cycle_s(), seat_bound && s.believed->effects.body_coupling);
}

}  // namespace

namespace {

// A typical size for a candidate's first parameter (Isolability's note).
double typical_value(const ParamSpec& p, const twin::VehicleParams& believed) {
  if (std::isnan(p.neutral)) return start_value(p, believed);
  const double up = p.neutral + 5.0 * p.floor;
  return up <= p.hi ? up : p.neutral - 5.0 * p.floor;
}

// The weighted residual vector of `sim` over both halves.
Eigen::VectorXd residual_vector(const Misfit& m, const Simulation& sim) {
  Eigen::VectorXd r(static_cast<Eigen::Index>(m.residual_count(false) + m.residual_count(true)));
  m.residuals(sim.traces, false, r.data());
  m.residuals(sim.traces, true, r.data() + m.residual_count(false));
  return r;
}

}  // namespace

Isolability isolability(const Replayer& replayer, const twin::VehicleParams& believed, const SelectOptions& options) {
  Search s;
  prepare(s, replayer, believed, options);
  const Model base = s.model({});
  const std::vector<double> x0 = start_of(base, nullptr, nullptr, believed);
  const Simulation base_sim = base.simulate(x0);
  set_weights(s.misfit, base_sim.traces);
  // A signature is the change of the residual, r0 - r = the simulation's change, weighted.
  const Eigen::VectorXd r0 = residual_vector(s.misfit, base_sim);
  Isolability out;
  for (std::size_t c = 0; c < trace_count; ++c) {
    if (s.misfit.weight[c] != 0.0) out.channels.emplace_back(trace_name(static_cast<Trace>(c)));
  }
  // Nuisance directions: each moved by a fifth of its range.
  std::vector<Eigen::VectorXd> nuisance(base.specs.size());
  parallel_for(base.specs.size(), s.threads, [&](std::size_t i) {
    std::vector<double> x = x0;
    const double step = 0.2 * (base.specs[i].hi - base.specs[i].lo);
    x[i] += x[i] + step <= base.specs[i].hi ? step : -step;
    nuisance[i] = r0 - residual_vector(s.misfit, base.simulate(x));
  });
  Eigen::MatrixXd q(r0.size(), static_cast<Eigen::Index>(nuisance.size()));
  for (std::size_t i = 0; i < nuisance.size(); ++i) q.col(static_cast<Eigen::Index>(i)) = nuisance[i];
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(q);
  const Eigen::MatrixXd basis = qr.householderQ() * Eigen::MatrixXd::Identity(q.rows(), q.cols());
  std::vector<const Effect*> cands;
  for (const Effect& e : effect_library()) {
    if (!effect_present(believed, e.name)) cands.push_back(&e);
  }
  std::vector<Eigen::VectorXd> sig(cands.size());
  out.typical.assign(cands.size(), std::nan(""));
  parallel_for(cands.size(), s.threads, [&](std::size_t k) {
    const Model m = s.model({cands[k]});
    std::vector<double> x = start_of(m, &base, &x0, believed);
    if (cands[k]->param_count > 0) x[0] = out.typical[k] = typical_value(m.specs[0], believed);
    try {
      const Eigen::VectorXd v = r0 - residual_vector(s.misfit, m.simulate(x));
      sig[k] = v - basis * (basis.transpose() * v);
    } catch (const std::exception&) {
      sig[k] = Eigen::VectorXd::Zero(r0.size());
    }
  });
  const double scale = effective_n(s.misfit, s.o, static_cast<std::size_t>(r0.size())) / static_cast<double>(r0.size());
  for (std::size_t k = 0; k < cands.size(); ++k) {
    out.effects.emplace_back(cands[k]->name);
    out.visibility.push_back(scale * sig[k].squaredNorm());
    std::vector<double> row;
    for (std::size_t j = 0; j < cands.size(); ++j) {
      const double d = sig[k].norm() * sig[j].norm();
      row.push_back(d > 0.0 ? std::abs(sig[k].dot(sig[j])) / d : 0.0);
    }
    out.cosine.push_back(row);
  }
  return out;
}

std::array<TraceFit, trace_count> heldout_fit(const Replayer& r, const std::vector<bool>& heldout,
                                              const GridTraces& sim, std::optional<detect::EventType> type) {
  Replay tmp;
  tmp.recorded = r.recorded();
  tmp.simulated = sim;
  for (std::size_t i = 0; i < r.events().size(); ++i) {
    if (heldout[i]) tmp.events.push_back(r.events()[i]);
  }
  return fit_over_events(tmp, type);
}

double pooled_nrmse(const std::array<TraceFit, trace_count>& fits) {
  double s = 0.0;
  int n = 0;
  for (const TraceFit& t : fits) {
    if (t.samples == 0 || !std::isfinite(t.nrmse)) continue;
    s += t.nrmse * t.nrmse;
    ++n;
  }
  return n > 0 ? std::sqrt(s / n) : std::nan("");
}

Selection select_effects(const Replayer& replayer, const twin::VehicleParams& believed, const SelectOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  Search s;
  prepare(s, replayer, believed, options);
  Current cur{s.model({}), {}};
  const std::vector<double> x0 = start_of(cur.model, nullptr, nullptr, believed);
  set_weights(s.misfit, cur.model.simulate(x0).traces);
  s.misfit.train_size = s.misfit.residual_count(false);
  if (s.misfit.train_size == 0) throw std::runtime_error(replayer.origin() + ": explain: no channel to compare");
  cur.fit = fit_model(s, cur.model, nullptr, nullptr, s.threads);
  if (!cur.fit.ok) throw std::runtime_error(replayer.origin() + ": explain: the replay failed: " + cur.fit.error);
  // Weights from the fitted base: "nothing missing" then scores one per residual, whatever the unit.
  const std::array<double, trace_count> before = s.misfit.weight;
  set_weights(s.misfit, cur.fit.sim.traces);
  for (std::size_t c = 0; c < trace_count; ++c) {
    if (before[c] == 0.0) s.misfit.weight[c] = 0.0;
    if (before[c] != 0.0 && s.misfit.weight[c] == 0.0) s.misfit.weight[c] = before[c];
  }
  cur.fit.train_cost = s.misfit.cost(cur.fit.sim.traces, false);
  cur.fit.heldout_cost = s.misfit.cost(cur.fit.sim.traces, true);
  s.evaluations += 1;

  Selection sel;
  sel.base = to_model_fit(s, cur.model, cur.fit);
  sel.before = cur.fit.sim;
  std::vector<const Effect*> remaining;
  for (const Effect& e : effect_library()) {
    if (!effect_present(believed, e.name)) remaining.push_back(&e);
  }
  while (!remaining.empty() && cur.model.effects.size() < options.max_effects) {
    sel.rounds.push_back(run_round(s, cur, remaining));
    if (sel.rounds.back().added.empty()) break;
    sel.after_round.push_back(cur.fit.sim);
  }
  if (!cur.model.effects.empty()) {  // the uncertainty of what is reported
    FitFunctor fn;
    fn.model = &cur.model;
    fn.misfit = &s.misfit;
    fn.base_x = cur.fit.x;
    fn.free = all_of(cur.model);
    fn.threads = s.threads;
    set_sigma(fn, fn.free_of(cur.fit.x), cur.fit.train_cost, effective_n(s.misfit, s.o, s.misfit.train_size), cur.fit);
    s.evaluations += fn.evaluations;
  }
  sel.capped = !remaining.empty() && cur.model.effects.size() >= options.max_effects;
  sel.final_model = to_model_fit(s, cur.model, cur.fit);
  sel.after = cur.fit.sim;
  if (options.consistency && !cur.model.effects.empty()) check_consistency(s, cur, sel);
  sel.heldout_event.assign(replayer.events().size(), false);
  for (const Window& w : s.misfit.windows) sel.heldout_event[w.event] = w.heldout;
  sel.heldout_before = heldout_fit(replayer, sel.heldout_event, sel.before.traces);
  sel.heldout_after = heldout_fit(replayer, sel.heldout_event, sel.after.traces);
  sel.channel_weight = s.misfit.weight;
  sel.worst_cell = worst_cell(replayer, sel);
  sel.evaluations = s.evaluations;
  sel.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return sel;
}

}  // namespace dl::explain
