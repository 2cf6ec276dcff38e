# Quick motion map (coarse settings, about a minute on 2 workers): what the plain-bearing
# reference rotor settles to below its stability threshold (Fig. 5: 0.83 g mm at 2500 rad/s,
# 0.58 g mm at 3000 rad/s), from time integration started on the unstable orbit.
# The rotor is the built-in reference rotor (Rebufa et al. 2016, Table 2), layout
# reconstructed (see studies/paper-fig5.yaml for the annotated values).
name: quick-motion-map

materials:
  steel: {youngs_modulus: 211 GPa, poisson_ratio: 0.3, density: 7800 kg/m^3, internal_damping: 2e-7 s}
  aluminium: {youngs_modulus: 70 GPa, poisson_ratio: 0.33, density: 2700 kg/m^3}

shaft:
  max_element_length: 5 mm
  sections:
    - {length: 130 mm, outer_radius: 2.5 mm, material: steel}

disks:
  - {name: disk, position: 65 mm, material: aluminium, outer_radius: 7.5 mm, length: 5 mm}

couplings:
  - {name: drive, position: 0 mm, radial_stiffness: 8400 N/m, angular_stiffness: 0.014 N*m/deg}

bearings:
  - {name: A, position: 30 mm, length: 5 mm, clearance: 10 um, viscosity: 0.002 Pa*s,
     ambient_pressure: 0 bar, cavitation_pressure: -1 bar,
     mesh: {n_theta: 48, n_zeta: 12}}  # coarse film mesh (the default is 48 x 24)
  - {name: B, position: 100 mm, length: 5 mm, clearance: 10 um, viscosity: 0.002 Pa*s,
     ambient_pressure: 0 bar, cavitation_pressure: -1 bar,
     mesh: {n_theta: 48, n_zeta: 12}}  # coarse film mesh (the default is 48 x 24)

unbalance:
  - {position: 65 mm, magnitude: 0.5 g*mm, phase: 0 deg}

gravity: 9.81 m/s^2
speed: 2500 rad/s

solver:
  harmonics: 3
  samples: 16
  floquet_modes: 8

study:
  kind: motion-map
  speeds: {start: 2500 rad/s, stop: 3000 rad/s, count: 2}
  unbalances: {start: 0.4 g*mm, stop: 0.7 g*mm, count: 2}
  revolutions: 120
  keep: 40
  steps_per_revolution: 32
