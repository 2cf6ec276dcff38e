"""Paper Fig. 5 in Python: the minimum unbalance for a stable orbit against speed.

    python examples/fig5_curve.py [OUTPUT_DIR] [--full]

For each speed a threshold search (bracketing, then regula falsi on the Floquet
spectral radius) finds the smallest unbalance whose synchronous orbit is stable;
each search starts from the bracket of its neighbour, as ``texstab sweep`` does.
By default the settings are those of ``studies/quick-fig5.yaml`` (coarse harmonic
balance, 48 x 12 film cells, 5 % tolerance, two speeds, the longitudinal texture only;
about 5 s);
``--full`` uses the default solver settings, six speeds, 0.1 % and the plain bearing
too, as ``studies/paper-fig5.yaml`` (a few minutes).
Writes ``fig5.png``.
"""

import sys
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import texstab

texstab.configure_process()

args = [a for a in sys.argv[1:] if a != "--full"]
full = "--full" in sys.argv
out = Path(args[0] if args else ".")
quick = [] if full else ["solver.harmonics=3", "solver.samples=16", "solver.floquet_modes=8",
                         "bearings[*].mesh={n_theta: 48, n_zeta: 12}"]
speeds = np.linspace(2500.0, 3000.0, 6 if full else 2)  # rad/s
tolerance = 0.001 if full else 0.05
textures = ["{kind: longitudinal, amplitude: 0.5}", *(["{kind: smooth}"] if full else [])]

fig, ax = plt.subplots(figsize=(6, 4))
for texture in textures:
    cfg = texstab.load_config(overrides=[*quick, f"bearings[*].texture={texture}"])
    bracket, thresholds = (0.3e-6, 1.5e-6), []  # kg m
    for speed in speeds:
        job = texstab.ThresholdJob(cfg, speed, bracket, tolerance=tolerance, method="illinois")
        result, _ = texstab.threshold_search(job)
        if not result.success:
            raise SystemExit(f"{texture} at {speed:.0f} rad/s: {result.message}")
        thresholds.append(result.threshold)
        print(f"{texture} {speed:.0f} rad/s: {result.threshold * 1e6:.4f} g mm "
              f"({result.nfev} solves)")
        if full:  # the next search starts around this one's answer
            bracket = (0.8 * result.threshold, 1.25 * result.threshold)
    ax.plot(speeds, np.array(thresholds) * 1e6, "o-", label=texture)
ax.set_xlabel("speed [rad/s]")
ax.set_ylabel("minimum unbalance for stability [g mm]")
ax.legend()
ax.grid(alpha=0.3)
fig.savefig(out / "fig5.png", dpi=120)
print(f"wrote {out / 'fig5.png'}")
