"""The bearing films as one nonlinear force on the rotor's bearing DOFs.

Implements the :class:`texstab.hbm.nonlinear.NonlinearForce` interface: given
the displacements and velocities of the bearing DOFs at Nt time samples, it
returns the film forces and their exact Jacobians.  Per bearing node the DOFs
are ``(u_x, u_y, s_x, s_y)``, exactly the journal state the film model takes,
and the film's generalised forces ``(F_x, F_y, M_sx, M_sy)`` are conjugate to
them, so no projection beyond the selection of DOFs is needed.

Film contact and LCP non-convergence become
:class:`~texstab.hbm.nonlinear.ForceEvaluationError` with the reason, which the
solvers turn into a failed point.  The active sets of the last call are kept
and warm-start the next call with the same number of samples (Newton
iterations move the orbit little, so most LCPs then converge in one or two
iterations; a cache of one state's sets, from the first residual of a harmonic
balance started from rest, is replaced there by rotated starts, see
``FilmBearing.batch_full``).

Bearings with mass-conserving (``"jfo"``) cavitation have memory: their force at
one sample depends on the whole periodic motion. With any of them the object is a
:class:`texstab.hbm.aft.PeriodicForce` (``has_memory``): ``evaluate_periodic``
returns the periodic films' forces (:func:`texstab.film.periodic_film`, warm-started
from the previous call's periodic film) with Jacobians dense in time, and the
memoryless ``evaluate`` refuses.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from texstab.film.bearing import BatchResult, FilmBearing
from texstab.film.errors import FilmContactError, FilmConvergenceError
from texstab.film.periodic import CAVITATION_MODELS, PeriodicFilm, periodic_film
from texstab.hbm.nonlinear import ForceEvaluationError


class BearingForces:
    """Film forces of several bearings on their 4 DOFs each (4 nb DOFs in all).

    ``evaluate(x, v)`` with ``x, v`` of shape (Nt, 4 nb) (m, rad; m/s, rad/s)
    returns ``f`` (Nt, 4 nb) in N and N m and block-diagonal ``df/dx``,
    ``df/dv`` (Nt, 4 nb, 4 nb).  ``speed`` is the shaft speed (rad/s); it may be
    changed between calls (continuation in speed keeps the warm-start cache).
    ``cavitation`` gives each bearing's model, ``"reynolds"`` (default) or ``"jfo"``;
    with any ``"jfo"`` bearing use ``evaluate_periodic`` (module docstring).
    """

    def __init__(
        self,
        bearings: Sequence[FilmBearing],
        speed: float,
        names: Sequence[str] | None = None,
        cavitation: Sequence[str] | None = None,
    ) -> None:
        self.bearings = tuple(bearings)
        self.speed = float(speed)
        self.names = (
            tuple(names) if names is not None else tuple(str(i) for i in range(len(self.bearings)))
        )
        models = tuple(cavitation) if cavitation is not None else ("reynolds",) * len(self.bearings)
        if len(models) != len(self.bearings):
            raise ValueError(f"cavitation: {len(models)} models for {len(self.bearings)} bearings")
        for name, model in zip(self.names, models, strict=True):
            if model not in CAVITATION_MODELS:
                raise ValueError(
                    f"bearing {name}: cavitation must be one of {CAVITATION_MODELS}, got {model!r}"
                )
        self.cavitation = models
        self.has_memory = "jfo" in models
        self.n_dofs = 4 * len(self.bearings)
        self._periodic: list[PeriodicFilm | None] = [None] * len(self.bearings)
        self._active: list[np.ndarray | None] = [None] * len(self.bearings)
        self._last: tuple[np.ndarray, np.ndarray, tuple[np.ndarray, ...], float] | None = None
        self.n_film_solves = 0

    @property
    def periodic_films(self) -> tuple[PeriodicFilm | None, ...]:
        """The JFO bearings' periodic films of the last ``evaluate_periodic`` (fill
        fraction, cavitated fraction, pressure of the orbit); ``None`` for Reynolds
        bearings or before the first call."""
        return tuple(self._periodic)

    def evaluate(self, x: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if self.has_memory:
            jfo = [n for n, c in zip(self.names, self.cavitation, strict=True) if c == "jfo"]
            raise NotImplementedError(
                f"bearings {jfo}: cavitation 'jfo' has memory (the force at a sample depends "
                "on the whole periodic motion); the memoryless per-sample evaluation (Floquet, "
                "time integration) cannot honour it: use evaluate_periodic"
            )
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
        for i in range(len(self.bearings)):
            sl = slice(4 * i, 4 * i + 4)
            r = self._reynolds(i, x[:, sl], v[:, sl])
            f[:, sl] = r.force
            jx[:, sl, sl] = r.dF_dq
            jv[:, sl, sl] = r.dF_dqdot
        return f, jx, jv

    def _reynolds(self, i: int, x: np.ndarray, v: np.ndarray) -> BatchResult:
        """Swift-Stieber films of bearing ``i`` at the samples, warm-started from its cache."""
        nt = x.shape[0]
        cache = self._active[i]
        warm = cache if cache is not None and cache.shape[0] == nt else None
        try:
            r = self.bearings[i].batch_full(x, v, self.speed, warm)
        except FilmContactError as err:
            raise ForceEvaluationError(f"bearing {self.names[i]}: {err}") from err
        except FilmConvergenceError as err:
            raise ForceEvaluationError(
                f"bearing {self.names[i]}: film LCP did not converge: {err}"
            ) from err
        self.n_film_solves += int(np.count_nonzero(r.iterations))
        self._active[i] = r.active
        return r

    def evaluate_periodic(
        self, x: np.ndarray, v: np.ndarray, period: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Forces of the periodic films along the samples ``x, v`` (Nt, 4 nb) of one period
        of ``period`` (s): ``f`` (Nt, 4 nb), ``df/dx``, ``df/dv`` (Nt, 4 nb, Nt, 4 nb)
        (``[k, a, j, b] = d f_a(t_k) / d x_b(t_j)``; block-diagonal in time for the Reynolds
        bearings) and ``df/dperiod`` (Nt, 4 nb) at fixed samples."""
        nt = x.shape[0]
        nd = self.n_dofs
        f = np.zeros((nt, nd))
        jx = np.zeros((nt, nd, nt, nd))
        jv = np.zeros((nt, nd, nt, nd))
        jp = np.zeros((nt, nd))
        idx = np.arange(nt)
        for i, bearing in enumerate(self.bearings):
            sl = slice(4 * i, 4 * i + 4)
            if self.cavitation[i] == "reynolds":
                rb = self._reynolds(i, x[:, sl], v[:, sl])
                f[:, sl] = rb.force
                jx[idx, sl, idx, sl] = rb.dF_dq
                jv[idx, sl, idx, sl] = rb.dF_dqdot
                continue
            cache = self._periodic[i]
            warm = cache if cache is not None and cache.force.shape[0] == nt else None
            try:
                r = periodic_film(
                    bearing, self.speed, period, x[:, sl], v[:, sl], "jfo", start=warm
                )
            except FilmContactError as err:
                raise ForceEvaluationError(f"bearing {self.names[i]}: {err}") from err
            except FilmConvergenceError as err:
                raise ForceEvaluationError(
                    f"bearing {self.names[i]}: JFO film did not converge: {err}"
                ) from err
            self._periodic[i] = r
            f[:, sl] = r.force
            jx[:, sl, :, sl] = r.dF_dq
            jv[:, sl, :, sl] = r.dF_dqdot
            jp[:, sl] = r.dF_dperiod
        return f, jx, jv, jp


def _same(a: np.ndarray, b: np.ndarray, rtol: float = 1e-13) -> bool:
    """Equal shapes and values equal to round-off (relative to the largest entry)."""
    if a.shape != b.shape:
        return False
    scale = max(float(np.max(np.abs(a), initial=0.0)), 1e-300)
    return bool(np.max(np.abs(a - b), initial=0.0) <= rtol * scale)
