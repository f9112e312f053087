// daemon_log.hpp — the daemon's log: lines an engineer can `tail -f` or follow with
// `journalctl -u drivelined -f`, and an optional JSON-lines copy.
//
// Design note. One spdlog async logger (a preallocated queue and its own thread) so a log line
// costs the processing thread a format into a fixed buffer and a queue slot, never a write(2);
// when the queue is full the oldest line is overwritten and counted (dropped_lines()), the
// processing thread never waits. Sinks: stderr with a timestamp, or the journal (spdlog's
// systemd sink, with the line's priority) when stderr is a journal stream ($JOURNAL_STREAM); and
// when log.json_file is set, a rotating file of one JSON object per line. Warnings of one kind
// are limited to log.warnings_per_min (a token bucket per kind); the rest are counted and the
// health line names them, so a flood neither hides the other lines nor goes unnoticed.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "daemon/daemon_config.hpp"

namespace dl::daemon {

// Installs the default logger from `settings` (call once at start, and again on SIGHUP).
// to_stderr false: the JSON-lines file only (tests).
void setup_log(const LogSettings& settings, const std::string& json_path, bool to_stderr = true);
// Lines the async queue overwrote before they were written.
[[nodiscard]] std::uint64_t dropped_lines() noexcept;
void flush_log() noexcept;

class WarningLimiter {
 public:
  static constexpr std::size_t kinds = 32;
  void configure(double per_min) noexcept;
  // True when a warning of `kind` at wall time now_s may be logged; else it is counted.
  [[nodiscard]] bool allow(std::size_t kind, double now_s) noexcept;
  // Warnings of `kind` not logged since the last take (and resets the count).
  [[nodiscard]] std::uint64_t take_suppressed(std::size_t kind) noexcept;

 private:
  double per_s_ = 0.2;
  double burst_ = 12.0;
  std::array<double, kinds> tokens_{};
  std::array<double, kinds> last_s_{};
  std::array<bool, kinds> started_{};
  std::array<std::uint64_t, kinds> suppressed_{};
};

}  // namespace dl::daemon
