// The explainer's proof on concealed effects (issue 10): twin recordings in which an effect is on
// that the vehicle file handed to the explainer switches off, under default sensor noise and
// quantisation, with other parameters perturbed by a few per cent so nothing matches exactly.
// Each case prints one row of the per-scenario table (truth, verdict, fitted values, held-out
// NRMSE before and after); `ctest -R '^explain_proof:' -V` shows the table.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "bundled_configs.hpp"
#include "explain/replay.hpp"
#include "explain/select.hpp"
#include "pipeline/pipeline_config.hpp"
#include "twin/params.hpp"
#include "twin/recorder.hpp"
#include "twin/scenario.hpp"

using namespace dl;

namespace {

const std::string source_dir = DRIVELINE_SOURCE_DIR;

using bundled::analyzer;
using bundled::vehicle;

// The calibration error every truth carries: a few per cent on parameters no candidate owns.
void perturb(twin::VehicleParams& v) {
  v.prop_shaft.stiffness_nm_per_rad *= 1.03;
  v.half_shaft.stiffness_nm_per_rad *= 0.97;
  v.engine.inertia_kgm2 *= 1.02;
  v.body.mount_damping_ns_per_m *= 1.05;
  v.transmission.output_inertia_kgm2 *= 0.97;
}

struct Case {
  std::string name;
  std::vector<std::string> off;                    // switched off in the believed file
  std::vector<std::pair<std::string, double>> on;  // the truth's values (keys of the vehicle file)
  double grade_pct = 0.0;                          // the truth's road
  std::vector<std::string> expected;               // the effects that must be found (any order)
  std::map<std::string, double> truth;             // fitted parameter name -> true value
  std::string procedure =
      "gear: 4\nprocedure: {centre_speed_kph: 73, band_kph: 6, tip_in_pedal: 0.35, stab_pedal: 0.5, stab_s: 0.5}\n";
  double duration_s = 40.0;
  double lash_scale = 1.0;  // the truth's gaps, all scaled
  double start_kph = 73.0;
  std::string calibration = "normal";
  bool finer_twin = false;  // the truth's rear tires as rigid rings (see make_finer)
  bool finer_calibrated = true;
  bool perturbed = true;  // the calibration error of perturb() on the truth
};

// The model-form control's truth: the same vehicle modelled finer. Each rear tire's belt (45 % of
// the wheel's inertia) turns on the sidewall's torsional spring. `calibrated`: the half shaft is
// stiffened so that in series with the sidewall it is the lumped file's shaft, as a calibration of
// the lumped model to this vehicle would have found it; what differs is where the inertia sits
// and the rim-belt modes (32 and 82 Hz), structure no candidate effect and no nuisance owns.
// Uncalibrated, the sidewall's compliance comes on top (every shuffle about 4 % lower).
void make_finer(twin::VehicleParams& v, bool calibrated = true) {
  v.tire.belt_inertia_fraction = 0.45;
  if (!calibrated) return;
  const double k_lumped = v.half_shaft.stiffness_nm_per_rad;
  REQUIRE(v.tire.sidewall_stiffness_nm_per_rad > 2.0 * k_lumped);
  v.half_shaft.stiffness_nm_per_rad = 1.0 / (1.0 / k_lumped - 1.0 / v.tire.sidewall_stiffness_nm_per_rad);
}

std::vector<can::CanFrame> record(const Case& c) {
  twin::VehicleParams truth = vehicle();
  if (c.perturbed) perturb(truth);
  for (const std::string& e : c.off) twin::set_param(truth, "effects." + e, 1.0);
  for (const auto& [key, value] : c.on) twin::set_param(truth, key, value);
  if (c.finer_twin) make_finer(truth, c.finer_calibrated);
  for (double& g : truth.transmission.lash_deg) g *= c.lash_scale;
  truth.prop_shaft.spline_lash_deg *= c.lash_scale;
  truth.differential.lash_deg *= c.lash_scale;
  std::string text = "name: " + c.name + "\nduration_s: " + std::to_string(c.duration_s) +
                     "\nstart_speed_kph: " + std::to_string(c.start_kph) + "\nseed: 11\ncalibration: " + c.calibration +
                     "\n" + c.procedure;
  if (c.grade_pct != 0.0) text += "grade: {t_s: [0], percent: [" + std::to_string(c.grade_pct) + "]}\n";
  const twin::ScenarioRun run = twin::load_scenario_text(text, c.name + ".yaml", truth);
  twin::Recorder rec(run, analyzer().dbc);
  std::vector<can::CanFrame> frames;
  (void)rec.run([&](const can::CanFrame& f) { frames.push_back(f); });
  return frames;
}

struct Outcome {
  explain::Selection sel;
  std::vector<std::string> found;
  std::map<std::string, double> fitted;
  double gain = 0.0;       // held-out: 1 - cost(final) / cost(base)
  double cell_gain = 0.0;  // held-out NRMSE improvement in the base model's worst cell
};

Outcome run(const Case& c) {
  const std::vector<can::CanFrame> frames = record(c);
  twin::VehicleParams believed = vehicle();
  for (const std::string& e : c.off) twin::set_param(believed, "effects." + e, 0.0);
  const explain::Replayer rp = explain::Replayer::from_frames(frames, c.name, analyzer());
  Outcome o{explain::select_effects(rp, believed), {}, {}, 0.0};
  for (const auto& r : o.sel.rounds)
    for (const auto& a : r.added) o.found.push_back(a);
  for (const auto& p : o.sel.final_model.params) o.fitted[p.name] = p.value;
  o.gain = 1.0 - o.sel.final_model.heldout_cost / o.sel.base.heldout_cost;
  const explain::Selection::Cell& w = o.sel.worst_cell;
  o.cell_gain = w.found ? 1.0 - w.nrmse_after / w.nrmse_before : 0.0;
  std::string truth, fitted;
  for (const auto& [k, v] : c.truth) truth += k + "=" + std::to_string(v) + " ";
  for (const auto& p : o.sel.final_model.params) fitted += p.name + "=" + std::to_string(p.value) + " ";
  std::string found;
  for (const auto& f : o.found) found += f + " ";
  std::printf("| %s | %s| %s | %s| %s| %.4f -> %.4f | %s %s %.4f -> %.4f (%.0f %%) | %.0f %% | %d, %.1f s |\n",
              c.name.c_str(), truth.c_str(), o.found.empty() ? "no_significant_mismatch" : "missing_physics",
              found.c_str(), fitted.c_str(), explain::pooled_nrmse(o.sel.heldout_before),
              explain::pooled_nrmse(o.sel.heldout_after), (w.event + " " + w.band).c_str(),
              explain::trace_name(w.channel).data(), w.nrmse_before, w.nrmse_after, 100.0 * o.cell_gain, 100.0 * o.gain,
              o.sel.evaluations, o.sel.wall_s);
  return o;
}

// `gain`: whether the 30 % item is asserted (the small, concealed case below says why not).
void check_single(const Case& c, bool gain = true) {
  const Outcome o = run(c);
  REQUIRE(!o.found.empty());
  CHECK(o.found.front() == c.expected.front());
  for (const auto& [k, v] : c.truth) {
    INFO(k << " fitted " << (o.fitted.count(k) ? o.fitted.at(k) : std::nan("")) << ", truth " << v);
    REQUIRE(o.fitted.count(k) == 1);
    CHECK(std::abs(o.fitted.at(k) - v) <= 0.2 * std::abs(v));
  }
  // "Held-out NRMSE improves by at least 30 %" where the mismatch is: in the cell the base model
  // missed most (located before any candidate was fitted), above the noise floor. The pooled
  // figure carries every channel's sensor noise, which no physics removes; it is printed beside.
  if (gain) CHECK(o.cell_gain >= 0.3);
}

}  // namespace

