# Digital-twin vehicle. Written by `driveline calibrate`; fitted: transmission.stiffness_nm_per_deg[3] transmission.stiffness_nm_per_deg[4] transmission.stiffness_nm_per_deg[5] transmission.stiffness_nm_per_deg[6] body.mount_stiffness_n_per_m powerplant.mount_stiffness_nm_per_rad axle.windup_stiffness_nm_per_rad
# Targets: 3:ti:3.42 4:ti:4.34 5:ti:4.90 6:ti:5.51 3:to:3.38 4:to:4.33 5:to:4.94 6:to:5.49 body:1.1 pp_pitch:11 diff_pitch:41
# Regenerate with tools/twin/calibrate_vehicle.sh; edit the script, not this file.

vehicle:
  name: "light-duty RWD pickup, 10-speed automatic (twin default)"  # label copied into truth files
  mass_kg: 2500  # kg, [1500, 4500] curb mass including the body, excluding payload
  road_load_f0_n: 178  # N, [0, 1500] road load F0 (Eq. 1), full-size pickup coast-down
  road_load_f1_n_per_mps: 4  # N/(m/s), [0, 60] road load F1 (Eq. 1)
  road_load_f2_n_per_mps2: 0.78  # N/(m/s)^2, [0, 3] road load F2 (Eq. 1)

engine:
  inertia_kgm2: 0.36  # kg m^2, [0.25, 0.4] engine + flexplate + converter cover and pump
  max_torque:  # full-pedal torque map vs engine speed
    rpm: [700, 1000, 1500, 2000, 2500, 3000, 3500, 4000, 4500, 5000, 5500, 6000]  # rpm
    nm: [250, 350, 520, 590, 610, 620, 630, 620, 600, 570, 530, 470]  # Nm
  drag_torque:  # closed-pedal (fuel cut) torque vs engine speed
    rpm: [700, 1500, 2500, 3500, 4500, 6000]  # rpm
    nm: [-20, -30, -40, -50, -62, -80]  # Nm
  torque_lag_s: 0.02  # s, [0, 0.3] first-order build-up of delivered torque (torque_delay)
  torque_delay_s: 0.03  # s, [0, 0.3] transport delay request->delivered, whole ECU ticks (torque_delay)
  can_torque_gain: 1.04  # 1, [0.8, 1.25] CAN-reported torque = gain * delivered + offset
  can_torque_offset_nm: 6  # Nm, [-60, 60] offset of the CAN-reported torque estimate
  can_torque_delay_s: 0.02  # s, [0, 0.3] age of the CAN-reported torque estimate
  can_torque_lag_s: 0.04  # s, [0, 0.5] smoothing of the CAN-reported torque estimate

ecu:
  period_s: 0.01  # s, [0.002, 0.05] torque-management task period

calibration:
  normal:
    lash_band_low_nm: -15  # Nm, [-200, 0] lower edge of the slow lash-ramp band
    lash_band_high_nm: 45  # Nm, [0, 300] upper edge of the slow lash-ramp band
    lash_rate_nm_per_s: 500  # Nm/s, [20, 5000] ramp rate through the lash band
    rise_rate_nm_per_s: 1800  # Nm/s, [50, 20000] rising ramp rate after lash
    fall_rate_nm_per_s: 1200  # Nm/s, [50, 20000] falling ramp rate outside the band
    hold_torque_nm: 330  # Nm, [0, 1000] rising ramp pauses here (Fig. 60 A)
    hold_time_s: 0.35  # s, [0, 3] length of that pause, 0 = none
    lockup_apply_time_s: 0.45  # s, [0.01, 5] lock-up capacity build-up time constant
  sport:
    lash_band_low_nm: -15  # Nm, [-200, 0] lower edge of the slow lash-ramp band
    lash_band_high_nm: 45  # Nm, [0, 300] upper edge of the slow lash-ramp band
    lash_rate_nm_per_s: 1100  # Nm/s, [20, 5000] ramp rate through the lash band
    rise_rate_nm_per_s: 4000  # Nm/s, [50, 20000] rising ramp rate after lash
    fall_rate_nm_per_s: 2500  # Nm/s, [50, 20000] falling ramp rate outside the band
    hold_torque_nm: 330  # Nm, [0, 1000] rising ramp pauses here
    hold_time_s: 0  # s, [0, 3] length of that pause, 0 = none (Sport drives through)
    lockup_apply_time_s: 0.15  # s, [0.01, 5] lock-up capacity build-up time constant

