"""Compile the Reynolds film kernels once, before a parallel study starts its workers.

The compiled kernels (:mod:`texstab.film.kernels`, numba ``cache=True``) compile on
their first call in a fresh install (about 17 s of CPU) and load from numba's cache
afterwards (0.2 s). Study workers started on an empty cache would each compile their
own copy; :func:`kernels_cached` tells, from the file system alone (importing numba
takes 0.3-0.5 s), whether the cache already holds them, and :func:`warm_up` compiles
them in the calling process, so that the workers started after it load them
(docs/performance.md, "First-use compilation"), for the films of a study's base
configuration (a grid whose points change the mesh may still compile the other
factorisation's signature in its workers).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from texstab.film.bearing import FilmBearing

#: the kernels the film calls from Python (the others are compiled into them)
ENTRY_POINTS = ("face_coefficients", "solve_lcp")


def cache_dirs() -> list[Path]:
    """Where numba keeps the cache of :mod:`texstab.film.kernels`: ``NUMBA_CACHE_DIR``
    when set, else ``__pycache__`` next to the module, or (when that is not writable)
    numba's user-wide cache directory (``$XDG_CACHE_HOME/numba``, ``~/.cache/numba``)."""
    env = os.environ.get("NUMBA_CACHE_DIR")
    if env:
        return [Path(env)]
    user = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "numba"
    return [Path(__file__).resolve().parent / "__pycache__", user]


def kernels_cached() -> bool:
    """True if numba's cache has an index file for every :data:`ENTRY_POINTS` kernel of
    this Python version (a stale index, after an upgrade, also counts: the workers then
    compile as they would without the check)."""
    tag = f"py{sys.version_info.major}{sys.version_info.minor}.nbi"
    dirs = [d for d in cache_dirs() if d.is_dir()]
    return all(
        any(next(d.rglob(f"kernels.{name}-*.{tag}"), None) is not None for d in dirs)
        for name in ENTRY_POINTS
    )


def warm_up(films: Sequence[FilmBearing], speed: float = 2500.0) -> None:
    """Compile (or load) the kernels for ``films`` in this process: one batch with
    Jacobians on each (the calls, argument types and factorisation of a study's harmonic
    balance; numba compiles a kernel whole, whatever branches the data take), the journal
    centred (no contact whatever the texture), ``speed`` in rad/s."""
    for film in films:
        q = np.zeros((2, 4))
        film.batch_full(q, q, speed)
