// scenario.cpp — scenario YAML: strict keys, ranges, and errors with file:line and key.
#include "twin/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "config/gears.hpp"
#include "config/param_table.hpp"
#include "config/text.hpp"
#include "config/yaml_node.hpp"

namespace dl::twin {

using config::ConfigError;

namespace {

struct Reader {
  std::string origin;
  std::vector<std::string> problems;

  void fail(const YAML::Node& n, const std::string& key, const std::string& what) {
    problems.push_back(config::where(origin, n) + ": " + key + ": " + what);
  }

  bool number(const YAML::Node& n, const std::string& key, double lo, double hi, double& out) {
    double v = 0.0;
    if (!config::parse_number(n, v)) {
      fail(n, key, "expected a number");
      return false;
    }
    if (v < lo || v > hi) {
      fail(
          n, key,
          config::format_number(v) + " outside [" + config::format_number(lo) + ", " + config::format_number(hi) + "]");
      return false;
    }
    out = v;
    return true;
  }
  bool integer(const YAML::Node& n, const std::string& key, double lo, double hi, int& out) {
    double v = 0.0;
    if (!number(n, key, lo, hi, v)) return false;
    if (v != std::floor(v)) {
      fail(n, key, "expected a whole number");
      return false;
    }
    out = static_cast<int>(v);
    return true;
  }
  bool flag(const YAML::Node& n, const std::string& key, bool& out) {
    if (n.IsScalar() && (n.Scalar() == "true" || n.Scalar() == "false")) {
      out = n.Scalar() == "true";
      return true;
    }
    fail(n, key, "expected true or false");
    return false;
  }
  bool list(const YAML::Node& n, const std::string& key, double lo, double hi, std::vector<double>& out) {
    if (!n.IsSequence() || n.size() < 1) {
      fail(n, key, "expected a list of numbers");
      return false;
    }
    out.clear();
    for (std::size_t i = 0; i < n.size(); ++i) {
      double v = 0.0;
      if (!number(n[i], key + "[" + std::to_string(i) + "]", lo, hi, v)) return false;
      out.push_back(v);
    }
    return true;
  }
  // Every key of mapping `n` must be in `allowed`; returns false (and reports) otherwise.
  bool keys(const YAML::Node& n, const std::string& prefix, const std::set<std::string>& allowed) {
    if (!n.IsMap()) {
      fail(n, prefix, "expected a mapping");
      return false;
    }
    bool ok = true;
    for (auto it = n.begin(); it != n.end(); ++it) {
      const std::string k = it->first.Scalar();
      const std::string full = prefix.empty() ? k : prefix + "." + k;
      if (allowed.count(k) == 0) {
        fail(it->first, full, "unknown key");
        ok = false;
      }
    }
    return ok;
  }
};

bool increasing(const std::vector<double>& v) {
  for (std::size_t i = 1; i < v.size(); ++i) {
    if (!(v[i] > v[i - 1])) return false;
  }
  return true;
}

void read_procedure(Reader& r, const YAML::Node& n, Scenario& s) {
  if (!r.keys(n, "procedure", {"centre_speed_kph", "band_kph", "tip_in_pedal", "stab_pedal", "stab_s"})) return;
  ProcedureSpec p;
  if (n["centre_speed_kph"]) r.number(n["centre_speed_kph"], "procedure.centre_speed_kph", 15, 150, p.centre_speed_kph);
  if (n["band_kph"]) r.number(n["band_kph"], "procedure.band_kph", 1, 30, p.band_kph);
  if (n["tip_in_pedal"]) r.number(n["tip_in_pedal"], "procedure.tip_in_pedal", 0.05, 1, p.tip_in_pedal);
  if (n["stab_pedal"]) r.number(n["stab_pedal"], "procedure.stab_pedal", 0.05, 1, p.stab_pedal);
  // A stab is a tip-in and tip-out within one second (Eq. 8).
  if (n["stab_s"]) r.number(n["stab_s"], "procedure.stab_s", 0.05, 0.95, p.stab_s);
  s.procedure = p;
}

void read_profile(Reader& r, const YAML::Node& n, Scenario& s) {
  if (!r.keys(n, "profile", {"type", "t_s", "value"})) return;
  ProfileSpec p;
  const YAML::Node type = n["type"];
  if (!type || !type.IsScalar() ||
      (type.Scalar() != "pedal" && type.Scalar() != "torque" && type.Scalar() != "request")) {
    r.fail(type ? type : n, "profile.type", "expected pedal, torque or request");
    return;
  }
  p.request = type.Scalar() == "request";
  p.torque = type.Scalar() == "torque" || p.request;
  if (!n["t_s"] || !n["value"]) {
    r.fail(n, "profile", "needs t_s and value lists");
    return;
  }
  if (!r.list(n["t_s"], "profile.t_s", 0, 36000, p.t_s)) return;
  if (!r.list(n["value"], "profile.value", p.torque ? -500 : 0, p.torque ? 2000 : 1, p.value)) return;
  if (p.t_s.size() != p.value.size()) r.fail(n, "profile", "t_s and value differ in length");
  if (!increasing(p.t_s)) r.fail(n["t_s"], "profile.t_s", "must be strictly increasing");
  s.profile = p;
}

void read_grade(Reader& r, const YAML::Node& n, Scenario& s) {
  if (!r.keys(n, "grade", {"t_s", "distance_m", "percent"})) return;
  GradeSpec g;
  g.by_distance = static_cast<bool>(n["distance_m"]);
  if (static_cast<bool>(n["t_s"]) == g.by_distance) {
    r.fail(n, "grade", "give exactly one of t_s or distance_m");
    return;
  }
  const std::string xkey = g.by_distance ? "grade.distance_m" : "grade.t_s";
  if (!n["percent"]) {
    r.fail(n, "grade", "needs percent");
    return;
  }
  if (!r.list(n[g.by_distance ? "distance_m" : "t_s"], xkey, 0, 1e6, g.x)) return;
  if (!r.list(n["percent"], "grade.percent", -30, 30, g.percent)) return;
  if (g.x.size() != g.percent.size()) r.fail(n, "grade", "percent and " + xkey + " differ in length");
  if (!increasing(g.x)) r.fail(n, xkey, "must be strictly increasing");
  s.grade = g;
}

void read_gears(Reader& r, const YAML::Node& n, Scenario& s) {
  if (!n.IsSequence()) {
    r.fail(n, "gear_schedule", "expected a list of {t_s, gear}");
    return;
  }
  for (std::size_t i = 0; i < n.size(); ++i) {
    const std::string key = "gear_schedule[" + std::to_string(i) + "]";
    if (!r.keys(n[i], key, {"t_s", "gear"}) || !n[i]["t_s"] || !n[i]["gear"]) {
      if (n[i].IsMap()) r.fail(n[i], key, "needs t_s and gear");
      continue;
    }
    GearChange c;
    if (r.number(n[i]["t_s"], key + ".t_s", 0, 36000, c.t_s) &&
        r.integer(n[i]["gear"], key + ".gear", 1, config::max_gears, c.gear)) {
      if (!s.gear_schedule.empty() && c.t_s <= s.gear_schedule.back().t_s) r.fail(n[i], key + ".t_s", "must increase");
      s.gear_schedule.push_back(c);
    }
  }
}

void read_lockup(Reader& r, const YAML::Node& n, Scenario& s) {
  if (!n.IsSequence()) {
    r.fail(n, "lockup_schedule", "expected a list of {t_s, applied}");
    return;
  }
  for (std::size_t i = 0; i < n.size(); ++i) {
    const std::string key = "lockup_schedule[" + std::to_string(i) + "]";
    if (!r.keys(n[i], key, {"t_s", "applied"}) || !n[i]["t_s"] || !n[i]["applied"]) {
      if (n[i].IsMap()) r.fail(n[i], key, "needs t_s and applied");
      continue;
    }
    LockupChange c;
    if (r.number(n[i]["t_s"], key + ".t_s", 0, 36000, c.t_s) && r.flag(n[i]["applied"], key + ".applied", c.applied)) {
      if (!s.lockup_schedule.empty() && c.t_s <= s.lockup_schedule.back().t_s)
        r.fail(n[i], key + ".t_s", "must increase");
      s.lockup_schedule.push_back(c);
    }
  }
}

bool read_choice(Reader& r, const YAML::Node& n, const std::string& key, const char* a, const char* b, bool& is_b) {
  if (n.IsScalar() && (n.Scalar() == a || n.Scalar() == b)) {
    is_b = n.Scalar() == b;
    return true;
  }
  r.fail(n, key, std::string("expected ") + a + " or " + b);
  return false;
}

// A YAML value as JSON for the truth file: flags and numbers typed, lists kept.
nlohmann::ordered_json json_of(const YAML::Node& n) {
  if (n.IsSequence()) {
    nlohmann::ordered_json a = nlohmann::ordered_json::array();
    for (const auto& item : n) a.push_back(json_of(item));
    return a;
  }
  if (!n.IsScalar()) return nullptr;
  if (n.Scalar() == "true" || n.Scalar() == "false") return n.Scalar() == "true";
  double v = 0.0;
  if (config::parse_number(n, v)) {
    if (v == std::floor(v) && std::abs(v) < 9.007199254740992e15) return static_cast<std::int64_t>(v);  // 36, not 36.0
    return v;
  }
  return n.Scalar();
}

// Every leaf of the overrides mapping as "section.key": value, in file order.
void flatten(const YAML::Node& n, const std::string& prefix, nlohmann::ordered_json& out) {
  if (!n.IsMap()) {
    out[prefix] = json_of(n);
    return;
  }
  for (auto it = n.begin(); it != n.end(); ++it) {
    flatten(it->second, prefix.empty() ? it->first.Scalar() : prefix + "." + it->first.Scalar(), out);
  }
}

// `drive:` and `payload:` write their effect only when present, and never beside the override
// that owns the same switch (one owner per switch).
void apply_shorthand(Reader& r, const YAML::Node& root, const char* key, const char* effect, bool value,
                     ScenarioRun& run) {
  const YAML::Node& overrides = root["overrides"];
  if (overrides && overrides.IsMap() && overrides["effects"] && overrides["effects"].IsMap() &&
      overrides["effects"][effect]) {
    r.fail(root[key], key, std::string("also set by overrides.effects.") + effect + ": give one of them");
    return;
  }
  effect_ref(run.params.effects, effect) = value;
  run.overrides[std::string("effects.") + effect] = value;
}

void read_shorthands(Reader& r, const YAML::Node& root, ScenarioRun& run) {
  bool awd = false;
  if (root["drive"] && read_choice(r, root["drive"], "drive", "2wd", "4wd", awd)) {
    apply_shorthand(r, root, "drive", "awd_split", awd, run);
  }
  bool payload = false;
  if (root["payload"] && r.flag(root["payload"], "payload", payload)) {
    apply_shorthand(r, root, "payload", "payload_mass", payload, run);
  }
}

}  // namespace

double Scenario::start_speed_mps() const noexcept {
  if (start_speed_kph > 0.0) return start_speed_kph / 3.6;
  if (procedure) return (procedure->centre_speed_kph + procedure->band_kph) / 3.6;
  return 50.0 / 3.6;
}

double Scenario::reference_speed_mps() const noexcept {
  return procedure ? procedure->centre_speed_kph / 3.6 : start_speed_mps();
}

std::vector<int> Scenario::gears_used() const {
  std::vector<int> g{gear};
  for (const auto& c : gear_schedule) g.push_back(c.gear);
  std::sort(g.begin(), g.end());
  g.erase(std::unique(g.begin(), g.end()), g.end());
  return g;
}

ScenarioRun load_scenario_text(const std::string& text, const std::string& origin, const VehicleParams& vehicle) {
  Reader r{origin, {}};
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError({origin + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax: " + e.msg});
  }
  config::require_plain_unique_keys(root, origin);
  ScenarioRun run{Scenario{}, vehicle};
  Scenario& s = run.scenario;
  s.origin = origin;
  const std::set<std::string> top{"name",      "duration_s", "gear",  "gear_schedule",   "calibration",
                                  "drive",     "payload",    "seed",  "start_speed_kph", "pedal_rate_per_s",
                                  "procedure", "profile",    "grade", "overrides",       "lockup_schedule"};
  if (!r.keys(root, "", top)) {
    if (!root.IsMap()) throw ConfigError(std::move(r.problems));
  }
  s.name = root["name"] && root["name"].IsScalar() ? root["name"].Scalar() : origin;
  if (root["duration_s"]) r.number(root["duration_s"], "duration_s", 1, 36000, s.duration_s);
  if (root["gear"]) r.integer(root["gear"], "gear", 1, config::max_gears, s.gear);
  if (root["gear_schedule"]) read_gears(r, root["gear_schedule"], s);
  if (root["lockup_schedule"]) read_lockup(r, root["lockup_schedule"], s);
  if (root["calibration"]) {
    bool sport = false;
    read_choice(r, root["calibration"], "calibration", "normal", "sport", sport);
    s.calibration = sport ? CalibrationKind::sport : CalibrationKind::normal;
  }
  if (root["seed"]) {
    double seed = 0.0;
    if (r.number(root["seed"], "seed", 0, 9.007199254740992e15, seed)) s.seed = static_cast<std::uint64_t>(seed);
  }
  if (root["start_speed_kph"]) r.number(root["start_speed_kph"], "start_speed_kph", 10, 150, s.start_speed_kph);
  if (root["pedal_rate_per_s"]) r.number(root["pedal_rate_per_s"], "pedal_rate_per_s", 0.2, 100, s.pedal_rate_per_s);
  if (root["procedure"]) read_procedure(r, root["procedure"], s);
  if (root["profile"]) read_profile(r, root["profile"], s);
  if (root["grade"]) read_grade(r, root["grade"], s);
  if (static_cast<bool>(s.procedure) == static_cast<bool>(s.profile)) {
    r.fail(root, "procedure", "give exactly one of procedure or profile");
  }
  read_shorthands(r, root, run);
  if (root["overrides"]) {
    apply_yaml(run.params, root["overrides"], origin, r.problems);
    if (root["overrides"].IsMap()) flatten(root["overrides"], "", run.overrides);
  }
  if (r.problems.empty()) {
    for (auto& msg : validate(run.params)) r.problems.push_back(origin + ": overrides: " + msg);
  }
  if (!r.problems.empty()) throw ConfigError(std::move(r.problems));
  return run;
}

ScenarioRun load_scenario(const std::string& path, const VehicleParams& vehicle) {
  const config::FileText file = config::read_file(path);
  if (!file.ok()) throw ConfigError({path + ": scenario file: " + file.error});
  return load_scenario_text(file.text, path, vehicle);
}

}  // namespace dl::twin
