# Quick version of paper-fig5.yaml: minimum unbalance for stability at two speeds,
# longitudinal texture and plain bearings, coarse tolerance.
# The rotor is the built-in reference rotor (Rebufa et al. 2016, Table 2).
# Values from the paper's Table 2 are marked [paper]; the layout (positions) is
# reconstructed because the paper's Fig. 3 is missing, and is marked [reconstructed].
name: quick-fig5

materials:
  steel:                             # [paper] shaft material
    youngs_modulus: 211 GPa
    poisson_ratio: 0.3
    density: 7800 kg/m^3
    internal_damping: 2e-7 s         # [paper] eta = 2e-7 (read as seconds)
  aluminium:                         # [paper] disk density; E and nu [reconstructed], unused by a rigid disk
    youngs_modulus: 70 GPa
    poisson_ratio: 0.33
    density: 2700 kg/m^3

shaft:
  max_element_length: 5 mm           # [reconstructed] mesh setting
  sections:
    - length: 130 mm                 # [paper]
      outer_radius: 2.5 mm           # [paper]
      material: steel

disks:
  - name: disk
    position: 65 mm                  # [reconstructed] between the bearings
    material: aluminium
    outer_radius: 7.5 mm             # [paper]
    length: 5 mm                     # [paper]; bored to the shaft

couplings:
  - name: drive
    position: 0 mm                   # [reconstructed] drive end
    radial_stiffness: 8400 N/m       # [paper]
    angular_stiffness: 0.014 N*m/deg # [paper] "0.014 N/deg", read as N m per degree

bearings:
  - name: A
    position: 30 mm                  # [reconstructed]
    length: 5 mm                     # [paper]
    clearance: 10 um                 # [paper]
    viscosity: 0.002 Pa*s            # [paper]
    ambient_pressure: 0 bar          # [paper] atmospheric at the edges
    cavitation_pressure: -1 bar      # [paper]
    mesh: {n_theta: 48, n_zeta: 12}    # coarse film mesh (the default is 48 x 24)
  - name: B
    position: 100 mm                 # [reconstructed]
    length: 5 mm
    clearance: 10 um
    viscosity: 0.002 Pa*s
    ambient_pressure: 0 bar
    cavitation_pressure: -1 bar
    mesh: {n_theta: 48, n_zeta: 12}    # coarse film mesh (the default is 48 x 24)

unbalance:
  - position: 65 mm                  # [reconstructed] on the disk
    magnitude: 0.5 g*mm              # [reconstructed] order of magnitude of the paper's thresholds
    phase: 0 deg

gravity: 9.81 m/s^2
speed: 2500 rad/s                    # [paper] lower end of the 2500-3000 rad/s range

solver:
  harmonics: 3
  samples: 16
  floquet_modes: 8

study:
  kind: bisect-unbalance
  speeds: {start: 2500 rad/s, stop: 3000 rad/s, count: 2}
  textures:
    - {kind: longitudinal, amplitude: 0.5}
    - {kind: smooth}
  unbalance_low: 0.3 g*mm
  unbalance_high: 1.5 g*mm
  tolerance: 0.05
