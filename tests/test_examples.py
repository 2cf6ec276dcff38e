"""Every script in examples/ runs (fresh interpreter, Agg backend, outputs in a tmp dir).

Each run is also checked against something it does not compute itself: the numbers
``texstab`` commands print (README, regression values), the committed reference
store of ``texstab sweep studies/quick-fig5.yaml``, texstab's own store reader, or
a threshold found by a different algorithm.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from texstab.store import ResultStore

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
QUICK_FIG5 = ROOT / "results" / "reference" / "quick-fig5.h5"


def run_example(name: str, tmp_path: Path, *args: str | Path) -> str:
    """Run ``examples/<name> ARGS`` in ``tmp_path``; its stdout."""
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / name), *map(str, args)],
        cwd=tmp_path,
        env=os.environ | {"MPLBACKEND": "Agg"},
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def _reference_thresholds() -> dict[str, float]:
    with ResultStore.open_read(QUICK_FIG5) as store:
        return {r.key: r.scalars["threshold_kg_m"] for r in store.records()}


def test_every_example_has_a_test() -> None:
    tested = set(re.findall(r'run_example\(\s*"([a-z0-9_]+\.py)"', Path(__file__).read_text()))
    assert {p.name for p in EXAMPLES.glob("*.py")} == tested


def test_operating_point(tmp_path: Path) -> None:
    """Regression: the values `texstab solve --speed 2500 --unbalance 1g*mm` prints (README)."""
    out = run_example("operating_point.py", tmp_path, tmp_path)
    assert "stable: True, spectral radius 0.758016" in out
    assert "bearing A: max |u|/C 0.2051" in out
    assert (tmp_path / "orbit.png").stat().st_size > 10_000


def test_campbell_on_films(tmp_path: Path) -> None:
    """Regression: the whirl onset `texstab modes --support film` reports (README)."""
    out = run_example("campbell_films.py", tmp_path, tmp_path)
    assert "whirl onset of the balanced rotor: 162.3 rad/s" in out
    decs = [float(x) for x in re.findall(r"log dec ([+-][0-9.]+)", out)]
    assert decs[0] > 0 > decs[-1]  # stable below the onset, whirling above
    assert (tmp_path / "campbell.png").stat().st_size > 10_000


def test_bearing_design_chart(tmp_path: Path) -> None:
    """Both models' charts are the numbers `texstab bearing --sweep-eccentricity ...
    --json` prints (a separate process reading the same configuration); heavier load,
    smaller Sommerfeld number; the mass-conserving film ruptures more than Swift-Stieber's
    under the same load."""
    out = run_example("bearing_design_chart.py", tmp_path, tmp_path)
    rows = [line.split() for line in out.splitlines() if re.match(r"(reynolds|jfo) ", line)]
    assert len(rows) == 8
    for model in ("reynolds", "jfo"):
        mine = np.array([[float(v) for v in r[1:]] for r in rows if r[0] == model])
        np.testing.assert_allclose(mine[:, 0], [0.1, 0.2, 0.3, 0.4])
        assert np.all(np.diff(mine[:, 1]) < 0)  # S falls as e/C grows
        proc = subprocess.run(
            [sys.executable, "-m", "texstab.cli.main", "bearing", "--texture", "transverse:0.5",
             "--sweep-eccentricity", "0.1:0.4:4", "--cavitation", model, "--json"],
            capture_output=True, text=True, check=True, cwd=tmp_path,
        )
        points = json.loads(proc.stdout)["points"]
        np.testing.assert_allclose(mine[:, 1], [p["sommerfeld"] for p in points], atol=1e-4)
        np.testing.assert_allclose(mine[:, 2], [p["attitude_deg"] for p in points], atol=0.01)
        np.testing.assert_allclose(
            mine[:, 4], [p["coefficients_dimensionless"]["Kxy"] for p in points], atol=1e-3
        )
        assert (tmp_path / f"design-chart-{model}.png").stat().st_size > 10_000
    cav = dict(re.findall(r"load 5 N, (\w+): .* cavitated ([0-9.]+)", out))
    assert float(cav["jfo"]) > float(cav["reynolds"]) > 0


def test_fig5_curve_matches_the_sweep_command(tmp_path: Path) -> None:
    """The Python loop finds the thresholds `texstab sweep studies/quick-fig5.yaml` stored."""
    out = run_example("fig5_curve.py", tmp_path, tmp_path)
    found = re.findall(r"longitudinal, amplitude: 0.5\} (\d+) rad/s: ([0-9.]+) g mm", out)
    reference = _reference_thresholds()
    assert len(found) == 2
    for speed, value in found:
        expected = reference[f"speed={float(speed)}|texture=longitudinal 0.5"] * 1e6
        assert float(value) == pytest.approx(expected, abs=1e-4)
    assert (tmp_path / "fig5.png").stat().st_size > 10_000


def test_reading_a_store_with_plain_h5py(tmp_path: Path) -> None:
    """Plain h5py reads the same thresholds as texstab's store reader."""
    out = run_example("read_store_h5py.py", tmp_path, QUICK_FIG5)
    rows = re.findall(r"^\s+(speed=\S+(?: 0.5)?)\s+ok\s+threshold ([0-9.]+) g mm", out, re.M)
    printed = dict(rows)
    reference = _reference_thresholds()
    assert printed.keys() == reference.keys()
    for key, value in printed.items():
        assert float(value) == pytest.approx(reference[key] * 1e6, abs=1e-4)


def test_joblib_study(tmp_path: Path) -> None:
    """Verdicts agree with the threshold search: unstable below ~0.85 g mm, stable above."""
    run_example("joblib_study.py", tmp_path, tmp_path)
    rows = (tmp_path / "study.csv").read_text().splitlines()[1:]
    assert len(rows) == 6
    threshold = _reference_thresholds()["speed=2500.0|texture=smooth"] * 1e6  # 0.851 g mm
    for row in rows:
        clearance, unbalance, ok, stable = row.split(",")[:4]
        assert ok == "True"
        if clearance == "10.0":
            assert stable == str(float(unbalance) > threshold)