torque_converter:
  piston_inertia_kgm2: 0.02  # kg m^2, [0.005, 0.1] lock-up piston + damper input plates
  turbine_inertia_kgm2: 0.1  # kg m^2, [0.03, 0.25] turbine, input shaft and input-side gearbox parts (TIS plane)
  k_factor:  # capacity (K-factor) vs turbine/pump speed ratio; capacity 1/K^2 reaches 0 at ratio 1
    speed_ratio: [0, 0.3, 0.6, 0.8, 0.9, 0.95, 0.98]  # 1
    rpm_per_sqrt_nm: [110, 112, 120, 140, 180, 260, 450]  # rpm/sqrt(Nm)
  torque_ratio:  # turbine/pump torque ratio vs speed ratio
    speed_ratio: [0, 0.4, 0.85, 1]  # 1
    ratio: [2, 1.6, 1, 1]  # 1
  overrun_capacity_ratio: 0.6  # 1, [0.1, 2] capacity when the turbine drives the pump, relative
  damper:
    stage1_stiffness_nm_per_deg: 42.7  # Nm/deg, [12.7, 62.7] lock-up damper first stage (Table 13 range)
    stage1_angle_deg: 8  # deg, [1, 30] damper deflection where stage 2 begins
    stage2_stiffness_nm_per_deg: 90  # Nm/deg, [12.7, 300] lock-up damper second stage (Fig. 92)
    coast_stiffness_ratio: 1  # 1, [0.5, 1] coast-side / drive-side damper stiffness (stiffness_asymmetry)
    damping_beta_s: 0.003  # s, [0, 0.05] viscous damping = beta * stiffness
    hysteresis_torque_nm: 12  # Nm, [0, 150] half-height of the friction hysteresis loop (Fig. 92)
    hysteresis_stiffness_nm_per_deg: 60  # Nm/deg, [1, 1000] initial slope of the hysteresis friction (Dahl)
  lockup:
    capacity_max_nm: 1100  # Nm, [100, 3000] largest lock-up clutch capacity
    capacity_margin: 1.2  # 1, [1, 3] commanded capacity / |requested torque| when locked
    capacity_min_nm: 40  # Nm, [0, 500] capacity floor while lock-up is scheduled
    kinetic_ratio: 0.9  # 1, [0.5, 1] slipping / static friction capacity
    min_gear: 2  # gear, [1, 10] lock-up scheduled from this gear up
    min_speed_kph: 25  # km/h, [0, 150] lock-up scheduled above this vehicle speed

transmission:
  ratios: [4.696, 2.985, 2.146, 1.769, 1.52, 1.275, 1, 0.854, 0.689, 0.636]  # 1, each in [0.3, 8] gear ratios 1..10
  stiffness_nm_per_deg: [150, 150, 17.324415118129334, 99.64509802101313, 119.04458863689138, 72.99096854058547, 150, 150, 150, 150]  # Nm/deg, each in [5, 1500] equivalent torsional stiffness per gear, TIS plane
  lash_deg: [7, 4.6, 3.3, 2.7, 2.3, 1.95, 1.5, 1.3, 1.05, 0.95]  # deg, each in [0, 30] gear-train lash per gear, TIS plane
  damping_ratio: 0.1  # 1, [0, 1] damping ratio of the gear train's local mode (in contact)
  output_inertia_kgm2: 0.04  # kg m^2, [0.02, 0.08] output shaft and output-side parts (TOS plane)
  input_drag_nms_per_rad: 0.02  # Nm s/rad, [0, 0.5] spin loss on the input side
  output_drag_nms_per_rad: 0.01  # Nm s/rad, [0, 0.5] spin loss on the output side

prop_shaft:
  inertia_kgm2: 0.035  # kg m^2, [0.02, 0.05] propeller shaft with pinion
  stiffness_nm_per_rad: 25000  # Nm/rad, [5000, 1e+05] torsional stiffness of the shaft
  spline_lash_deg: 1.5  # deg, [0, 10] slip-yoke spline lash
  damping_ratio: 0.1  # 1, [0, 1] damping ratio of the prop shaft's local mode (also the 4WD chain)
  drag_nms_per_rad: 0.005  # Nm s/rad, [0, 0.5] bearing and seal drag

