"""Design chart of bearing A of the reference rotor with a transverse texture, with both
cavitation models.

    python examples/bearing_design_chart.py [OUTPUT_DIR]

Over a range of eccentricity ratios the journal is placed where the film load is
vertical, and the steady characteristics there are printed for the Reynolds
(Swift-Stieber) film and the mass-conserving JFO film: Sommerfeld number, attitude
angle, friction coefficient and the dimensionless cross-coupled stiffness (the JFO
stiffness exact too; the steady JFO film has no damping). Then one load is
carried by each film. Writes ``design-chart-reynolds.png`` and ``design-chart-jfo.png``
(as ``texstab bearing --texture transverse:0.5 --sweep-eccentricity 0.1:0.4:4
[--cavitation jfo] --plot ...``).
"""

import sys
from pathlib import Path

import numpy as np

import texstab

texstab.configure_process()

out = Path(sys.argv[1] if len(sys.argv) > 1 else ".")
cfg = texstab.load_config(overrides=["bearings[*].texture={kind: transverse, amplitude: 0.5}"])
bearing = texstab.film_bearing(cfg, 0)  # bearing A as configured: mesh, texture, fluid
speed = 2500.0  # rad/s
eccentricities = np.linspace(0.1, 0.4, 4)  # contact at e/C = 1 - hr/C = 0.5

print("model     e/C        S  attitude [deg]       f    Kxy C/W")
for model in ("reynolds", "jfo"):
    chart = texstab.design_chart(bearing, eccentricities, speed, cavitation=model)
    for p in chart:
        print(f"{model:8s}  {p.eccentricity:.3f}  {p.sommerfeld:7.4f}  {p.attitude_deg:14.2f}"
              f"  {p.friction_coefficient:.4f}  {p.stiffness_dimensionless[0, 1]:8.3f}")
    fig = texstab.design_chart_figure(
        [p.eccentricity for p in chart],
        [p.sommerfeld for p in chart],
        [p.attitude_deg for p in chart],
        [p.stiffness_dimensionless for p in chart],
        None if model == "jfo" else [p.damping_dimensionless for p in chart],
        title=f"bearing A, transverse texture hr/C = 0.5, {speed:g} rad/s, {model}",
    )
    fig.savefig(out / f"design-chart-{model}.png", dpi=100)
    print(f"wrote {out / f'design-chart-{model}.png'}")

for model in ("reynolds", "jfo"):  # a vertical load of 5 N carried by each film
    p = texstab.bearing_characteristics(bearing, speed, load=5.0, cavitation=model)
    print(f"load 5 N, {model}: e/C {p.eccentricity:.4f}, attitude {p.attitude_deg:.2f} deg, "
          f"cavitated {p.cavitated_fraction:.3f}")
