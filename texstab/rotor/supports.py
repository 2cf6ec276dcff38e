"""Simple support definitions for linear analyses (pinned or spring supports)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np

from texstab.rotor.assembly import RotorModel

__all__ = ["SupportKind", "support_constraints"]

SupportKind = Literal["free", "rigid", "springs"]
"""'free', 'rigid' (pinned translations) or 'springs' (isotropic translational springs)."""


def support_constraints(
    model: RotorModel,
    supports: SupportKind,
    positions: Sequence[float],
    stiffness: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Unconstrained DOFs and added stiffness of a support definition.

    Args:
        model: the rotor.
        supports: ``'free'`` (nothing), ``'rigid'`` (``u_x = u_y = 0`` at the
            positions, slopes free) or ``'springs'`` (isotropic springs
            ``stiffness`` on ``u_x, u_y`` at the positions).
        positions: axial support positions [m], nodes of the model.
        stiffness: spring stiffness for ``'springs'`` [N/m].

    Returns:
        ``(free, K_add)``: (nf,) indices of the unconstrained DOFs and the (N, N)
        support stiffness to add to K.

    Raises:
        ValueError: inconsistent arguments or a position that is not a node.
    """
    N = model.n_dof
    K_add = np.zeros((N, N))
    nodes = [model.node_at(p) for p in positions]
    if supports == "free":
        if nodes:
            raise ValueError("supports='free' takes no support positions")
        return np.arange(N), K_add
    if not nodes:
        raise ValueError(f"supports={supports!r} needs support positions")
    if supports == "rigid":
        fixed = sorted({4 * i + k for i in nodes for k in (0, 1)})
        return np.setdiff1d(np.arange(N), fixed), K_add
    if supports == "springs":
        if not stiffness > 0.0:
            raise ValueError(f"support stiffness must be > 0, got {stiffness!r}")
        for i in nodes:
            K_add[4 * i, 4 * i] += stiffness
            K_add[4 * i + 1, 4 * i + 1] += stiffness
        return np.arange(N), K_add
    raise ValueError(f"unknown supports {supports!r}: expected 'free', 'rigid' or 'springs'")
