// daemon_config.hpp — config/drivelined.yaml: which analyzer file to run and the daemon's own
// sections (input, publish, state, log).
//
// Design note. The analyzer file stays the one description of the vehicle and of how to read
// it (`driveline analyze` and the daemon run the very same file); this file only adds what a
// deployed process needs. Paths are relative to this file, except a relative state.path, which
// goes under $STATE_DIRECTORY when systemd gives one (the unit's StateDirectory=; /etc is read-only
// there). Every key is declared once in a table (config::ParamRow: key, unit, range, meaning),
// unknown keys and values out of range are errors naming file:line: key, all reported at once
// (config::ConfigError; the daemon exits 2). reload_settings() re-reads only what SIGHUP may
// change: the log section and the publish thresholds.
#pragma once

#include <cstdint>
#include <map>
#include <span>
#include <string>

#include "can/dbc.hpp"
#include "config/param_table.hpp"
#include "pipeline/pipeline_config.hpp"
#include "rom/publish_gate.hpp"

namespace dl::daemon {

struct InputSettings {
  std::string interface = "can0";   // SocketCAN interface read when not replaying
  std::size_t ring_frames = 65536;  // reader -> processing ring (a 1 Mbit/s bus fills 8000 frames/s)
  std::size_t batch = 64;           // frames per recvmmsg call
  int receive_buffer_bytes = 0;     // SO_RCVBUF request; 0: the kernel default
};

// What goes onto the bus: the gate's thresholds (rom/publish_gate.hpp, the same defaults) and the
// frames' ids (the ROM DBC gives the defaults; a remap names the message).
struct PublishSettings {
  std::string interface;  // SocketCAN interface the ROM frames go to; empty: none (a log only)
  std::string dbc_path;   // the ROM frames' DBC, resolved
  double period_s = 0.5;  // how often (data time) the store is looked at for changes
  bool events = true;     // one drivability frame per detected event
  rom::PublishGateConfig gate{};
  std::map<std::string, std::uint32_t> ids;       // message name -> frame id
  std::map<std::string, std::uint16_t> data_ids;  // message name -> E2E data id
  can::Database dbc;                              // parsed at load
};

struct StateSettings {
  std::string path;  // resolved; empty: no persistence
  double period_s = 30.0;
};

struct LogSettings {
  std::string level = "info";  // trace | debug | info | warn | error
  double health_period_s = 10.0;
  double warnings_per_min = 12.0;  // per kind; the rest are counted and summarised
  std::string json_file;           // JSON-lines copy of every log line; empty: none
  std::size_t json_max_bytes = 10U << 20;
  std::size_t json_files = 3;
};

struct DaemonConfig {
  std::string origin;         // this file
  std::string analyzer_path;  // resolved
  pipeline::AnalyzerConfig analyzer;
  InputSettings input;
  PublishSettings publish;
  StateSettings state;
  LogSettings log;
};

// Reads and validates the file and the analyzer file it names. Throws config::ConfigError with
// every problem ("file:line: key: what").
[[nodiscard]] DaemonConfig load_daemon_config(const std::string& path);
[[nodiscard]] DaemonConfig load_daemon_config_text(const std::string& text, const std::string& origin);

// The keys this file takes, for the docs and the tests.
[[nodiscard]] std::span<const config::ParamRow> daemon_keys() noexcept;

}  // namespace dl::daemon
