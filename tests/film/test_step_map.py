"""Compressed step maps (``texstab.film.step_map``): the ruptured rows of the inverse.

Reference: the rows of the inverse of the step's mixed matrix by direct transposed
solves with its LU factors (one right-hand side per ruptured node: the previous
formulation), on the steps of a periodic film for both rotation senses, and on a
partition with a closed ring of ruptured nodes (a whole circumference); the motion
response against ``-out C`` with those rows (the previous formulation's product on
every node: the map now marches the ruptured rows on the neighbours' ``y_B C``).
"""

from __future__ import annotations

import numpy as np

from texstab.film import FilmBearing, periodic_film
from texstab.film.jfo import mixed_solve_again, solve_mixed
from texstab.film.step_map import step_map
from texstab.film.transient import balance_sensitivity

from .test_periodic import ELLIPSE, OM, orbit


def _bearing() -> FilmBearing:
    return FilmBearing(2.5e-3, 5e-3, 1e-5, 0.002, 0.0, -1e5, n_theta=24, n_zeta=6)


def _reference(b: FilmBearing, st) -> np.ndarray:
    """``[diag(h0) E_R ; F_act] A^-1`` by transposed solves, one per output row."""
    op, act = b.operator, st.solved.active
    rows = np.flatnonzero(~act)
    rhs = np.zeros((op.n, rows.size + 4))
    rhs[rows, np.arange(rows.size)] = st.h[rows]
    rhs[:, rows.size :] = (op.forces * act).T
    return mixed_solve_again(op, st.solved, rhs, transpose=True).T


def _motion_reference(b: FilmBearing, st, out: np.ndarray) -> np.ndarray:
    """The motion response as the previous formulation formed it: ``-out C`` on every
    node (``C = [dres/de | dres/dedot | dres/ddtau]``) plus the ``r dh0/de`` term."""
    op = b.operator
    c = np.hstack([balance_sensitivity(b, st), op.rate.T, st.dres_ddtau[:, None]])
    rows = np.flatnonzero(~st.solved.active)
    motion = -(out @ c)
    motion[: rows.size, :4] += st.solved.r[rows, None] * op.dh_node.T[rows]
    return motion


def _error(b: FilmBearing, st) -> float:
    ref = _reference(b, st)
    mp = step_map(b, st)
    out = mp.out
    assert out.shape == ref.shape
    m_ref = _motion_reference(b, st, ref)
    return max(
        float(np.abs(out - ref).max() / np.abs(ref).max()),
        float(np.abs(mp.motion - m_ref).max() / np.abs(m_ref).max()),
    )


def test_step_map_rows_equal_direct_solves_both_senses() -> None:
    """Every step of a periodic film (18-46 % of the area ruptured), shaft turning
    either way."""
    b = _bearing()
    Q, Qd, T = orbit(16, **ELLIPSE)
    worst = 0.0
    for om in (OM, -OM):
        pf = periodic_film(b, om, T, Q, Qd, "jfo", derivatives=False)
        assert pf.cavitated_fraction.min() > 0.15
        worst = max(worst, *(_error(b, st) for st in pf.steps))
    assert worst < 1e-12


def test_step_map_rows_with_a_closed_ruptured_ring() -> None:
    """A partition with one whole circumference ruptured (its transport a closed
    ring, solved by closing the march) and a second ruptured patch, both senses."""
    b = _bearing()
    op, mesh = b.operator, b.mesh
    Q, Qd, T = orbit(16, **ELLIPSE)
    worst = 0.0
    for om in (OM, -OM):
        st = periodic_film(b, om, T, Q, Qd, "jfo", derivatives=False).steps[3]
        grid = np.ones((mesh.n_zeta - 1, mesh.n_theta), dtype=bool)
        grid[2] = False
        grid[0, 5:9] = False
        act = mesh.to_vector(grid)
        storage = (op.volume / st.dtau * st.alpha[0]) * st.h
        one = solve_mixed(op, st.coef, np.ones(op.n), storage, act, max_iter=1)
        ring = st._replace(solved=one._replace(active=act))  # the factors of ``act``
        worst = max(worst, _error(b, ring))
    assert worst < 1e-12


def test_step_map_columns_equal_direct_solves() -> None:
    """The columns of the previous steps' ruptured nodes
    (:meth:`StepMap.columns`, what the tangents use) against the same columns of the
    direct ``out``; every step of a periodic film, both senses."""
    b = _bearing()
    Q, Qd, T = orbit(16, **ELLIPSE)
    worst_cols = 0.0
    for om in (OM, -OM):
        steps = periodic_film(b, om, T, Q, Qd, "jfo", derivatives=False).steps
        for k, st in enumerate(steps):
            ref = _reference(b, st)
            mp = step_map(b, st)
            cols = np.flatnonzero(~steps[k - 1].solved.active)
            worst_cols = max(
                worst_cols, np.abs(mp.columns(cols) - ref[:, cols]).max() / np.abs(ref).max()
            )
    assert worst_cols < 1e-12


def test_motion_columns_equal_balance_sensitivity() -> None:
    """The compiled ``C = [dres/de | dres/dedot | dres/ddtau]`` of the maps against its
    numpy definition (``transient.balance_sensitivity``, the rates, ``dres_ddtau``):
    the same operations in the same order, bit-equal; both senses."""
    from texstab.film.jfo_kernels import motion_columns

    b = _bearing()
    op = b.operator
    Q, Qd, T = orbit(16, **ELLIPSE)
    for om in (OM, -OM):
        for st in periodic_film(b, om, T, Q, Qd, "jfo", derivatives=False).steps[::5]:
            ref = np.hstack([balance_sensitivity(b, st), op.rate.T, st.dres_ddtau[:, None]])
            coef = st.coef
            c = motion_columns(
                st.solved.p, st.solved.r, coef.p_a, coef.dt[0], coef.db[0], op.face_a,
                op.face_b, op.upstream(coef.sign), op.node_faces, op.dh_face,
                op.volume / st.dtau * st.alpha[0], op.dh_node, op.rate, st.dres_ddtau,
            )  # fmt: skip
            assert np.array_equal(c, ref)
