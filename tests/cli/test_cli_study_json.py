"""``sweep`` / ``bisect-unbalance --json``: the documented document (docs/commands.md).

Contract tests: the JSON is compared with the store read directly, not with itself.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from texstab.cli.main import main
from texstab.store import ResultStore

ROOT = Path(__file__).resolve().parents[2]
KEYS = {"file", "kind", "finished", "counts", "failure_reasons", "results", "points"}


def run(*args: str):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def test_bisect_unbalance_json_gives_the_curves_and_counts(tmp_path):
    out = tmp_path / "tiny.h5"
    result = run("bisect-unbalance", str(ROOT / "studies" / "quick-fig5.yaml"), "--speeds",
                 "2500:2500:1", "--textures", "smooth", "--tolerance", "0.2", "-o", str(out),
                 "--backend", "serial", "--json")
    assert result.exit_code == 0, result.output
    d = json.loads(result.output)  # stdout is the JSON document only (no progress lines)
    assert set(d) == KEYS
    assert d["kind"] == "bisect-unbalance" and d["finished"] is True
    assert d["counts"] == {"planned": 1, "stored": 1, "ok": 1, "failed": 0}
    assert d["failure_reasons"] == []
    curve = d["results"]["curve smooth"]
    assert curve["strings"]["parameter"] == "speed"
    with ResultStore.open_read(out) as store:
        stored = store.result("curve smooth")
        (record,) = store.records()
    for name, values in stored.arrays.items():
        assert curve["arrays"][name] == values.tolist()
    (point,) = d["points"]
    assert point["status"] == "ok" and point["params"] == {"speed": 2500.0, "texture": "smooth"}
    assert point["scalars"]["threshold_kg_m"] == record.scalars["threshold_kg_m"]
    assert curve["arrays"]["threshold_kg_m"] == [record.scalars["threshold_kg_m"]]
    assert point["strings"]["bifurcation"] == record.strings["bifurcation"]


def test_grid_json_points_omit_what_a_point_lacks(tmp_path):
    out = tmp_path / "grid.h5"
    result = run("sweep", str(ROOT / "studies" / "quick-grid.yaml"), "-o", str(out),
                 "--backend", "serial", "--json", "--set",
                 'study.parameters={speed: [2500 rad/s], "unbalance[0].magnitude": '
                 "[1 g*mm, 500 g*mm]}")
    assert result.exit_code == 0, result.output  # one point failed, not all
    d = json.loads(result.output)
    assert d["counts"] == {"planned": 2, "stored": 2, "ok": 1, "failed": 1}
    assert d["results"] == {}
    ok, failed = d["points"]
    with ResultStore.open_read(out) as store:
        summary = store.summary()
    assert ok["scalars"]["orbit_max"] == summary["scalars/orbit_max"][0]
    assert ok["scalars"]["spectral_radius"] == pytest.approx(0.7638, abs=1e-3)  # quick-grid, 48x12
    assert failed["status"] == "failed" and "film contact" in failed["reason"]
    assert "spectral_radius" not in failed["scalars"]  # NaN in the table: absent, not null


def test_failure_reasons_group_reasons_that_differ_in_their_numbers():
    from texstab.studies.outcome import StudyOutcome

    failures = (
        ("a", "film contact: h0_min = -123.5 (units of C)"),
        ("b", "film contact: h0_min = -1.61e+02 (units of C)"),
        ("c", "harmonic balance did not converge in 40 iterations"),
    )
    outcome = StudyOutcome(path="x.h5", kind="grid", finished="", n_ok=1, n_failed=3,
                           failures=failures, results=(), points=())
    assert outcome.failure_reasons() == [
        ("film contact: h0_min = -123.5 (units of C)", 2),
        ("harmonic balance did not converge in 40 iterations", 1),
    ]
    assert not outcome.all_failed and outcome.n_points == 4
