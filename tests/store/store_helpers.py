"""Small records shared by the store tests (imported by name: keep this module name unique)."""

from __future__ import annotations

import numpy as np

from texstab.store import PointRecord, fingerprint, point_key

STUDY_TEXT = "study:\n  kind: grid\n  speed: [2000, 2500, 3000]\n"
SETTINGS = {"harmonics": 5, "tolerance": 1e-9, "film_grid": [48, 12]}
FINGERPRINT = fingerprint(STUDY_TEXT, SETTINGS)


def make_record(index: int, *, failed: bool = False) -> PointRecord:
    """A deterministic point: speed sweep over two textures, every arrays kind."""
    params = {"speed": 2000.0 + 250.0 * index, "texture": ("transverse", "plain")[index % 2]}
    if failed:
        return PointRecord.failed(
            point_key(params), index, params, "RuntimeError: diverged", wall_s=0.01
        )
    rng = np.random.default_rng(index)
    scalars = {"amplitude": float(rng.random()), "spectral_radius": 0.9 + 0.01 * index}
    if index % 2 == 0:
        scalars["threshold"] = 0.3 + 0.01 * index
    return PointRecord(
        key=point_key(params),
        index=index,
        params=params,
        scalars=scalars,
        strings={"verdict": "stable", "bifurcation": "flip"},
        arrays={
            "harmonics": rng.standard_normal((5, 8)) + 1j * rng.standard_normal((5, 8)),
            "multipliers": rng.standard_normal(16) + 0j,
            "iterations": np.arange(index + 1, dtype=np.int32),
        },
        wall_s=0.1 * index,
    )
