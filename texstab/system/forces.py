"""The bearing films as one nonlinear force on the rotor's bearing DOFs.

Implements the :class:`texstab.hbm.nonlinear.NonlinearForce` interface: given
the displacements and velocities of the bearing DOFs at Nt time samples, it
returns the film forces and their exact Jacobians.  Per bearing node the DOFs
are ``(u_x, u_y, s_x, s_y)``, exactly the journal state the film model takes,
and the film's generalised forces ``(F_x, F_y, M_sx, M_sy)`` are conjugate to
them, so no projection beyond the selection of DOFs is needed.

Film contact and LCP non-convergence become
:class:`~texstab.hbm.nonlinear.ForceEvaluationError` with the reason, which the
solvers turn into a failed point.  The active sets and pressures of the last
call are kept and warm-start the next call with the same number of samples
(Newton iterations move the orbit little, so most LCPs then converge in one or
two iterations; each sample starts from its cached set where the cached
pressure is still close, else from the set predicted from the sample before
it, and a cache of one state's sets, from the first residual of a harmonic
balance started from rest, is replaced by the predicted starts, see
``FilmBearing.batch_full``).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from contextlib import contextmanager

import numpy as np

from texstab.film.bearing import FilmBearing
from texstab.film.errors import FilmContactError, FilmConvergenceError
from texstab.hbm.nonlinear import ForceEvaluationError


@contextmanager
def film_errors(bearing: str, film: str) -> Iterator[None]:
    """Film failures as a :class:`ForceEvaluationError` naming the ``bearing``: contact
    as it is, non-convergence of the ``film`` solve (e.g. "film LCP") said so."""
    try:
        yield
    except FilmContactError as err:
        raise ForceEvaluationError(f"bearing {bearing}: {err}") from err
    except FilmConvergenceError as err:
        raise ForceEvaluationError(f"bearing {bearing}: {film} did not converge: {err}") from err


class BearingForces:
    """Film forces of several bearings on their 4 DOFs each (4 nb DOFs in all).

    ``evaluate(x, v)`` with ``x, v`` of shape (Nt, 4 nb) (m, rad; m/s, rad/s)
    returns ``f`` (Nt, 4 nb) in N and N m and block-diagonal ``df/dx``,
    ``df/dv`` (Nt, 4 nb, 4 nb).  ``speed`` is the shaft speed (rad/s); it may be
    changed between calls (continuation in speed keeps the warm-start cache).
    """

    def __init__(
        self, bearings: Sequence[FilmBearing], speed: float, names: Sequence[str] | None = None
    ) -> None:
        self.bearings = tuple(bearings)
        self.speed = float(speed)
        self.names = (
            tuple(names) if names is not None else tuple(str(i) for i in range(len(self.bearings)))
        )
        self.n_dofs = 4 * len(self.bearings)
        self._active: list[np.ndarray | None] = [None] * len(self.bearings)
        self._pressure: list[np.ndarray | None] = [None] * len(self.bearings)
        self._last: tuple[np.ndarray, np.ndarray, tuple[np.ndarray, ...], float] | None = None
        self.n_film_solves = 0

    def evaluate(self, x: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        # The Floquet analysis of a converged orbit asks again for the samples of the last
        # Newton residual (resynthesised, so equal to round-off); answer from memory
        # instead of re-solving every film.
        last = self._last
        if last is not None and last[3] == self.speed and _same(last[0], x) and _same(last[1], v):
            return tuple(a.copy() for a in last[2])  # type: ignore[return-value]
        out = self._evaluate(x, v)
        self._last = (x.copy(), v.copy(), tuple(a.copy() for a in out), self.speed)
        return out

    def _evaluate(self, x: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        nt = x.shape[0]
        f = np.zeros((nt, self.n_dofs))
        jx = np.zeros((nt, self.n_dofs, self.n_dofs))
        jv = np.zeros((nt, self.n_dofs, self.n_dofs))
        for i, bearing in enumerate(self.bearings):
            sl = slice(4 * i, 4 * i + 4)
            cache = self._active[i]
            usable = cache is not None and cache.shape[0] == nt
            warm, p_warm = (cache, self._pressure[i]) if usable else (None, None)
            with film_errors(self.names[i], "film LCP"):
                r = bearing.batch_full(x[:, sl], v[:, sl], self.speed, warm, p_warm)
            self.n_film_solves += int(np.count_nonzero(r.iterations))
            self._active[i] = r.active
            self._pressure[i] = r.pressure
            f[:, sl] = r.force
            jx[:, sl, sl] = r.dF_dq
            jv[:, sl, sl] = r.dF_dqdot
        return f, jx, jv


def _same(a: np.ndarray, b: np.ndarray, rtol: float = 1e-13) -> bool:
    """Equal shapes and values equal to round-off (relative to the largest entry)."""
    if a.shape != b.shape:
        return False
    scale = max(float(np.max(np.abs(a), initial=0.0)), 1e-300)
    return bool(np.max(np.abs(a - b), initial=0.0) <= rtol * scale)
