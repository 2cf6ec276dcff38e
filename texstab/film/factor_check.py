"""The flow factors of one texture from its three sources, side by side (``texstab
flow-factors``): the numerical solution of the homogenization cell problems, the
cubic-spline table the film model interpolates (cached on disk), and, for the sinusoidal
textures, the closed form of the paper's Table 1, with their relative errors.

A closed-form kind (``smooth``, ``transverse``, ``longitudinal``) is solved as its cell
shape (``sinusoid_transverse``, ``sinusoid_longitudinal``) for the comparison; the
sinusoidal cell shapes are compared with the closed form of the same texture.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from texstab.film.cell import (
    CellGrid,
    TabulatedFlowFactors,
    solve_cell,
    tabulated_texture,
    texture_shape,
)
from texstab.film.flow_factors import Texture, flow_factors

#: The three factors, in the order of the outputs.
FACTOR_NAMES = ("a11", "a22", "b1")
#: Cell shape solved numerically for each closed-form texture kind.
CELL_OF_CLOSED = {
    "smooth": "sinusoid_transverse",
    "transverse": "sinusoid_transverse",
    "longitudinal": "sinusoid_longitudinal",
}
#: Closed form of each sinusoidal cell shape.
CLOSED_OF_CELL = {"sinusoid_transverse": "transverse", "sinusoid_longitudinal": "longitudinal"}


def relative_error(a: NDArray[np.float64], ref: NDArray[np.float64]) -> NDArray[np.float64]:
    """Pointwise ``|a - ref| / |ref|`` (``ref`` floored at the smallest normal float)."""
    return np.abs(a - ref) / np.maximum(np.abs(ref), np.finfo(float).tiny)


@dataclass(frozen=True)
class FactorComparison:
    """The factors of one texture at the plain films ``h0`` (n,) (units of C).

    ``cell``, ``table``, ``closed_form``: ``{"a11", "a22", "b1"}`` -> (n,) arrays from
    the cell problems, the spline table and the closed form (``None`` without one);
    ``errors``: ``{"table_vs_cell", "cell_vs_closed_form", "table_vs_closed_form"}`` ->
    per factor the maximum relative error over ``h0`` (``None`` without a closed form);
    ``table_vs_cell``, ``cell_vs_closed_form`` (n,): at each ``h0`` the maximum over the
    three factors (the latter ``None`` without a closed form).
    """

    h0: NDArray[np.float64]
    cell: dict[str, NDArray[np.float64]]
    table: dict[str, NDArray[np.float64]]
    closed_form: dict[str, NDArray[np.float64]] | None
    errors: dict[str, dict[str, float] | None]
    table_vs_cell: NDArray[np.float64]
    cell_vs_closed_form: NDArray[np.float64] | None


@dataclass(frozen=True, eq=False)
class FactorSources:
    """One texture's cell grid and spline table (see :meth:`build`).

    ``kind`` the texture kind (a closed-form kind or a cell shape of
    :func:`~texstab.film.cell.texture_shape`), ``amplitude`` hr/C, ``params`` the shape's
    keyword parameters, ``n_cell`` volumes per side of the unit cell; ``shape_name`` the
    cell shape solved, ``grid`` its :class:`~texstab.film.cell.CellGrid`, ``table`` the
    film model's factor table, ``closed_kind`` the closed form compared with (or ``None``).
    """

    kind: str
    amplitude: float
    params: Mapping[str, Any]
    n_cell: int
    shape_name: str
    grid: CellGrid
    table: TabulatedFlowFactors
    closed_kind: str | None = field(default=None)

    @classmethod
    def build(
        cls,
        kind: str,
        amplitude: float,
        params: Mapping[str, Any] | None = None,
        n_cell: int = 64,
        cache_dir: str | Path | None = None,
    ) -> FactorSources:
        """The cell grid and the (cached, with ``cache_dir``) table of texture ``kind``.

        Raises ``ValueError`` for an unknown shape or parameters the shape refuses.
        """
        params = dict(params or {})
        shape_name = CELL_OF_CLOSED.get(kind, kind)
        grid = CellGrid.build(texture_shape(shape_name, amplitude, **params), n_cell)
        tab = tabulated_texture(shape_name, amplitude, cache_dir=cache_dir, n_cell=n_cell,
                                **params)
        closed = kind if kind in CELL_OF_CLOSED else CLOSED_OF_CELL.get(kind)
        return cls(kind, float(amplitude), params, n_cell, shape_name, grid, tab.table, closed)

    @property
    def contact_gap(self) -> float:
        """Plain film (units of C) at which the surfaces of the cell touch (>= 0)."""
        return max(self.grid.contact_gap, 0.0)

    def default_h0(self) -> NDArray[np.float64]:
        """25 plain films from the first table node (just above contact) to 2 (or the
        table's end)."""
        return np.linspace(self.table.contact_gap, min(2.0, self.table.h_max), 25)

    def compare(self, h0: ArrayLike | None = None) -> FactorComparison:
        """The factors of the three sources at the plain films ``h0`` (default
        :meth:`default_h0`), which must lie in the table's range.

        Raises ``ValueError`` outside the table, :class:`FilmContactError` from a cell
        problem at contact.
        """
        h = self.default_h0() if h0 is None else np.asarray(h0, dtype=float).ravel()
        lo, hi = self.table.contact_gap, self.table.h_max
        if h.size == 0 or h.min() < lo - 1e-12 or h.max() > hi + 1e-12:
            raise ValueError(f"the table covers h0/C from {lo:.4g} (contact + margin) to "
                             f"{hi:.4g}")
        cells = [solve_cell(self.grid, float(x)) for x in h]
        cell = {n: np.array([c[n] for c in cells]) for n in FACTOR_NAMES}
        ev = self.table.evaluate(h)
        tabled = {"a11": ev.a11, "a22": ev.a22, "b1": ev.b1}
        closed = None
        if self.closed_kind is not None:
            ff = flow_factors(h, Texture(self.closed_kind, self.amplitude))
            closed = {"a11": ff.a11, "a22": ff.a22, "b1": ff.b1}

        def worst(a: dict, ref: dict | None) -> dict[str, float] | None:
            if ref is None:
                return None
            return {n: float(np.max(relative_error(a[n], ref[n]))) for n in FACTOR_NAMES}

        def per_point(a: dict, ref: dict | None) -> NDArray[np.float64] | None:
            if ref is None:
                return None
            return np.max([relative_error(a[n], ref[n]) for n in FACTOR_NAMES], axis=0)

        return FactorComparison(
            h0=h,
            cell=cell,
            table=tabled,
            closed_form=closed,
            errors={
                "table_vs_cell": worst(tabled, cell),
                "cell_vs_closed_form": worst(cell, closed),
                "table_vs_closed_form": worst(tabled, closed),
            },
            table_vs_cell=per_point(tabled, cell),
            cell_vs_closed_form=per_point(cell, closed),
        )
