gear: 12
gear: 3
gear_schedule:
  - {t_s: 20, gear: 4, gear: 5}
  - 7
profile: {type: pedal, t_s: [0, 2, 1], value: [0, 1]}
procedure: {}
grade: {t_s: [0], distance_m: [0]}
overrides: {effects: {lash: 0}}
