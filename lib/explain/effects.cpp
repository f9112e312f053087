// effects.cpp — the candidate library and the nuisances (effects.hpp).
#include "explain/effects.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace dl::explain {

namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

void set_key(twin::VehicleParams& v, const ParamSpec& p, double x) {
  if (!p.key.empty()) twin::set_param(v, p.key, x);
}

// The lash scale multiplies every gap of the vehicle file (gear train per gear, spline,
// differential, the 4WD chain and front differential): the explainer says how much lash the
// data need, in proportion to the file's distribution; the analyzer's lash estimate says where.
void scale_lash(twin::VehicleParams& v, double k) {
  for (double& g : v.transmission.lash_deg) g *= k;
  v.prop_shaft.spline_lash_deg *= k;
  v.differential.lash_deg *= k;
  v.awd.chain_lash_deg *= k;
  v.awd.front_diff_lash_deg *= k;
}

// Effects whose parameters are plain vehicle keys: switch on, set each key.
#define DL_SWITCH_APPLY(fn, member)                                                  \
  void fn(twin::VehicleParams& v, InputChange&, std::span<const double> x) {         \
    v.effects.member = true;                                                         \
    const Effect* e = find_effect(#member);                                          \
    for (std::size_t i = 0; i < e->param_count; ++i) set_key(v, e->params[i], x[i]); \
  }

DL_SWITCH_APPLY(apply_asymmetry, stiffness_asymmetry)
DL_SWITCH_APPLY(apply_tc_slip, tc_slip)
DL_SWITCH_APPLY(apply_hysteresis, damper_hysteresis)
DL_SWITCH_APPLY(apply_body, body_coupling)
DL_SWITCH_APPLY(apply_payload, payload_mass)
DL_SWITCH_APPLY(apply_awd, awd_split)
DL_SWITCH_APPLY(apply_tire_slip, tire_slip)
#undef DL_SWITCH_APPLY

void apply_lash(twin::VehicleParams& v, InputChange&, std::span<const double> x) {
  v.effects.lash = true;
  scale_lash(v, x[0]);
}

// The twin delays torque by whole ECU ticks; the rest of the fitted delay moves the input's
// sampling phase, so the delay is continuous for the fit (and it, not the phase, is reported).
void apply_delay(twin::VehicleParams& v, InputChange& in, std::span<const double> x) {
  v.effects.torque_delay = true;
  const double period = v.ecu.period_s;
  const double ticks = std::floor(x[0] / period);
  v.engine.torque_delay_s = ticks * period;
  in.advance_s -= x[0] - ticks * period;
}

void apply_grade(twin::VehicleParams& v, InputChange& in, std::span<const double> x) {
  v.effects.road_grade = true;
  in.grade_pct = x[0];
}

constexpr std::array<Effect, 10> library{{
    {"stiffness_asymmetry",
     "The driveline is softer on the coast side than on the drive side (hypoid mesh and pinion support): "
     "tip-outs ring at a lower shuffle frequency than tip-ins.",
     {{{"coast_stiffness_ratio", "differential.coast_stiffness_ratio", 0.5, 1.0, 0.97, 1.0, 0.02}}},
     1,
     apply_asymmetry},
    {"lash",
     "Free play in the gear train, spline and differential: at every torque reversal the shafts cross a gap "
     "with no torque before the teeth meet again (clunk); it changes the traces only at reversals.",
     {{{"lash_scale", "", 0.0, 4.0, 1.0, 0.0, 0.15}}},
     1,
     apply_lash},
    {"tc_slip",
     "The lock-up clutch slips or opens: the engine decouples from the turbine, which adds slip damping and "
     "moves the shuffle mode while the clutch is not locked.",
     {{{"capacity_margin", "torque_converter.lockup.capacity_margin", 1.0, 3.0, nan, nan, 0.0}}},
     1,
     apply_tc_slip},
    {"damper_hysteresis",
     "Friction in the lock-up damper: a torque hysteresis loop that damps small oscillations more than "
     "large ones, so the decay depends on its amplitude.",
     {{{"hysteresis_torque_nm", "torque_converter.damper.hysteresis_torque_nm", 0.0, 150.0, 20.0, 0.0, 3.0}}},
     1,
     apply_hysteresis},
    {"body_coupling",
     "The cab and bed move on their mounts (a body mode near 1 Hz) and the powertrain and axle pitch: it "
     "shows in the seat acceleration, at the body frequency.",
     {{{"body_mount_stiffness_n_per_m", "body.mount_stiffness_n_per_m", 8000.0, 120000.0, nan, nan, 0.0}}},
     1,
     apply_body},
    {"road_grade",
     "The road was not level: a grade loads the driveline with a steady force the replay on a level road does "
     "not see, so the speeds drift apart between events.",
     {{{"grade_pct", "", -8.0, 8.0, 0.0, 0.0, 0.3}}},
     1,
     apply_grade},
    {"torque_delay",
     "The engine delivers a torque request late (transport delay of the torque path): every torque step, "
     "in every gear, starts the shuffle later than the request.",
     {{{"torque_delay_s", "", 0.0, 0.15, 0.02, 0.0, 0.005}}},
     1,
     apply_delay,
     true},
    {"payload_mass",
     "Mass in the bed: a heavier body lowers the shuffle frequency of tip-ins and tip-outs alike and slows "
     "the body mode.",
     {{{"payload_mass_kg", "payload.mass_kg", 0.0, 1500.0, 200.0, 0.0, 100.0}}},
     1,
     apply_payload},
    {"awd_split",
     "Four-wheel drive engaged: the transfer case, front prop shaft and front axle join the driveline, "
     "adding inertia and compliance to the shuffle mode.",
     {},
     0,
     apply_awd},
    {"tire_slip",
     "The tires slip longitudinally: a speed-dependent slip damping, which carries most of the shuffle "
     "damping; without it the shuffle decays far too slowly.",
     {{{"tire_slip_stiffness_n", "tire.slip_stiffness_n", 30000.0, 500000.0, nan, nan, 0.0}}},
     1,
     apply_tire_slip},
}};

void apply_advance(twin::VehicleParams&, InputChange& in, std::span<const double> x) { in.advance_s += x[0]; }

void apply_gear_stiffness(twin::VehicleParams& v, InputChange&, std::span<const double> x) {
  for (double& k : v.transmission.stiffness_nm_per_deg) k *= x[0];
}

void apply_mount_damping(twin::VehicleParams& v, InputChange&, std::span<const double> x) {
  v.body.mount_damping_ns_per_m *= x[0];
}

}  // namespace

