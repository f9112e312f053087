# A mixed drive: pull away in 3rd, shift up through 4th, 5th and 6th with tip-ins, tip-outs and
# stabs in each gear, over a gentle hill (grade by distance).
name: mixed_drive
duration_s: 90
gear: 3
start_speed_kph: 45
calibration: normal
seed: 7
gear_schedule:
  - {t_s: 20, gear: 4}
  - {t_s: 42, gear: 5}
  - {t_s: 64, gear: 6}
profile:
  type: pedal
  t_s:   [0, 2, 2.1, 8, 8.1, 12, 12.1, 12.5, 12.6, 19, 22, 22.1, 30, 30.1, 35, 35.1, 35.5, 35.6, 41, 44, 44.1, 52, 52.1, 57, 57.1, 57.6, 57.7, 63, 66, 66.1, 76, 76.1, 82, 82.1, 82.5, 82.6, 90]
  value: [0, 0, 0.40, 0.40, 0, 0, 0.55, 0.55, 0, 0, 0, 0.35, 0.35, 0, 0, 0.6, 0.6, 0, 0, 0, 0.35, 0.35, 0, 0, 0.6, 0.6, 0, 0, 0, 0.45, 0.45, 0, 0, 0.7, 0.7, 0, 0]
grade:
  distance_m: [0, 300, 600, 900, 1500]
  percent:    [0, 2.5, 2.5, -1.5, 0]
