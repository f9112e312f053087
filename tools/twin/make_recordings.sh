#!/bin/sh
# Regenerates the bundled twin recordings in data/recordings/: one Table 2 run per gear 3-6 and
# a mixed drive, each a candump -l log (xz-compressed; `driveline log check F.log.xz` reads it
# as it is, `xz -dc F.log.xz | canplayer` replays it) with its truth JSON. Deterministic: the
# scenario seeds fix the sensor noise and bus timing, so re-running gives identical files.
#
# The rough-sensor set (rough_g*): the same drives and seeds as road_g*, measured with counted ring-gear and wheel
# speeds, 1 % tooth errors and an unfiltered torque bridge (config/scenarios/rough_g*.yaml), each
# long enough for 11 tip-ins with their tip-outs (the scenario's own duration). Other seeds of
# the same set: `driveline sim --scenario config/scenarios/rough_g3_56.yaml --seed N ...`.
#
# usage: tools/twin/make_recordings.sh [path/to/driveline] [out-dir]
#        (default build/default/bin/driveline and data/recordings)
#        DRIVELINE_NO_XZ=1 leaves the logs uncompressed (tests/twin/bundled_recordings.sh compares
#        them with the bundled ones)
set -eu
here=$(cd "$(dirname "$0")/../.." && pwd)
tool=${1:-$here/build/default/bin/driveline}
out=${2:-$here/data/recordings}
mkdir -p "$out"
make() {  # scenario [duration_s] (default: the scenario's own)
  name=$1
  "$tool" sim --config "$here/config/vehicle.yaml" --scenario "$here/config/scenarios/$name.yaml" \
    --dbc "$here/dbc/vehicle.dbc" ${2:+--duration-s "$2"} --out "$out/$name.log" --truth "$out/$name.truth.json"
  [ "${DRIVELINE_NO_XZ:-0}" = 1 ] || xz -9 -f "$out/$name.log"
}
make road_g3_56 40
make road_g4_73 40
make road_g5_73 40
make road_g6_88 40
make mixed_drive 90
make rough_g3_56
make rough_g4_73
make rough_g5_73
make rough_g6_88
ls -l "$out"
