name: short
duration_s: 10
gear: 3
procedure: {centre_speed_kph: 56, band_kph: 6}
overrides:
  engine:
    inertia_kgm2: 0.3
