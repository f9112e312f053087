#!/bin/sh
# Regenerates config/vehicle.yaml: the twin's default vehicle, calibrated from the built-in
# parameter defaults (lib/twin/params.cpp) to the dissertation's Table 11 shuffle targets
# (TISS, Normal 2WD) and the Ch. 5.2 body/pitch mode targets (1.1, 11, 41 Hz).
#
# What is fitted, and why only this: the issue allows only the per-gear ratio and the
# transmission's per-gear stiffness and lash to vary between gears, so the per-gear transmission
# stiffness of gears 3-6 carries the gear-to-gear differences; one differential coast/drive
# stiffness ratio carries the TI/TO shift; the body-mount, powerplant-mount and axle wind-up
# stiffnesses place the three body modes. Every other parameter keeps its declared default.
#
# usage: tools/twin/calibrate_vehicle.sh [path/to/driveline]   (default build/default/bin/driveline)
set -eu
here=$(cd "$(dirname "$0")/../.." && pwd)
tool=${1:-$here/build/default/bin/driveline}
"$tool" calibrate --out "$here/config/vehicle.yaml" \
  --fit 'transmission.stiffness_nm_per_deg[3]' 'transmission.stiffness_nm_per_deg[4]' \
        'transmission.stiffness_nm_per_deg[5]' 'transmission.stiffness_nm_per_deg[6]' \
        differential.coast_stiffness_ratio \
        body.mount_stiffness_n_per_m powerplant.mount_stiffness_nm_per_rad axle.windup_stiffness_nm_per_rad \
  --target 3:ti:3.42 4:ti:4.34 5:ti:4.90 6:ti:5.51 \
           3:to:3.38 4:to:4.33 5:to:4.94 6:to:5.49 \
           body:1.1 pp_pitch:11 diff_pitch:41
