"""Read a study results file with plain h5py (no texstab needed): the Fig. 5 quick study.

    python examples/read_store_h5py.py [RESULTS.h5]

The layout is documented in docs/results-format.md: root attributes describe the
study, ``summary/`` is a table with one row per point (one 1-D dataset per column),
``points/`` holds each point in full (``header``: one JSON text per point, giving
where its arrays start in the concatenated ``arrays/``) and ``results/<name>/`` the study-level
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

    # one point in full (the one of index 0): its multipliers (complex) at the boundary
    order = np.argsort(f["summary/index"][()])
    first = json.loads(f["points/header"].asstr()[order[0]])
    _, _, shape, start = next(a for a in first["arrays"] if a[0] == "boundary_multipliers")
    mu = f["points/arrays/boundary_multipliers"][start : start + int(np.prod(shape))]
    print(f"point {first['key']}: |mu|max at the boundary {np.abs(mu).max():.5f}")
