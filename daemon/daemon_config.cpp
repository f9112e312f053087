// daemon_config.cpp — see daemon_config.hpp for the design note.
#include "daemon/daemon_config.hpp"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "can/can_frame.hpp"
#include "can/dbc.hpp"
#include "config/text.hpp"
#include "config/yaml_node.hpp"

namespace dl::daemon {
namespace {

enum class Kind : std::uint8_t { text, path, real, integer, flag, level, id_map };

struct Key {
  config::ParamRow row;
  Kind kind = Kind::real;
  std::function<void(DaemonConfig&, double)> number;              // real, integer, flag
  std::function<void(DaemonConfig&, const std::string&)> string;  // text, path, level
  std::function<void(DaemonConfig&, const std::string&, std::uint32_t)> id;
};

constexpr double big = 1e12;

// A frame or data id: decimal, or hex as 0x.. (how ids are written everywhere else).
bool parse_id(const YAML::Node& n, double& out) {
  if (!n.IsScalar()) return false;
  const std::string& s = n.Scalar();
  if (s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'X')) {
    if (s.size() > 10) return false;
    char* end = nullptr;
    const unsigned long v = std::strtoul(s.c_str() + 2, &end, 16);
    if (end == nullptr || *end != '\0' || end == s.c_str() + 2) return false;
    out = static_cast<double>(v);
    return true;
  }
  return config::parse_number(n, out);
}

const std::vector<Key>& keys() {
  static const std::vector<Key> table = [] {
    std::vector<Key> k;
    const auto num = [&k](std::string_view key, std::string_view unit, double lo, double hi, Kind kind,
                          std::string_view meaning, std::function<void(DaemonConfig&, double)> set) {
      k.push_back({{key, unit, lo, hi, meaning}, kind, std::move(set), {}, {}});
    };
    const auto str = [&k](std::string_view key, Kind kind, std::string_view meaning,
                          std::function<void(DaemonConfig&, const std::string&)> set) {
      k.push_back({{key, "", 0, 0, meaning}, kind, {}, std::move(set), {}});
    };
    str("analyzer", Kind::path, "the analyzer file the pipeline runs (DBC, channels, tunables)",
        [](DaemonConfig& c, const std::string& v) { c.analyzer_path = v; });
    str("input.interface", Kind::text, "SocketCAN interface read when not replaying",
        [](DaemonConfig& c, const std::string& v) { c.input.interface = v; });
    num("input.ring_frames", "frames", 1024, 1 << 24, Kind::integer, "reader -> processing ring capacity",
        [](DaemonConfig& c, double v) { c.input.ring_frames = static_cast<std::size_t>(v); });
    num("input.batch", "frames", 1, 1024, Kind::integer, "frames per recvmmsg call",
        [](DaemonConfig& c, double v) { c.input.batch = static_cast<std::size_t>(v); });
    num("input.receive_buffer_bytes", "B", 0, 1 << 28, Kind::integer, "SO_RCVBUF request, 0 = kernel default",
        [](DaemonConfig& c, double v) { c.input.receive_buffer_bytes = static_cast<int>(v); });
    str("publish.interface", Kind::text, "SocketCAN interface for the ROM frames; empty: none",
        [](DaemonConfig& c, const std::string& v) { c.publish.interface = v; });
    str("publish.dbc", Kind::path, "the ROM frames' DBC",
        [](DaemonConfig& c, const std::string& v) { c.publish.dbc_path = v; });
    num("publish.period_s", "s", 0.01, 60, Kind::real, "how often the ROM store is checked for changes",
        [](DaemonConfig& c, double v) { c.publish.period_s = v; });
    num("publish.events", "", 0, 1, Kind::flag, "one drivability frame per detected event",
        [](DaemonConfig& c, double v) { c.publish.events = v != 0.0; });
    num("publish.min_freq_hz", "Hz", 0, 100, Kind::real, "plausibility: lowest shuffle frequency sent",
        [](DaemonConfig& c, double v) { c.publish.gate.min_freq_hz = v; });
    num("publish.max_freq_hz", "Hz", 0, 100, Kind::real, "plausibility: highest shuffle frequency sent",
        [](DaemonConfig& c, double v) { c.publish.gate.max_freq_hz = v; });
    num("publish.max_lash_deg", "deg", 0, 360, Kind::real, "plausibility: largest lash sent (TIS plane)",
        [](DaemonConfig& c, double v) { c.publish.gate.max_lash_deg = v; });
    num("publish.min_zeta", "1", 0, 1, Kind::real, "plausibility: smallest damping ratio sent",
        [](DaemonConfig& c, double v) { c.publish.gate.min_zeta = v; });
    num("publish.max_zeta", "1", 0, 1, Kind::real, "plausibility: largest damping ratio sent",
        [](DaemonConfig& c, double v) { c.publish.gate.max_zeta = v; });
    num("publish.min_events", "events", 1, 1e6, Kind::integer, "events a figure needs before it is sent",
        [](DaemonConfig& c, double v) { c.publish.gate.min_events = static_cast<std::uint64_t>(v); });
    num("publish.max_std_rel", "1", 0, 10, Kind::real, "largest per-event std over the figure",
        [](DaemonConfig& c, double v) { c.publish.gate.max_std_rel = v; });
    num("publish.max_ci95_rel", "1", 0, 10, Kind::real, "largest 95 % half-width over the figure",
        [](DaemonConfig& c, double v) { c.publish.gate.max_ci95_rel = v; });
    num("publish.step_rel", "1", 0, 1, Kind::real, "a figure is resent when it moved by more than this fraction",
        [](DaemonConfig& c, double v) { c.publish.gate.step_rel = v; });
    num("publish.refresh_s", "s", 0.1, 3600, Kind::real, "a figure is resent at least this often",
        [](DaemonConfig& c, double v) { c.publish.gate.refresh_s = v; });
    num("publish.require_converged", "", 0, 1, Kind::flag,
        "only figures whose 95 % interval the analyzer calls converged",
        [](DaemonConfig& c, double v) { c.publish.gate.require_converged = v != 0.0; });
    num("publish.max_frames_per_s", "1/s", 2, 10000, Kind::integer, "ROM frames in any 1 s window (a lash item is two)",
        [](DaemonConfig& c, double v) { c.publish.gate.max_frames_per_s = static_cast<std::uint32_t>(v); });
    k.push_back({{"publish.ids", "", 0, can::max_extended_id, "message name -> frame id, overriding the ROM DBC's"},
                 Kind::id_map,
                 {},
                 {},
                 [](DaemonConfig& c, const std::string& n, std::uint32_t id) { c.publish.ids[n] = id; }});
    k.push_back({{"publish.data_ids", "", 0, 0xFFFF, "message name -> E2E data id (CRC seed)"},
                 Kind::id_map,
                 {},
                 {},
                 [](DaemonConfig& c, const std::string& n, std::uint32_t id) {
                   c.publish.data_ids[n] = static_cast<std::uint16_t>(id);
                 }});
    str("state.path", Kind::text, "ROM state file; relative: under $STATE_DIRECTORY, else beside this file",
        [](DaemonConfig& c, const std::string& v) { c.state.path = v; });
    num("state.period_s", "s", 0.05, 86400, Kind::real, "how often the state is written (and at shutdown)",
        [](DaemonConfig& c, double v) { c.state.period_s = v; });
    str("log.level", Kind::level, "trace | debug | info | warn | error",
        [](DaemonConfig& c, const std::string& v) { c.log.level = v; });
    num("log.health_period_s", "s", 1, 3600, Kind::real, "period of the health line",
        [](DaemonConfig& c, double v) { c.log.health_period_s = v; });
    num("log.warnings_per_min", "1/min", 1, 1e4, Kind::real, "warnings of one kind shown per minute",
        [](DaemonConfig& c, double v) { c.log.warnings_per_min = v; });
    str("log.json_file", Kind::text, "JSON-lines copy of the log (relative: beside the state); empty: none",
        [](DaemonConfig& c, const std::string& v) { c.log.json_file = v; });
    num("log.json_max_bytes", "B", 4096, big, Kind::integer, "size at which the JSON log rotates",
        [](DaemonConfig& c, double v) { c.log.json_max_bytes = static_cast<std::size_t>(v); });
    num("log.json_files", "files", 1, 100, Kind::integer, "rotated JSON logs kept",
        [](DaemonConfig& c, double v) { c.log.json_files = static_cast<std::size_t>(v); });
    return k;
  }();
  return table;
}

struct Loader {
  std::string origin;
  std::filesystem::path dir;
  std::vector<std::string> problems;
  DaemonConfig out;

