"""One operating point of the reference rotor: the synchronous orbit, its stability, a figure.

    python examples/operating_point.py [OUTPUT_DIR]

Solves the harmonic balance at 2500 rad/s and 1 g mm, prints the Floquet verdict and
the orbit size at each bearing, and writes ``orbit.png`` (journal orbits and the
multipliers; the same figure as ``texstab solve --plot``).
"""

import sys
from pathlib import Path

import texstab

texstab.configure_process()  # first: one BLAS thread and the heap setting, as the command

out = Path(sys.argv[1] if len(sys.argv) > 1 else ".")
cfg = texstab.load_config()  # the built-in reference rotor; or load_config("my-rotor.yaml")
system = texstab.RotorBearingSystem.from_config(cfg)
op = texstab.solve_operating_point(system, speed=2500.0, unbalance=1e-6)  # rad/s, kg m

print(f"converged in {op.nit} iterations, {op.wall_s:.2f} s")
print(f"stable: {op.stable}, spectral radius {op.spectral_radius:.6f}")
for name in system.bearing_names:
    print(f"bearing {name}: max |u|/C {op.amplitudes.bearing(name).max_eccentricity:.4f}")

orbits = texstab.journal_orbits(system, op.harmonics)
fig = texstab.orbit_figure(orbits, op.multipliers, title="2500 rad/s, 1 g mm", stable=op.stable)
fig.savefig(out / "orbit.png", dpi=120)
print(f"wrote {out / 'orbit.png'}")