differential:
  ratio: 3.55  # 1, [2.5, 5] final drive ratio
  ring_inertia_kgm2: 0.15  # kg m^2, [0.05, 0.5] ring gear, carrier, side gears (axle plane)
  stiffness_nm_per_rad: 125000  # Nm/rad, [20000, 1e+06] hypoid mesh + pinion drive-side stiffness, ring plane
  coast_stiffness_ratio: 0.63  # 1, [0.5, 1] coast-side / drive-side hypoid mesh + pinion support stiffness (stiffness_asymmetry)
  lash_deg: 1  # deg, [0, 5] ring-pinion and side-gear lash, ring plane
  damping_ratio: 0.1  # 1, [0, 1] damping ratio of the mesh's local mode (also the front axle)

half_shaft:
  stiffness_nm_per_rad: 12000  # Nm/rad, [6000, 25000] each rear half shaft
  damping_ratio: 0.1  # 1, [0, 1] damping ratio of the half shaft's local mode (also the front pair)

wheel:
  inertia_kgm2: 1.6  # kg m^2, [1.2, 2] each wheel + tire + hub + rotor

tire:
  rolling_radius_m: 0.4  # m, [0.3, 0.5] effective rolling radius
  slip_stiffness_n: 160000  # N, [30000, 5e+05] longitudinal slip stiffness per tire (force per unit slip)
  carcass_stiffness_n_per_m: 4e+05  # N/m, [50000, 2e+06] longitudinal carcass stiffness per tire
  carcass_damping_ns_per_m: 300  # N s/m, [0, 10000] carcass damping per tire
  min_speed_mps: 1  # m/s, [0.1, 5] speed floor of the slip-damping law
  belt_inertia_fraction: 0  # 1, [0, 0.8] model form: share of each rear wheel's inertia in the tire belt, turning on the sidewall (rigid-ring tire); 0: wheel and tire one inertia
  sidewall_stiffness_nm_per_rad: 80000  # Nm/rad, [10000, 1e+06] torsional stiffness rim to belt per tire (with belt_inertia_fraction > 0)
  sidewall_damping_ratio: 0.05  # 1, [0, 1] damping ratio of the rim-belt local mode (with belt_inertia_fraction > 0)

body:
  mass_kg: 900  # kg, [200, 2000] cab and bed on the body mounts (part of vehicle.mass_kg)
  mount_stiffness_n_per_m: 29868.397517936904  # N/m, [1000, 1e+06] longitudinal body-on-frame stiffness (~1.1 Hz mode)
  mount_damping_ns_per_m: 1500  # N s/m, [0, 50000] longitudinal body-on-frame damping

axle:
  pitch_inertia_kgm2: 6  # kg m^2, [1, 40] rear axle housing about the axle (differential pitch)
  windup_stiffness_nm_per_rad: 421103.4313169356  # Nm/rad, [10000, 5e+06] leaf-spring wind-up (~41 Hz mode)
  windup_damping_nms_per_rad: 300  # Nm s/rad, [0, 20000] wind-up damping
  lever_arm_m: 0.3  # m, [0.05, 1] pitch centre to suspension plane (Eq. 12)

powerplant:
  pitch_inertia_kgm2: 30  # kg m^2, [5, 100] engine + transmission about the pitch axis
  mount_stiffness_nm_per_rad: 143550.755995893  # Nm/rad, [1000, 2e+06] mount pitch stiffness (~11 Hz mode)
  mount_damping_nms_per_rad: 400  # Nm s/rad, [0, 20000] mount pitch damping
  lever_arm_m: 0.35  # m, [0.05, 1.5] output spline to upper mount (Eq. 13 l_Trns)
  nose_lever_ratio: 0.5  # 1, [0, 5] l_Tnose / l_Dnose of Eq. 13

payload:
  mass_kg: 225  # kg, [0, 1500] bed payload (payload_mass)

awd:
  chain_lash_deg: 0.8  # deg, [0, 5] transfer-case chain and front spline lash, front prop plane
  chain_stiffness_nm_per_rad: 4000  # Nm/rad, [2000, 2e+05] chain + front prop shaft, front prop plane
  front_prop_inertia_kgm2: 0.02  # kg m^2, [0.005, 0.1] front prop shaft and pinion
  front_diff_ratio: 3.55  # 1, [2.5, 5] front final drive ratio
  front_ring_inertia_kgm2: 0.08  # kg m^2, [0.02, 0.5] front ring gear and carrier
  front_diff_stiffness_nm_per_rad: 1e+05  # Nm/rad, [20000, 1e+06] front hypoid drive-side stiffness, ring plane
  front_diff_lash_deg: 1  # deg, [0, 5] front differential lash, ring plane
  front_half_shaft_stiffness_nm_per_rad: 6000  # Nm/rad, [4000, 25000] each front CV half shaft
  front_wheel_inertia_kgm2: 1.6  # kg m^2, [1.2, 2] each front wheel + tire

