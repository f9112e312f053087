// daemon_run.hpp — drivelined's processing: input thread -> frame ring -> Pipeline -> ROM store ->
// publish gate -> output thread; logs, health, state, signals, systemd notification.
//
// Design note. Three threads and one owner of the analysis. The input thread (SocketCanReader
// on a bus, ReplayReader on a log) only fills the frame ring; the processing thread (the one
// calling run()) owns the very Pipeline `driveline analyze` uses, the ROM journal and the
// publish gate, and waits on nothing but an empty ring (parked on the reader's doorbell, woken by
// the next push): it pops frames in batches, pushes them, drains the events
// (one log line each), and every publish.period_s of *data* time looks at the ROM snapshot and
// queues the frames the gate lets through into the output thread's ring (FrameOutput), which
// does the writing. Data time, not wall time, drives publishing so a replay as fast as possible
// publishes what a real-time one would, frame for frame. Wall time drives the health line, the
// watchdog and the state file (written by the output side, not here: fsync may take long).
// Signals only set flags (request_stop, request_reload) that the loop reads between batches.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "daemon/daemon_config.hpp"

namespace dl::daemon {

struct RunOptions {
  std::string config_path;          // for SIGHUP reloads
  std::vector<std::string> replay;  // logs played back to back; empty: read input.interface
  double rate_x = 1.0;              // replay pace; 0 = as fast as possible (lossless)
  std::string output_log;           // candump log of the published frames; empty: none
  std::string json_path;            // at exit: events, ROM and diagnostics as `driveline analyze --json`
  // At exit: the run report of `driveline analyze --report` (tools/driveline/report). Costs the
  // processing thread, per event, the report's curve fits and their allocations; empty: none.
  std::string report_path;
  bool persist = true;  // false: neither load nor write the state file
  // Test hooks, called on the processing thread right before its loop and right after it (an
  // allocation-counting test arms itself there).
  std::function<void()> loop_started;
  std::function<void()> loop_ended;
  int slow_consumer_us = 0;  // test aid: the processing thread sleeps this long per batch (forces drops)
};

// When the ring is empty the processing thread parks on the input's doorbell (rt/doorbell.hpp):
// the reader rings it after each push, so a frame waits for a wake-up, not for a fixed sleep to
// end (a 250 us sleep, the loop before: p99.9 0.9-1.3 ms for 4.9 % of a core at 8000 frames/s;
// woken: 0.1 ms for 3.1-3.4 %, drivelined_bench). The wait is bounded so the loop's clock work (watchdog,
// health line, state file, stop and reload flags) runs when the bus is silent.
inline constexpr std::int64_t idle_timeout_ns = 10'000'000;

// Set from signal handlers (async-signal-safe: lock-free atomics only).
void request_stop() noexcept;
void request_reload() noexcept;
// Installs SIGTERM/SIGINT -> request_stop, SIGHUP -> request_reload.
void install_signal_handlers();

// Runs until the input ends (replay) or a stop is requested; returns the exit code (0 clean, 1 a
// runtime failure such as an unwritable output). Setup errors throw (the caller exits 2).
int run_daemon(const DaemonConfig& config, const RunOptions& options);

}  // namespace dl::daemon