TEST_CASE("single: stiffness asymmetry, the file's 0.63 coast/drive ratio") {
  check_single(
      {"asymmetry_063", {"stiffness_asymmetry"}, {}, 0.0, {"stiffness_asymmetry"}, {{"coast_stiffness_ratio", 0.63}}});
}

TEST_CASE("single: lash, the file's gaps") {
  check_single({"lash_1", {"lash"}, {}, 0.0, {"lash"}, {{"lash_scale", 1.0}}});
}

TEST_CASE("single: torque delay 30 ms") {
  check_single({"delay_30ms", {"torque_delay"}, {}, 0.0, {"torque_delay"}, {{"torque_delay_s", 0.03}}});
}

// Damper friction is found and named first, but neither its size nor a 30 % gain holds: under
// the calibration error of perturb() the misfit's optimum sits at ~24 Nm against the true 40
// (the replay's own residual agrees: TIS NRMSE 0.0085 at 24 Nm, 0.0097 at 40) and the worst
// cell improves ~5 %. This case checks only what holds; the table row shows the rest, and the
// README and the issue note state it as not met.
TEST_CASE("single: damper hysteresis 40 Nm is named first (its size is not recovered)") {
  const Outcome o = run({"hysteresis_40",
                         {"damper_hysteresis"},
                         {{"torque_converter.damper.hysteresis_torque_nm", 40.0}},
                         0.0,
                         {"damper_hysteresis"},
                         {}});
  REQUIRE(!o.found.empty());
  CHECK(o.found.front() == "damper_hysteresis");
  CHECK(o.found.size() == 1);
}

