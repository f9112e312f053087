# Table 2 road procedure in gear 3 around 56 km/h (the same drive and seed as road_g3_56.yaml),
# measured with rough but ordinary production sensors instead of the twin's default ones: the
# ring-gear and wheel speeds are a plain count of tone-wheel edges over their 10 ms message cycle
# (quantised to one tooth per cycle, half a cycle late): the 40-tooth ring-gear pickup sees
# ~2.5-4 teeth per reading. TIS and TOS are period-measured as a TCM does for shift control
# (counting 36 TIS teeth over 10 ms would quantise it by 167 rpm, four times the shuffle's
# amplitude). Every analysed wheel has a 1 % rms tooth-edge error pattern (a tooth's width errs by
# ~1.4 %). Engine speed stays edge-timed (the ECM times every crank edge) and the prop-shaft strain
# bridge is read without a filter. The sensors block is the same in every
# rough_g*.yaml (tests/twin/test_sensors.cpp checks it).
name: rough_g3_56
duration_s: 140
gear: 3
calibration: normal
drive: 2wd
payload: false
seed: 356
procedure:
  centre_speed_kph: 56
  band_kph: 6
  tip_in_pedal: 0.35
  stab_pedal: 0.5
  stab_s: 0.5
overrides:
  sensors:
    engine_teeth: 132
    tis_teeth: 36
    tos_teeth: 48
    diff_teeth: 40
    wheel_teeth: 50
    tis_pitch_error_rms: 0.01
    tos_pitch_error_rms: 0.01
    diff_pitch_error_rms: 0.01
    wheel_pitch_error_rms: 0.01
    speed_method: count_per_cycle
    engine_speed_method: edge_timed  # the ECM times every crank edge (it needs the angle)
    tis_speed_method: edge_timed  # the TCM period-measures its shaft speeds
    tos_speed_method: edge_timed
    prop_torque_bandwidth_hz: 0
