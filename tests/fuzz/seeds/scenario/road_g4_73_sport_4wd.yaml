# The 4WD Sport condition: the transfer case locks the front axle in (front prop shaft, front
# differential and its lash); the shuffle frequency rises (Fig. 63).
name: road_g4_73_sport_4wd
duration_s: 60
gear: 4
calibration: sport
drive: 4wd
seed: 4732
procedure: {centre_speed_kph: 73, band_kph: 6, tip_in_pedal: 0.35, stab_pedal: 0.5, stab_s: 0.5}
