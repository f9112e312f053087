# Table 2 road procedure: gear 6 (ratio 1.275) around 73 km/h, Normal calibration, 2WD.
# Coast to the centre speed, throttle stab (pedal pulse < 1 s), coast to centre - band, tip in
# to centre + band, tip out; repeated for the whole run (dissertation Fig. 3-4).
name: road_g6_73
duration_s: 60
gear: 6
calibration: normal
drive: 2wd
payload: false
seed: 673
procedure:
  centre_speed_kph: 73
  band_kph: 6
  tip_in_pedal: 0.35
  stab_pedal: 0.5
  stab_s: 0.5