std::span<const Effect> effect_library() noexcept { return library; }

const Effect* find_effect(std::string_view name) noexcept {
  for (const Effect& e : library) {
    if (e.name == name) return &e;
  }
  return nullptr;
}

bool effect_present(const twin::VehicleParams& v, std::string_view name) {
  const twin::Effects& f = v.effects;
  if (name == "stiffness_asymmetry") return f.stiffness_asymmetry;
  if (name == "lash") return f.lash;
  if (name == "tc_slip") return f.tc_slip;
  if (name == "damper_hysteresis") return f.damper_hysteresis;
  if (name == "body_coupling") return f.body_coupling;
  if (name == "road_grade") return false;  // the replay drives a level road whatever the file says
  if (name == "torque_delay") return f.torque_delay;
  if (name == "payload_mass") return f.payload_mass;
  if (name == "awd_split") return f.awd_split;
  if (name == "tire_slip") return f.tire_slip;
  throw std::invalid_argument("explain: unknown effect '" + std::string(name) + "'");
}

double start_value(const ParamSpec& p, const twin::VehicleParams& believed) {
  const double x = std::isnan(p.start) && !p.key.empty() ? twin::get_param(believed, p.key) : p.start;
  return std::clamp(x, p.lo, p.hi);
}

NuisanceSet nuisances(double input_cycle_s, bool seat_bound) {
  NuisanceSet out;
  if (input_cycle_s > 0.0) {
    out.items[out.count++] = {{"input_advance_s", "", 0.0, input_cycle_s, 0.5 * input_cycle_s, nan, 0.0},
                              apply_advance};
  }
  out.items[out.count++] = {{"gear_train_stiffness_scale", "", 0.85, 1.15, 1.0, 1.0, 0.0}, apply_gear_stiffness};
  if (seat_bound) {
    out.items[out.count++] = {{"body_mount_damping_scale", "", 0.5, 2.0, 1.0, 1.0, 0.0}, apply_mount_damping};
  }
  return out;
}

}  // namespace dl::explain
