#!/usr/bin/env bash
# The main job on the bundled default: install, build, then process the bundled recording
# (a digital-twin mixed drive, data/recordings/mixed_drive.log.xz, encoded through dbc/vehicle.dbc).
# Until the daemon lands this runs the daemon's analysis pipeline over it (driveline analyze:
# events, shuffle, lash, VDV/TWVDV, ROM per gear), compares the ROM with the twin's truth and shows
# the twin's modes. The build prints one status line; its log goes to build/demo/build.log.
set -euo pipefail
cd "$(dirname "$0")/.."
out=build/demo
mkdir -p "$out"
bash tools/setup.sh > "$out/setup.log" 2>&1 || { echo "set-up failed; see $out/setup.log"; tail -20 "$out/setup.log"; exit 1; }
start=$(date +%s)
if { cmake --preset default && cmake --build --preset default -j"$(nproc)" --target driveline_cli; } > "$out/build.log" 2>&1; then
  echo "build: driveline ready in $(( $(date +%s) - start )) s (log: $out/build.log)"
else
  echo "build failed; the end of $out/build.log:"; tail -30 "$out/build.log"; exit 1
fi
bin=build/default/bin/driveline
rec=data/recordings/mixed_drive
echo
echo "== $rec.log.xz: the twin pickup's mixed drive (gears 3-6, TI / TO / stab in each), analysed"
"$bin" analyze --config config/analyzer.yaml --log "$rec.log.xz" --json "$out/mixed_drive.analysis.json"
cat <<'LEGEND'

legend: typ TI tip-in, TO tip-out, SB throttle stab (a TI with its TO within 1 s); ramp and peak:
prop-shaft torque; slip: lock-up slip factor (Eq. 10, rpm s); tcc: lock-up clutch in the event;
decay: the clutch during the free decay, which files the shuffle under the locked or open ROM row;
pp_rpm / pp_g: peak-to-peak shuffle of TIS and seat acceleration (1-12 Hz band); lash: crossings
of the lash zone, impact: where the last one landed; f_Hz, zeta: the shuffle fit; vdv: ISO 2631
vibration dose, m/s^1.75. In the ROM table [95 %] is the 95 % interval of the figure over its n events
(a figure whose interval is too wide is shown as not converged, -, with its interval).
LEGEND
echo
/usr/bin/python3 tools/demo/rom_vs_truth.py "$out/mixed_drive.analysis.json" "$rec.truth.json"
echo
echo "analysis JSON: $out/mixed_drive.analysis.json"
echo
echo "== the twin's linearised modes per gear (driveline modes)"
"$bin" modes --config config/vehicle.yaml
