"""Sensitivity of the 2500 rad/s stability threshold to Nh, Nt, the film mesh and the layout.

Prints a markdown table (docs/reproduction.md):

    python benchmarks/reproduction/sensitivity.py
"""

from __future__ import annotations

# isort: skip_file
from texstab.process import configure_process

configure_process()  # first, as the command does: one BLAS thread, heap thresholds

import dataclasses

from texstab.config import load_config
from texstab.studies.points import ThresholdJob, threshold_search
from texstab.system.equilibrium import whirl_onset
from texstab.system.model import RotorBearingSystem

SPEED = 2500.0
TEXTURES = {"plain": "{kind: smooth}", "transverse 0.5": "{kind: transverse, amplitude: 0.5}",
            "longitudinal 0.5": "{kind: longitudinal, amplitude: 0.5}"}


def threshold(path=None, overrides=(), **solver):
    cfg = load_config(path, list(overrides))
    cfg = dataclasses.replace(cfg, solver=dataclasses.replace(cfg.solver, **solver))
    job = ThresholdJob(config=cfg, speed=SPEED, bracket=(0.3e-6, 1.5e-6), tolerance=2e-3,
                       method="dichotomy")
    result, solved = threshold_search(job)
    if not result.success:
        return f"failed: {result.message}"
    lo, hi = result.bracket
    op = solved[hi]
    return (f"{hi * 1e6:.4f} g mm, amplitude {op.amplitudes['orbit_max']:.4f}, "
            f"{solved[lo].critical_type}")


def main() -> None:
    print("| case | plain | transverse 0.5 | longitudinal 0.5 |")
    print("|---|---|---|---|")
    cases = [("default (Nh 5, Nt 32, 48x12, CB 16)", None, (), {}),
             ("Nh 3, Nt 24", None, (), {"harmonics": 3, "samples": 24}),
             ("Nh 8, Nt 64", None, (), {"harmonics": 8, "samples": 64}),
             ("Nt 64", None, (), {"samples": 64}),
             ("film 24x6", None, ("bearings[*].mesh={n_theta: 24, n_zeta: 6}",), {}),
             ("film 96x24", None, ("bearings[*].mesh={n_theta: 96, n_zeta: 24}",), {}),
             ("full-model Floquet", None, (), {"floquet_modes": None}),
             ("overhung layout", "studies/paper-rotor-overhung.yaml", (), {})]
    for name, path, overrides, solver in cases:
        cells = [threshold(path, (*overrides, f"bearings[*].texture={t}"), **solver)
                 for t in TEXTURES.values()]
        print(f"| {name} | " + " | ".join(cells) + " |", flush=True)
    for path in (None, "studies/paper-rotor-overhung.yaml"):
        system = RotorBearingSystem.from_config(load_config(path))
        onset = whirl_onset(system, [50.0, 150.0, 300.0, 1000.0]).onset_speeds
        print(f"\nwhirl onset of the balanced rotor ({path or 'reference layout'}): "
              f"{', '.join(f'{w:.2f}' for w in onset)} rad/s")


if __name__ == "__main__":
    main()
