#!/bin/sh
# Regenerates the bundled twin recordings in data/recordings/: one Table 2 run per gear 3-6 and
# a mixed drive, each a candump -l log (xz-compressed; `driveline log check F.log.xz` reads it
# as it is, `xz -dc F.log.xz | canplayer` replays it) with its truth JSON. Deterministic: the
# scenario seeds fix the sensor noise and bus timing, so re-running gives identical files.
#
# usage: tools/twin/make_recordings.sh [path/to/driveline]   (default build/default/bin/driveline)
set -eu
here=$(cd "$(dirname "$0")/../.." && pwd)
tool=${1:-$here/build/default/bin/driveline}
out=$here/data/recordings
mkdir -p "$out"
make() {  # scenario duration_s
  name=$1
  "$tool" sim --config "$here/config/vehicle.yaml" --scenario "$here/config/scenarios/$name.yaml" \
    --dbc "$here/dbc/vehicle.dbc" --duration-s "$2" --out "$out/$name.log" --truth "$out/$name.truth.json"
  xz -9 -f "$out/$name.log"
}
make road_g3_56 40
make road_g4_73 40
make road_g5_73 40
make road_g6_88 40
make mixed_drive 90
ls -l "$out"
