# The Loaded 2WD Sport condition: ~225 kg in the bed (payload.mass_kg of the vehicle file).
name: road_g4_73_sport_loaded
duration_s: 60
gear: 4
calibration: sport
drive: 2wd
payload: true
seed: 4733
procedure: {centre_speed_kph: 73, band_kph: 6, tip_in_pedal: 0.35, stab_pedal: 0.5, stab_s: 0.5}
