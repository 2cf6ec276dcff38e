"""Numerical homogenization cell problems for arbitrary periodic textures.

Unit cell ``Y = [0, 1)^2`` (``y1`` along the sliding direction theta, ``y2`` along z),
local gap ``h(y) = h0 + t(y)`` (units of C) with the texture ``t`` on the stationary
surface (positive where the surface is recessed: dimples, grooves). Periodic problems
(Bayada, Martin & Vazquez 2005; Almqvist et al. 2007)::

    div(h^3 grad w_j) = -d(h^3)/dy_j      (j = 1, 2)
    div(h^3 grad w_3) =  d h /dy_1

and the homogenized factors, the cell averages of the local flux
``Q = h^3 (G + grad w) - h/2 e_1`` for a unit macroscopic gradient ``G`` or the Couette
drive::

    A_ij = < h^3 (delta_ij + d w_j / d y_i) >,    B_i = < h delta_i1 - h^3 d w_3 / d y_i >.

Discretisation: ``n x n`` periodic cell-centred finite volumes, two-point fluxes with
``h^3`` at the exact face midpoints; the averages are taken over the faces normal to
``y_i`` (the discrete flux through every cross-section is the same, so this is the exact
discrete mean flux). For a texture varying in one direction only, the discrete problem
reduces to periodic midpoint quadratures of ``h^-3``, ``h^-2``, ``h^3`` and is
spectrally accurate: it reproduces the closed forms of :mod:`~texstab.film.flow_factors`
to round-off for moderate ``n``.

The factors are tabulated once per texture over ``h0`` and interpolated by cubic splines
(values and exact spline derivatives, so film Jacobians stay consistent with the
interpolant); films thinner than the first table point are treated as contact.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray
from scipy.sparse.linalg import splu

from texstab.film.errors import FilmContactError
from texstab.film.flow_factors import FlowFactors, Texture

ShapeFn = Callable[[NDArray[np.float64], NDArray[np.float64]], NDArray[np.float64]]


# ---------------------------------------------------------------------------- textures
def _sinusoid_transverse(amplitude: float) -> ShapeFn:
    return lambda y1, y2: amplitude * np.sin(2 * np.pi * y1) + 0.0 * y2


def _sinusoid_longitudinal(amplitude: float) -> ShapeFn:
    return lambda y1, y2: amplitude * np.sin(2 * np.pi * y2) + 0.0 * y1


def _sinusoid_2d(amplitude: float) -> ShapeFn:
    return lambda y1, y2: amplitude * np.sin(2 * np.pi * y1) * np.sin(2 * np.pi * y2)


def _dimples(amplitude: float, radius: float = 0.3) -> ShapeFn:
    """Circular flat-bottomed dimple of depth ``amplitude`` and radius ``radius`` (cell
    units), centred in the cell; the mean gap is kept at ``h0`` (the texture has zero
    mean), so ``h = h0 + amplitude (indicator - area fraction)``."""
    if not 0.0 < radius < 0.5:
        raise ValueError("dimple radius must be in (0, 0.5) cell lengths")
    frac = np.pi * radius**2

    def t(y1: NDArray, y2: NDArray) -> NDArray:
        inside = (y1 - 0.5) ** 2 + (y2 - 0.5) ** 2 < radius**2
        return amplitude * (inside.astype(float) - frac)

    return t


def _grooves(amplitude: float, width: float = 0.5, direction: int = 1) -> ShapeFn:
    """Rectangular grooves of depth ``amplitude`` and width ``width`` (cell units), zero
    mean; ``direction = 1``: the gap varies along y1 (grooves across the sliding
    direction), ``2``: along y2 (grooves along the sliding direction)."""
    if not 0.0 < width < 1.0:
        raise ValueError("groove width must be in (0, 1) cell lengths")
    if direction not in (1, 2):
        raise ValueError("groove direction must be 1 or 2")

    def t(y1: NDArray, y2: NDArray) -> NDArray:
        y = y1 if direction == 1 else y2
        inside = np.abs(y - 0.5) < 0.5 * width
        return amplitude * (inside.astype(float) - width)

    return t


#: Registered texture shapes: name -> factory(amplitude, **params) -> t(y1, y2).
REGISTRY: dict[str, Callable[..., ShapeFn]] = {
    "sinusoid_transverse": _sinusoid_transverse,
    "sinusoid_longitudinal": _sinusoid_longitudinal,
    "sinusoid_2d": _sinusoid_2d,
    "dimples": _dimples,
    "grooves": _grooves,
}


def texture_shape(name: str, amplitude: float, **params: Any) -> ShapeFn:
    """Texture function ``t(y1, y2)`` (units of C) of a registered shape."""
    if name not in REGISTRY:
        raise ValueError(f"unknown texture shape {name!r}; registered: {sorted(REGISTRY)}")
    return REGISTRY[name](float(amplitude), **params)


# ---------------------------------------------------------------------------- cell solve
@dataclass(frozen=True, eq=False)
class CellGrid:
    """Periodic ``n x n`` grid of the unit cell with the texture sampled at the faces.

    ``t1`` (n, n): texture on the faces normal to y1 at ``(i/n, (k+1/2)/n)``; ``t2``
    likewise on the faces normal to y2; ``tc`` at the cell centres. Index ``[i, k]``:
    ``i`` along y1, ``k`` along y2.
    """

    n: int
    t1: NDArray[np.float64]
    t2: NDArray[np.float64]
    tc: NDArray[np.float64]

    @classmethod
    def build(cls, shape: ShapeFn, n: int = 64) -> CellGrid:
        """Sample ``shape`` on an ``n x n`` grid."""
        if n < 4:
            raise ValueError("cell grid needs n >= 4")
        c = (np.arange(n) + 0.5) / n
        f = np.arange(n) / n
        t1 = np.asarray(shape(f[:, None] + 0 * c[None, :], c[None, :] + 0 * f[:, None]), float)
        t2 = np.asarray(shape(c[:, None] + 0 * f[None, :], f[None, :] + 0 * c[:, None]), float)
        tc = np.asarray(shape(c[:, None] + 0 * c[None, :], c[None, :] + 0 * c[:, None]), float)
        return cls(n=n, t1=t1, t2=t2, tc=tc)

    @property
    def contact_gap(self) -> float:
        """``-min t``: the plain film at which the surfaces touch."""
        return float(-min(self.t1.min(), self.t2.min(), self.tc.min()))


def solve_cell(grid: CellGrid, h0: float) -> dict[str, float]:
    """Homogenized factors ``{'a11', 'a12', 'a21', 'a22', 'b1', 'b2'}`` of the cell at
    plain film ``h0`` (units of C).

    Raises :class:`FilmContactError` if ``h0 + t <= 0`` anywhere.
    """
    n = grid.n
    h1 = h0 + grid.t1  # faces normal to y1: face [i, k] between cells (i-1, k) and (i, k)
    h2 = h0 + grid.t2  # faces normal to y2: face [i, k] between cells (i, k-1) and (i, k)
    hmin = float(min(h1.min(), h2.min(), (h0 + grid.tc).min()))
    if not hmin > 0.0:
        raise FilmContactError(hmin, grid.contact_gap)
    c1 = h1**3
    c2 = h2**3
    dy = 1.0 / n
    idx = np.arange(n * n).reshape(n, n)
    west = np.roll(idx, 1, axis=0)  # cell (i-1, k): face [i, k] is its east face
    south = np.roll(idx, 1, axis=1)
    rows = np.concatenate([idx.ravel(), idx.ravel(), west.ravel(), south.ravel()])
    cols = np.concatenate([west.ravel(), south.ravel(), idx.ravel(), idx.ravel()])
    vals = -np.concatenate([c1.ravel(), c2.ravel(), c1.ravel(), c2.ravel()])
    diag = c1 + np.roll(c1, -1, axis=0) + c2 + np.roll(c2, -1, axis=1)
    # pin cell 0 (the operator annihilates constants; the right-hand sides have zero sum):
    # drop the couplings of row 0 and put 1 on its diagonal
    all_rows = np.concatenate([rows, idx.ravel()])
    all_cols = np.concatenate([cols, idx.ravel()])
    all_vals = np.concatenate([vals, diag.ravel()])
    keep = all_rows != 0
    all_rows = np.append(all_rows[keep], 0)
    all_cols = np.append(all_cols[keep], 0)
    all_vals = np.append(all_vals[keep], 1.0)
    K = sp.csc_matrix((all_vals, (all_rows, all_cols)), shape=(n * n, n * n))
    lu = splu(K)

    def div_face(g1: NDArray, g2: NDArray) -> NDArray:
        """Net outflow of the face fields (g1 on y1-faces, g2 on y2-faces) per cell."""
        return (np.roll(g1, -1, axis=0) - g1 + np.roll(g2, -1, axis=1) - g2) * dy

    zero = np.zeros((n, n))
    # sum_f h_f^3 (w_nb - w_i) = dy * (outflow of the drive) with drive -h^3 e_j or h e_1
    rhs = np.stack(
        [
            div_face(c1, zero).ravel(),  # j = 1: div(h^3 grad w) = -d(h^3)/dy1
            div_face(zero, c2).ravel(),  # j = 2
            -div_face(h1, zero).ravel(),  # w_3: div(h^3 grad w) = d h / dy1
        ],
        axis=1,
    )
    rhs[0] = 0.0
    w = lu.solve(rhs)
    w = w.reshape(n, n, 3)

    def grad1(v: NDArray) -> NDArray:  # on y1-faces: (v(i) - v(i-1)) / dy
        return (v - np.roll(v, 1, axis=0)) / dy

    def grad2(v: NDArray) -> NDArray:
        return (v - np.roll(v, 1, axis=1)) / dy

    w1, w2, w3 = w[..., 0], w[..., 1], w[..., 2]
    return {
        "a11": float(np.mean(c1 * (1.0 + grad1(w1)))),
        "a12": float(np.mean(c1 * grad1(w2))),
        "a21": float(np.mean(c2 * grad2(w1))),
        "a22": float(np.mean(c2 * (1.0 + grad2(w2)))),
        "b1": float(np.mean(h1 - c1 * grad1(w3))),
        "b2": float(np.mean(-c2 * grad2(w3))),
    }


# ---------------------------------------------------------------------------- tables
@dataclass(frozen=True, eq=False)
class TabulatedFlowFactors:
    """Cubic-spline tables of A11, A22, B1 over ``h0`` (see :func:`tabulate`).

    ``h0`` (K,) table nodes, ``a11``, ``a22``, ``b1`` (K,) values; ``contact_gap`` the
    first node (thinner films are treated as contact); ``h_max`` the last node (thicker
    films raise ``ValueError``).
    """

    h0: NDArray[np.float64]
    a11: NDArray[np.float64]
    a22: NDArray[np.float64]
    b1: NDArray[np.float64]
    description: str = ""
    _splines: tuple = field(init=False, repr=False)

    def __post_init__(self) -> None:
        # imported here: scipy.interpolate (with scipy.optimize and scipy.special) adds
        # 0.3 s to every worker's start-up, and only tabulated textures need it
        from scipy.interpolate import CubicSpline

        sps = tuple(
            CubicSpline(self.h0, v, bc_type="not-a-knot") for v in (self.a11, self.a22, self.b1)
        )
        object.__setattr__(self, "_splines", sps + tuple(s.derivative() for s in sps))

    @property
    def contact_gap(self) -> float:
        return float(self.h0[0])

    @property
    def h_max(self) -> float:
        return float(self.h0[-1])

    def evaluate(self, h0: NDArray[np.float64]) -> FlowFactors:
        """Factors and their ``d/dh0`` at ``h0`` (any shape)."""
        h = np.asarray(h0, dtype=float)
        if h.size and (h.min() < self.h0[0] or h.max() > self.h0[-1]):
            if h.min() < self.h0[0]:
                raise FilmContactError(float(h.min()), self.contact_gap)
            raise ValueError(
                f"plain film {float(h.max()):.4g} above the factor table range "
                f"(h0 <= {self.h_max:.4g})"
            )
        s = self._splines
        return FlowFactors(s[0](h), s[1](h), s[2](h), s[3](h), s[4](h), s[5](h))


def table_nodes(gap: float, h_max: float, count: int, margin: float) -> NDArray[np.float64]:
    """Nodes clustered towards the contact end: ``gap + margin + (h_max - gap - margin) s^2``
    with ``s`` uniform in [0, 1]."""
    lo = gap + margin
    s = np.linspace(0.0, 1.0, count)
    return lo + (h_max - lo) * s**2


def tabulate(
    shape: ShapeFn,
    n_cell: int = 64,
    h_max: float = 2.05,
    count: int = 48,
    margin: float = 0.02,
    symmetry_tol: float = 1e-8,
    description: str = "",
) -> TabulatedFlowFactors:
    """Solve the cell problems at ``count`` films from contact + ``margin`` to ``h_max``.

    Raises ``ValueError`` if the cross factors ``A12, A21, B2`` exceed ``symmetry_tol``
    relative to ``A11`` (the film operator assumes a symmetric cell).
    """
    grid = CellGrid.build(shape, n_cell)
    gap = max(grid.contact_gap, 0.0)
    nodes = table_nodes(gap, h_max, count, margin)
    vals = np.empty((count, 3))
    for k, h in enumerate(nodes):
        f = solve_cell(grid, float(h))
        cross = max(abs(f["a12"]), abs(f["a21"]), abs(f["b2"]))
        if cross > symmetry_tol * f["a11"]:
            raise ValueError(
                f"texture cell is not symmetric (cross factor {cross:.3g} at h0 = {h:.3g}); "
                "the film operator supports A12 = A21 = B2 = 0 only"
            )
        vals[k] = f["a11"], f["a22"], f["b1"]
    return TabulatedFlowFactors(nodes, vals[:, 0], vals[:, 1], vals[:, 2], description)


def _cache_key(name: str, amplitude: float, params: dict, settings: dict) -> str:
    text = json.dumps(
        {
            "name": name,
            "amplitude": amplitude,
            "params": params,
            "settings": settings,
            "version": 1,
        },
        sort_keys=True,
    )
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def tabulated_texture(
    name: str,
    amplitude: float,
    cache_dir: str | Path | None = None,
    n_cell: int = 64,
    h_max: float = 2.05,
    count: int = 48,
    margin: float = 0.02,
    **params: Any,
) -> Texture:
    """A :class:`Texture` of kind ``'tabulated'`` for a registered shape.

    With ``cache_dir`` the table is stored as ``<key>.npz`` keyed by a hash of the
    texture definition and the table settings, and reused on later calls.
    """
    settings = {"n_cell": n_cell, "h_max": h_max, "count": count, "margin": margin}
    desc = f"{name}(amplitude={amplitude}, {params})"
    path = None
    if cache_dir is not None:
        key = _cache_key(name, float(amplitude), params, settings)
        path = Path(cache_dir) / f"film-factors-{key}.npz"
        if path.exists():
            d = np.load(path)
            table = TabulatedFlowFactors(d["h0"], d["a11"], d["a22"], d["b1"], desc)
            return Texture("tabulated", float(amplitude), table)
    table = tabulate(
        texture_shape(name, amplitude, **params), n_cell, h_max, count, margin, description=desc
    )
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".tmp.npz")
        np.savez(tmp, h0=table.h0, a11=table.a11, a22=table.a22, b1=table.b1)
        tmp.replace(path)
    return Texture("tabulated", float(amplitude), table)
