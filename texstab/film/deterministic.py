"""Deterministic textures: a periodic texture resolved on the film mesh.

The homogenized film (:mod:`~texstab.film.flow_factors`, :mod:`~texstab.film.cell`)
replaces a texture by flow factors of the plain film ``h0``: the limit of infinitely
many periods. A *deterministic* texture is the same texture with a stated number of
periods, drawn on the film grid: the local gap is

    h(theta, zeta) = h0(theta, zeta) + t(y1, y2),
    y1 = k1 theta / (2 pi) - phase1,    y2 = k2 (zeta + 1/2) - phase2   (mod 1),

with ``t`` the cell shape of :data:`texstab.film.cell.REGISTRY` (units of C, zero mean,
positive where the bearing surface is recessed), ``k1`` periods around the
circumference and ``k2`` along the axis, and the film operator is the smooth-film one
(``A11 = A22 = h^3``, ``B1 = h``) at that local gap. The texture is on the stationary
bearing surface (DESIGN §2: smooth rotating journal), so it does not move: ``t`` is a
fixed field, and the squeeze term stays ``dh/dtau = dh0/dtau``.

Discretisation choices (the operator of :mod:`~texstab.film.reynolds`, unchanged):

* the face transmissibilities and Couette fluxes use the exact local gap at the face
  midpoint, ``h0_f + t(face)`` (not an average of node gaps), as the cell problems do
  (``h^3`` at the exact face midpoints): for a 1-D texture the discrete flux across the
  ridges is then a periodic midpoint rule of ``h^-3``, spectrally accurate in the cells
  per period;
* the node gap ``h0_i + t(node)`` is the film content of the mass-conserving films
  (void content ``r h``);
* the mean gap is ``h0``: the shapes have zero mean, and a sinusoid sampled at the
  ``c`` equally spaced face (or node) points of a period sums to zero exactly;
* the mesh must be aligned with the periods: along each direction in which the texture
  varies, the number of cells is a multiple of the periods with at least
  :data:`MIN_CELLS_PER_PERIOD` cells per period (every period is then sampled
  identically); the period counts are integers (the texture closes around the
  circumference, and fills the bearing length);
* a 2-D cell (dimples, ``sinusoid_2d``) is square in the homogenized model (the cell
  problems are isotropic in the unit cell): the physical cell ``2 pi R/k1 x L/k2``
  must be square to :data:`SQUARE_CELL_TOLERANCE`;
* contact: the surfaces touch where ``h0 + t <= 0``; the film refuses a journal
  position with ``min h0 <= -min t`` (the texture's contact gap, the same as the
  homogenized one: :attr:`DeterministicTexture.contact_gap`), which keeps every local gap
  of the grid positive.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: Fewest cells per texture period accepted along a direction in which the texture varies.
MIN_CELLS_PER_PERIOD = 4
#: Default cells per period (a sinusoid at 8 cells per period: see docs/theory/film.md §6b).
DEFAULT_CELLS_PER_PERIOD = 8
#: Largest relative departure of a 2-D texture's physical cell from a square.
SQUARE_CELL_TOLERANCE = 0.02

#: Cell shapes that can be resolved and the directions (y1 = theta, y2 = z) they vary in.
_VARIES: dict[str, tuple[bool, bool]] = {
    "sinusoid_transverse": (True, False),
    "sinusoid_longitudinal": (False, True),
    "sinusoid_2d": (True, True),
    "dimples": (True, True),
}
SHAPES: tuple[str, ...] = (*_VARIES, "grooves")


@dataclass(frozen=True)
class DeterministicTexture:
    """A periodic texture drawn on the film grid.

    Attributes
    ----------
    shape:
        A cell shape of :data:`texstab.film.cell.REGISTRY` (:data:`SHAPES`):
        ``'sinusoid_transverse'`` (the paper's transverse texture, ``r sin 2 pi y1``),
        ``'sinusoid_longitudinal'``, ``'sinusoid_2d'``, ``'dimples'``, ``'grooves'``.
    amplitude:
        ``hr / C`` in [0, 1): sinusoid amplitude, dimple or groove depth.
    periods:
        ``(k1, k2)``: periods around the circumference and along the axis (integers
        >= 1; the count of a direction the texture does not vary in must be 1).
    params:
        Shape parameters as sorted ``(name, value)`` pairs (``radius`` of dimples;
        ``width``, ``direction`` of grooves).
    phase:
        Offset of the texture in periods ``(along y1, along y2)``: the texture is
        ``t(y - phase)``.
    """

    shape: str
    amplitude: float
    periods: tuple[int, int]
    params: tuple[tuple[str, Any], ...] = ()
    phase: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        from texstab.film.cell import texture_shape

        if self.shape not in SHAPES:
            raise ValueError(
                f"texture shape {self.shape!r} cannot be resolved on the film mesh; "
                f"expected one of {SHAPES}"
            )
        a = float(self.amplitude)
        if not (np.isfinite(a) and 0.0 <= a < 1.0):
            raise ValueError(f"texture amplitude hr/C must be in [0, 1), got {self.amplitude!r}")
        object.__setattr__(self, "amplitude", a)
        object.__setattr__(self, "params", tuple(sorted(dict(self.params).items())))
        k = tuple(self.periods)
        if len(k) != 2 or not all(isinstance(v, int | np.integer) and v >= 1 for v in k):
            raise ValueError(f"texture periods must be two integers >= 1, got {self.periods!r}")
        object.__setattr__(self, "periods", (int(k[0]), int(k[1])))
        for name, varies, count in zip(
            ("around", "along the axis"), self.varies, self.periods, strict=True
        ):
            if not varies and count != 1:
                raise ValueError(
                    f"the {self.shape} texture does not vary {name}: its period count there "
                    f"must be 1, got {count}"
                )
        ph = tuple(float(v) for v in self.phase)
        if len(ph) != 2 or not all(np.isfinite(ph)):
            raise ValueError(f"texture phase must be two finite numbers, got {self.phase!r}")
        object.__setattr__(self, "phase", ph)
        texture_shape(self.shape, a, **dict(self.params))  # checks the shape parameters

    @property
    def varies(self) -> tuple[bool, bool]:
        """Whether the texture varies around the circumference (y1) and along the axis (y2)."""
        if self.shape == "grooves":
            axial = dict(self.params).get("direction", 1) == 2
            return (not axial, axial)
        return _VARIES[self.shape]

    def gap(self, theta: ArrayLike, zeta: ArrayLike) -> NDArray[np.float64]:
        """Texture ``t`` (units of C) at angles ``theta`` (rad) and stations ``zeta``
        (z/L in [-1/2, 1/2]), broadcast together."""
        th = np.asarray(theta, dtype=float)
        z = np.asarray(zeta, dtype=float)
        y1 = np.mod(self.periods[0] * th / (2.0 * np.pi) - self.phase[0], 1.0)
        y2 = np.mod(self.periods[1] * (z + 0.5) - self.phase[1], 1.0)
        y1, y2 = np.broadcast_arrays(y1, y2)
        from texstab.film.cell import texture_shape

        shape = texture_shape(self.shape, self.amplitude, **dict(self.params))
        return np.asarray(shape(y1, y2), dtype=float)

    @property
    def contact_gap(self) -> float:
        """``-min t``: the plain film at which the surfaces touch (the homogenized
        texture's contact gap): the amplitude for sinusoids, ``depth x area fraction``
        for dimples and grooves."""
        p = dict(self.params)
        if self.shape == "dimples":
            return self.amplitude * math.pi * p.get("radius", 0.3) ** 2
        if self.shape == "grooves":
            return self.amplitude * p.get("width", 0.5)
        return self.amplitude

    def check_mesh(self, n_theta: int, n_zeta: int) -> None:
        """Raise ``ValueError`` (naming ``n_theta`` / ``n_zeta``) unless the grid resolves the
        texture: along each direction it varies in, a multiple of its periods with at least
        :data:`MIN_CELLS_PER_PERIOD` cells per period."""
        for key, n, k, varies in zip(
            ("n_theta", "n_zeta"), (n_theta, n_zeta), self.periods, self.varies, strict=True
        ):
            if not varies:
                continue
            if n % k or n // k < MIN_CELLS_PER_PERIOD:
                raise ValueError(
                    f"{key}: {n} cells do not resolve {k} texture periods (need a multiple of "
                    f"{k} with at least {MIN_CELLS_PER_PERIOD} cells per period, e.g. "
                    f"{k * DEFAULT_CELLS_PER_PERIOD})"
                )

    def check_cell(self, radius: float, length: float) -> None:
        """Raise ``ValueError`` unless a 2-D texture's physical cell ``2 pi R/k1 x L/k2`` is
        square to :data:`SQUARE_CELL_TOLERANCE` (the homogenized cell is square)."""
        if not all(self.varies):
            return
        aspect = (2.0 * np.pi * radius / self.periods[0]) / (length / self.periods[1])
        if abs(aspect - 1.0) > SQUARE_CELL_TOLERANCE:
            best = max(1, round(self.periods[0] * length / (2.0 * np.pi * radius)))
            raise ValueError(
                f"axial_periods: the {self.shape} cell is {aspect:.4g} times as long around "
                f"as along the axis ({self.periods[0]} x {self.periods[1]} periods on "
                f"2 pi R = {2e3 * np.pi * radius:.4g} mm, L = {1e3 * length:.4g} mm); the "
                f"homogenized cell is square: use about {best} axial periods, or a period "
                f"count around for which one fits"
            )