  void problem(const YAML::Node& n, std::string_view key, std::string_view what) {
    problems.push_back(fmt::format("{}: {}: {}", config::where(origin, n), key, what));
  }
  [[nodiscard]] std::string resolve(const std::string& p) const {
    const std::filesystem::path path(p);
    return path.is_absolute() ? p : (dir / path).lexically_normal().string();
  }

  void number(const Key& k, const YAML::Node& v) {
    double value = 0.0;
    if (k.kind == Kind::flag) {
      bool b = false;
      if (!v.IsScalar() || !YAML::convert<bool>::decode(v, b)) return problem(v, k.row.key, "must be true or false");
      value = b ? 1.0 : 0.0;
    } else if (!config::parse_number(v, value)) {
      return problem(v, k.row.key, "must be a number");
    }
    if (!k.row.in_range(value))
      return problem(v, k.row.key,
                     fmt::format("{} is outside {}", config::format_number(value), config::range_text(k.row)));
    if (k.kind == Kind::integer && value != std::round(value)) return problem(v, k.row.key, "must be an integer");
    k.number(out, value);
  }

  void id_map(const Key& k, const YAML::Node& v) {
    if (!v.IsMap()) return problem(v, k.row.key, "must be a mapping of message name: id");
    for (const auto& kv : v) {
      const std::string name = kv.first.as<std::string>();
      const std::string key = std::string(k.row.key) + "." + name;
      double id = 0.0;
      if (!parse_id(kv.second, id) || id < 0 || id > k.row.max || id != std::round(id)) {
        problem(kv.second, key,
                fmt::format("must be an integer id in [0, 0x{:X}] (0x.. hex allowed)",
                            static_cast<std::uint32_t>(k.row.max)));
        continue;
      }
      k.id(out, name, static_cast<std::uint32_t>(id));
    }
  }

