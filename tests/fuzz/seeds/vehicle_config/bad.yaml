engine:
  inertia_kgm2: 0.3
  inertia_kgm2: 0.4
  max_torque: {rpm: [1000, 900], nm: [300]}
body: {mass_kg: -1}
transmission:
  lash_deg: [1, 2, 3]
foo: 1
