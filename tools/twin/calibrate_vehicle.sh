#!/bin/sh
# Regenerates config/vehicle.yaml: the twin's default vehicle, calibrated from the built-in
# parameter defaults (lib/twin/params.cpp) to the dissertation's Table 11 shuffle targets
# (TISS, Normal 2WD) and the Ch. 5.2 body/pitch mode targets (1.1, 11, 41 Hz).
#
# What is fitted, and why only this: the issue allows only the per-gear ratio and the
# transmission's per-gear stiffness and lash to vary between gears, so the per-gear transmission
# stiffness of gears 3-6 carries the gear-to-gear differences; the body-mount, powerplant-mount
# and axle wind-up stiffnesses place the three body modes. Every other parameter keeps its
# declared default.
#
# The coast/drive asymmetry is set, not fitted. Table 11's TI and TO targets differ by -0.8 to
# +1.2 % (TO above TI in 5th), far less than the dissertation's own per-event scatter (10-25 %
# of the mean, Tables 5-6), so a ratio fitted to them says nothing about the vehicle and left
# TO only 0.2 % below TI. Instead differential.coast_stiffness_ratio = 0.63 (params.cpp): the
# ring-plane hypoid element lumps the mesh with the pinion's support, and coast loads the
# pinion's convex flank and its smaller tail bearing (drive loads the head bearing), so the
# coast path is markedly softer at the light coast torques of a tip-out. In this driveline the
# hypoid is ~10 % of the shuffle compliance, so 0.63 puts TO 2.7-3.1 % below TI in gears 3-6
# (the dissertation's AME model had TO 2.5-6 % below TI). The fit then splits each gear's TI
# and TO targets about evenly: the worst of the eight is 5th TO at about -2 %.
#
# The linearisation includes the lock-up damper's friction at its small-amplitude (Dahl)
# tangent when damper_hysteresis is on (lib/twin/modal.cpp), so the fit is of the vehicle the
# simulator integrates.
#
# usage: tools/twin/calibrate_vehicle.sh [path/to/driveline]   (default build/default/bin/driveline)
set -eu
here=$(cd "$(dirname "$0")/../.." && pwd)
tool=${1:-$here/build/default/bin/driveline}
"$tool" calibrate --out "$here/config/vehicle.yaml" \
  --fit 'transmission.stiffness_nm_per_deg[3]' 'transmission.stiffness_nm_per_deg[4]' \
        'transmission.stiffness_nm_per_deg[5]' 'transmission.stiffness_nm_per_deg[6]' \
        body.mount_stiffness_n_per_m powerplant.mount_stiffness_nm_per_rad axle.windup_stiffness_nm_per_rad \
  --target 3:ti:3.42 4:ti:4.34 5:ti:4.90 6:ti:5.51 \
           3:to:3.38 4:to:4.33 5:to:4.94 6:to:5.49 \
           body:1.1 pp_pitch:11 diff_pitch:41