  void scalar(const Key& k, const YAML::Node& v) {
    if (!v.IsScalar()) return problem(v, k.row.key, "must be a string");
    const std::string s = v.Scalar();
    if (k.kind == Kind::level && s != "trace" && s != "debug" && s != "info" && s != "warn" && s != "error")
      return problem(v, k.row.key, fmt::format("'{}' is not one of trace|debug|info|warn|error", s));
    if (k.kind == Kind::path && s.empty()) return problem(v, k.row.key, "must not be empty");
    k.string(out, k.kind == Kind::path ? resolve(s) : s);
  }

  void value(const std::string& key, const YAML::Node& keynode, const YAML::Node& v) {
    for (const Key& k : keys()) {
      if (k.row.key != key) continue;
      if (k.kind == Kind::id_map) return id_map(k, v);
      if (k.number) return number(k, v);
      return scalar(k, v);
    }
    problem(keynode, key, "unknown key");
  }

  void load(const YAML::Node& root) {
    if (!root.IsMap()) return problem(root, "<top>", "must be a mapping (analyzer, input, publish, state, log)");
    for (const auto& kv : root) {
      const std::string top = kv.first.as<std::string>();
      if (top == "analyzer") {
        value(top, kv.first, kv.second);
      } else if (top == "input" || top == "publish" || top == "state" || top == "log") {
        if (!kv.second.IsMap()) {
          problem(kv.second, top, "must be a mapping");
          continue;
        }
        for (const auto& s : kv.second) value(top + "." + s.first.as<std::string>(), s.first, s.second);
      } else {
        problem(kv.first, top, "unknown section (analyzer, input, publish, state, log)");
      }
    }
    if (!root["analyzer"]) problem(root, "analyzer", "missing: the analyzer file to run");
    if (out.publish.gate.min_freq_hz >= out.publish.gate.max_freq_hz)
      problem(root, "publish.min_freq_hz", "must be below publish.max_freq_hz");
    if (out.publish.gate.min_zeta > out.publish.gate.max_zeta)
      problem(root, "publish.min_zeta", "must not exceed publish.max_zeta");
  }
};

// The ROM DBC parses, every remap names one of its messages, and no ROM frame id is one the
// vehicle's DBC uses (the controller would read our frame as a vehicle signal, or we ours back).
void check_rom_dbc(Loader& l, const YAML::Node& root) {
  const can::DbcParseResult parsed = can::parse_dbc_file(l.out.publish.dbc_path);
  if (!parsed.ok()) {
    for (const auto& d : parsed.diagnostics) l.problems.push_back(d.to_string());
    if (l.problems.empty()) l.problems.push_back(l.out.publish.dbc_path + ": cannot read the ROM DBC");
    throw config::ConfigError(std::move(l.problems));
  }
  l.out.publish.dbc = *parsed.database;
  const YAML::Node publish = root["publish"];
  std::map<std::string, std::uint32_t> final_ids;
  for (const auto& m : l.out.publish.dbc.messages) final_ids[m.name] = m.id;
  for (const auto& map : {"ids", "data_ids"}) {
    const std::map<std::string, std::uint32_t> given =
        std::string(map) == "ids"
            ? l.out.publish.ids
            : std::map<std::string, std::uint32_t>(l.out.publish.data_ids.begin(), l.out.publish.data_ids.end());
    for (const auto& [name, id] : given) {
      if (final_ids.count(name) == 0) {
        l.problem(publish[map][name], fmt::format("publish.{}.{}", map, name),
                  fmt::format("no message of that name in {}", l.out.publish.dbc_path));
      } else if (std::string(map) == "ids") {
        final_ids[name] = id;
      }
    }
  }
  for (const auto& [name, id] : final_ids) {
    for (const auto& v : l.out.analyzer.dbc.messages) {
      if (v.id != id) continue;
      l.problems.push_back(
          fmt::format("{}: publish: the ROM frame {} has id 0x{:X}, which the vehicle DBC's {} "
                      "uses too; remap it with publish.ids.{}",
                      l.origin, name, id, v.name, name));
    }
  }
  if (!l.problems.empty()) throw config::ConfigError(std::move(l.problems));
}

std::string state_path(const DaemonConfig& c, const std::filesystem::path& dir) {
  if (c.state.path.empty() || std::filesystem::path(c.state.path).is_absolute()) return c.state.path;
  // systemd may list several directories (StateDirectory=a b): the first is ours.
  if (const char* sd = std::getenv("STATE_DIRECTORY"); sd != nullptr && *sd != '\0') {
    std::string first(sd);
    first = first.substr(0, first.find(':'));
    return (std::filesystem::path(first) / c.state.path).lexically_normal().string();
  }
  return (dir / c.state.path).lexically_normal().string();
}

}  // namespace

