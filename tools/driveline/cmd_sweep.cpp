// cmd_sweep.cpp — `driveline sweep`: perturb named twin parameters and report the change in the
// tip-out TWVDV and TO shuffle frequency (the study of the dissertation's Tables 12 and 13).
// Optionally writes the baseline run's observables as CSV (--trace) for tools/twin/plot_tito.py.
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "args.hpp"
#include "commands.hpp"
#include "config/gears.hpp"
#include "twin/model.hpp"
#include "twin/params.hpp"
#include "twin/scenario.hpp"
#include "twin/sweep.hpp"

namespace dl::cli {
namespace {

struct FileCloser {
  void operator()(FILE* f) const noexcept { close_output(f); }
};
using File = std::unique_ptr<FILE, FileCloser>;

File open_out(const std::string& path) {
  File f(open_output(path));
  if (!f) throw std::runtime_error(path + ": cannot write");
  return f;
}

// The observables a TITO plot needs, speeds also reflected to the TIS plane. `awd` says whether
// the front lash elements are in the driveline (in 2WD their columns are meaningless).
class TraceWriter {
 public:
  TraceWriter(const std::string& path, const twin::VehicleParams& p) : f_(open_out(path)), p_(p) {
    std::fprintf(f_.get(),
                 "t_s,gear,pedal,engine_rpm,tis_rpm,tos_rpm,diff_rpm,wheel_rpm,tos_tis_rpm,diff_tis_rpm,wheel_tis_rpm,"
                 "vehicle_speed_kph,seat_accel_mps2,torque_request_nm,engine_torque_nm,prop_torque_nm,"
                 "damper_torque_nm,slip_rpm,clutch_locked,awd");
    for (std::size_t i = 0; i < twin::lash_count; ++i) {
      const char* n = twin::lash_name(i);
      std::fprintf(f_.get(), ",lash_%s_deg,lash_%s_half_gap_deg,lash_%s_contact", n, n, n);
    }
    std::fputc('\n', f_.get());
  }
  void operator()(const twin::Observables& o) const {
    const double ig = p_.transmission.ratios[static_cast<std::size_t>(o.gear - 1)];
    const double ifd = p_.differential.ratio;
    const double wheel = 0.5 * (o.wheel_rl_rpm + o.wheel_rr_rpm);
    std::fprintf(f_.get(),
                 "%.4f,%d,%.4f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.4f,%.5f,%.3f,%.3f,%.3f,%.3f,%.3f,%d,%d", o.t_s,
                 o.gear, o.pedal, o.engine_rpm, o.tis_rpm, o.tos_rpm, o.diff_rpm, wheel, o.tos_rpm * ig,
                 o.diff_rpm * ig * ifd, wheel * ig * ifd, o.vehicle_speed_mps * 3.6, o.seat_accel_mps2,
                 o.torque_request_nm, o.engine_torque_nm, o.prop_torque_nm, o.damper_torque_nm, o.slip_rpm,
                 o.clutch == twin::ClutchMode::locked ? 1 : 0, p_.effects.awd_split ? 1 : 0);
    for (const twin::LashObservation& l : o.lash) {
      std::fprintf(f_.get(), ",%.5f,%.5f,%d", l.deflection_deg, l.half_gap_deg, static_cast<int>(l.contact));
    }
    std::fputc('\n', f_.get());
  }

