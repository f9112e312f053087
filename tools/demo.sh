#!/usr/bin/env bash
# The main job on the bundled default: install, build, then run the daemon, drivelined, replaying
# the bundled twin recordings (the road set, gears 3-6, then the mixed drive with its gear
# changes; data/recordings/*.log.xz, encoded through dbc/vehicle.dbc) at ten times the recorded
# pace, as it would run on a logger: its live log (one line per event, per ROM figure published
# or withheld, health), the ROM frames it publishes (dbc/drivelined_rom.dbc, CRC + counter) into
# a candump log, then what a controller decodes from them, against the twin's truth.
# The build prints one status line; its log goes to build/demo/build.log.
set -euo pipefail
cd "$(dirname "$0")/.."
out=build/demo
mkdir -p "$out"
bash tools/setup.sh > "$out/setup.log" 2>&1 || { echo "set-up failed; see $out/setup.log"; tail -20 "$out/setup.log"; exit 1; }
start=$(date +%s)
if { cmake --preset default && cmake --build --preset default -j"$(nproc)" --target drivelined driveline_cli; } > "$out/build.log" 2>&1; then
  echo "build: drivelined and driveline ready in $(( $(date +%s) - start )) s (log: $out/build.log)"
else
  echo "build failed; the end of $out/build.log:"; tail -30 "$out/build.log"; exit 1
fi
bin=build/default/bin
rec=data/recordings
logs=("$rec/road_g3_56.log.xz" "$rec/road_g4_73.log.xz" "$rec/road_g5_73.log.xz" "$rec/road_g6_88.log.xz" "$rec/mixed_drive.log.xz")
rm -f "$out/drivelined.state"
echo
echo "== drivelined replaying the road set and the mixed drive (310 s of driving) at 10x: its live log"
"$bin/drivelined" --config config/drivelined.yaml --replay "${logs[@]}" --rate 10 \
  --state "$out/drivelined.state" --output-log "$out/rom_frames.log" --json "$out/drivelined.json"
cat <<'LEGEND'

legend: event lines: TI tip-in, TO tip-out, SB throttle stab; peak and ramp of the prop-shaft torque;
tcc: lock-up clutch in the event, decay: during the free decay (files the shuffle under the locked or
open ROM row); shuffle f and zeta of the decay fit; lash at the TIS plane with its uncertainty; vdv:
ISO 2631 vibration dose (m/s^1.75); pp: seat acceleration peak-to-peak. "publish" lines: a ROM figure
sent (it changed, with its 95 % interval and event count); "withheld": why a figure is not sent yet
(too few events, interval too wide). The ROM table at the end is the store's, published or not.
LEGEND
echo
echo "== what the anti-jerk controller receives: driveline rom decode over the published frames"
"$bin/driveline" rom decode --dbc dbc/drivelined_rom.dbc --log "$out/rom_frames.log" --json "$out/rom_table.json"
echo
/usr/bin/python3 tools/demo/published_vs_truth.py "$out/rom_table.json" "$rec"/road_g*.truth.json
echo
echo "published frames: $out/rom_frames.log; decoded table: $out/rom_table.json; analysis: $out/drivelined.json"
echo "state the next run starts from: $out/drivelined.state"
