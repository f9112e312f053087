# Table 2 road procedure: gear 4 (ratio 1.769) around 56 km/h, Normal calibration, 2WD.
# Coast to the centre speed, throttle stab (pedal pulse < 1 s), coast to centre - band, tip in
# to centre + band, tip out; repeated for the whole run (dissertation Fig. 3-4).
name: road_g4_56
duration_s: 60
gear: 4
calibration: normal
drive: 2wd
payload: false
seed: 456
procedure:
  centre_speed_kph: 56
  band_kph: 6
  tip_in_pedal: 0.35
  stab_pedal: 0.5
  stab_s: 0.5
