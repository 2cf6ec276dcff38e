"""Design chart of bearing A of the reference rotor with a transverse texture.

    python examples/bearing_design_chart.py [OUTPUT_DIR]

For a range of vertical loads the journal equilibrium is found on the film
(Newton with the exact film Jacobian), and the steady characteristics there are
printed: eccentricity, Sommerfeld number, attitude angle, minimum film, friction
and the dimensionless stiffness. Writes ``design-chart.png`` (as ``texstab bearing
--sweep-eccentricity ... --plot``).
"""

import sys
from pathlib import Path

import numpy as np

import texstab
from texstab.film import characteristics_at, equilibrium

texstab.configure_process()

out = Path(sys.argv[1] if len(sys.argv) > 1 else ".")
cfg = texstab.load_config(overrides=["bearings[*].texture={kind: transverse, amplitude: 0.5}"])
bearing = texstab.film_bearing(cfg, 0)  # bearing A as configured: mesh, texture, fluid
speed = 2500.0  # rad/s

points = []
for load in np.geomspace(0.5, 6.0, 6):  # N, along -y (gravity)
    q = equilibrium(bearing, np.array([0.0, -load]), speed)
    points.append(characteristics_at(bearing, q, speed))

print(" W [N]    e/C      S   attitude [deg]  h_min/C      f    Kxy C/W")
for p in points:
    print(f"{p.load_magnitude:6.3f}  {p.eccentricity:.3f}  {p.sommerfeld:7.3f}  "
          f"{p.attitude_deg:14.2f}  {p.h_min_ratio:7.3f}  {p.friction_coefficient:.4f}  "
          f"{p.stiffness_dimensionless[0, 1]:8.3f}")

fig = texstab.design_chart_figure(
    [p.eccentricity for p in points],
    [p.sommerfeld for p in points],
    [p.attitude_deg for p in points],
    [p.stiffness_dimensionless for p in points],
    [p.damping_dimensionless for p in points],
    title="bearing A, transverse texture hr/C = 0.5, 2500 rad/s",
)
fig.savefig(out / "design-chart.png", dpi=120)
print(f"wrote {out / 'design-chart.png'}")
