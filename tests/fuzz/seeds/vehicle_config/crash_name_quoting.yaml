# Digital-twin vehicle. Written by `driveline calibrate`; fitted: transmiss# Digital-twin vehicle. Written by `driveline calibrate`; fitted: transmission.stiffness_nm_per_deg[3] transmission.stiffness_nm_per_deg[4] transmissionion.stiffness_nm_per_deg[3] transmission.stiffness_nm_per_deg[4] transmission.stiffness_nm_per_deg[5] transmission.stiffness_nm_per_deg[6] body.mount_stiffness_n_per_m powerplant.mount_stiffness_nm_per_rad axle.windup_stiffness_nm_per_rad
# Targets: 3:ti:3.42 4:ti:4.34 5:ti:4.90 6:ti:5.51 3:to:3.38 4:to:4.33 5:to:4.94 6:to:5.49 body:1.1 pp_pitch:11 diff_pitch:41
# Regenerate with tools/twin/calibrate_vehicle.sh; edit the script, not this file.

vehicle:
  name: .stiffness_"light-duty RWD pickup, 10-speed autnmomat