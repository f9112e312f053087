// sweep.hpp — parameter perturbation of the twin against its tip-out comfort and shuffle
// frequency, the study of the dissertation's Tables 12 and 13.
//
// Design note. A sweep runs one maneuver on the baseline vehicle and once more per perturbed
// parameter set, and compares three numbers of the tip-out (TO) events:
//   - TWVDV: seat-track +X acceleration and prop-shaft torque sampled on a 500 Hz grid and fed
//     through dsp::TwvdvMeter (ISO 2631-1 Wk, 1.5 s windows, Eq. 22 product by default), exactly
//     as the analyzer does; an event's value is the peak of the windows overlapping
//     [t_TO, t_TO + metric_window_s] (the analyzer's peak hold), averaged over the run's TO events;
//   - the TO shuffle frequency of the linearisation (damped, coast contact, at the speed the first
//     TO happened), which is what the dissertation's Table 11 calls the shuffle frequency;
//   - the same frequency measured from the simulated response (zero crossings of the TIS-plane
//     twist rate once the torque request has settled and the lock-up clutch holds), an
//     independent check that the time response moved with the modes.
// The run is noiseless (observables, not sensors), so a 0 % change reproduces the baseline bit
// for bit.
//
// The maneuver is a scenario: by default tito_scenario(), a Table 2-like tip-in from a coast at
// the start speed, held, then a tip-out, in a fixed gear; any scenario file with TO events works.
//
// Parameterisation (what "K & C" of Table 12 means here): the lock-up damper's viscous damping is
// damping_beta_s * stiffness, so a damper stiffness change carries its damping by the same
// fraction; shafts and lash elements carry c = 2 zeta sqrt(k J), so a stiffness change carries
// their damping by about half the fraction. Perturb the damping keys as well to decouple them.
//
// This is a batch tool: it allocates freely and is not for the real-time path.
#pragma once

#include <functional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "dsp/vdv.hpp"
#include "twin/scenario.hpp"
#include "twin/simulator.hpp"

namespace dl::twin {

// One perturbed parameter set: every key scaled by (1 + fraction), all at once.
struct Perturbation {
  std::vector<std::pair<std::string, double>> changes;  // key, fraction (+0.1 = +10 %)
  [[nodiscard]] std::string label() const;              // "key +10%" or "a -10% & b +10%"
};

// "KEY" (−10 % and +10 %) or "KEY:P,P,..." with P like "-10%", "+5%", "0%", "2.5" (percent,
// the sign and '%' optional): one single-key Perturbation per percentage. Throws
// std::invalid_argument naming `text` for a bad percentage (not a number, not finite, ≤ -100 %).
// Keys are checked by apply_perturbation, not here.
[[nodiscard]] std::vector<Perturbation> parse_param_spec(std::string_view text);
// "KEY=P,KEY=P,...": one Perturbation changing several keys together (Table 12's combined rows).
[[nodiscard]] Perturbation parse_combo_spec(std::string_view text);

// Applies `p` to `params`. Throws config::ConfigError naming the key when it is unknown or an effect
// switch, std::invalid_argument when the perturbed value leaves the key's declared range or the
// set fails validate().
void apply_perturbation(VehicleParams& params, const Perturbation& p);

struct SweepOptions {
  int gear = 3;
  double start_speed_kph = 50.0;  // Table 2: tip in from centre - band (56 - 6 km/h)
  double tip_in_pedal = 0.35;     // Table 2's scenarios' tip-in pedal
  double tip_in_s = 1.0;          // coast until here, then tip in
  double tip_out_s = 4.0;         // hold the tip-in until here, then tip out
  double end_s = 8.0;
  dsp::TwvdvConfig twvdv{};      // sample rate is taken from grid_rate_hz
  double grid_rate_hz = 500.0;   // the analyzer's grid (and the seat accelerometer's 2 ms)
  double metric_window_s = 1.5;  // the analyzer's per-event peak-hold span
  double trace_period_s = 1e-3;  // rate of the optional observer
};

// The built-in maneuver: coast at the start speed, pedal step to tip_in_pedal at tip_in_s (the
// driver's finite pedal rate), back to 0 at tip_out_s, run to end_s, in options.gear.
[[nodiscard]] Scenario tito_scenario(const SweepOptions& options);

struct ToResponse {
  int to_events = 0;                  // TO events the driver logged
  double twvdv = 0.0;                 // mean over TO events of the peak-held TWVDV (configured form)
  double vdv_accel = 0.0;             // same for the acceleration VDV alone (m/s^1.75)
  double peak_seat_accel_mps2 = 0.0;  // largest |seat accel| within the TO metric spans
  double modal_to_hz = 0.0;           // damped TO shuffle frequency of the linearisation
  double modal_to_zeta = 0.0;
  double measured_to_hz = 0.0;   // mean over TO events where the measurement succeeded
  int measured_events = 0;       // TO events with a measured frequency
  double speed_at_to_kph = 0.0;  // vehicle speed at the first TO
};

using ObservablesSink = std::function<void(const Observables&)>;

// Runs `run` once. `sink`, if set, receives the observables every options.trace_period_s.
// Throws std::invalid_argument when the scenario has no TO event (nothing to compare) or the
// simulator rejects the set (step too large for a stiffened element).
[[nodiscard]] ToResponse to_response(const ScenarioRun& run, const SweepOptions& options,
                                     const ObservablesSink& sink = {});

struct SweepRow {
  Perturbation perturbation;
  ToResponse response;
  double d_twvdv_pct = 0.0;
  double d_vdv_pct = 0.0;
  double d_modal_hz_pct = 0.0;
  double d_measured_hz_pct = 0.0;  // 0 when either run has no measured frequency
  bool measured_valid = false;
};

struct SweepResult {
  ToResponse baseline;
  std::vector<SweepRow> rows;
};

// The baseline and one run per perturbation. Every perturbation is applied (and so checked)
// before the first run, so a bad key fails at once.
[[nodiscard]] SweepResult sweep(const ScenarioRun& base, const std::vector<Perturbation>& perturbations,
                                const SweepOptions& options);

}  // namespace dl::twin
