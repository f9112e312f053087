#!/bin/sh
# Makes more seeds of the rough-sensor set on the fly (data/recordings/rough_g* is seed 356, 473,
# 573, 688): for each rough_g*.yaml and each seed 1..N, OUT/<scenario>_s<seed>.log and its truth.
# A seed changes only the sensors (tooth patterns, noise, bus phases and jitter): the drive, the
# events and the truth are those of the bundled recording. About 0.3 s per run in the default build.
#
# usage: tools/twin/rough_seeds.sh OUT-DIR [N=5] [path/to/driveline]
set -eu
here=$(cd "$(dirname "$0")/../.." && pwd)
out=${1:?usage: rough_seeds.sh OUT-DIR [N] [driveline]}
n=${2:-5}
tool=${3:-$here/build/default/bin/driveline}
mkdir -p "$out"
for sc in "$here"/config/scenarios/rough_g*.yaml; do
  name=$(basename "$sc" .yaml)
  seed=1
  while [ "$seed" -le "$n" ]; do
    "$tool" sim --config "$here/config/vehicle.yaml" --scenario "$sc" --dbc "$here/dbc/vehicle.dbc" --seed "$seed" \
      --out "$out/${name}_s$seed.log" --truth "$out/${name}_s$seed.truth.json"
    seed=$((seed + 1))
  done
done
