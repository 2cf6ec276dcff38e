"""Today's code path of the film kernel, for the benchmarks' same-run baselines.

:func:`band_kernel` keeps the compiled kernel on the band Cholesky whatever the mesh
(the kernel before the sparse factor). :func:`todays_kernel` switches
:class:`texstab.film.bearing.FilmBearing` to the whole-array numpy definitions that were
the hot path before the compiled kernels
(``reference_coefficients``, ``reference_solve_states``, ``reference_jacobians``: the
numpy assembly, the lock-step active-set LCP on LAPACK ``dpbsv`` and the ``dpbtrs``
adjoint solves) for the duration of a ``with`` block, and condenses the rotor afresh at
every point as today's path did (no reuse of the condensed operator,
``texstab.hbm.condensation._OPERATORS``). Only the benchmarks use it.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import texstab.film.bearing as film_bearing
import texstab.hbm.condensation as condensation
from texstab.film.reynolds import reference_coefficients
from texstab.film.reynolds_lcp import reference_jacobians, reference_solve_states, solve_states


def _reference_solve_states(op, coef, active, tol, max_iter, factor=None):
    """``reference_solve_states``: today's path has one linear solver, the band
    Cholesky, whatever ``factor`` the bearing selected."""
    return reference_solve_states(op, coef, active, tol, max_iter)


_SWITCH = {
    "coefficients": reference_coefficients,
    "solve_states": _reference_solve_states,
    "jacobians": reference_jacobians,
}


@contextmanager
def todays_kernel() -> Iterator[None]:
    """Run the film solves of the block on today's numpy kernel, condensing afresh."""
    saved = {name: getattr(film_bearing, name) for name in _SWITCH}
    kept = condensation._OPERATORS_KEPT
    try:
        for name, func in _SWITCH.items():
            setattr(film_bearing, name, func)
        condensation._OPERATORS_KEPT = 0
        condensation._OPERATORS.clear()
        yield
    finally:
        for name, func in saved.items():
            setattr(film_bearing, name, func)
        condensation._OPERATORS_KEPT = kept


def _band_solve_states(op, coef, active, tol, max_iter, factor=None):
    """The compiled ``solve_states`` on the band Cholesky (``factor`` dropped)."""
    return solve_states(op, coef, active, tol, max_iter)


@contextmanager
def band_kernel() -> Iterator[None]:
    """Run the film solves of the block on the compiled kernel with the band Cholesky."""
    saved = film_bearing.solve_states
    try:
        film_bearing.solve_states = _band_solve_states
        yield
    finally:
        film_bearing.solve_states = saved
