"""The Python examples of docs/api.md and of the README run and give the documented numbers."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


def python_blocks(path: Path) -> list[str]:
    return re.findall(r"```python\n(.*?)```", path.read_text(encoding="utf-8"), flags=re.S)


def _block(path: Path, marker: str) -> str:
    (block,) = [b for b in python_blocks(path) if marker in b]
    return block


def run_block(code: str, where: Path) -> tuple[str, dict]:
    namespace: dict = {}
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, str(where), "exec"), namespace)
    return out.getvalue(), namespace


@pytest.mark.parametrize("page", ["docs/api.md", "README.md"])
def test_operating_point_in_five_lines(page: str) -> None:
    """Regression: the values `texstab solve --speed 2500 --unbalance 1g*mm` prints (README)."""
    code = _block(ROOT / page, "solve_operating_point")
    assert len(code.strip().splitlines()) <= 5
    out, _ = run_block(code, ROOT / page)
    stable, rho, ecc = out.split()
    assert stable == "True"
    assert float(rho) == pytest.approx(0.758016, abs=1e-6)
    assert float(ecc) == pytest.approx(0.2051, abs=1e-4)


def test_bearing_example_models_and_placements() -> None:
    """The load asked for is carried; the JFO point's load is that of an independent
    solve_jfo at its journal position, and vertical; the tilted journal carries moments;
    at the light reference load nothing cavitates, so the mass-conserving film and the
    Reynolds LCP (different algorithms) place the journal alike."""
    from texstab.film import bearing_characteristics, solve_jfo

    page = ROOT / "docs" / "api.md"
    _, ns = run_block(_block(page, "bearing_characteristics"), page)
    bearing, ch, jfo, tilted = ns["bearing"], ns["ch"], ns["jfo"], ns["tilted"]
    assert ch.cavitated_fraction == 0.0
    np.testing.assert_allclose(ch.load, [0.0, -0.108], atol=1e-12)
    np.testing.assert_allclose(solve_jfo(bearing, jfo.q, 2500.0).force[:2], -jfo.load,
                               rtol=1e-12)
    assert jfo.damping is None and abs(jfo.load[0]) < 1e-9 * jfo.load_magnitude
    light = bearing_characteristics(bearing, 2500.0, load=0.108, cavitation="jfo")
    np.testing.assert_allclose(light.q, ch.q, rtol=1e-6, atol=1e-6 * bearing.clearance)
    assert tilted.moment.shape == (2,) and np.abs(tilted.moment).max() > 0
    assert len(ns["chart"]) == 3 and ns["table"].stiffness.shape == (3, 2, 2)


def test_process_settings_block_runs() -> None:
    page = ROOT / "docs" / "api.md"
    run_block(_block(page, "configure_process()  # first"), page)


@pytest.mark.slow
@pytest.mark.parametrize("page", ["docs/api.md", "README.md"])
def test_fig5_curve_in_ten_lines(page: str) -> None:
    """The loop agrees, within its 1 % tolerance, with the paper-fig5 study's thresholds
    (docs/reproduction.md: longitudinal 0.832 g mm at 2500 rad/s, 0.579 at 3000, on the
    default 48 x 24 film mesh)."""
    code = _block(ROOT / page, "threshold_search")
    assert len(code.strip().splitlines()) <= 10
    out, _ = run_block(code, ROOT / page)
    found = [float(v) for v in re.findall(r"([0-9.]+) g mm \(converged\)", out)]
    assert len(found) == 3
    assert found[0] == pytest.approx(0.832, rel=0.015)
    assert found[2] == pytest.approx(0.579, rel=0.015)
    assert found[0] > found[1] > found[2]


@pytest.mark.slow
def test_study_block_reproduces_the_reference_store(tmp_path, monkeypatch) -> None:
    """The study run from Python stores what `texstab sweep` stored (results/reference)."""
    from texstab.store.compare import compare_stores

    page = ROOT / "docs" / "api.md"
    code = _block(page, "run_study_file").replace(
        '"studies/quick-fig5.yaml"', repr(str(ROOT / "studies" / "quick-fig5.yaml"))
    )
    monkeypatch.chdir(tmp_path)
    run_block(code, page)
    assert compare_stores(tmp_path / "quick-fig5.h5", ROOT / "results/reference/quick-fig5.h5",
                          rtol=1e-9) == []
    assert list((tmp_path / "figures").glob("*.png"))


def test_run_study_file_refuses_a_configuration_without_study(tmp_path) -> None:
    import texstab

    with pytest.raises(texstab.ConfigError, match=r"^study .*no `study:` section"):
        texstab.run_study_file(None, tmp_path / "out.h5")
    assert not (tmp_path / "out.h5").exists()


def test_run_study_file_refuses_to_replace_a_file_unless_asked(tmp_path) -> None:
    import texstab

    existing = tmp_path / "out.h5"
    existing.write_bytes(b"not mine")
    with pytest.raises(FileExistsError, match="use --resume to continue it or --overwrite"):
        texstab.run_study_file(ROOT / "studies" / "quick-fig5.yaml", existing)
    assert existing.read_bytes() == b"not mine"
