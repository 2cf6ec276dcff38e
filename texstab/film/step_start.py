"""Starting partition of a marched JFO step: the previous period's, or the zone carried on.

A step of a marched period (:func:`texstab.film.periodic._march`) starts its active-set
iteration (:func:`texstab.film.jfo.solve_mixed`) from a guess of its partition
(pressurised / ruptured nodes): by default the partition of the same sample in the
previous period, or of the film the march started from (a Newton iterate's), which is
exact once the film is periodic.  When the motion has changed much since that film
(the first evaluation of a new operating point, a cavitation zone that appears or
vanishes), that guess is poor: 5-8 solves a step, each a banded LU.  The partition the
march itself has just found is then the better guess, carried on by the motion of the
cavitation zone from one sample to the next (it turns with the whirl: about
``n_theta / Nt`` cells a sample for a synchronous orbit, none for a static load).

:func:`carried_start` decides from the previous step, where both guesses can be scored
against the partition found: the shift of the zone is the circumferential roll that best
maps the partition two steps back onto the last one, and the carried zone is used only
where it would have been the better guess there.  Only the start changes, never the
complementarity problem: the solution is the same (the LCP of an M-matrix has one), only
its number of solves.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from texstab.film.mesh import FilmMesh

#: Circumferential shifts tried (cells), in the order that breaks ties.
SHIFTS: tuple[int, ...] = (0, 1, -1, 2, -2, 3, -3)


def theta_rolls(mesh: FilmMesh) -> NDArray[np.intp]:
    """Band-order gathers ``(len(SHIFTS), n)``: ``v[rolls[j]]`` is the band vector ``v``
    rolled by ``SHIFTS[j]`` cells in theta (``np.roll`` of its grid along axis 1)."""
    return np.array([np.roll(mesh.pos, s, axis=1).ravel()[mesh.perm] for s in SHIFTS])


def carried_start(
    guess_prev: NDArray[np.bool_],
    final_prev: NDArray[np.bool_],
    final_prev2: NDArray[np.bool_],
    rolls: NDArray[np.intp],
) -> NDArray[np.bool_] | None:
    """The previous step's partition ``final_prev`` (n,) rolled by the zone's shift
    from ``final_prev2`` (the step before), if that prediction scores better on the
    previous step than its guess ``guess_prev`` did (strictly fewer wrong nodes);
    ``None`` to keep the default guess."""
    wrong = np.count_nonzero(final_prev2[rolls] != final_prev[None, :], axis=1)
    j = int(np.argmin(wrong))  # first minimum: the smallest shift
    if wrong[j] >= np.count_nonzero(guess_prev != final_prev):
        return None
    return final_prev[rolls[j]]


def turned_partition(
    mesh: FilmMesh, signed: NDArray[np.float64], angle: float
) -> NDArray[np.bool_]:
    """The zone of ``signed`` (n,) (band order; positive on the pressurised nodes, e.g.
    the pressure, and minus the void elsewhere) turned by ``angle`` (rad, positive
    towards increasing theta): the field interpolated linearly between its two nearest
    whole-cell rolls, pressurised where positive.  A cavitation zone that turns with a
    whirling journal by a fraction of a cell per sample (a synchronous orbit at 48 x
    32: 1.5 cells) is followed where any whole-cell roll is a cell off every other
    sample."""
    shift = angle / mesh.d_theta
    whole = int(np.floor(shift))
    frac = shift - whole
    grid = mesh.to_grid(signed)
    turned = (1.0 - frac) * np.roll(grid, whole, axis=1) + frac * np.roll(grid, whole + 1, axis=1)
    return mesh.to_vector(turned) > 0.0


def journal_advance(e0: NDArray[np.float64], e1: NDArray[np.float64]) -> float:
    """Angle (rad, in [-pi, pi)) the journal centre ``e[:2]`` turns about the bearing
    centre from the state ``e0`` to ``e1`` (4,)."""
    d = np.arctan2(e1[1], e1[0]) - np.arctan2(e0[1], e0[0])
    return float((d + np.pi) % (2.0 * np.pi) - np.pi)
