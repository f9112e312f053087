# driveline analyze / drivelined: the analysis pipeline's configuration for the twin pickup
# (dbc/vehicle.dbc). Channel map contract: `channel: {message: <BO_ name>, signal: <SG_ name>}`,
# optional `scale` / `offset` (channel = scale * physical + offset; without them a known unit
# mismatch such as m/s^2 -> g is converted). Optional channels may be left out. Every tunable is
# declared once in lib/pipeline/pipeline_config.cpp (range, unit, meaning; the default is the
# library's); `driveline analyze --print-config FILE` writes them all with their values.

dbc: ../dbc/vehicle.dbc  # relative to this file

# The analysed vehicle: the twin pickup's values (config/vehicle.yaml). Every field but
# reverse_ratio is required; nothing comes from the twin's file.
vehicle:
  gear_ratios: [4.696, 2.985, 2.146, 1.769, 1.52, 1.275, 1, 0.854, 0.689, 0.636]  # TIS/TOS, gears 1..10 (Eq. 2-5)
  final_drive: 3.55            # ring gear / pinion
  tire_rolling_radius_m: 0.4   # m, TOSSd (Eq. 21)

channels:
  pedal_pct: {message: ECM_Pedal, signal: AccelPedalPosition}
  engine_torque_nm: {message: ECM_EngineSpeedTorque, signal: EngineTorqueRequest}  # the "requested" CAN torque (Fig. 23-24)
  engine_speed_rpm: {message: ECM_EngineSpeedTorque, signal: EngineSpeed}
  tiss_rpm: {message: TCM_ShaftSpeeds, signal: TransInputSpeed}
  toss_rpm: {message: TCM_ShaftSpeeds, signal: TransOutputSpeed}
  diff_speed_rpm: {message: DAQ_DiffSpeedPropTorque, signal: DiffSpeed}
  wheel_rl_rpm: {message: ABS_WheelSpeeds, signal: WheelSpeedRL}
  wheel_rr_rpm: {message: ABS_WheelSpeeds, signal: WheelSpeedRR}
  # the "measured" torque; its DAQ's first-order 40 Hz low-pass lags it by 1 / (2 pi 40 Hz) = 4 ms
  # (config/vehicle.yaml sensors.prop_torque_bandwidth_hz). The speeds above need no latency_s: a
  # tone-wheel speed is taken as half a message cycle late (5 ms here) unless its binding says so.
  prop_torque_nm: {message: DAQ_DiffSpeedPropTorque, signal: PropShaftTorque, latency_s: 0.004}
  gear: {message: TCM_Status, signal: GearEngaged}
  tcc_locked: {message: TCM_Status, signal: TccState}  # 0 open, 1 slipping, 2 locked
  seat_accel_x_g: {message: DAQ_SeatTrackAccel, signal: SeatTrackAccelX}  # m/s^2 in the DBC, converted to g
  vehicle_speed_kph: {message: ABS_VehicleSpeed, signal: VehicleSpeed}
  drive_mode: {message: TCM_Status, signal: DriveMode}

grid:
  rate_hz: 500  # Hz, [50, 5000] analysis grid every channel is resampled onto

detector:
  pedal_on_pct: 5   # %, [0.1, 90] Eq. 8 threshold: a TI when the pedal rises above it
  pedal_off_pct: 4  # %, [0, 90] a TO when it falls below it (hysteresis)
  sb_max_s: 1       # s, [0.05, 5] a TI followed by a TO within this is one throttle stab

alignment:  # a check of the declared latencies from the data: reported, never applied (README)
  estimate_lag: false  # off: on the twin it reads -4.4 ms with the latencies right
  warn_margin_s: 0.002  # s, [0, 0.1] warn when its 95 % interval clears 0 by more than this

shuffle:
  method: pencil  # peaks (the dissertation's decfit) | pencil (matrix pencil + refinement)
  signal: auto    # auto (per event the best fit of tis, prop_torque, engine when locked) | tis | tos | diff | prop_torque | engine

vdv:
  window_s: 1.5         # s, [0.1, 60] VDV window (Eq. 20)
  overlap: 0.75         # 1, [0, 0.99] fraction of a window shared with the next
  form: product_eq22    # product_eq22 (Eq. 22, default) | geometric_mean_code (the dissertation's code)
