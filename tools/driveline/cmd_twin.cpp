// cmd_twin.cpp — the digital twin's commands: `driveline modes` (modal analysis), `driveline
// calibrate` (fit parameters to target frequencies) and `driveline sim` (scenario -> candump
// recording + truth JSON).
#include <cmath>
#include <cstdio>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "args.hpp"
#include "can/candump.hpp"
#include "can/dbc.hpp"
#include "commands.hpp"
#include "config/gears.hpp"
#include "twin/calibrate.hpp"
#include "twin/modal.hpp"
#include "twin/params.hpp"
#include "twin/recorder.hpp"
#include "twin/scenario.hpp"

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

// "ti"/"to" are the modes of the locked torque converter (what the table header and the JSON
// state); "ti_open"/"to_open" those with the lock-up open, the converter slipping.
constexpr const char* lockup_state = "locked";

// fn, fd, zeta and the converter's slip of an open-converter shuffle, or dashes.
std::string open_columns(const std::optional<twin::OpenShuffle>& m) {
  if (!m) return "    -      -      -        -";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%5.2f  %5.2f  %5.3f  %7.1f", m->mode.freq_hz, m->mode.damped_freq_hz, m->mode.zeta,
                m->converter.slip_rpm());
  return buf;
}

void print_open_table(const std::map<int, twin::GearModes>& gears, const twin::VehicleParams& p) {
  std::printf(
      "\nlock-up open: the converter slips until its pump absorbs the engine torque (slip = engine - turbine)\n");
  std::printf("gear  ratio | TI fn    fd     zeta   slip    | TO fn    fd     zeta   slip    (Hz, rpm)\n");
  for (const auto& [gear, g] : gears) {
    std::printf("%4d %6.3f | %s | %s\n", gear, p.transmission.ratios[static_cast<std::size_t>(gear - 1)],
                open_columns(g.ti_open).c_str(), open_columns(g.to_open).c_str());
  }
}

void print_modes_table(const std::map<int, twin::GearModes>& gears, const twin::VehicleParams& p) {
  std::printf("linearised at %.0f km/h, lock-up %s; TI at %.0f Nm, TO at %.0f Nm engine torque\n",
              p.linearisation.speed_kph, lockup_state, p.linearisation.drive_torque_nm,
              p.linearisation.coast_torque_nm);
  std::printf("gear  ratio | TI fn    fd     zeta  | TO fn    fd     zeta  | body   pp_pitch diff_pitch (Hz)\n");
  for (const auto& [gear, g] : gears) {
    std::printf("%4d %6.3f | %5.2f  %5.2f  %5.3f | %5.2f  %5.2f  %5.3f | %s %s  %s\n", gear,
                p.transmission.ratios[static_cast<std::size_t>(gear - 1)], g.ti.freq_hz, g.ti.damped_freq_hz, g.ti.zeta,
                g.to.freq_hz, g.to.damped_freq_hz, g.to.zeta, opt_hz(g.body_hz).c_str(), opt_hz(g.pp_pitch_hz).c_str(),
                opt_hz(g.diff_pitch_hz).c_str());
  }
  print_open_table(gears, p);
}

// Everything the tables show: the linearisation point (the "open" entry describes ti_open and
// to_open), and per gear its ratio beside the modes.
nlohmann::ordered_json modes_document(const std::map<int, twin::GearModes>& gears, const twin::VehicleParams& p) {
  twin::Model reference;
  reference.configure(p, 3);
  nlohmann::ordered_json modes = twin::modes_json(gears, reference);
  for (auto& [gear, g] : modes["gears"].items()) {
    g["ratio"] = p.transmission.ratios[static_cast<std::size_t>(std::stoi(gear) - 1)];
  }
  nlohmann::ordered_json out;
  out["linearisation"] = {{"speed_kph", p.linearisation.speed_kph},
                          {"lockup", lockup_state},
                          {"ti_engine_torque_nm", p.linearisation.drive_torque_nm},
                          {"to_engine_torque_nm", p.linearisation.coast_torque_nm},
                          {"open", {{"lockup", "open"}, {"clutch_torque_nm", 0.0}}}};
  out["gears"] = std::move(modes["gears"]);
  return out;
}

void register_modes(CLI::App& app) {
  auto* cmd = app.add_subcommand("modes", "Per-gear shuffle (TI/TO), body-on-frame and pitch modes of the twin");
  static std::string config;
  static bool json = false;
  static double speed_kph = 0.0;
  cmd->add_option("--config", config, "vehicle YAML (default: built-in uncalibrated defaults)")
      ->check(input_file(false));
  cmd->add_flag("--json", json, "print JSON instead of a table");
  cmd->add_option("--speed-kph", speed_kph, "linearisation speed (default: linearisation.speed_kph)")
      ->check(finite_range(1.0, 300.0));
  cmd->callback([] {
    twin::VehicleParams p = load_or_default(config);
    if (speed_kph > 0.0) p.linearisation.speed_kph = speed_kph;
    std::map<int, twin::GearModes> gears;
    for (int g = 1; g <= config::max_gears; ++g) gears[g] = twin::gear_modes(p, g);
    if (json) {
      std::printf("%s\n", modes_document(gears, p).dump(2).c_str());
    } else {
      print_modes_table(gears, p);
    }
  });
}

// One number of a --target, finite and in [lo, hi], or an error naming the target and the part.
double target_number(const std::string& target, const std::string& part, const char* what, double lo, double hi) {
  double v = 0;
  if (part.empty() || !CLI::detail::lexical_cast(part, v))
    throw std::invalid_argument("--target " + target + ": " + what + " '" + part + "' is not a number");
  if (!std::isfinite(v) || v < lo || v > hi)
    throw std::invalid_argument(
        fmt::format("--target {}: {} '{}' is out of range [{}, {}]", target, what, part, lo, hi));
  return v;
}