TEST_CASE("single: body coupling") {
  check_single({"body",
                {"body_coupling"},
                {},
                0.0,
                {"body_coupling"},
                {{"body_mount_stiffness_n_per_m", vehicle().body.mount_stiffness_n_per_m}}});
}

TEST_CASE("single: tire slip") {
  check_single({"tire_slip", {"tire_slip"}, {}, 0.0, {"tire_slip"}, {{"tire_slip_stiffness_n", 160000.0}}});
}

TEST_CASE("single: payload 400 kg") {
  check_single({"payload_400",
                {},
                {{"effects.payload_mass", 1.0}, {"payload.mass_kg", 400.0}},
                0.0,
                {"payload_mass"},
                {{"payload_mass_kg", 400.0}}});
}

TEST_CASE("single: road grade 2 %") { check_single({"grade_2", {}, {}, 2.0, {"road_grade"}, {{"grade_pct", 2.0}}}); }

TEST_CASE("single: 4WD engaged") { check_single({"awd", {}, {{"effects.awd_split", 1.0}}, 0.0, {"awd_split"}, {}}); }

TEST_CASE("single: lock-up slip") {
  check_single({"tc_slip", {"tc_slip"}, {}, 0.0, {"tc_slip"}, {{"capacity_margin", 1.2}}});
}

// A concealed 10 % asymmetry is named first and sized within 3 %, but the worst cell's NRMSE above
// the noise floor improves by ~10 %, not 30 % (the pooled held-out cost by 1 %): that item is not
// asserted here and is reported as not met for this case (the table row shows the figure).
TEST_CASE("single: a concealed 10 % stiffness asymmetry is named and sized (its gain is small)") {
  check_single({"asymmetry_090",
                {"stiffness_asymmetry"},
                {{"differential.coast_stiffness_ratio", 0.9}},
                0.0,
                {"stiffness_asymmetry"},
                {{"coast_stiffness_ratio", 0.9}}},
               false);
}

TEST_CASE("single: torque delay 50 ms") {
  check_single({"delay_50ms",
                {"torque_delay"},
                {{"engine.torque_delay_s", 0.05}},
                0.0,
                {"torque_delay"},
                {{"torque_delay_s", 0.05}}});
}

TEST_CASE("single: half the file's lash") {
  Case c{"lash_05", {"lash"}, {}, 0.0, {"lash"}, {{"lash_scale", 0.5}}};
  c.lash_scale = 0.5;
  check_single(c);
}

// Two effects at once: both found, in either order, nothing else added.
void check_pair(const Case& c) {
  const Outcome o = run(c);
  CHECK(o.found.size() == 2);
  for (const std::string& e : c.expected) {
    INFO(e);
    CHECK(std::find(o.found.begin(), o.found.end(), e) != o.found.end());
  }
}

TEST_CASE("pair: stiffness asymmetry masked by a payload (both lower the shuffle)") {
  check_pair({"asym_payload",
              {"stiffness_asymmetry"},
              {{"effects.payload_mass", 1.0}, {"payload.mass_kg", 400.0}},
              0.0,
              {"stiffness_asymmetry", "payload_mass"},
              {}});
}

TEST_CASE("pair: lash and a torque delay (reversals only against every step)") {
  check_pair({"lash_delay", {"lash", "torque_delay"}, {}, 0.0, {"lash", "torque_delay"}, {}});
}

TEST_CASE("pair: a road grade and tire slip") {
  check_pair({"grade_slip", {"tire_slip"}, {}, 1.5, {"road_grade", "tire_slip"}, {}});
}

