// sweep.cpp — TO comfort and shuffle frequency of one twin run, and the perturbation sweep.
#include "twin/sweep.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <stdexcept>

#include "twin/driver.hpp"
#include "twin/modal.hpp"
#include "twin/response.hpp"

namespace dl::twin {

namespace {

std::string trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return std::string(s);
}

// "-10%", "+10%", "10", "0%" -> fraction. `arg` is the whole argument, for the message.
double parse_percent(std::string_view text, std::string_view arg) {
  std::string t = trim(text);
  const auto bad = [&](const char* why) {
    return std::invalid_argument("'" + std::string(arg) + "': bad percentage '" + t + "' (" + why +
                                 "; expected e.g. -10%, +5%, 0%)");
  };
  std::string_view v = t;
  if (!v.empty() && v.back() == '%') v.remove_suffix(1);
  if (!v.empty() && v.front() == '+') v.remove_prefix(1);
  if (v.empty()) throw bad("empty");
  double pct = 0.0;
  const auto res = std::from_chars(v.data(), v.data() + v.size(), pct);
  if (res.ec != std::errc{} || res.ptr != v.data() + v.size()) throw bad("not a number");
  if (!std::isfinite(pct)) throw bad("not finite");
  if (pct <= -100.0) throw bad("a parameter cannot shrink by 100 % or more");
  return pct / 100.0;
}

std::string percent_text(double fraction) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%+g%%", fraction * 100.0);
  return buf;
}

double pct_change(double value, double base) { return base != 0.0 ? (value / base - 1.0) * 100.0 : 0.0; }

}  // namespace

std::string Perturbation::label() const {
  std::string s;
  for (const auto& [key, fraction] : changes) s += (s.empty() ? "" : " & ") + key + " " + percent_text(fraction);
  return s;
}

std::vector<Perturbation> parse_param_spec(std::string_view text) {
  const auto colon = text.find(':');
  const std::string key = trim(text.substr(0, colon));
  if (key.empty()) throw std::invalid_argument("'" + std::string(text) + "': no parameter key");
  std::vector<double> fractions{-0.1, 0.1};
  if (colon != std::string_view::npos) {
    fractions.clear();
    std::string_view rest = text.substr(colon + 1);
    while (true) {
      const auto comma = rest.find(',');
      fractions.push_back(parse_percent(rest.substr(0, comma), text));
      if (comma == std::string_view::npos) break;
      rest.remove_prefix(comma + 1);
    }
  }
  std::vector<Perturbation> out;
  for (const double f : fractions) out.push_back({{{key, f}}});
  return out;
}

Perturbation parse_combo_spec(std::string_view text) {
  Perturbation p;
  std::string_view rest = text;
  while (true) {
    const auto comma = rest.find(',');
    const std::string_view item = rest.substr(0, comma);
    const auto eq = item.find('=');
    if (eq == std::string_view::npos || trim(item.substr(0, eq)).empty()) {
      throw std::invalid_argument("'" + std::string(text) + "': expected KEY=PERCENT[,KEY=PERCENT...], got '" +
                                  trim(item) + "'");
    }
    p.changes.emplace_back(trim(item.substr(0, eq)), parse_percent(item.substr(eq + 1), text));
    if (comma == std::string_view::npos) break;
    rest.remove_prefix(comma + 1);
  }
  return p;
}

void apply_perturbation(VehicleParams& params, const Perturbation& p) {
  for (const auto& [key, fraction] : p.changes) {
    if (key.rfind("effects.", 0) == 0) {
      throw config::ConfigError({key + ": an effect switch, not a parameter that can be scaled by a percentage"});
    }
    const double base = get_param(params, key);  // throws ConfigError naming an unknown key
    const double value = base * (1.0 + fraction);
    const config::ParamRow range = param_range(key);
    if (!range.in_range(value)) {
      const std::string unit(range.unit);
      char buf[160];
      std::snprintf(buf, sizeof buf, ": %g %s %s = %g %s, outside the declared range [%g, %g]", base,
                    percent_text(fraction).c_str(), unit.c_str(), value, unit.c_str(), range.min, range.max);
      throw std::invalid_argument(key + buf);
    }
    set_param(params, key, value);
  }
  const std::vector<std::string> problems = validate(params);
  if (!problems.empty()) throw std::invalid_argument(p.label() + ": " + problems.front());
}

