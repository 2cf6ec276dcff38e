"""Static deflection and support reactions under gravity."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from texstab.rotor.assembly import RotorModel
from texstab.rotor.rigid import free_rigid_motions

__all__ = ["StaticResult", "static_reactions"]


@dataclass(frozen=True, eq=False)
class StaticResult:
    """Static solution with pinned supports.

    Attributes:
        displacement: (N,) static DOF vector [m, rad].
        support_positions: (s,) axial support positions [m].
        support_nodes: (s,) node index of each support.
        reactions: (s, 2) force exerted by each support on the rotor, (F_x, F_y) [N]
            (gravity along -y gives positive F_y).
        total_mass: rotor mass [kg].
        center_of_gravity: axial position of the centre of mass [m].
        weight: total weight ``total_mass * gravity`` [N].
    """

    displacement: np.ndarray
    support_positions: np.ndarray
    support_nodes: np.ndarray
    reactions: np.ndarray
    total_mass: float
    center_of_gravity: float
    weight: float


def static_reactions(
    model: RotorModel,
    support_positions: Sequence[float],
    gravity: float | None = None,
    speed: float = 0.0,
    extra_load: np.ndarray | None = None,
) -> StaticResult:
    """Solve ``(K + speed Kc) x = f`` with ``u_x = u_y = 0`` at the supports.

    Slopes are free at the supports; the ground springs of the model are active.
    ``f`` is the gravity load (scaled from ``model.gravity_load`` to ``gravity``)
    plus ``extra_load``. The reactions are ``r = (K + speed Kc) x - f`` on the
    constrained DOFs.

    Args:
        model: the rotor.
        support_positions: axial positions of the pinned supports [m] (nodes).
        gravity: gravitational acceleration along -y [m/s^2]; default the model's.
        speed: spin speed [rad/s] for the circulatory term of internal damping.
        extra_load: optional (N,) additional static load [N, N m].

    Raises:
        ValueError: the constrained system is singular: a rigid-body motion is left
            free by the supports and ground springs.
    """
    g = model.gravity if gravity is None else float(gravity)
    if g == 0.0:
        f = np.zeros(model.n_dof)
    elif model.gravity != 0.0:
        f = model.gravity_load * (g / model.gravity)
    else:
        raise ValueError("the model was assembled with gravity = 0; reassemble it")
    if extra_load is not None:
        f = f + np.asarray(extra_load, dtype=float)
    nodes = np.array([model.node_at(p) for p in support_positions], dtype=int)
    fixed = (
        np.sort(np.concatenate([4 * nodes, 4 * nodes + 1]))
        if nodes.size
        else np.array([], dtype=int)
    )
    free = np.setdiff1d(np.arange(model.n_dof), fixed)
    if free_rigid_motions(model, free, np.zeros_like(model.K), 1e-10).shape[1]:
        raise ValueError(
            "static problem is singular: the supports and ground springs leave a "
            f"rigid-body motion free (supports at {list(support_positions)!r})"
        )
    A = model.stiffness(speed)
    Aff = A[np.ix_(free, free)]
    x = np.zeros(model.n_dof)
    x[free] = np.linalg.solve(Aff, f[free])
    r = A @ x - f
    reactions = (
        np.stack([r[4 * nodes], r[4 * nodes + 1]], axis=1) if nodes.size else np.zeros((0, 2))
    )
    return StaticResult(
        displacement=x,
        support_positions=np.asarray(support_positions, dtype=float),
        support_nodes=nodes,
        reactions=reactions,
        total_mass=model.total_mass,
        center_of_gravity=model.center_of_gravity,
        weight=model.total_mass * g,
    )
