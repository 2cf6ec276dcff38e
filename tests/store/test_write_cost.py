"""Cost of one durable point write in a study file of 500 points (run with ``-m slow -s``).

A point here is the size of a real one: 11 x 40 complex harmonics, 80 complex
multipliers, a residual history, 3 scalars and 2 strings (about 8.5 kB of
data). The 20 000-point scale benchmark, quoted in docs/results-format.md, is
``benchmarks/store/bench_scale.py``; this test keeps a quick check of the
per-point cost at 500 points.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from texstab.store import PointRecord, ResultStore, point_key


def realistic_record(index: int, rng: np.random.Generator) -> PointRecord:
    params = {"speed": 2000.0 + index, "texture": "transverse"}
    return PointRecord(
        key=point_key(params),
        index=index,
        params=params,
        scalars={"amplitude": rng.random(), "spectral_radius": rng.random(), "newton_it": 7.0},
        strings={"verdict": "stable", "bifurcation": "flip"},
        arrays={
            "harmonics": rng.standard_normal((11, 40)) + 1j,
            "multipliers": rng.standard_normal(80) + 0j,
            "residuals": rng.random(12),
        },
        wall_s=0.5,
    )


@pytest.mark.slow
@pytest.mark.parametrize("fsync", [True, False])
def test_cost_per_point_of_a_500_point_file(tmp_path, fsync):
    rng = np.random.default_rng(0)
    store = ResultStore.create(
        tmp_path / "cost.h5",
        kind="grid",
        study_text="x: 1\n",
        fingerprint="f",
        settings={},
        fsync=fsync,
    )
    times = []
    for i in range(500):
        record = realistic_record(i, rng)
        start = time.perf_counter()
        store.write(record)
        times.append(time.perf_counter() - start)
    size_mb = store.path.stat().st_size / 1e6
    store.close()
    start = time.perf_counter()
    reopened = ResultStore.open_resume(tmp_path / "cost.h5", "f")
    resume_s = time.perf_counter() - start
    reopened.close()
    ms = np.array(times) * 1e3
    print(
        f"\nfsync={fsync}: file {size_mb:.1f} MB; ms per point: first 50 {ms[:50].mean():.1f}, "
        f"last 50 {ms[-50:].mean():.1f}, mean {ms.mean():.1f}, max {ms.max():.1f}; "
        f"open_resume with verification {resume_s:.2f} s"
    )
    assert ms[-50:].mean() < 250.0