Scenario tito_scenario(const SweepOptions& o) {
  if (!(o.tip_in_s > 0.0 && o.tip_out_s > o.tip_in_s + 0.01 && o.end_s > o.tip_out_s + 0.01)) {
    throw std::invalid_argument("sweep maneuver: needs 0 < tip_in_s < tip_out_s < end_s");
  }
  if (!(o.tip_in_pedal > 0.05 && o.tip_in_pedal <= 1.0)) {
    throw std::invalid_argument("sweep maneuver: tip_in_pedal must be in (0.05, 1] (Eq. 8's 5 % threshold)");
  }
  Scenario s;
  s.name = "sweep_tito_g" + std::to_string(o.gear);
  s.origin = "built-in sweep maneuver";
  s.duration_s = o.end_s;
  s.gear = o.gear;
  s.start_speed_kph = o.start_speed_kph;
  ProfileSpec pr;
  pr.t_s = {0.0, o.tip_in_s, o.tip_in_s + 1e-3, o.tip_out_s, o.tip_out_s + 1e-3, o.end_s};
  pr.value = {0.0, 0.0, o.tip_in_pedal, o.tip_in_pedal, 0.0, 0.0};
  s.profile = pr;
  return s;
}

namespace {

struct WindowRecord {
  double start_s = 0.0, end_s = 0.0;
  double twvdv = 0.0, vdv_accel = 0.0;
};

// What one run leaves for the evaluation: the grid samples and the completed TWVDV windows.
struct RunSamples {
  std::vector<double> t_s, twist, request_nm, seat_mps2, speed_mps;
  std::vector<std::uint8_t> locked;
  std::vector<WindowRecord> windows;
  std::vector<DriveEvent> events;
};

std::uint64_t steps_per(double period_s, double h_s, const char* what) {
  const double n = period_s / h_s;
  const auto k = static_cast<std::uint64_t>(std::llround(n));
  if (k < 1 || std::abs(n - static_cast<double>(k)) > 1e-6 * n) {
    throw std::invalid_argument(std::string(what) + " must be a whole number of integration steps");
  }
  return k;
}

// The recorder's start-up: steady at the start speed with the first profile torque.
void start(Simulator& sim, const Scenario& s, const VehicleParams& params) {
  const double v = s.start_speed_mps();
  Model m;
  m.configure(params, s.gear);
  const double engine_rpm = v / m.rolling_radius_m() * m.gear_ratio() * m.final_drive() * rpm_per_rad_s;
  double torque = m.torque_map_nm(0.0, engine_rpm);
  if (s.profile) {
    torque = s.profile->torque ? interpolate(s.profile->t_s, s.profile->value, 0.0)
                               : m.torque_map_nm(s.profile->value.front(), engine_rpm);
  }
  sim.initialise(v, torque);
}

RunSamples simulate(const ScenarioRun& run, const SweepOptions& o, const ObservablesSink& sink) {
  const Scenario& s = run.scenario;
  Simulator sim(run.params, s.gear, s.calibration);
  Driver driver(s);
  start(sim, s, run.params);
  const double h = sim.step_s();
  const std::uint64_t per_tick = steps_per(sim.ecu_period_s(), h, "ecu.period_s");
  const std::uint64_t per_grid = steps_per(1.0 / o.grid_rate_hz, h, "the VDV grid period");
  const std::uint64_t per_trace = sink ? steps_per(o.trace_period_s, h, "the trace period") : 0;
  dsp::TwvdvConfig tc = o.twvdv;
  tc.vdv.sample_rate_hz = o.grid_rate_hz;
  dsp::TwvdvMeter meter;
  if (!meter.configure(tc)) throw std::invalid_argument("sweep: invalid VDV window, overlap or weighting");
  RunSamples r;
  const double x0 = sim.state()[dof_chassis];
  const auto n_steps = static_cast<std::uint64_t>(std::llround(s.duration_s / h));
  if (sink) sink(sim.observe());
  for (std::uint64_t n = 0; n < n_steps; ++n) {
    if (n % per_tick == 0) {
      const DriverCommand c =
          driver.update(sim.time_s(), sim.ecu_period_s(), sim.state()[vel(dof_chassis)], sim.state()[dof_chassis] - x0);
      apply_command(sim, c);
    }
    sim.step();
    const bool grid = (n + 1) % per_grid == 0;
    const bool trace = sink && (n + 1) % per_trace == 0;
    if (!grid && !trace) continue;
    const Observables ob = sim.observe();
    if (trace) sink(ob);
    if (!grid) continue;
    r.t_s.push_back(ob.t_s);
    r.twist.push_back(ob.twist_rate_tis_rad_s);
    r.request_nm.push_back(ob.torque_request_nm);
    r.seat_mps2.push_back(ob.seat_accel_mps2);
    r.speed_mps.push_back(ob.vehicle_speed_mps);
    r.locked.push_back(ob.clutch == ClutchMode::locked ? 1 : 0);
    if (meter.process(ob.seat_accel_mps2, ob.prop_torque_nm) && meter.last().valid) {
      const dsp::TwvdvWindow& w = meter.last();
      const double t0 = r.t_s[static_cast<std::size_t>(w.first_sample)];
      r.windows.push_back({t0, t0 + static_cast<double>(w.samples - 1) / o.grid_rate_hz, w.twvdv, w.vdv_accel});
    }
  }
  driver.finish(sim.time_s());
  r.events = driver.events();
  return r;
}

std::size_t index_at(const std::vector<double>& t_s, double t) {
  return static_cast<std::size_t>(std::lower_bound(t_s.begin(), t_s.end(), t) - t_s.begin());
}

// The TO shuffle from the twist rate: from when the torque request has stopped ramping (under
// 50 Nm/s over 20 ms; the closed-pedal drag still drifts with engine speed) with the clutch
// holding, to the next event (at most 3.5 s later).
Oscillation measure_to(const RunSamples& r, double t_to, double t_next, double grid_rate_hz) {
  constexpr double settled_rate_nm_per_s = 50.0;
  constexpr double lag_s = 0.02;
  const auto lag = static_cast<std::size_t>(std::lround(lag_s * grid_rate_hz));
  std::size_t i = std::max(index_at(r.t_s, t_to + 0.05), lag);
  const std::size_t stop = index_at(r.t_s, std::min(t_next, t_to + 3.5));
  while (i < stop &&
         (std::abs(r.request_nm[i] - r.request_nm[i - lag]) > settled_rate_nm_per_s * lag_s || r.locked[i] == 0)) {
    ++i;
  }
  if (i >= stop) return {};
  return measure_oscillation(r.t_s, r.twist, r.t_s[i] + 0.02, r.t_s[stop - 1], 0.1);
}

}  // namespace

