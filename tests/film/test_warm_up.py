"""Compiling the film kernels before a parallel study's workers start (texstab.film.warm_up)."""

from __future__ import annotations

import fnmatch
import sys
from pathlib import Path

import texstab.film.kernels as kernels
import texstab.studies.runner as runner
from texstab.config import load_config
from texstab.film.bearing import FilmBearing
from texstab.film.warm_up import ENTRY_POINTS, cache_dirs, kernels_cached, warm_up


def test_index_file_names_are_numbas():
    """The file-system check looks for the index files numba itself writes (its cache
    locator asked directly) in the directories it names."""
    tag = f"py{sys.version_info.major}{sys.version_info.minor}.nbi"
    for name in ENTRY_POINTS:
        index = Path(getattr(kernels, name)._cache._cache_file._index_path)
        assert fnmatch.fnmatch(index.name, f"kernels.{name}-*.{tag}")
        assert any(index.is_relative_to(d) for d in cache_dirs())


def test_kernels_cached_reads_the_cache_directory(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    assert cache_dirs() == [tmp_path]
    assert not kernels_cached()
    tag = f"py{sys.version_info.major}{sys.version_info.minor}.nbi"
    sub = tmp_path / "work" / "texstab" / "film"
    sub.mkdir(parents=True)
    (sub / f"kernels.solve_lcp-472.{tag}").touch()
    assert not kernels_cached()  # one entry point only
    (sub / f"kernels.face_coefficients-63.{tag}").touch()
    assert kernels_cached()


def test_warm_up_compiles_the_entry_points():
    film = FilmBearing(2.5e-3, 5e-3, 1e-5, 0.002, 0.0, -1e5)
    warm_up([film])
    for name in ENTRY_POINTS:
        assert getattr(kernels, name).signatures


def test_parallel_study_compiles_first_only_on_an_empty_cache(monkeypatch):
    calls = []
    monkeypatch.setattr("texstab.film.warm_up.warm_up", lambda films: calls.append(len(films)))
    cfg = load_config(None)
    monkeypatch.setattr("texstab.film.warm_up.kernels_cached", lambda: True)
    runner.compile_for_workers(cfg)
    assert calls == []
    monkeypatch.setattr("texstab.film.warm_up.kernels_cached", lambda: False)
    runner.compile_for_workers(cfg)
    assert calls == [2]
