"""`--resume --retry-failed` computes the failed points of a study again (review item 1)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from click.testing import CliRunner

import texstab.studies.runner as runner
from texstab.cli.main import main
from texstab.config.build import build_config, load_source
from texstab.store import ResultStore
from texstab.studies.runner import run_study

STUDY = Path(__file__).resolve().parents[2] / "studies" / "quick-grid.yaml"
GRID = ["study={kind: grid, parameters: {speed: [2500 rad/s, 3000 rad/s]}}",
        "solver={harmonics: 3, samples: 16, floquet_modes: 8}"]


def test_retry_failed_recomputes_exactly_the_failed_points(tmp_path, monkeypatch):
    src = load_source(None, GRID)
    cfg = build_config(src)
    real = runner.operating_point_record

    def killed_at_3000(task):  # as if the worker had been killed for memory at 3000 rad/s
        if "3000" in task.key:
            raise MemoryError("worker killed")
        return real(task)

    path = tmp_path / "grid.h5"
    monkeypatch.setattr(runner, "operating_point_record", killed_at_3000)
    run_study(cfg, "grid", path, backend="serial", quiet=True, src=src)
    assert ResultStore.open_read(path).n_failed == 1
    computed = []
    run_study(cfg, "grid", path, backend="serial", quiet=True, src=src, resume=True,
              on_record=lambda r: computed.append(r.key))
    assert computed == []  # a plain resume keeps a recorded failure
    monkeypatch.setattr(runner, "operating_point_record", real)
    run_study(cfg, "grid", path, backend="serial", quiet=True, src=src, resume=True,
              retry_failed=True, on_record=lambda r: computed.append(r.key))
    assert len(computed) == 1 and "3000" in computed[0]
    fresh = run_study(cfg, "grid", tmp_path / "fresh.h5", backend="serial", quiet=True, src=src)
    retried = ResultStore.open_read(path)
    assert (retried.n_ok, retried.n_failed) == (2, 0) and retried.finished

    def plain(p):
        return [dataclasses.replace(r, wall_s=0.0) for r in ResultStore.open_read(p).records()]

    assert plain(path) == plain(fresh)


def test_retry_failed_from_the_command_line(tmp_path):
    out = tmp_path / "grid.h5"
    args = ["sweep", str(STUDY), "-o", str(out), "--quiet", "--backend", "serial"]
    result = CliRunner().invoke(main, [*args, "--set", GRID[0], "--set", GRID[1]])
    assert result.exit_code == 0, result.output
    again = CliRunner().invoke(
        main, [*args, "--set", GRID[0], "--set", GRID[1], "--resume", "--retry-failed"]
    )
    assert again.exit_code == 0, again.output
    assert len(ResultStore.open_read(out)) == 2