ToResponse to_response(const ScenarioRun& run, const SweepOptions& o, const ObservablesSink& sink) {
  const RunSamples r = simulate(run, o, sink);
  ToResponse out;
  int first_gear = 0;
  for (std::size_t e = 0; e < r.events.size(); ++e) {
    if (r.events[e].type != EventType::to) continue;
    const double t0 = r.events[e].t_s;
    const double t1 = t0 + o.metric_window_s;
    if (out.to_events == 0) {
      first_gear = r.events[e].gear;
      out.speed_at_to_kph = r.speed_mps[std::min(index_at(r.t_s, t0), r.t_s.size() - 1)] * 3.6;
    }
    ++out.to_events;
    double peak_tw = 0.0, peak_vdv = 0.0;
    for (const WindowRecord& w : r.windows) {  // the analyzer's peak hold
      if (w.end_s <= t0 || w.start_s >= t1) continue;
      peak_tw = std::max(peak_tw, w.twvdv);
      peak_vdv = std::max(peak_vdv, w.vdv_accel);
    }
    out.twvdv += peak_tw;
    out.vdv_accel += peak_vdv;
    for (std::size_t i = index_at(r.t_s, t0); i < r.t_s.size() && r.t_s[i] < t1; ++i) {
      out.peak_seat_accel_mps2 = std::max(out.peak_seat_accel_mps2, std::abs(r.seat_mps2[i]));
    }
    const double t_next = e + 1 < r.events.size() ? r.events[e + 1].t_s : r.t_s.back();
    const Oscillation osc = measure_to(r, t0, t_next, o.grid_rate_hz);
    if (osc.ok) {
      out.measured_to_hz += osc.freq_hz;
      ++out.measured_events;
    }
  }
  if (out.to_events == 0) throw std::invalid_argument(run.scenario.name + ": the maneuver has no tip-out event");
  out.twvdv /= out.to_events;
  out.vdv_accel /= out.to_events;
  if (out.measured_events > 0) out.measured_to_hz /= out.measured_events;
  const GearModes gm = gear_modes(run.params, first_gear, out.speed_at_to_kph / 3.6);
  out.modal_to_hz = gm.to.damped_freq_hz;
  out.modal_to_zeta = gm.to.zeta;
  return out;
}

SweepResult sweep(const ScenarioRun& base, const std::vector<Perturbation>& perturbations, const SweepOptions& o) {
  std::vector<ScenarioRun> runs;
  for (const Perturbation& p : perturbations) {
    runs.push_back(base);
    apply_perturbation(runs.back().params, p);
  }
  SweepResult out;
  out.baseline = to_response(base, o);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    SweepRow row;
    row.perturbation = perturbations[i];
    row.response = to_response(runs[i], o);
    const ToResponse& b = out.baseline;
    row.d_twvdv_pct = pct_change(row.response.twvdv, b.twvdv);
    row.d_vdv_pct = pct_change(row.response.vdv_accel, b.vdv_accel);
    row.d_modal_hz_pct = pct_change(row.response.modal_to_hz, b.modal_to_hz);
    row.measured_valid = row.response.measured_events > 0 && b.measured_events > 0;
    if (row.measured_valid) row.d_measured_hz_pct = pct_change(row.response.measured_to_hz, b.measured_to_hz);
    out.rows.push_back(row);
  }
  return out;
}

}  // namespace dl::twin
