// cmd_twin.cpp — `driveline modes` and `driveline calibrate`: the digital twin's modal analysis
// and the fit of chosen parameters to target frequencies.
#include <cstdio>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.hpp"
#include "twin/calibrate.hpp"
#include "twin/modal.hpp"
#include "twin/params.hpp"

namespace dl::cli {
namespace {

twin::VehicleParams load_or_default(const std::string& path) {
  return path.empty() ? twin::default_params() : twin::load_vehicle_yaml(path);
}

std::string opt_hz(const std::optional<double>& v) {
  if (!v) return "    -";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%6.2f", *v);
  return buf;
}

void print_modes_table(const std::map<int, twin::GearModes>& gears, const twin::VehicleParams& p) {
  std::printf("linearised at %.0f km/h, lock-up locked; TI at %.0f Nm, TO at %.0f Nm engine torque\n",
              p.linearisation.speed_kph, p.linearisation.drive_torque_nm, p.linearisation.coast_torque_nm);
  std::printf("gear  ratio | TI fn    fd     zeta  | TO fn    fd     zeta  | body   pp_pitch diff_pitch (Hz)\n");
  for (const auto& [gear, g] : gears) {
    std::printf("%4d %6.3f | %5.2f  %5.2f  %5.3f | %5.2f  %5.2f  %5.3f | %s %s  %s\n", gear,
                p.transmission.ratios[static_cast<std::size_t>(gear - 1)], g.ti.freq_hz, g.ti.damped_freq_hz,
                g.ti.zeta, g.to.freq_hz, g.to.damped_freq_hz, g.to.zeta, opt_hz(g.body_hz).c_str(),
                opt_hz(g.pp_pitch_hz).c_str(), opt_hz(g.diff_pitch_hz).c_str());
  }
}

void register_modes(CLI::App& app) {
  auto* cmd = app.add_subcommand("modes", "Per-gear shuffle (TI/TO), body-on-frame and pitch modes of the twin");
  static std::string config;
  static bool json = false;
  static double speed_kph = 0.0;
  cmd->add_option("--config", config, "vehicle YAML (default: built-in uncalibrated defaults)");
  cmd->add_flag("--json", json, "print JSON instead of a table");
  cmd->add_option("--speed-kph", speed_kph, "linearisation speed (default: linearisation.speed_kph)");
  cmd->callback([] {
    twin::VehicleParams p = load_or_default(config);
    if (speed_kph > 0.0) p.linearisation.speed_kph = speed_kph;
    std::map<int, twin::GearModes> gears;
    for (int g = 1; g <= static_cast<int>(twin::gear_count); ++g) gears[g] = twin::gear_modes(p, g);
    if (json) {
      twin::Model reference;
      reference.configure(p, 3);
      std::printf("%s\n", twin::modes_json(gears, reference).dump(2).c_str());
    } else {
      print_modes_table(gears, p);
    }
  });
}

// "3:ti:3.42", "5:to:4.94", "body:1.1", "pp_pitch:11", "diff_pitch:41".
twin::FitTarget parse_target(const std::string& text) {
  twin::FitTarget t;
  const auto first = text.find(':');
  const auto last = text.rfind(':');
  if (first == std::string::npos) throw std::invalid_argument("--target " + text + ": expected GEAR:ti|to:HZ or body|pp_pitch|diff_pitch:HZ");
  t.freq_hz = std::stod(text.substr(last + 1));
  const std::string head = text.substr(0, first);
  if (first == last) {
    if (head == "body") t.kind = twin::FitTarget::Kind::body;
    else if (head == "pp_pitch") t.kind = twin::FitTarget::Kind::pp_pitch;
    else if (head == "diff_pitch") t.kind = twin::FitTarget::Kind::diff_pitch;
    else throw std::invalid_argument("--target " + text + ": unknown mode '" + head + "'");
    t.gear = 3;
    return t;
  }
  t.gear = std::stoi(head);
  const std::string side = text.substr(first + 1, last - first - 1);
  if (side == "ti") t.kind = twin::FitTarget::Kind::ti;
  else if (side == "to") t.kind = twin::FitTarget::Kind::to;
  else throw std::invalid_argument("--target " + text + ": side must be ti or to");
  return t;
}

void register_calibrate(CLI::App& app) {
  auto* cmd = app.add_subcommand("calibrate", "Fit chosen parameters to target mode frequencies (Levenberg-Marquardt); write the fitted YAML");
  static std::string config;
  static std::string out;
  static std::vector<std::string> fit;
  static std::vector<std::string> targets;
  static double prior = 0.0;
  cmd->add_option("--config", config, "starting vehicle YAML (default: built-in defaults)");
  cmd->add_option("--prior-weight", prior, "weight of ln(p / p_start) residuals that keep parameters near their start")
      ->capture_default_str();
  cmd->add_option("--fit", fit, "parameter keys to fit, e.g. transmission.stiffness_nm_per_deg[3]")->required();
  cmd->add_option("--target", targets, "GEAR:ti|to:HZ (damped shuffle) or body|pp_pitch|diff_pitch:HZ")->required();
  cmd->add_option("--out", out, "write the fitted vehicle YAML here")->required();
  cmd->callback([] {
    twin::VehicleParams p = load_or_default(config);
    std::vector<twin::FitTarget> ts;
    for (const auto& t : targets) ts.push_back(parse_target(t));
    const twin::FitResult r = twin::calibrate(p, fit, ts, prior);
    std::printf("Levenberg-Marquardt: %d function evaluations, status %d, rms error %.3f %%\n", r.evaluations, r.status,
                r.rms_error_pct);
    for (std::size_t i = 0; i < fit.size(); ++i) {
      std::printf("  %-45s %12.6g -> %12.6g%s\n", fit[i].c_str(), r.start[i], r.fitted[i],
                  r.at_bound[i] ? "  (at its declared bound)" : "");
    }
    for (std::size_t i = 0; i < ts.size(); ++i) {
      std::printf("  target %-18s %7.3f Hz  model %7.3f Hz  error %+6.2f %%\n", targets[i].c_str(), ts[i].freq_hz,
                  r.model_hz[i], r.error_pct[i]);
    }
    std::string header = "Digital-twin vehicle. Written by `driveline calibrate`";
    header += "; fitted:";
    for (const auto& k : fit) header += " " + k;
    if (prior > 0.0) header += " (prior weight " + std::to_string(prior) + ")";
    header += "\nTargets:";
    for (const auto& t : targets) header += " " + t;
    header += "\nRegenerate with tools/twin/calibrate_vehicle.sh; edit the script, not this file.";
    if (FILE* f = std::fopen(out.c_str(), "w")) {
      const std::string text = twin::to_yaml(p, header);
      std::fwrite(text.data(), 1, text.size(), f);
      std::fclose(f);
    } else {
      throw std::runtime_error(out + ": cannot write");
    }
  });
}

}  // namespace

void register_twin_commands(CLI::App& app) {
  register_modes(app);
  register_calibrate(app);
}

}  // namespace dl::cli
