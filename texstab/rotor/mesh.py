"""Finite element mesh of a shaft made of sections laid end to end from z = 0."""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from texstab.rotor.materials import SectionProperties, ShaftSection, section_properties

__all__ = ["Mesh", "build_mesh"]


@dataclass(frozen=True, eq=False)
class Mesh:
    """Nodes and elements of a shaft mesh.

    Attributes:
        nodes: (n,) axial node positions [m], strictly increasing, nodes[0] = 0.
        element_section: (n - 1,) index into ``sections`` of each element.
        sections: the shaft sections, in axial order.
        element_properties: (n - 1,) cross-section properties of each element.
    """

    nodes: np.ndarray
    element_section: np.ndarray
    sections: tuple[ShaftSection, ...]
    element_properties: tuple[SectionProperties, ...]

    @property
    def n_nodes(self) -> int:
        """Number of nodes n."""
        return int(self.nodes.size)

    @property
    def n_elements(self) -> int:
        """Number of elements n - 1."""
        return int(self.nodes.size - 1)

    @property
    def element_lengths(self) -> np.ndarray:
        """(n - 1,) element lengths [m]."""
        return np.diff(self.nodes)

    @property
    def length(self) -> float:
        """Total shaft length [m]."""
        return float(self.nodes[-1])


def _merge(fixed: list[float], points: list[float], tol: float) -> list[float]:
    """Sorted union of ``fixed`` and ``points``, dropping any point closer than ``tol``
    to a fixed one or to a point already kept (fixed points are always kept)."""
    out = sorted(fixed)
    for p in sorted(points):
        if all(abs(p - q) > tol for q in out):
            out.append(p)
    return sorted(out)


def build_mesh(
    sections: Sequence[ShaftSection],
    stations: Sequence[float] = (),
    *,
    merge_tol: float = 1e-9,
) -> Mesh:
    """Mesh a shaft so that stations and section boundaries are nodes.

    Break points are z = 0, every section boundary, the shaft end and every station
    (bearing centres, disks, couplings, unbalance positions...). Break points
    closer than ``merge_tol * total_length`` are merged; the interval between two
    consecutive break points (it always lies inside one section) is split evenly
    into the fewest elements not longer than the section's ``max_element_length``.

    Args:
        sections: shaft sections in axial order (at least one).
        stations: axial positions [m] that must be nodes; each must lie in
            [0, total length] (within the merge tolerance).
        merge_tol: relative tolerance for merging break points [-].

    Returns:
        the :class:`Mesh`.

    Raises:
        ValueError: no section, or a station outside the shaft (the message names
            the position).
    """
    sections = tuple(sections)
    if not sections:
        raise ValueError("at least one shaft section is required")
    bounds = np.concatenate(([0.0], np.cumsum([s.length for s in sections])))
    total = float(bounds[-1])
    tol = merge_tol * total
    points: list[float] = []
    for st in stations:
        z = float(st)
        if not (-tol <= z <= total + tol) or math.isnan(z):
            raise ValueError(f"station at z = {z!r} m lies outside the shaft [0, {total!r}] m")
        points.append(min(max(z, 0.0), total))
    # Section boundaries are kept exactly; stations within tol of one merge into it.
    breaks = _merge([float(b) for b in bounds], points, tol)
    nodes: list[float] = [breaks[0]]
    elem_sec: list[int] = []
    for a, b in itertools.pairwise(breaks):
        mid = 0.5 * (a + b)
        k = int(np.searchsorted(bounds, mid, side="right") - 1)
        k = min(max(k, 0), len(sections) - 1)
        n_el = max(1, math.ceil((b - a) / sections[k].max_element_length * (1.0 - 1e-12)))
        inner = np.linspace(a, b, n_el + 1)[1:-1]
        nodes.extend(float(x) for x in inner)
        nodes.append(b)
        elem_sec.extend([k] * n_el)
    props = tuple(section_properties(sections[k]) for k in elem_sec)
    node_arr = np.asarray(nodes, dtype=float)
    sec_arr = np.asarray(elem_sec, dtype=int)
    node_arr.setflags(write=False)
    sec_arr.setflags(write=False)
    return Mesh(
        nodes=node_arr, element_section=sec_arr, sections=sections, element_properties=props
    )
