"""texstab info / compare / export and the output options of sweep: JSON, CSV, refusals."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

from texstab.cli.main import main
from texstab.store import ResultStore
from texstab.store.compare import compare_stores

ROOT = Path(__file__).resolve().parents[2]
FIG5 = ROOT / "results" / "reference" / "quick-fig5.h5"
GRID = ROOT / "studies" / "quick-grid.yaml"


def run(*args: str):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def test_info_rows_keep_the_creation_time_whole():
    result = run("info", FIG5)
    assert result.exit_code == 0, result.output
    line = next(ln for ln in result.output.splitlines() if " created " in ln)
    created = json.loads(run("info", "--json", FIG5).output)["created"]
    assert created.count(":") == 3 and created in line  # the time's colons stay in the value


def test_info_json():
    d = json.loads(run("info", "--json", FIG5).output)
    assert (d["kind"], d["n_points"], d["n_ok"], d["pending"]) == ("bisect-unbalance", 4, 4, 0)
    assert d["state"].startswith("finished") and not d["running"]
    assert len(d["points_table"]) == 4
    assert {p["status"] for p in d["points_table"]} == {"ok"}


def doubled_thresholds(tmp_path: Path) -> Path:
    other = tmp_path / "other.h5"
    shutil.copyfile(FIG5, other)
    with h5py.File(other, "r+") as f:  # edit a copy: layout v1 has no file digest
        for name in f["points"]:
            scalars = f[f"points/{name}/scalars"]
            scalars.attrs["threshold_kg_m"] = 2 * scalars.attrs["threshold_kg_m"]
    return other


def test_compare_refuses_a_nan_tolerance(tmp_path):
    """Review item 6: `--rtol nan` passed everything."""
    for option in ("--rtol", "--atol"):
        for bad in ("nan", "-1", "inf"):
            result = run("compare", FIG5, FIG5, option, bad)
            assert result.exit_code == 2 and f"Invalid value for {option}" in result.output
    with pytest.raises(ValueError, match="rtol must be a finite number"):
        compare_stores(FIG5, FIG5, rtol=float("nan"))


def test_compare_json(tmp_path):
    same = json.loads(run("compare", "--json", FIG5, FIG5).output)
    assert same["agree"] and same["differences"] == []
    result = CliRunner().invoke(main, ["compare", "--json", str(FIG5), str(FIG5)])
    assert result.exit_code == 0


def test_export_csv_reads_back_the_summary_and_the_curves(tmp_path):
    result = run("export", FIG5, "--csv", "-o", tmp_path)
    assert result.exit_code == 0, result.output
    store = ResultStore.open_read(FIG5)
    table = store.summary()
    with (tmp_path / "quick-fig5-summary.csv").open(encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert [r["key"] for r in rows] == list(table["key"])
    thresholds = [float(r["scalars/threshold_kg_m"]) for r in rows]
    np.testing.assert_array_equal(thresholds, table["scalars/threshold_kg_m"])  # bit for bit
    curve = store.result("curve smooth")
    lines = (tmp_path / "quick-fig5-curve_smooth.csv").read_text(encoding="utf-8").splitlines()
    assert "# texture = smooth" in lines
    data = list(csv.DictReader(ln for ln in lines if not ln.startswith("#")))
    np.testing.assert_array_equal(
        [float(r["threshold_kg_m"]) for r in data], curve.arrays["threshold_kg_m"]
    )
    assert run("export", FIG5).exit_code == 2  # the format must be named


@pytest.mark.parametrize("workers", ["0", "-1", "1000"])
def test_bad_worker_counts_are_refused_before_any_file_exists(tmp_path, workers):
    """Review item 7: `--workers 0` left an empty store that blocked the next run."""
    out = tmp_path / "grid.h5"
    result = run("sweep", GRID, "-o", out, "--workers", workers, "--quiet")
    assert result.exit_code == 2 and "Invalid value for '--workers'" in result.output
    assert not out.exists()


def test_a_run_that_fails_before_any_point_leaves_no_file(tmp_path):
    from texstab.config.build import build_config, load_source
    from texstab.studies.runner import run_study

    src = load_source(str(GRID), [])
    out = tmp_path / "grid.h5"
    with pytest.raises(ValueError, match="workers"):
        run_study(build_config(src), "x", out, workers=0, src=src, quiet=True)
    assert not out.exists()


@pytest.mark.parametrize("name", ["../../escape", "a/b", ".hidden"])
def test_a_name_that_is_not_a_file_name_is_refused(tmp_path, name, monkeypatch):
    """Review item 8: `name: ../../x` wrote outside results/.  Refused by the
    configuration's name rule (path separators) or, for what it allows, by the
    command's file-name check (a leading '.')."""
    monkeypatch.chdir(tmp_path)
    result = run("sweep", GRID, "--set", f"name={name}", "--quiet")
    assert result.exit_code == 2
    assert "cannot be used as the file name" in result.output or "path separator" in result.output
    assert not list(tmp_path.rglob("*.h5"))


def test_retry_failed_needs_resume(tmp_path):
    result = run("sweep", GRID, "-o", tmp_path / "g.h5", "--retry-failed")
    assert result.exit_code == 2 and "--retry-failed" in result.output
