"""Linear steady-state response to a synchronous (1x) harmonic force."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.linalg

from texstab.rotor.assembly import RotorModel
from texstab.rotor.supports import SupportKind, support_constraints

__all__ = ["synchronous_response"]


def synchronous_response(
    model: RotorModel,
    cos_part: np.ndarray,
    sin_part: np.ndarray,
    speed: float,
    supports: SupportKind = "free",
    support_positions: Sequence[float] = (),
    support_stiffness: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Steady response ``x(t) = x_cos cos(Omega t) + x_sin sin(Omega t)`` of the linear rotor.

    With ``f(t) = cos_part cos(Omega t) + sin_part sin(Omega t)`` (e.g. from
    :func:`~texstab.rotor.forcing.unbalance_force`), ``Ks = K + Omega Kc - Omega^2 M``
    and ``C = Kb + C_ext + Omega G``, the harmonic balance of ``M x'' + C x' +
    (K + Omega Kc) x = f`` at frequency Omega is::

        Ks x_cos + Omega C x_sin = cos_part,    Ks x_sin - Omega C x_cos = sin_part

    solved on the unconstrained DOFs (supports as in :func:`~texstab.rotor.modes.modes`).

    Args:
        model: the rotor.
        cos_part: (N,) force coefficient of ``cos(Omega t)`` [N, N m].
        sin_part: (N,) force coefficient of ``sin(Omega t)`` [N, N m].
        speed: spin speed = forcing frequency Omega [rad/s].
        supports: 'free', 'rigid' or 'springs'.
        support_positions: axial support positions [m].
        support_stiffness: spring stiffness for ``'springs'`` [N/m].

    Returns:
        ``(x_cos, x_sin)``, each (N,) [m, rad]; constrained DOFs are 0.

    Raises:
        ValueError: the dynamic stiffness is singular (undamped resonance, or a
            free rigid-body motion at Omega = 0).
    """
    free, K_add = support_constraints(model, supports, support_positions, support_stiffness)
    ix = np.ix_(free, free)
    w = float(speed)
    Ks = (model.stiffness(w) + K_add - w**2 * model.M)[ix]
    C = w * model.damping(w)[ix]
    A = np.block([[Ks, C], [-C, Ks]])
    b = np.concatenate([np.asarray(cos_part, float)[free], np.asarray(sin_part, float)[free]])
    try:
        sol = scipy.linalg.solve(A, b)
    except np.linalg.LinAlgError as exc:
        raise ValueError(f"dynamic stiffness is singular at Omega = {w!r} rad/s") from exc
    xc = np.zeros(model.n_dof)
    xs = np.zeros(model.n_dof)
    xc[free] = sol[: free.size]
    xs[free] = sol[free.size :]
    return xc, xs
