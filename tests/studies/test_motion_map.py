"""Motion-map study on the reference rotor, end to end: tiny grid, resume, plot.

The settled kinds are checked against what the harmonic balance says at the same
points (independent of the time integration): above the stability threshold the
synchronous orbit is stable, so the integration settles on it (periodic, with the
orbit's amplitude); below it the orbit is unstable and the motion must leave it
(not period 1).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np
import pytest

from texstab.config.build import build_config, load_source
from texstab.config.source import ConfigError
from texstab.plots.studies import plot_store
from texstab.store import ResultStore
from texstab.studies.runner import run_study
from texstab.system.model import RotorBearingSystem
from texstab.system.operating_point import solve_operating_point

matplotlib.use("Agg")
ROOT = Path(__file__).resolve().parents[2]

# 3000 rad/s: threshold ~0.58 g mm (plain bearings, Fig. 5): 0.4 below, 0.9 above
STUDY = ("study={kind: motion-map, speeds: {start: 3000 rad/s, stop: 3000 rad/s, count: 1}, "
         "unbalances: {start: 0.4 g*mm, stop: 0.9 g*mm, count: 2}, revolutions: 30, keep: 10, "
         "steps_per_revolution: 32, perturbation: 0.005}")
SOLVER = "solver={harmonics: 3, samples: 16, floquet_modes: 8}"
MESH = "bearings[*].mesh={n_theta: 48, n_zeta: 12}"  # coarse, as the quick studies


def _records(path):
    with ResultStore.open_read(path) as store:
        return [(r.key, r.status, r.strings, r.scalars) for r in store.records()]


def test_motion_map_end_to_end_with_resume(tmp_path):
    src = load_source(None, [STUDY, SOLVER, MESH])
    cfg = build_config(src)
    seen = []

    def stop_after_one(record):
        seen.append(record.key)
        raise KeyboardInterrupt

    part = tmp_path / "map.h5"
    with pytest.raises(KeyboardInterrupt):
        run_study(cfg, "motion", part, backend="serial", quiet=True, src=src,
                  on_record=stop_after_one)
    computed = []
    run_study(cfg, "motion", part, backend="serial", quiet=True, src=src, resume=True,
              on_record=lambda r: computed.append(r.key))
    assert len(seen) == 1 and seen[0] not in computed and len(computed) == 1
    with ResultStore.open_read(part) as store:
        assert store.kind == "motion-map" and store.finished
        recs = {r.params["unbalance"]: r for r in store.records()}
    system = RotorBearingSystem.from_config(build_config(load_source(None, [SOLVER, MESH])))
    for u, r in recs.items():
        op = solve_operating_point(system, 3000.0, u)
        print(u, op.stable, op.spectral_radius, r.strings, r.scalars)
        assert r.ok and r.strings["contact"] == "no"
        assert 0 < r.scalars["h_min"] < 1 and r.scalars["ecc_max"] < 1
        assert r.scalars["whirl_ratio"] == 0.0 if op.stable else r.scalars["whirl_ratio"] > 0
        if op.stable:
            assert r.strings["motion"] == "periodic"
            np.testing.assert_allclose(r.scalars["orbit_max"], op.amplitudes.orbit_max,
                                       rtol=0.02)
        else:
            assert r.strings["motion"] != "periodic"
    assert {op_stable for op_stable in [r.strings["motion"] == "periodic" for r in recs.values()]} \
        == {True, False}, "one point on each side of the boundary"
    files = plot_store(part, tmp_path, boundary=ROOT / "results" / "reference" / "quick-fig5.h5")
    assert files[0].stat().st_size > 0


def test_motion_map_needs_its_ranges():
    with pytest.raises(ConfigError, match="unbalances"):
        build_config(load_source(None, [
            "study={kind: motion-map, speeds: {start: 2500 rad/s, stop: 3000 rad/s, count: 2}}"]))
    with pytest.raises(ConfigError, match="keep"):
        build_config(load_source(None, [STUDY.replace("keep: 10", "keep: 30")]))
