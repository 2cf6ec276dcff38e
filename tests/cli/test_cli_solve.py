"""texstab solve / simulate: JSON contract, plots, failures reported (exit 1), no traceback."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from texstab.cli.main import main


def run(*args: str):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def test_solve_json_contract(tmp_path):
    plot = tmp_path / "orbit.png"
    result = run("solve", "--speed", "2500", "--unbalance", "1g*mm", "--json", "--plot", str(plot))
    assert result.exit_code == 0, result.output
    d = json.loads(result.output)
    for key in ("converged", "stable", "multipliers", "spectral_radius", "critical_type",
                "amplitude", "iterations", "wall_s"):
        assert key in d
    assert d["converged"] and d["stable"] and d["critical_type"] is None
    assert max(abs(complex(*m)) for m in d["multipliers"]) == pytest.approx(d["spectral_radius"])
    assert set(d["amplitude"]["bearings"]) == {"A", "B"}
    assert 0 < d["amplitude"]["bearings"]["A"]["orbit_radius"] < 1
    assert plot.stat().st_size > 10_000


def test_solve_reports_instability_and_failure():
    d = json.loads(run("solve", "--unbalance", "0.3g*mm", "--json").output)
    assert d["stable"] is False and d["critical_type"] in {"flip", "neimark-sacker", "fold"}
    failed = run("solve", "--unbalance", "500g*mm", "--json")
    assert failed.exit_code == 1
    d = json.loads(failed.output)
    assert not d["converged"] and "contact" in d["failure"]
    bad = run("solve", "--unbalance", "3 kg")
    assert bad.exit_code == 2 and "not an unbalance" in bad.output


def test_simulate_json_and_plot(tmp_path):
    plot = tmp_path / "sim.png"
    result = run("simulate", "--unbalance", "1g*mm", "--revolutions", "3", "--steps", "32",
                 "--from", "hbm", "--json", "--plot", str(plot))
    assert result.exit_code == 0, result.output
    d = json.loads(result.output)
    assert d["failure"] == "" and d["revolutions_done"] == pytest.approx(3)
    rel = d["orbit_radius_last_revolution"]["A"] / d["hbm_orbit_radius"]["A"] - 1
    assert abs(rel) < 5e-3
    assert len(d["poincare"]["A"]) == 4
    assert plot.stat().st_size > 10_000


def test_compare_detects_drift(tmp_path):
    """A re-run matches the committed reference store; a changed clearance is reported."""
    from pathlib import Path

    ref = Path(__file__).resolve().parents[2] / "results" / "reference" / "quick-grid.h5"
    study = Path(__file__).resolve().parents[2] / "studies" / "quick-grid.yaml"
    same, moved = tmp_path / "same.h5", tmp_path / "moved.h5"
    first = run("sweep", str(study), "-o", str(same), "--quiet", "--backend", "serial")
    assert first.exit_code == 0
    assert run("compare", str(same), str(ref)).exit_code == 0
    assert run("sweep", str(study), "-o", str(moved), "--quiet", "--backend", "serial",
               "--set", "bearings[*].clearance=10.1 um").exit_code == 0
    result = run("compare", str(moved), str(ref), "--rtol", "1e-4")
    assert result.exit_code == 1
    assert "orbit_max" in result.output and "differences" in result.output
