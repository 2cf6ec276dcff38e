"""Read a study results file with plain h5py (no texstab needed): the Fig. 5 quick study.

    python examples/read_store_h5py.py [RESULTS.h5]

The layout is documented in docs/results-format.md: root attributes describe the
study, ``summary/`` is a table with one row per point (one 1-D dataset per column),
``points/<index>/`` holds each point in full and ``results/<name>/`` the study-level
results (here one threshold curve per texture).
"""

import json
import sys
from pathlib import Path

import h5py
import numpy as np

default = Path(__file__).resolve().parents[1] / "results" / "reference" / "quick-fig5.h5"
path = Path(sys.argv[1]) if len(sys.argv) > 1 else default

with h5py.File(path, "r") as f:
    print(f"{path.name}: {f.attrs['kind']} study, texstab {f.attrs['texstab_version']}, "
          f"finished {f.attrs['finished'] or 'no'}")
    print("solver settings:", json.loads(f.attrs["settings"])["solver"])

    table = f["summary"]
    keys = table["key"].asstr()[:]
    status = table["status"].asstr()[:]
    threshold = table["scalars/threshold_kg_m"][:]  # NaN where a point has none (failed)
    for key, st, u in zip(keys, status, threshold, strict=True):
        print(f"  {key:40s} {st:6s} threshold {u * 1e6:.4f} g mm")

    for name, group in f["results"].items():
        speed = group["arrays/speed"][:]
        u = group["arrays/threshold_kg_m"][:]
        amplitude = group["arrays/boundary_orbit_max"][:]
        print(f"{name}: speeds {speed} rad/s")
        print(f"  threshold {np.round(u * 1e6, 4)} g mm, "
              f"boundary amplitude/C {np.round(amplitude, 4)}")

    first = f["points/000000"]  # one point in full: its multipliers (complex) at the boundary
    mu = first["arrays/boundary_multipliers"][:]
    print(f"point {first.attrs['key']}: |mu|max at the boundary {np.abs(mu).max():.5f}")
