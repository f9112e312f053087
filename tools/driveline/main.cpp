// driveline — the command-line front end of the drivelined library.
#include <cstdio>
#include <exception>

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"driveline: CAN, DBC, digital-twin and shuffle/clunk analysis tools"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "driveline 0.1.0");
  dl::cli::register_log_commands(app);
  dl::cli::register_dbc_commands(app);
  dl::cli::register_decode_commands(app);
  dl::cli::register_twin_commands(app);
  dl::cli::register_analyze_commands(app);
  dl::cli::register_sweep_commands(app);
  dl::cli::register_rom_commands(app);
  dl::cli::register_explain_commands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // CLI11's own codes (105, 106, ...) are not ours: every argument error is a usage error.
    const int rc = app.exit(e);
    if (rc == dl::cli::exit_ok || dynamic_cast<const CLI::RuntimeError*>(&e) != nullptr) return rc;
    return dl::cli::exit_usage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "driveline: error: %s\n", e.what());
    return dl::cli::exit_usage;
  }
  return dl::cli::exit_ok;
}
