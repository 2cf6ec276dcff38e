"""Starting void content of a periodic JFO film that has not yet cavitated: the steady
film in the frame of the whirl.

The first cavitating film of a harmonic balance (the iterate after the journals at
rest, whose film is full) has no nearby film to start from.  Marched from a full film,
its first period builds the cavitation zone up from nothing, and that period's
partitions are not the periodic ones: a second marched period follows (the reference
point's first cavitating orbit: 2 x 32 steps, about 150 banded LUs per bearing).

A journal whirling on a circle of radius ``eps C`` at ``nu Omega`` carries a film that
is steady in the whirling frame, and that film is the steady JFO film of the same
bearing at shaft speed ``Omega (1 - 2 nu)`` with the same dimensional edge pressure
(the circular-whirl check of ``tests/film/test_periodic.py``; ``nu = 1``, the
synchronous orbit, turns the steady problem the other way: the steady film at
``+Omega`` cavitates on the opposite side).  :func:`whirl_start` takes the journal's
instantaneous whirl rate about the bearing centre at the last two samples and returns
the void contents of those steady films as the state entering the period: about 30 %
fewer LUs for the reference point's first cavitating orbit.  Only a start (the march
and its checks decide the periodic film, which does not depend on it); ``None`` where
the frame is not defined well enough to help (journal near the centre, ``nu`` near
1/2 where the whirling-frame film has no Couette flow, a steady solve that fails, a
whirling-frame film without void).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from texstab.film.bearing import FilmBearing
from texstab.film.errors import FilmContactError
from texstab.film.jfo import solve_jfo
from texstab.film.reynolds import node_film

#: Smallest journal eccentricity ratio about the centre that defines a whirl rate.
MIN_ECCENTRICITY = 0.02
#: Smallest ``|1 - 2 nu|``: the whirling frame's shaft speed relative to ``Omega``.
MIN_SPEED_FACTOR = 0.25


def whirl_rate(e: NDArray[np.float64], edot: NDArray[np.float64]) -> float:
    """Angular rate of the journal centre ``e[:2]`` about the bearing centre per unit
    of ``tau = |Omega| t``, from ``edot = de/dtau`` (dimensionless, (4,) each)."""
    r2 = e[0] * e[0] + e[1] * e[1]
    return float((e[0] * edot[1] - e[1] * edot[0]) / r2)


def whirl_start(
    bearing: FilmBearing,
    omega: float,
    Q: NDArray[np.float64],
    E: NDArray[np.float64],
    Ed: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """Void contents ``(v^{-1}, v^{-2})`` (n,) each, band order, units of C, of the
    whirling-frame steady films at the last two samples: ``Q`` (Nt, 4) SI journal
    states, ``E``, ``Ed`` (Nt, 4) their dimensionless states and rates ``de/dtau``;
    ``omega`` the shaft speed (rad/s).  ``None`` when not applicable (module docstring)."""
    mesh, op = bearing.mesh, bearing.operator
    out = []
    active = None
    for k in (-1, -2):
        if np.hypot(E[k, 0], E[k, 1]) < MIN_ECCENTRICITY:
            return None
        factor = 1.0 - 2.0 * np.sign(omega) * whirl_rate(E[k], Ed[k])
        if not (np.isfinite(factor) and abs(factor) >= MIN_SPEED_FACTOR):
            return None
        try:
            st = solve_jfo(bearing, Q[k], omega * factor, active=active)
        except FilmContactError:
            return None
        if not st.converged:
            return None
        active = st.active  # the next sample's zone is close: start its solve there
        h = node_film(op, E[k][None])[0]
        out.append(mesh.to_vector(1.0 - st.saturation) * h)
    if not np.any(out[0]):
        return None  # no void: no start beyond the full film's
    return out[0], out[1]