 private:
  File f_;
  const twin::VehicleParams& p_;
};

nlohmann::ordered_json response_json(const twin::ToResponse& r) {
  return {{"to_events", r.to_events},
          {"twvdv", r.twvdv},
          {"vdv_accel", r.vdv_accel},
          {"peak_seat_accel_mps2", r.peak_seat_accel_mps2},
          {"modal_to_hz", r.modal_to_hz},
          {"modal_to_zeta", r.modal_to_zeta},
          {"measured_to_hz", r.measured_events > 0 ? nlohmann::ordered_json(r.measured_to_hz) : nullptr},
          {"speed_at_to_kph", r.speed_at_to_kph}};
}

nlohmann::ordered_json sweep_json(const twin::SweepResult& s, const std::string& maneuver, const char* form) {
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  for (const twin::SweepRow& row : s.rows) {
    nlohmann::ordered_json changes = nlohmann::ordered_json::array();
    for (const auto& [key, f] : row.perturbation.changes) changes.push_back({{"key", key}, {"change_pct", f * 100.0}});
    rows.push_back(
        {{"label", row.perturbation.label()},
         {"changes", changes},
         {"response", response_json(row.response)},
         {"d_twvdv_pct", row.d_twvdv_pct},
         {"d_vdv_pct", row.d_vdv_pct},
         {"d_modal_to_hz_pct", row.d_modal_hz_pct},
         {"d_measured_to_hz_pct", row.measured_valid ? nlohmann::ordered_json(row.d_measured_hz_pct) : nullptr}});
  }
  return {{"maneuver", maneuver}, {"twvdv_form", form}, {"baseline", response_json(s.baseline)}, {"rows", rows}};
}

std::string measured_text(const twin::ToResponse& r) {
  char buf[32];
  if (r.measured_events == 0) return "      -";
  std::snprintf(buf, sizeof buf, "%7.3f", r.measured_to_hz);
  return buf;
}

void print_table(const twin::SweepResult& s, const std::string& maneuver, const char* form) {
  const twin::ToResponse& b = s.baseline;
  std::printf("%s; TWVDV = %s (Wk, 1.5 s windows, peak over [TO, TO + 1.5 s])\n", maneuver.c_str(), form);
  std::printf(
      "baseline: %d TO event(s) at %.1f km/h, TWVDV %.4g, VDV %.4g m/s^1.75, f_TO modal %.3f Hz (zeta %.3f), "
      "measured %s Hz\n",
      b.to_events, b.speed_at_to_kph, b.twvdv, b.vdv_accel, b.modal_to_hz, b.modal_to_zeta, measured_text(b).c_str());
  std::printf("%-52s %8s %10s %9s %8s %8s %8s %8s %9s\n", "parameter", "change", "TWVDV", "dTWVDV%", "dVDV%", "fTO Hz",
              "df%", "fmeas Hz", "dfmeas%");
  for (const twin::SweepRow& row : s.rows) {
    std::string keys, changes;
    for (const auto& [key, f] : row.perturbation.changes) {
      char pct[24];
      std::snprintf(pct, sizeof pct, "%+g%%", f * 100.0);
      keys += (keys.empty() ? "" : " & ") + key;
      changes += (changes.empty() ? "" : "&") + std::string(pct);
    }
    char dm[24] = "        -";
    if (row.measured_valid) std::snprintf(dm, sizeof dm, "%+9.2f", row.d_measured_hz_pct);
    std::printf("%-52s %8s %10.4g %+9.2f %+8.2f %8.3f %+8.2f %8s %9s\n", keys.c_str(), changes.c_str(),
                row.response.twvdv, row.d_twvdv_pct, row.d_vdv_pct, row.response.modal_to_hz, row.d_modal_hz_pct,
                measured_text(row.response).c_str(), dm);
  }
}

}  // namespace

void register_sweep_commands(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "sweep", "Perturb twin parameters; change in tip-out TWVDV and TO shuffle frequency (Tables 12-13)");
  static std::string config, scenario, json_out, trace_out, form = "product";
  static std::vector<std::string> params, combos;
  static twin::SweepOptions o;
  cmd->add_option("--config", config, "vehicle YAML (default: built-in uncalibrated defaults)")
      ->check(input_file(false));
  auto* gear = cmd->add_option("--gear", o.gear, "gear of the built-in maneuver (overrides a scenario's)")
                   ->check(integer_range(1, config::max_gears))
                   ->capture_default_str();
  cmd->add_option("--scenario", scenario, "maneuver as a scenario YAML with TO events (default: built-in TITO)")
      ->check(input_file(false));
  cmd->add_option("--param", params, "KEY[:P,P...] perturb one key by each percentage (default -10%,+10%)");
  cmd->add_option("--combo", combos, "KEY=P[,KEY=P...] perturb several keys together (one row)");
  cmd->add_option("--speed-kph", o.start_speed_kph, "start speed of the built-in maneuver")
      ->check(finite_range(1.0, 250.0))
      ->capture_default_str();
  cmd->add_option("--pedal", o.tip_in_pedal, "tip-in pedal of the built-in maneuver (0..1)")
      ->check(finite_range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--form", form, "TWVDV form: product (Eq. 22) or geometric (the dissertation's code)")
      ->check(CLI::IsMember({"product", "geometric"}))
      ->capture_default_str();
  cmd->add_option("--json", json_out, "write the sweep as JSON here ('-' for standard output)")->check(output_file());
  cmd->add_option("--trace", trace_out,
                  "write the baseline run's observables (1 ms CSV) here ('-' for standard output)")
      ->check(output_file());
  cmd->callback([gear] {
    if (params.empty() && combos.empty() && trace_out.empty()) {
      throw std::invalid_argument("sweep: give at least one --param or --combo (or --trace)");
    }
    std::vector<twin::Perturbation> ps;
    for (const auto& p : params) {
      for (auto& one : twin::parse_param_spec(p)) ps.push_back(std::move(one));
    }
    for (const auto& c : combos) ps.push_back(twin::parse_combo_spec(c));
    const twin::VehicleParams vehicle = config.empty() ? twin::default_params() : twin::load_vehicle_yaml(config);
    twin::ScenarioRun run;
    std::string maneuver;
    if (scenario.empty()) {
      run = {twin::tito_scenario(o), vehicle, {}};
      char buf[200];
      std::snprintf(buf, sizeof buf, "gear %d, built-in TITO: pedal %.2f at %.1f s from %.0f km/h, tip-out at %.1f s",
                    o.gear, o.tip_in_pedal, o.tip_in_s, o.start_speed_kph, o.tip_out_s);
      maneuver = buf;
    } else {
      run = twin::load_scenario(scenario, vehicle);
      if (gear->count() > 0) run.scenario.gear = o.gear;
      maneuver = "gear " + std::to_string(run.scenario.gear) + ", scenario " + scenario;
    }
    o.twvdv.form = form == "product" ? dsp::TwvdvForm::product_eq22 : dsp::TwvdvForm::geometric_mean_code;
    const char* form_name = form == "product" ? "Eq. 22 product" : "geometric mean (code)";
    twin::SweepResult result;
    if (!trace_out.empty()) {
      const TraceWriter writer(trace_out, run.params);
      result.baseline = twin::to_response(run, o, [&writer](const twin::Observables& ob) { writer(ob); });
    }
    if (!ps.empty()) result = twin::sweep(run, ps, o);
    print_table(result, maneuver, form_name);
    if (!json_out.empty()) {
      const std::string text = sweep_json(result, maneuver, form_name).dump(2) + "\n";
      const File f = open_out(json_out);
      std::fwrite(text.data(), 1, text.size(), f.get());
    }
  });
}

}  // namespace dl::cli
