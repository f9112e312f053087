engine: &e {inertia_kgm2: 0.3, self: *e}
? [a, b]
: 1
~: 2
body: [1, {mass_kg: 