sensors:
  engine_teeth: 132  # teeth, [8, 400] flexplate ring gear seen by the engine-speed pickup
  tis_teeth: 36  # teeth, [8, 400] transmission input speed tone wheel
  tos_teeth: 48  # teeth, [8, 400] transmission output speed tone wheel
  diff_teeth: 40  # teeth, [8, 400] differential (ring gear) pickup
  wheel_teeth: 50  # teeth, [8, 400] ABS tone rings
  engine_pitch_error_rms: 5e-04  # 1, [0, 0.05] rms tooth-edge position error, fraction of the pitch (a fixed, seeded pattern)
  tis_pitch_error_rms: 5e-04  # 1, [0, 0.05] rms tooth-edge position error, fraction of the pitch (a fixed, seeded pattern)
  tos_pitch_error_rms: 5e-04  # 1, [0, 0.05] rms tooth-edge position error, fraction of the pitch (a fixed, seeded pattern)
  diff_pitch_error_rms: 5e-04  # 1, [0, 0.05] rms tooth-edge position error, fraction of the pitch (a fixed, seeded pattern)
  wheel_pitch_error_rms: 5e-04  # 1, [0, 0.05] rms tooth-edge position error, fraction of the pitch (a fixed, seeded pattern)
  speed_method: edge_timed  # edge_timed: edges x pitch / time between last edges; count_per_cycle: edges in the cycle x pitch / cycle time
  engine_speed_method: inherit  # this wheel's speed method; inherit: sensors.speed_method
  tis_speed_method: inherit  # this wheel's speed method; inherit: sensors.speed_method
  tos_speed_method: inherit  # this wheel's speed method; inherit: sensors.speed_method
  diff_speed_method: inherit  # this wheel's speed method; inherit: sensors.speed_method
  wheel_speed_method: inherit  # this wheel's speed method; inherit: sensors.speed_method
  timer_resolution_s: 1e-06  # s, [1e-08, 1e-04] edge time-stamp resolution of the speed inputs
  prop_torque_noise_nm: 4  # Nm, [0, 100] rms noise of the prop-shaft strain bridge
  prop_torque_bandwidth_hz: 40  # Hz, [0, 1000] strain-bridge telemetry low-pass (first order); 0 = instant, sampled when sent
  prop_torque_resolution_nm: 0.5  # Nm, [0.01, 20] strain-bridge resolution
  seat_accel_noise_mps2: 0.03  # m/s^2, [0, 2] rms noise of the seat-track accelerometer (incl. road input)
  seat_accel_bandwidth_hz: 100  # Hz, [1, 1000] accelerometer anti-alias low-pass (first order)
  seat_accel_resolution_mps2: 0.005  # m/s^2, [1e-04, 0.5] accelerometer resolution
  long_accel_noise_mps2: 0.02  # m/s^2, [0, 2] rms noise of the ABS longitudinal accel
  long_accel_resolution_mps2: 0  # m/s^2, [0, 0.5] ABS longitudinal accel resolution; 0 = only the DBC signal's factor
  pedal_resolution_pct: 0.4  # %, [0.01, 5] pedal position resolution
  bus_latency_s: 0  # s, [0, 0.05] fixed delay from a message's cycle slot (when it samples) to its transmission
  bus_jitter_s: 2e-04  # s, [0, 0.002] largest transmit delay of a frame after its cycle slot
  messages: {}  # per DBC message name: {cycle_s, latency_s, jitter_s}, each optional (default: DBC cycle, bus_latency_s, bus_jitter_s)

linearisation:
  speed_kph: 72  # km/h, [10, 200] vehicle speed of the modal linearisation
  drive_torque_nm: 150  # Nm, [5, 800] engine torque of the drive-contact (TI) point
  coast_torque_nm: -40  # Nm, [-300, -1] engine torque of the coast-contact (TO) point

integration:
  step_s: 5e-04  # s, [1e-05, 0.002] fixed RK4 step

effects:
  stiffness_asymmetry: true  # drive/coast contact stiffness differ
  lash: true  # backlash gaps
  tc_slip: true  # lock-up clutch may slip or open
  damper_hysteresis: true  # lock-up damper friction hysteresis
  body_coupling: true  # body-on-frame mode and pitch reactions
  road_grade: true  # scenario grade profile
  torque_delay: true  # engine torque delay and lag
  payload_mass: false  # payload in the bed
  awd_split: false  # 4WD engaged
  tire_slip: true  # tire longitudinal slip
