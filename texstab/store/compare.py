"""Comparing two study files point by point: the regression check of ``texstab compare``.

Points are matched by key.  A difference is reported when a point is missing
on one side, its status or a string differs, or a scalar or array moved by
more than ``rtol`` relative to the larger magnitude (plus ``atol``).  Solver
bookkeeping (iteration counts, residual histories, timings) is ignored by
default: it may legitimately change with the machine while the results do not.
"""

from __future__ import annotations

import fnmatch
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .hdf5 import ResultStore

#: Quantities not compared by default (glob patterns on their names).
DEFAULT_IGNORE = ("*iterations*", "*n_film_solves*", "*residual_norms*", "*n_evaluations*")


@dataclass(frozen=True)
class Difference:
    """One thing that moved between the two files."""

    key: str
    quantity: str
    a: str
    b: str
    relative: float | None = None

    def as_dict(self) -> dict[str, object]:
        """Plain data for JSON (``relative`` is ``None`` when not a numeric difference)."""
        relative = self.relative
        if relative is not None and not math.isfinite(relative):
            relative = None
        return {"point": self.key, "quantity": self.quantity, "a": self.a, "b": self.b,
                "relative": relative}


def _rel(a: np.ndarray, b: np.ndarray, atol: float) -> float:
    scale = max(float(np.max(np.abs(a), initial=0.0)), float(np.max(np.abs(b), initial=0.0)))
    diff = float(np.max(np.abs(a - b), initial=0.0))
    return 0.0 if diff <= atol else diff / max(scale, 1e-300)


def compare_stores(
    path_a: str | Path,
    path_b: str | Path,
    rtol: float = 1e-6,
    atol: float = 0.0,
    ignore: Sequence[str] = DEFAULT_IGNORE,
) -> list[Difference]:
    """Differences between two study files (empty when they agree).

    ``rtol`` and ``atol`` must be finite and >= 0 (``ValueError`` otherwise: a NaN
    tolerance would make every comparison pass).
    """
    for name, value in (("rtol", rtol), ("atol", atol)):
        if not isinstance(value, int | float) or not math.isfinite(value) or value < 0:
            raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")

    def ignored(name: str) -> bool:
        return any(fnmatch.fnmatch(name, pattern) for pattern in ignore)

    out: list[Difference] = []
    with ResultStore.open_read(path_a) as sa, ResultStore.open_read(path_b) as sb:
        if sa.kind != sb.kind:
            out.append(Difference("", "study kind", sa.kind, sb.kind))
        ra = {r.key: r for r in sa.records()}
        rb = {r.key: r for r in sb.records()}
        for key in sorted(set(ra) ^ set(rb)):
            out.append(
                Difference(
                    key,
                    "point",
                    "present" if key in ra else "missing",
                    "present" if key in rb else "missing",
                )
            )
        for key in sorted(set(ra) & set(rb)):
            a, b = ra[key], rb[key]
            if a.status != b.status:
                out.append(Difference(key, "status", a.status, b.status))
                continue
            for name in sorted(set(a.strings) | set(b.strings)):
                if not ignored(name) and a.strings.get(name) != b.strings.get(name):
                    out.append(
                        Difference(key, name, str(a.strings.get(name)), str(b.strings.get(name)))
                    )
            for kind, da, db in (("", a.scalars, b.scalars), ("", a.arrays, b.arrays)):
                for name in sorted(set(da) | set(db)):
                    if ignored(name):
                        continue
                    if name not in da or name not in db:
                        out.append(
                            Difference(
                                key,
                                kind + name,
                                "present" if name in da else "missing",
                                "present" if name in db else "missing",
                            )
                        )
                        continue
                    va, vb = np.asarray(da[name]), np.asarray(db[name])
                    if va.shape != vb.shape:
                        out.append(Difference(key, name, f"shape {va.shape}", f"shape {vb.shape}"))
                        continue
                    if va.dtype == bool or vb.dtype == bool:
                        if not np.array_equal(va, vb):
                            out.append(Difference(key, name, "differs", "differs"))
                        continue
                    rel = _rel(va, vb, atol)
                    if rel > rtol:
                        show = (
                            (lambda v: f"{float(v):.10g}")
                            if va.ndim == 0
                            else (lambda v: f"array max {float(np.max(np.abs(v))):.6g}")
                        )
                        out.append(Difference(key, name, show(va), show(vb), rel))
    return out
