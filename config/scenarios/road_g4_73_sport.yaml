# The Sport 2WD condition of the road tests (Ch. 2.1): same procedure, the Sport torque
# calibration (faster ramps, no torque hang-up, quicker lock-up apply; Fig. 60).
name: road_g4_73_sport
duration_s: 60
gear: 4
calibration: sport
drive: 2wd
seed: 4731
procedure: {centre_speed_kph: 73, band_kph: 6, tip_in_pedal: 0.35, stab_pedal: 0.5, stab_s: 0.5}
