"""Homogenized flow factors of the Reynolds equation for textured bearings.

All quantities are dimensionless: the plain film ``h0`` and the texture amplitude ``r``
are in units of the radial clearance C. For the symmetric textures handled here the
cross factors vanish (A12 = A21 = B2 = 0), so a texture is described by three scalar
functions of the local plain film: A11 (circumferential Poiseuille), A22 (axial
Poiseuille) and B1 (circumferential Couette), together with their derivatives with
respect to ``h0`` (used by the exact film Jacobians).

Closed forms (texture on the stationary bearing, 1-D sinusoid ``h = h0 + r sin(y/eps)``),
all following from the exact cell averages ``<h^3> = h0^3 + 3/2 h0 r^2``,
``<h^-2> = h0 / (h0^2 - r^2)^(3/2)`` and ``<h^-3> = (2 h0^2 + r^2) / (2 (h0^2 - r^2)^(5/2))``:

* smooth: ``A11 = A22 = h0^3``, ``B1 = h0``;
* transverse (varies along theta): ``A11 = 1/<h^-3>``, ``A22 = <h^3>``,
  ``B1 = <h^-2>/<h^-3>``;
* longitudinal (varies along z): ``A11 = <h^3>``, ``A22 = 1/<h^-3>``, ``B1 = h0``.

Any other periodic texture enters as ``kind='tabulated'`` with a factor table computed
from the cell problems (:mod:`texstab.film.cell`). A texture resolved on the film grid
(``kind='deterministic'``, :mod:`texstab.film.deterministic`) has the smooth factors of
the *local* gap: the caller passes ``h0 + t`` for ``h0``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from texstab.film.errors import FilmContactError

if TYPE_CHECKING:
    from texstab.film.deterministic import DeterministicTexture

KINDS: tuple[str, ...] = ("smooth", "transverse", "longitudinal", "tabulated", "deterministic")


class FactorTable(Protocol):
    """Flow factors of an arbitrary texture as functions of ``h0`` (see ``cell.py``)."""

    @property
    def contact_gap(self) -> float:
        """Plain film (units of C) at and below which the table declares contact."""
        ...

    def evaluate(self, h0: NDArray[np.float64]) -> FlowFactors:
        """Factors and ``d/dh0`` at ``h0`` (any shape)."""
        ...


@dataclass(frozen=True)
class Texture:
    """Texture of the stationary bearing surface.

    Attributes
    ----------
    kind:
        ``'smooth'``, ``'transverse'`` (sinusoid along the circumference, grooves
        parallel to the axis) or ``'longitudinal'`` (sinusoid along the axis, grooves
        parallel to the sliding direction).
    amplitude:
        Sinusoid amplitude ``hr / C`` (dimensionless, >= 0, < 1). Must be 0 for
        ``'smooth'``; informative only for ``'tabulated'``.
    table:
        For ``kind='tabulated'`` only: the factor table (e.g.
        :func:`texstab.film.cell.tabulated_texture`).
    resolved:
        For ``kind='deterministic'`` only: the texture drawn on the film grid
        (:class:`texstab.film.deterministic.DeterministicTexture`; ``amplitude`` is its
        amplitude). Build with :meth:`Texture.deterministic`.
    """

    kind: str = "smooth"
    amplitude: float = 0.0
    table: FactorTable | None = None
    resolved: DeterministicTexture | None = None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"unknown texture kind {self.kind!r}; expected one of {KINDS}")
        if (self.kind == "tabulated") != (self.table is not None):
            raise ValueError("a factor table is given with, and only with, kind='tabulated'")
        if (self.kind == "deterministic") != (self.resolved is not None):
            raise ValueError(
                "a resolved texture is given with, and only with, kind='deterministic'"
            )
        if self.resolved is not None and float(self.amplitude) != self.resolved.amplitude:
            raise ValueError("a deterministic texture's amplitude is its resolved texture's")
        a = float(self.amplitude)
        if not np.isfinite(a) or a < 0.0 or a >= 1.0:
            raise ValueError(f"texture amplitude hr/C must be in [0, 1), got {self.amplitude!r}")
        if self.kind == "smooth" and a != 0.0:
            raise ValueError("a smooth texture has amplitude 0")
        object.__setattr__(self, "amplitude", a)

    @classmethod
    def deterministic(cls, resolved: DeterministicTexture) -> Texture:
        """The texture ``resolved`` drawn on the film grid."""
        return cls("deterministic", resolved.amplitude, resolved=resolved)

    @property
    def contact_gap(self) -> float:
        """Plain film (units of C) at and below which the surfaces touch."""
        if self.table is not None:
            return float(self.table.contact_gap)
        if self.resolved is not None:
            return self.resolved.contact_gap
        return self.amplitude


class FlowFactors(NamedTuple):
    """Flow factors and their derivatives, each an array of the shape of ``h0``."""

    a11: NDArray[np.float64]
    a22: NDArray[np.float64]
    b1: NDArray[np.float64]
    da11: NDArray[np.float64]
    da22: NDArray[np.float64]
    db1: NDArray[np.float64]


def check_no_contact(h0: ArrayLike, texture: Texture) -> None:
    """Raise :class:`FilmContactError` unless every ``h0`` exceeds the contact gap (for a
    texture resolved on the grid, ``h0`` is the local gap, which must be positive)."""
    h = np.asarray(h0, dtype=float)
    hmin = float(np.min(h)) if h.size else np.inf
    gap = 0.0 if texture.kind == "deterministic" else texture.contact_gap
    if not hmin > gap:
        raise FilmContactError(hmin, gap)


def _sinusoid_harmonic(h: NDArray[np.float64], r: float) -> tuple[NDArray, NDArray]:
    """``1/<h^-3>`` of ``h + r sin`` and its derivative in ``h``."""
    r2 = r * r
    s = h * h - r2
    den = 2.0 * h * h + r2
    s32 = s * np.sqrt(s)
    val = 2.0 * s32 * s / den
    der = 2.0 * s32 * h * (6.0 * h * h + 9.0 * r2) / (den * den)
    return val, der


def _sinusoid_cubic(h: NDArray[np.float64], r: float) -> tuple[NDArray, NDArray]:
    """``<h^3>`` of ``h + r sin`` and its derivative in ``h``."""
    r2 = r * r
    return h * h * h + 1.5 * h * r2, 3.0 * h * h + 1.5 * r2


def flow_factors(h0: ArrayLike, texture: Texture, check: bool = True) -> FlowFactors:
    """Flow factors A11, A22, B1 and their ``d/dh0`` at plain film ``h0``.

    Parameters
    ----------
    h0:
        Plain film thickness (units of C), any shape.
    texture:
        The bearing texture.
    check:
        If true (default), raise :class:`FilmContactError` when ``min h0 <= hr/C``.

    Returns
    -------
    FlowFactors
        Six arrays of the shape of ``h0`` (dimensionless).
    """
    h = np.asarray(h0, dtype=float)
    if check:
        check_no_contact(h, texture)
    if texture.table is not None:
        return texture.table.evaluate(h)
    r = texture.amplitude
    if texture.kind in ("smooth", "deterministic"):
        h2 = h * h
        cub = h2 * h
        dcub = 3.0 * h2
        one = np.ones_like(h)
        return FlowFactors(cub, cub, h.copy(), dcub, dcub, one)
    if texture.kind == "transverse":
        harm, dharm = _sinusoid_harmonic(h, r)
        cub, dcub = _sinusoid_cubic(h, r)
        r2 = r * r
        den = 2.0 * h * h + r2
        b1 = 2.0 * h * (h * h - r2) / den
        db1 = 2.0 * (2.0 * h**4 + 5.0 * h * h * r2 - r2 * r2) / (den * den)
        return FlowFactors(harm, cub, b1, dharm, dcub, db1)
    # longitudinal
    harm, dharm = _sinusoid_harmonic(h, r)
    cub, dcub = _sinusoid_cubic(h, r)
    return FlowFactors(cub, harm, h.copy(), dcub, dharm, np.ones_like(h))
