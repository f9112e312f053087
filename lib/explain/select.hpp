// select.hpp — which missing physics the data demand: fitted candidates, scored on held-out events,
// added one at a time (issue 10 step 3).
//
// Design note. The misfit of a model is the residual recorded - simulated over the events'
// windows (from 0.5 s before each trigger to 3 s after it or 0.5 s before the next trigger, so
// no two windows share a sample), each window and channel less its mean (the open-loop replay's
// speed offset), sampled at about 50 Hz (the shuffle and body bands are far below it), each
// channel divided by the rms residual of the vehicle file as the user gave it. Every channel
// so starts with an equal say, and a channel the model gets right stays small.
//
// The events alternate, in time order, between a training half and a held-out half. For each
// model (the accepted effects plus one candidate, and the nuisances, effects.hpp) the
// parameters are fitted on the training half by Levenberg-Marquardt (Eigen's, bounds by a
// logistic transform, a forward-difference Jacobian over whole twin replays, the candidate's
// first parameter started from the best of a five-point scan of its prior range). A candidate is
// accepted when all of these hold:
//   - dBIC < max_delta_bic on the training half: BIC = n_eff ln(cost / n) + k ln(n_eff), with
//     n_eff = n * min(1, 2 info_bandwidth_hz / sample rate) (neighbouring residuals of a
//     band-limited misfit are not independent, so the plain count would accept anything);
//   - on the held-out half, which the fit never saw, the cost falls by more than noise would
//     make it: n_eff ln(cost_new / cost_current) < max_heldout_delta (no parameter charge there:
//     the held-out half already charges for overfitting). A relative threshold would not do: the
//     cost holds the recording's sensor noise, which no physics removes, so a real 10 %
//     asymmetry lowers it by under 1 %;
//   - a parameter departs from its neutral value by at least its floor (effects.hpp);
//   - a clear margin over the runner-up: its gain exceeds the runner-up's by min_margin of its own.
//     Without it the two are fitted together; if the pair passes against the better one alone,
//     both are added, else the better one is added and the other named as a near-equal rival.
// The winner is added, everything refitted, and the search repeats until nothing passes
// (greedy forward selection, at most max_effects). Candidates of a round are fitted in parallel.
// Nothing in the recording but its channels is read: no metadata, no truth file.
//
// After selection each accepted parameter is fitted again on the TI and the TO events alone and
// on each gear alone (the others and the nuisances held): a physical parameter must come out the
// same; one whose class fits differ by more than drift_tolerance of its value is reported as
// drifting (it is compensating for something else).
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "explain/effects.hpp"
#include "explain/replay.hpp"

