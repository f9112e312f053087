#!/usr/bin/env bash
# The main job on the bundled default: install, build, then process the bundled recording
# (a digital-twin mixed drive, data/recordings/mixed_drive.log.xz, encoded through dbc/vehicle.dbc).
# Until the daemon lands this checks the log, decodes it through the DBC and shows the twin's modes.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
cmake --preset default
cmake --build --preset default -j"$(nproc)" --target driveline_cli
bin=build/default/bin/driveline
rec=data/recordings/mixed_drive
out=build/demo
mkdir -p "$out"
xz -dc "$rec.log.xz" > "$out/mixed_drive.log"
"$bin" dbc check dbc/vehicle.dbc
"$bin" log check "$out/mixed_drive.log"
"$bin" decode --dbc dbc/vehicle.dbc --log "$out/mixed_drive.log" > "$out/mixed_drive.jsonl"
echo "decoded $(wc -l < "$out/mixed_drive.jsonl") frames to $out/mixed_drive.jsonl; the first three:"
head -3 "$out/mixed_drive.jsonl"
"$bin" modes --config config/vehicle.yaml