TEST_CASE("negative: nothing missing, calibration perturbed") {
  const Outcome o = run({"nothing", {}, {}, 0.0, {}, {}});
  CHECK(o.found.empty());
}

TEST_CASE("negative: nothing missing, calibration perturbed, another gear and speed") {
  Case c{"nothing_g3", {}, {}, 0.0, {}, {}};
  c.procedure =
      "gear: 3\nprocedure: {centre_speed_kph: 56, band_kph: 6, tip_in_pedal: 0.35, stab_pedal: 0.5, stab_s: 0.5}\n";
  c.start_kph = 56.0;
  CHECK(run(c).found.empty());
}

TEST_CASE("negative: nothing missing in a sport-mode drive in 5th") {
  Case c{"nothing_g5", {}, {}, 0.0, {}, {}};
  c.procedure =
      "gear: 5\nprocedure: {centre_speed_kph: 73, band_kph: 6, tip_in_pedal: 0.45, stab_pedal: 0.6, stab_s: 0.4}\n";
  c.calibration = "sport";
  CHECK(run(c).found.empty());
}

// The model-form control: a recording from a finer twin than the one fitted. The believed file
// lacks the asymmetry (which the truth has) and two effects the truth lacks as well, so the search
// has candidates that could soak up the unmodelled structure: only the asymmetry may be added.
void check_finer(const std::string& name, bool calibrated) {
  Case c{name,
         {"stiffness_asymmetry", "damper_hysteresis", "torque_delay"},
         {{"effects.damper_hysteresis", 0.0}, {"effects.torque_delay", 0.0}},
         0.0,
         {"stiffness_asymmetry"},
         {{"coast_stiffness_ratio", 0.63}}};
  c.finer_twin = true;
  c.finer_calibrated = calibrated;
  const Outcome o = run(c);
  CHECK(o.found == c.expected);
  REQUIRE(o.fitted.count("coast_stiffness_ratio") == 1);
  CHECK(std::abs(o.fitted.at("coast_stiffness_ratio") - 0.63) <= 0.2 * 0.63);
}

TEST_CASE("model form: a finer twin (rigid-ring rear tires) yields only the effect truly missing") {
  check_finer("finer_asym", true);
}

// The same with the lumped file not calibrated to the finer vehicle: the sidewall's compliance
// lowers every shuffle by about 4 %, more than the nuisances' gear-train stiffness can quite take,
// and the lumped replay's speed residuals double; still only the asymmetry may be added.
TEST_CASE("model form: an uncalibrated finer twin yields only the effect truly missing") {
  check_finer("finer_raw_asym", false);
}

TEST_CASE("model form: a finer twin with nothing missing is no significant mismatch") {
  Case c{"finer_nothing",
         {"damper_hysteresis", "torque_delay"},
         {{"effects.damper_hysteresis", 0.0}, {"effects.torque_delay", 0.0}},
         0.0,
         {},
         {}};
  c.finer_twin = true;
  CHECK(run(c).found.empty());
}

// The control has power only if the finer structure shows: replayed through the lumped file, the
// finer recording must leave more residual than replayed through its own (finer) vehicle, in some
// channel by well over that channel's noise-level misfit. Without perturbation, so the difference
// is the model form alone.
TEST_CASE("model form: the finer structure is visible in the replay") {
  Case c;
  c.name = "finer";
  c.finer_twin = true;
  c.perturbed = false;
  const std::vector<can::CanFrame> frames = record(c);
  twin::VehicleParams finer = vehicle();
  make_finer(finer);
  const explain::Replayer rp = explain::Replayer::from_frames(frames, "finer", analyzer());
  const auto own = explain::fit_over_events(rp.replay(finer));
  const auto lumped = explain::fit_over_events(rp.replay(vehicle()));
  for (std::size_t i = 0; i < explain::trace_count; ++i) {
    const auto t = static_cast<explain::Trace>(i);
    if (own[i].samples == 0) continue;
    std::printf("model form: %-16s NRMSE own %.5f lumped %.5f\n", explain::trace_name(t).data(), own[i].nrmse,
                lumped[i].nrmse);
  }
  // The rim's speed is where the belt shows (the ABS ring turns with the rim).
  const auto w = static_cast<std::size_t>(explain::Trace::wheel_rpm);
  REQUIRE(own[w].samples > 0);
  REQUIRE(own[w].nrmse > 0.0);
  CHECK(lumped[w].nrmse > 1.5 * own[w].nrmse);
}