namespace dl::explain {

struct SelectOptions {
  double pre_s = 0.5;  // event windows
  double post_s = 3.0;
  double sample_rate_hz = 50.0;     // the misfit's sampling (a stride of the grid)
  double info_bandwidth_hz = 10.0;  // for n_eff
  double max_delta_bic = -10.0;
  double max_heldout_delta = -10.0;
  double min_margin = 0.3;
  std::size_t max_effects = 5;   // the search stops there even if more would pass (Selection::capped)
  int max_evaluations = 24;      // twin replays per Levenberg-Marquardt fit
  double drift_tolerance = 0.3;  // relative spread of per-class fits
  unsigned threads = 0;          // 0: std::thread::hardware_concurrency()
  bool consistency = true;       // the per-class refits
};

struct FittedParam {
  std::string name;
  double value = 0.0;
  double sigma = 0.0;  // 1-sigma from the Gauss-Newton covariance at the solution
  double lo = 0.0, hi = 0.0;
  bool at_bound = false;
};

// One model: effects (in the order added) and nuisances, fitted on the training half.
struct ModelFit {
  std::vector<std::string> effects;
  std::vector<FittedParam> params;    // the effects' parameters, in order
  std::vector<FittedParam> nuisance;  // the nuisances
  double train_cost = 0.0;            // sum of squared normalised residuals
  double heldout_cost = 0.0;
  std::size_t train_n = 0;
  std::size_t heldout_n = 0;
  double bic = 0.0;
  int evaluations = 0;  // twin replays spent
  bool ok = false;      // false: a replay failed (the reason in `error`)
  std::string error;
};

struct CandidateScore {
  std::string effect;
  ModelFit fit;
  double delta_bic = 0.0;
  double validation_gain = 0.0;  // 1 - heldout(model + candidate) / heldout(model)
  double heldout_delta = 0.0;    // n_eff ln(heldout(model + candidate) / heldout(model))
  bool above_floor = false;
  bool passes = false;  // dBIC, gain and floor (the margin is judged over the round)
};

struct Round {
  std::vector<CandidateScore> candidates;  // best validation gain first
  std::vector<std::string> added;          // none: the search ended here
  std::string rival;                       // a near-equal runner-up, when the pair did not pass
};

struct Consistency {
  std::string effect, param, subset;  // subset: "TI", "TO", "gear 4", ...
  double value = 0.0;
  double sigma = 0.0;
  std::size_t events = 0;  // windows in the subset
};

struct Selection {
  ModelFit base;                   // the vehicle file with nuisances fitted: "nothing missing"
  std::vector<Round> rounds;       // in order
  ModelFit final_model;            // base + every added effect
  std::vector<Consistency> drift;  // per-class refits of the added parameters
  std::vector<std::string> drifting;
  std::array<TraceFit, trace_count> heldout_before{};  // the base model, held-out events
  std::array<TraceFit, trace_count> heldout_after{};   // the final model
  // Where the base model misses most, chosen from the base alone (before any candidate is fitted):
  // the top pooled TI/TO/SB cell of locate() (locate.hpp) in the body, shuffle or pitch band
  // (below them is the open-loop drift, above them tooth and sensor noise), and on the held-out
  // events of that class its band-limited NRMSE above the noise floor, sqrt(excess), before and after.
  struct Cell {
    Trace channel = Trace::tis_rpm;
    std::string event, band;  // locate's names
    double nrmse_before = 0.0, nrmse_after = 0.0;
    bool found = false;  // false: nothing stood above the noise floor
  };
  Cell worst_cell;
  Simulation before, after;                          // the two replays, for plots
  std::vector<Simulation> after_round;               // the model after each round that added
  std::vector<bool> heldout_event;                   // per Replayer::events(), true: held out
  std::array<double, trace_count> channel_weight{};  // the misfit's 1 / base rms residual; 0: not compared
  int evaluations = 0;
  double wall_s = 0.0;
  bool capped = false;  // stopped at max_effects: more may be missing
};

// Isolability: before any data is fitted, which candidates this vehicle's mapped channels can see
// and tell apart. On a replay of a recording the twin made of `believed` itself (the caller makes
// it: the same drive, the vehicle file's sensors), each candidate's signature is the change of
// the misfit's residual vector (as the selection weighs it, so in units of the recording's own
// noise) when the effect is switched on at a typical size (its file value, or its neutral value
// plus five floors), less its projection on the nuisances' signatures (they are co-fitted, so
// what they can mimic is no evidence). `visibility` is the signature's energy in effective
// samples (n_eff / n of its sum of squares): under ~25 (5 sigma) the data cannot show the effect.
// Two visible candidates whose signatures' |cosine| exceeds 0.9 cannot be told apart.
struct Isolability {
  std::vector<std::string> effects;  // the candidates
  std::vector<double> typical;       // the size each was switched on at (its first parameter)
  std::vector<double> visibility;
  std::vector<std::vector<double>> cosine;  // |cos| between signatures, effects x effects
  std::vector<std::string> channels;        // compared (mapped and carrying a signal)
};
[[nodiscard]] Isolability isolability(const Replayer& replayer, const twin::VehicleParams& believed,
                                      const SelectOptions& options = {});

// fit_over_events of `sim` against the recording over the events flagged in `heldout` only (and
// of `type`, when given).
[[nodiscard]] std::array<TraceFit, trace_count> heldout_fit(const Replayer& replayer, const std::vector<bool>& heldout,
                                                            const GridTraces& sim,
                                                            std::optional<detect::EventType> type = std::nullopt);
// A replay's misfit as one figure: the rms over the compared channels of their NRMSE (NaN: none).
[[nodiscard]] double pooled_nrmse(const std::array<TraceFit, trace_count>& fits);

// Runs the selection over the candidates absent from `believed` (effect_present). Throws
// std::runtime_error when the recording has fewer than two events (nothing to hold out).
[[nodiscard]] Selection select_effects(const Replayer& replayer, const twin::VehicleParams& believed,
                                       const SelectOptions& options = {});

}  // namespace dl::explain
