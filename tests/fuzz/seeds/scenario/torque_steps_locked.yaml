# Engine-torque steps (no pedal map) with the lock-up held locked and the damper friction off,
# the conditions of the linearisation: a clean case for checking shuffle estimators against the
# modal truth. Shows scenario overrides of vehicle effects and parameters.
name: torque_steps_locked
duration_s: 40
gear: 4
start_speed_kph: 60
seed: 11
profile:
  type: torque
  t_s:   [0, 3, 3.01, 9, 9.01, 15, 15.01, 21, 21.01, 27, 27.01, 33, 33.01, 40]
  value: [-40, -40, 150, 150, -40, -40, 200, 200, -40, -40, 120, 120, -40, -40]
overrides:
  effects: {tc_slip: false, damper_hysteresis: false}
  calibration:
    normal: {rise_rate_nm_per_s: 3000}