std::span<const config::ParamRow> daemon_keys() noexcept {
  static const std::vector<config::ParamRow> rows = [] {
    std::vector<config::ParamRow> r;
    for (const Key& k : keys()) r.push_back(k.row);
    return r;
  }();
  return rows;
}

DaemonConfig load_daemon_config_text(const std::string& text, const std::string& origin) {
  Loader l;
  l.origin = origin;
  l.dir = std::filesystem::path(origin).parent_path();
  l.out.origin = origin;
  l.out.state.path = "drivelined.state";
  l.out.publish.dbc_path = l.resolve("../dbc/drivelined_rom.dbc");
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw config::ConfigError({fmt::format("{}:{}: {}", origin, e.mark.line + 1, e.msg)});
  }
  config::require_plain_unique_keys(root, origin);
  l.load(root);
  if (!l.problems.empty()) throw config::ConfigError(std::move(l.problems));
  l.out.state.path = state_path(l.out, l.dir);
  l.out.analyzer = pipeline::load_analyzer_config(l.out.analyzer_path);  // its own file:line problems
  check_rom_dbc(l, root);
  return std::move(l.out);
}

DaemonConfig load_daemon_config(const std::string& path) {
  const config::FileText file = config::read_file(path);
  if (!file.ok()) throw config::ConfigError({fmt::format("{}: {}", path, file.error)});
  return load_daemon_config_text(file.text, path);
}

}  // namespace dl::daemon
