#!/usr/bin/env bash
# The explain speed figure of the README (issue 10: a 60 s recording with the full library, < 60 s
# on 2 cores), made reproducible: the twin drives road_g4_73 for 60 s with config/vehicle.yaml, and
# `driveline explain` reads it with the seven effects the search can find switched off in its
# vehicle file, so every candidate of the library is searched. Prints the CPU, the wall and CPU
# time, the replay count and, as the reference a figure can be compared with on another machine,
# one `driveline analyze` of the same recording (a replay costs about as much).
#   tools/explain/bench_explain.sh [BUILD_DIR]     (default build/default; build/release is faster)
set -euo pipefail
cd "$(dirname "$0")/../.."
bin="${1:-build/default}/bin/driveline"
[[ -x "$bin" ]] || { echo "bench_explain: $bin not built" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$bin" sim --config config/vehicle.yaml --scenario config/scenarios/road_g4_73.yaml --duration-s 60 \
  --out "$work/road60.log" --truth "$work/road60.json"
sed -E 's/^(  (stiffness_asymmetry|lash|tc_slip|damper_hysteresis|body_coupling|torque_delay|tire_slip)): true/\1: false/' \
  config/vehicle.yaml > "$work/vehicle_none.yaml"
off='^  (stiffness_asymmetry|lash|tc_slip|damper_hysteresis|body_coupling|torque_delay|tire_slip): false'
[[ $(grep -cE "$off" "$work/vehicle_none.yaml") -eq 7 ]] ||
  { echo "bench_explain: could not switch the effects off in $work/vehicle_none.yaml" >&2; exit 1; }
# /usr/bin/time (Debian `time`) also gives the max RSS; bash's own `time` where it is absent.
timed() {
  local label=$1; shift
  if [[ -x /usr/bin/time ]]; then /usr/bin/time -f "$label: %e s wall, %U s CPU, %M KB max RSS" "$@"
  else TIMEFORMAT="$label: %R s wall, %U s CPU"; time "$@"; fi
}
echo "cpu: $(lscpu | sed -n 's/^Model name: *//p' | head -1), $(nproc) cores"
timed "analyze (reference)" "$bin" analyze --config config/analyzer.yaml --log "$work/road60.log" > /dev/null
timed explain "$bin" explain --vehicle "$work/vehicle_none.yaml" --analyzer config/analyzer.yaml \
  --log "$work/road60.log" -q --json "$work/explain.json" 2> >(grep -v 'replayed in' >&2)
/usr/bin/python3 -c '
import json, sys
d = json.load(open(sys.argv[1]))
print("replays: %d; found: %s" % (d["replays"], ", ".join(f["effect"] for f in d["findings"])))
' "$work/explain.json"
