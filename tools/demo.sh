#!/usr/bin/env bash
# The main job on the bundled default: install, build, then process the bundled recording
# (a digital-twin mixed drive, data/recordings/mixed_drive.log.xz, encoded through dbc/vehicle.dbc).
# Until the daemon lands this checks the log, runs the daemon's analysis pipeline over it
# (driveline analyze: events, shuffle, lash, VDV/TWVDV, ROM per gear) and shows the twin's modes.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
cmake --preset default
cmake --build --preset default -j"$(nproc)" --target driveline_cli
bin=build/default/bin/driveline
rec=data/recordings/mixed_drive
out=build/demo
mkdir -p "$out"
"$bin" dbc check dbc/vehicle.dbc
"$bin" log check "$rec.log.xz"
"$bin" analyze --config config/analyzer.yaml --log "$rec.log.xz" --json "$out/mixed_drive.analysis.json"
echo "analysis JSON: $out/mixed_drive.analysis.json (truth: $rec.truth.json)"
"$bin" modes --config config/vehicle.yaml
