// commands.hpp — the `driveline` tool's sub-command groups. Each cmd_*.cpp defines one
// register_* function that adds its sub-commands (and their callbacks) to the app.
#pragma once

#include <CLI/CLI.hpp>

namespace dl::cli {

void register_log_commands(CLI::App& app);      // cmd_log.cpp: log check / log convert
void register_dbc_commands(CLI::App& app);      // cmd_dbc.cpp: dbc check
void register_decode_commands(CLI::App& app);   // cmd_decode.cpp: decode
void register_twin_commands(CLI::App& app);     // cmd_twin.cpp: modes / calibrate (digital twin)
void register_analyze_commands(CLI::App& app);  // cmd_analyze.cpp: analyze (the pipeline over a log)
void register_sweep_commands(CLI::App& app);    // cmd_sweep.cpp: sweep (twin parameter perturbation, Tables 12-13)
void register_rom_commands(CLI::App& app);      // cmd_rom.cpp: rom decode (what the controller receives)
void register_explain_commands(CLI::App& app);  // cmd_explain.cpp: explain (partial: the twin replay's residuals)

// Exit codes shared by all sub-commands.
inline constexpr int exit_ok = 0;
inline constexpr int exit_failed = 1;  // the input was read but did not pass (parse errors, ...)
inline constexpr int exit_usage = 2;   // bad arguments or unreadable files

}  // namespace dl::cli
