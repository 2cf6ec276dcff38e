"""Today's code path of the film kernel, for the benchmarks' same-run baselines.

:func:`band_kernel` keeps the compiled kernel on the band Cholesky whatever the mesh
(the kernel before the sparse factor); :func:`unpredicted_kernel` runs the compiled
kernel with the starting sets of the code before the predicted starts
(:func:`rotated_starts`: today's path's starts too). :func:`todays_kernel` switches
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

import numpy as np

import texstab.film.bearing as film_bearing
import texstab.hbm.condensation as condensation
from texstab.film.reynolds import reference_coefficients
from texstab.film.reynolds_lcp import reference_jacobians, reference_solve_states, solve_states


def rotated_starts(solve):
    """``solve(op, coef, active, tol, max_iter)`` with the starting sets of the code
    before the predicted starts: samples without a start of their own (``chain.warm``
    False) start from the final set of the first sample, solved alone first, rotated with
    the journal (the rotations of ``chain`` composed), the first sample too, its solve
    counted with it; the others from their own sets."""

    def solve_rotated(op, coef, active, tol, max_iter, chain=None):
        if chain is None or chain.warm.all():
            return solve(op, coef, active, tol, max_iter)
        first = solve(op, _first(coef), active[:1], tol, max_iter)
        starts = np.array(active, dtype=bool)
        pos = np.arange(starts.shape[1])  # position in state s of each node of state 0
        for s in range(starts.shape[0]):
            pos = chain.rotation(s)[pos]
            if s == 0 or not chain.warm[s]:
                starts[s, pos] = first.active[0]
        res = solve(op, coef, starts, tol, max_iter)
        res.iterations[0] += first.iterations[0]
        res.factorisations[0] += first.factorisations[0]
        return res

    return solve_rotated


def _first(coef):
    """The coefficients of the first state alone."""
    keys = ("t", "t_nodes", "diag", "rhs", "b", "dt", "db")
    return coef._replace(**{k: getattr(coef, k)[:1] for k in keys})


_todays_solve = rotated_starts(reference_solve_states)


def _reference_solve_states(op, coef, active, tol, max_iter, factor=None, chain=None):
    """``reference_solve_states`` with :func:`rotated_starts`: today's path has one linear
    solver, the band Cholesky, whatever ``factor`` the bearing selected, and no predicted
    starts."""
    return _todays_solve(op, coef, active, tol, max_iter, chain)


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
    operators = condensation._OPERATORS.copy()  # restored after: the next block keeps them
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
        condensation._OPERATORS.clear()
        condensation._OPERATORS.update(operators)


def _band_solve_states(op, coef, active, tol, max_iter, factor=None, chain=None):
    """The compiled ``solve_states`` on the band Cholesky (``factor`` dropped)."""
    return solve_states(op, coef, active, tol, max_iter, chain=chain)


@contextmanager
def unpredicted_kernel() -> Iterator[None]:
    """Run the film solves of the block on the compiled kernel (its factorisation by mesh
    size) with the starting sets of the code before the predicted starts
    (:func:`rotated_starts`)."""
    saved = film_bearing.solve_states

    def solve(op, coef, active, tol, max_iter, factor=None, chain=None):
        def plain(op, coef, active, tol, max_iter):
            return solve_states(op, coef, active, tol, max_iter, factor=factor)

        return rotated_starts(plain)(op, coef, active, tol, max_iter, chain)

    try:
        film_bearing.solve_states = solve
        yield
    finally:
        film_bearing.solve_states = saved


@contextmanager
def band_kernel() -> Iterator[None]:
    """Run the film solves of the block on the compiled kernel with the band Cholesky."""
    saved = film_bearing.solve_states
    try:
        film_bearing.solve_states = _band_solve_states
        yield
    finally:
        film_bearing.solve_states = saved
