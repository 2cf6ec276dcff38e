"""``texstab criticality`` on stored studies: tasks, store evidence, resume, info, plots.

The default tests replace the (long) classification by a stand-in so that what
is checked is the study machinery: one task per located flip / Neimark-Sacker
boundary, each verdict written into the store as it finishes (durable, digest
checked on reading), an interrupted run resumed without recomputing, and the
verdicts shown by ``texstab info`` and on the figures.  The classification of
the rotor boundaries themselves is tested in tests/system/test_rotor_criticality.py.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import matplotlib
import numpy as np
import pytest
from click.testing import CliRunner

import texstab.studies.criticality as crit
from cli.main import main
from texstab.plots.studies import plot_store
from texstab.store import PointRecord, ResultStore
from texstab.system.criticality import IntegrationSettings

matplotlib.use("Agg")
REFERENCE = Path(__file__).resolve().parents[2] / "results" / "reference"


def fake_record(task):
    """Stand-in classifier (regression of the machinery only): a verdict per kind."""
    job = task.payload
    verdict = {"flip": "supercritical", "neimark-sacker": "subcritical"}[job.kind]
    ring = np.stack([np.cos(np.arange(20.0)), np.sin(np.arange(20.0)), np.zeros(20),
                     np.zeros(20)], axis=1)
    arrays = {"section_1": 0.1 * ring, "section_2": 0.2 * ring} if verdict == "subcritical" else {}
    return PointRecord(key=task.key, index=task.index, params=dict(task.params),
                       strings={"kind": job.kind, "criticality": verdict,
                                "parameter": job.parameter, "method": "stand-in"},
                       scalars={"hysteresis": 1e-8, "boundary": job.p_stable,
                                "modulus_1": 1.02, "distance_1": 0.1}, arrays=arrays)


def test_tasks_of_a_threshold_study_and_of_a_continuation():
    with ResultStore.open_read(REFERENCE / "quick-fig5.h5") as store:
        tasks = crit.boundary_tasks(store, IntegrationSettings())
    kinds = {t.key: t.payload.kind for t in tasks}
    assert kinds == {"speed=2500.0|texture=longitudinal 0.5": "neimark-sacker",
                     "speed=2500.0|texture=smooth": "flip",
                     "speed=3000.0|texture=longitudinal 0.5": "neimark-sacker",
                     "speed=3000.0|texture=smooth": "flip"}
    for t in tasks:  # the bracket of the search: stable above, unstable below
        job = t.payload
        assert job.parameter == "unbalance" and job.p_unstable < job.p_stable
        assert job.rho_unstable > 1 >= job.rho_stable and job.warm.shape == (7, 8)
    with ResultStore.open_read(REFERENCE / "quick-fig4.h5") as store:
        tasks = crit.boundary_tasks(store, IntegrationSettings())
        branch = store.records()[0]
    assert [t.payload.kind for t in tasks] == ["neimark-sacker", "neimark-sacker", "flip", "flip"]
    p = branch.arrays["bifurcation_parameter"]
    for t, pb in zip(tasks, p, strict=True):
        job = t.payload
        assert job.parameter == "speed" and min(job.p_stable, job.p_unstable) <= pb
        assert pb <= max(job.p_stable, job.p_unstable)
    assert all(t.payload.copied for t in tasks if t.payload.kind == "flip")
    # this branch's Neimark-Sacker points are further pairs leaving an already unstable
    # orbit (spectral radius > 1 on both sides): nothing to classify, said so
    record = crit.boundary_record(tasks[0])
    assert record.ok and record.strings["criticality"] == "not a loss of stability"
    # a store written before branch switching has no flip verdict to copy
    assert crit.boundary_record(tasks[2]).strings["criticality"] == "not stored"


def test_verdicts_are_stored_resumed_shown_and_plotted(tmp_path, monkeypatch):
    path = tmp_path / "fig5.h5"
    shutil.copy(REFERENCE / "quick-fig5.h5", path)
    monkeypatch.setattr(crit, "boundary_record", fake_record)
    seen = []

    def stop_after_two(result):
        seen.append(result.name)
        if len(seen) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        crit.run_criticality(path, backend="serial", on_result=stop_after_two)
    again = []
    stored = crit.run_criticality(path, backend="serial", on_result=lambda r: again.append(r.name))
    assert len(again) == 2 and not set(again) & set(seen) and len(stored) == 4
    with ResultStore.open_read(path) as store:  # digests verified on reading
        assert store.n_ok == 4 and len(crit.stored_verdicts(store)) == 4
    assert stored["speed=2500.0|texture=smooth"].strings["criticality"] == "supercritical"
    out = CliRunner().invoke(main, ["info", str(path)])
    assert out.exit_code == 0 and "criticality of the located boundaries" in out.output
    assert "subcritical" in out.output and ">= 0.01 g mm" in out.output
    files = plot_store(path, tmp_path)  # the Fig. 5 figure and the sections' figure
    assert len(files) == 2 and all(f.stat().st_size > 0 for f in files)
    # nothing left to do: a rerun computes nothing
    assert crit.run_criticality(path, backend="serial", on_result=lambda r: 1 / 0) == stored


def test_refuses_a_grid_study(tmp_path):
    with pytest.raises(ValueError, match="criticality needs"):
        crit.run_criticality(shutil.copy(REFERENCE / "quick-grid.h5", tmp_path / "g.h5"),
                             backend="serial")


def test_a_continuation_flip_the_doubled_branch_did_not_decide_is_integrated(monkeypatch):
    """Regression of the machinery (stand-in classifier): a continuation flip whose stored
    doubled-branch verdict is undetermined goes to the time integration (the fit first,
    then the settled runs), and the record keeps both verdicts."""
    import dataclasses

    from texstab.system.criticality import RotorCriticality

    with ResultStore.open_read(REFERENCE / "quick-fig4.h5") as store:
        tasks = crit.boundary_tasks(store, IntegrationSettings())
    task = next(t for t in tasks if t.payload.kind == "flip")
    job = dataclasses.replace(task.payload, copied=(("criticality", "undetermined"),
                                                    ("method", "period-doubled branch")),
                              rho_stable=0.99, rho_unstable=1.01)
    calls = []

    def stand_in(section, boundary, side, delta, settings, *, hysteresis=True,
                 kind="neimark-sacker", settle=True):
        calls.append((kind, settle, settings.fit))
        return RotorCriticality(
            criticality="supercritical" if settle else "undetermined", parameter="speed",
            boundary=boundary, side=side, delta=delta, result=None,
            moduli=np.array([1.02]), method="settled runs" if settle else "normal form")

    monkeypatch.setattr(crit, "rotor_ns_criticality", stand_in)
    record = crit.boundary_record(dataclasses.replace(task, payload=job))
    assert calls == [("flip", False, True), ("flip", True, False)]
    assert record.strings["criticality"] == "supercritical"
    assert record.strings["branch_criticality"] == "undetermined"
    assert record.strings["method"].startswith("time integration")


def test_the_settled_flag_turns_the_fit_off(tmp_path, monkeypatch):
    import cli.criticality as cmd

    seen = {}

    def capture(results, **kw):
        seen.update(kw)
        return {}

    monkeypatch.setattr(cmd, "run_criticality", capture)
    path = shutil.copy(REFERENCE / "quick-fig5.h5", tmp_path / "f.h5")
    for args, fit in (([], True), (["--settled"], False)):
        out = CliRunner().invoke(main, ["criticality", str(path), "--backend", "serial", *args])
        assert out.exit_code == 0, out.output
        assert seen["settings"].fit is fit