// "3:ti:3.42", "5:to:4.94", "body:1.1", "pp_pitch:11", "diff_pitch:41".
twin::FitTarget parse_target(const std::string& text) {
  twin::FitTarget t;
  const auto first = text.find(':');
  const auto last = text.rfind(':');
  if (first == std::string::npos)
    throw std::invalid_argument("--target " + text + ": expected GEAR:ti|to:HZ or body|pp_pitch|diff_pitch:HZ");
  t.freq_hz = target_number(text, text.substr(last + 1), "frequency", 0.01, 1000.0);
  const std::string head = text.substr(0, first);
  if (first == last) {
    if (head == "body")
      t.kind = twin::FitTarget::Kind::body;
    else if (head == "pp_pitch")
      t.kind = twin::FitTarget::Kind::pp_pitch;
    else if (head == "diff_pitch")
      t.kind = twin::FitTarget::Kind::diff_pitch;
    else
      throw std::invalid_argument("--target " + text + ": unknown mode '" + head + "'");
    t.gear = 3;
    return t;
  }
  const double gear = target_number(text, head, "gear", 1, config::max_gears);
  if (gear != std::floor(gear))
    throw std::invalid_argument("--target " + text + ": gear '" + head + "' is not a whole number");
  t.gear = static_cast<int>(gear);
  const std::string side = text.substr(first + 1, last - first - 1);
  if (side == "ti")
    t.kind = twin::FitTarget::Kind::ti;
  else if (side == "to")
    t.kind = twin::FitTarget::Kind::to;
  else
    throw std::invalid_argument("--target " + text + ": side must be ti or to");
  return t;
}

void register_calibrate(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "calibrate", "Fit chosen parameters to target mode frequencies (Levenberg-Marquardt); write the fitted YAML");
  static std::string config;
  static std::string out;
  static std::vector<std::string> fit;
  static std::vector<std::string> targets;
  static double prior = 0.0;
  cmd->add_option("--config", config, "starting vehicle YAML (default: built-in defaults)")->check(input_file(false));
  cmd->add_option("--prior-weight", prior, "weight of ln(p / p_start) residuals that keep parameters near their start")
      ->check(finite_range(0.0, 1e6))
      ->capture_default_str();
  cmd->add_option("--fit", fit, "parameter keys to fit, e.g. transmission.stiffness_nm_per_deg[3]")->required();
  cmd->add_option("--target", targets, "GEAR:ti|to:HZ (damped shuffle) or body|pp_pitch|diff_pitch:HZ")->required();
  cmd->add_option("--out", out, "write the fitted vehicle YAML here ('-' for standard output)")
      ->check(output_file())
      ->required();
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
    if (!write_output(out, twin::to_yaml(p, header))) throw std::runtime_error(out + ": cannot write");
  });
}

can::Database load_dbc(const std::string& path) {
  can::DbcParseResult parsed = can::parse_dbc_file(path);
  if (!parsed.ok()) {
    std::string msg = path + ": DBC does not parse";
    for (const auto& d : parsed.diagnostics) msg += "\n" + d.to_string();
    throw std::runtime_error(msg);
  }
  return std::move(*parsed.database);
}

void register_sim(CLI::App& app) {
  auto* cmd =
      app.add_subcommand("sim", "Drive a scenario on the twin; write a candump -l recording and its truth JSON");
  static std::string config, scenario, out, truth, dbc = "dbc/vehicle.dbc", iface = "can0";
  static double duration_s = 0.0;
  static std::int64_t seed = -1;
  cmd->add_option("--config", config, "vehicle YAML (default: built-in defaults)")->check(input_file(false));
  cmd->add_option("--scenario", scenario, "scenario YAML")->check(input_file(false))->required();
  cmd->add_option("--out", out, "candump -l log to write ('-' for standard output)")->check(output_file())->required();
  cmd->add_option("--truth", truth, "truth JSON to write ('-' for standard output)")->check(output_file());
  cmd->add_option("--dbc", dbc, "DBC the frames are encoded with")->check(input_file(false))->capture_default_str();
  cmd->add_option("--iface", iface, "interface name in the log")->check(interface_name())->capture_default_str();
  cmd->add_option("--duration-s", duration_s, "override the scenario's duration")->check(finite_range(0.001, 86400.0));
  cmd->add_option("--seed", seed, "override the scenario's seed")
      ->check(integer_range(0, std::numeric_limits<std::int64_t>::max()));
  cmd->callback([] {
    twin::ScenarioRun run = twin::load_scenario(scenario, load_or_default(config));
    if (duration_s > 0.0) run.scenario.duration_s = duration_s;
    if (seed >= 0) run.scenario.seed = static_cast<std::uint64_t>(seed);
    const can::Database db = load_dbc(dbc);
    twin::Recorder recorder(run, db);
    can::CandumpWriter writer(out);
    const twin::RecordingStats st = recorder.run([&](const can::CanFrame& f) { writer.write(f, iface); });
    writer.close();
    if (!truth.empty()) {
      if (!write_output(truth, recorder.truth().dump(2) + "\n")) throw std::runtime_error(truth + ": cannot write");
    }
    std::fprintf(stderr, "%s: %llu frames in %.1f s (%.0f frames/s), %llu values clamped to their DBC range\n",
                 out.c_str(), static_cast<unsigned long long>(st.frames), st.duration_s, st.frames_per_s(),
                 static_cast<unsigned long long>(st.clamped_values));
  });
}

}  // namespace

void register_twin_commands(CLI::App& app) {
  register_modes(app);
  register_calibrate(app);
  register_sim(app);
}

}  // namespace dl::cli
