// effects.hpp — what the explainer may find missing: the twin's physics, each as a candidate with
// its parameters and prior ranges, and the nuisances every fit carries.
//
// Design note. A candidate is one of the twin's `effects:` switches (params.hpp) that the vehicle
// file the user believes in leaves off, plus the one or two parameters that say how strong it is.
// Adding it switches the effect on in a copy of that vehicle and sets its parameters; the fit
// (select.hpp) moves them inside the prior range. Each parameter declares
//   - `neutral`: the value at which the effect does nothing (a stiffness ratio of 1, no lash, no
//     payload, no delay); NaN when the switch itself is the effect (tire slip: off means no slip
//     at all, there is no neutral stiffness);
//   - `floor`: the smallest departure from neutral a driveline engineer would call a finding
//     rather than a calibration tolerance (a 2 % stiffness ratio, 0.3 deg of lash, 5 ms of delay).
//     A fit that only improves by moving a parameter less than that is not reported as physics.
// Road grade is the exception among the names: the recording does not measure the grade and the
// replay always drives a level road, so it is a candidate whatever the vehicle file says.
//
// Nuisances are what an ordinary calibration gets slightly wrong and a fit must be allowed to
// correct before blaming missing physics (issue 10 step 3): the input message's sampling phase,
// the gear train's stiffness and the body mounts' damping. They are co-fitted with every
// candidate, including "nothing missing", so a few per cent of calibration error is absorbed
// there instead of by a spurious effect.
#pragma once

#include <array>
#include <cstddef>
#include <span>
#include <string_view>

#include "twin/params.hpp"

namespace dl::explain {

struct ParamSpec {
  std::string_view name;  // reported key, unit in the name
  std::string_view key;   // the vehicle file's key it sets, or empty (a scale, the grade)
  double lo = 0.0;        // prior range: the fit's bounds
  double hi = 0.0;
  double start = 0.0;    // where the fit starts; NaN: the believed vehicle file's value of `key`
  double neutral = 0.0;  // the effect does nothing here; NaN: the switch is the effect
  double floor = 0.0;    // |value - neutral| below this is a tolerance, not a finding
};
// The start of `p` for a fit over `believed` (NaN start: the file's value, clamped to the range).
[[nodiscard]] double start_value(const ParamSpec& p, const twin::VehicleParams& believed);

// What a candidate or a nuisance changes beside the vehicle: the replay's input and road. Each
// apply adds to the advance, so their order does not matter.
struct InputChange {
  double advance_s = 0.0;  // the input read this far ahead (Replayer::simulate)
  double grade_pct = 0.0;
};

using ApplyFn = void (*)(twin::VehicleParams& v, InputChange& in, std::span<const double> x);

struct Effect {
  std::string_view name;         // the twin's effects: key
  std::string_view explanation;  // one or two sentences for a driveline engineer
  std::array<ParamSpec, 2> params{};
  std::size_t param_count = 0;
  ApplyFn apply = nullptr;  // switches the effect on and sets its param_count parameters
  // A transport delay and the input's sampling phase are one time shift to the data: with this
  // effect in a model the phase is held at half a cycle (its unbiased guess) and the delay
  // carries the shift, known to within that half cycle.
  bool pins_input_phase = false;
  [[nodiscard]] std::span<const ParamSpec> parameters() const noexcept { return {params.data(), param_count}; }
};

// The candidate library, in the twin's effects order.
[[nodiscard]] std::span<const Effect> effect_library() noexcept;
[[nodiscard]] const Effect* find_effect(std::string_view name) noexcept;
// Whether `v` already has the effect (road_grade: never, see the note).
[[nodiscard]] bool effect_present(const twin::VehicleParams& v, std::string_view name);

struct Nuisance {
  ParamSpec spec;  // neutral = the value that changes nothing
  ApplyFn apply = nullptr;
};
// The nuisances for a replay whose input message has cycle `input_cycle_s` (the advance's range;
// 0: the advance stays at 0 and is not fitted) and whose seat channel is `seat_bound`.
struct NuisanceSet {
  std::array<Nuisance, 3> items{};
  std::size_t count = 0;
  [[nodiscard]] std::span<const Nuisance> list() const noexcept { return {items.data(), count}; }
};
[[nodiscard]] NuisanceSet nuisances(double input_cycle_s, bool seat_bound);

}  // namespace dl::explain
