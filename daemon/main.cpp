// main.cpp — drivelined's command line; everything it runs lives in drivelined_core.
#include <cstdio>

#include <CLI/CLI.hpp>

int main(int argc, char** argv) {
  CLI::App app{"drivelined: real-time driveline shuffle and clunk analysis on a CAN bus, publishing ROM parameters"};
  app.set_version_flag("--version", "drivelined " DRIVELINED_VERSION);
  CLI11_PARSE(app, argc, argv);
  std::fprintf(stderr, "drivelined: nothing to run yet\n");
  return 2;
}
