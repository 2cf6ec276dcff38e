"""Studies on the reference rotor: threshold vs brute force, backends, resume, plots."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import matplotlib
import numpy as np
import pytest

from texstab.config import load_config
from texstab.config.build import build_config, load_source
from texstab.plots.studies import continuation_figure, grid_figure, plot_store, threshold_figure
from texstab.store import ResultStore, StoreError
from texstab.studies.points import ThresholdJob, threshold_search
from texstab.studies.runner import run_study
from texstab.system.model import RotorBearingSystem
from texstab.system.operating_point import solve_operating_point

matplotlib.use("Agg")
ROOT = Path(__file__).resolve().parents[2]
REFERENCE = ROOT / "results" / "reference"
def test_threshold_search_matches_brute_force_grid():
    """At 2500 rad/s: the first stable unbalance of a fine grid vs both search methods.

    Floquet with 128 exponentials: with the default 32 the spectral radius of the
    discrete model jumps across the threshold (the cavitated set of the film changes
    at one of the few samples) and regula falsi ties with dichotomy (13 solves each,
    docs/performance.md); with 128 the jump is four times smaller and it wins.
    """
    base = load_config(None, ["bearings[*].mesh={n_theta: 48, n_zeta: 12}"])  # its numbers' mesh
    cfg = dataclasses.replace(base, solver=dataclasses.replace(base.solver, floquet_samples=128))
    system = RotorBearingSystem.from_config(cfg)
    grid = np.linspace(0.80e-6, 0.845e-6, 19)  # 0.0025 g mm spacing
    stable = [solve_operating_point(system, 2500.0, u, cfg.solver).stable for u in grid]
    first = int(np.argmax(stable))
    assert stable[first] and not any(stable[:first]), "stability must be monotone here"
    brute = (grid[first - 1], grid[first])
    counts = {}
    found = {}
    for method in ("dichotomy", "illinois"):
        job = ThresholdJob(config=cfg, speed=2500.0, bracket=(0.3e-6, 1.5e-6), tolerance=1e-3,
                           method=method)
        result, _ = threshold_search(job)
        assert result.success
        found[method] = result.threshold
        counts[method] = result.nfev
        assert brute[0] - 1e-3 * brute[1] <= result.threshold <= brute[1] + 1e-3 * brute[1]
    print(f"brute force bracket {brute[0] * 1e6:.4f}-{brute[1] * 1e6:.4f} g mm; "
          f"thresholds {found}; solves {counts}")
    assert found["illinois"] == pytest.approx(found["dichotomy"], rel=2e-3)
    assert counts["illinois"] < counts["dichotomy"]


GRID_STUDY = ["study={kind: grid, parameters: {speed: [2500 rad/s, 3000 rad/s]}}",
              "solver={harmonics: 3, samples: 16, floquet_modes: 8}"]


def _records(path: Path) -> list:
    with ResultStore.open_read(path) as store:
        return [dataclasses.replace(r, wall_s=0.0) for r in store.records()]


def test_serial_two_workers_and_dask_store_identical_results(tmp_path):
    """Bitwise identical records (wall times aside) whatever the backend."""
    src = load_source(None, GRID_STUDY)

    cfg = build_config(src)
    outputs = {}
    for backend, workers in (("serial", 1), ("loky", 2), ("dask", 2)):
        outputs[backend] = run_study(cfg, "grid", tmp_path / f"{backend}.h5", workers=workers,
                                     backend=backend, quiet=True, src=src)
    serial = _records(outputs["serial"])
    assert len(serial) == 2 and all(r.ok for r in serial)
    assert _records(outputs["loky"]) == serial
    assert _records(outputs["dask"]) == serial


def test_interrupted_study_resumes_without_recomputing(tmp_path):
    src = load_source(None, src_overrides())

    cfg = build_config(src)
    full = run_study(cfg, "grid", tmp_path / "full.h5", backend="serial", quiet=True, src=src)
    seen = []

    def stop_after_one(record):
        seen.append(record.key)
        raise KeyboardInterrupt

    part = tmp_path / "part.h5"
    with pytest.raises(KeyboardInterrupt):
        run_study(cfg, "grid", part, backend="serial", quiet=True, src=src,
                  on_record=stop_after_one)
    computed = []
    run_study(cfg, "grid", part, backend="serial", quiet=True, src=src, resume=True,
              on_record=lambda r: computed.append(r.key))
    assert seen[0] not in computed and len(computed) == 2
    assert _records(part) == _records(full)
    other = build_config(load_source(None, [*src_overrides(), "bearings[0].clearance=11 um"]))
    with pytest.raises(StoreError, match=r"fingerprint|configuration"):
        run_study(other, "grid", part, backend="serial", quiet=True, src=src, resume=True)


def src_overrides():
    return ["study={kind: grid, parameters: {speed: [2500 rad/s, 2600 rad/s, 2700 rad/s]}}",
            "solver={harmonics: 3, samples: 16}"]


def _axes_labelled(fig) -> None:
    for ax in fig.axes:
        if ax.has_data():
            assert ax.get_xlabel() and ax.get_ylabel()


@pytest.mark.parametrize("name", ["quick-fig4", "quick-fig5", "quick-fig6", "quick-grid"])
def test_figures_from_committed_reference_stores(name, tmp_path):
    path = REFERENCE / f"{name}.h5"
    (out,) = plot_store(path, tmp_path)
    assert out.stat().st_size > 20_000
    with ResultStore.open_read(path) as store:
        if store.kind == "continuation":
            fig = continuation_figure(store.records(), name)
        elif store.kind == "grid":
            fig = grid_figure(store.records(), name)
        else:
            fig = threshold_figure(store, name)
    _axes_labelled(fig)
    units = " ".join(ax.get_xlabel() + ax.get_ylabel() for ax in fig.axes)
    assert "[" in units  # every axis says its unit
