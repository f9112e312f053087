engine:
  inertia_kgm2: 0.3
  max_torque: {rpm: [1000, 2000, 3000], nm: [300, 400, 350]}
body:
  mass_kg: 800
effects: {lash: true}
