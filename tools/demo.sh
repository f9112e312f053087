#!/usr/bin/env bash
# The main job on the bundled default: install, build, then process the bundled recording.
# (Until the daemon lands this reads and decodes the bundled log with the `driveline` tool.)
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
cmake --preset default
cmake --build --preset default -j"$(nproc)" --target driveline_cli
bin=build/default/bin/driveline
log=tests/fuzz/seeds/candump/savvycan-head.log
"$bin" log check "$log"
