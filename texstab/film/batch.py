"""Lock-step film solves of many time samples at once (AFT), vectorised across samples.

Same discretisation, LCP and adjoint Jacobians as :mod:`~texstab.film.reynolds` and
:class:`~texstab.film.bearing.FilmBearing`, with every per-node operation done on arrays
with a leading sample axis ``S``; only the banded Cholesky factorisations and solves
(LAPACK) loop over the samples. All samples run the primal-dual active-set iteration in
lock step from their own starting sets (typically the cached sets of the previous call,
which converge in one solve); converged samples drop out of later iterations.

Shapes: ``S`` samples, ``N = n_theta``, ``M = n_zeta``, ``n = N (M-1)`` unknowns.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import NDArray

from texstab.film.errors import FilmContactError, FilmConvergenceError
from texstab.film.flow_factors import flow_factors
from texstab.film.reynolds import cholesky_banded, solve_cholesky

if TYPE_CHECKING:
    from texstab.film.bearing import BatchResult, FilmBearing


class _BatchCoefficients(NamedTuple):
    t_theta: NDArray  # (S, M-1, N)
    t_prev: NDArray  # (S, M-1, N)
    t_zeta: NDArray  # (S, M, N)
    dt_theta: NDArray
    dt_zeta: NDArray
    db_theta: NDArray
    diag: NDArray
    rhs: NDArray


def _assemble(bearing: FilmBearing, e: NDArray, edot: NDArray, sign: float, p_a: float):
    m = bearing.mesh
    nt, nz, n_th = m.n_tf, m.n_zf, m.n_theta
    s = e.shape[0]
    h = 1.0 + e @ m.dh_de[:, : nt + nz]  # (S, nt + nz)
    ff = flow_factors(h, bearing.texture, check=False)
    ct = m.d_zeta / m.d_theta
    cz = bearing.beta * m.d_theta / m.d_zeta
    half = 0.5 * sign * m.d_zeta
    t_t = (ct * ff.a11[:, :nt]).reshape(s, -1, n_th)
    t_z = (cz * ff.a22[:, nt:]).reshape(s, -1, n_th)
    t_prev = t_t[:, :, m.j_prev]
    diag = t_t + t_prev + t_z[:, :-1] + t_z[:, 1:]
    b = (half * ff.b1[:, :nt]).reshape(s, -1, n_th)
    hdot = (edot @ m.dh_de[:, nt + nz :]).reshape(s, -1, n_th)
    rhs = b[:, :, m.j_prev] - b - (m.d_theta * m.d_zeta) * hdot
    rhs[:, 0] += p_a * t_z[:, 0]
    rhs[:, -1] += p_a * t_z[:, -1]
    return _BatchCoefficients(
        t_t,
        t_prev,
        t_z,
        (ct * ff.da11[:, :nt]).reshape(s, -1, n_th),
        (cz * ff.da22[:, nt:]).reshape(s, -1, n_th),
        (half * ff.db1[:, :nt]).reshape(s, -1, n_th),
        diag,
        rhs,
    )


def _residual(bearing: FilmBearing, c: _BatchCoefficients, p: NDArray) -> NDArray:
    m = bearing.mesh
    w = c.diag * p
    w -= c.t_theta * p[:, :, m.j_next]
    w -= c.t_prev * p[:, :, m.j_prev]
    tz = c.t_zeta[:, 1:-1]
    w[:, :-1] -= tz * p[:, 1:]
    w[:, 1:] -= tz * p[:, :-1]
    w -= c.rhs
    return w


def _bands(bearing: FilmBearing, c: _BatchCoefficients, act: NDArray) -> NDArray:
    m = bearing.mesh
    n = m.n_unknowns
    s = act.shape[0]
    ab = np.zeros((s, (m.kd + 1) * n))
    af = act.astype(float)
    ab[:, m.pos] = np.where(act, c.diag, 1.0)
    ab[:, m.idx_theta] = -c.t_theta * af * af[:, :, m.j_next]
    ab[:, m.idx_zeta] = -c.t_zeta[:, 1:-1] * af[:, :-1] * af[:, 1:]
    return ab.reshape(s, m.kd + 1, n)


def batch_lockstep(
    bearing: FilmBearing,
    Q: NDArray[np.float64],
    Qdot: NDArray[np.float64],
    omega: float,
    active: NDArray[np.bool_],
) -> BatchResult:
    """Forces and exact Jacobians at ``S`` samples ``Q``, ``Qdot`` (S, 4) from the
    starting sets ``active`` (S, M-1, N); see :meth:`FilmBearing.batch_full`."""
    from texstab.film.bearing import BatchResult

    m = bearing.mesh
    om = float(omega)
    if not (np.isfinite(om) and om != 0.0):
        raise ValueError(f"omega must be finite and non-zero, got {omega!r}")
    if not (np.isfinite(Q).all() and np.isfinite(Qdot).all()):
        raise ValueError("Q and Qdot must be finite")
    sc = bearing._scale
    e = Q * sc
    edot = Qdot * (sc / abs(om))
    lo = np.hypot(e[:, 0] - 0.5 * e[:, 2], e[:, 1] - 0.5 * e[:, 3])
    hi = np.hypot(e[:, 0] + 0.5 * e[:, 2], e[:, 1] + 0.5 * e[:, 3])
    hmin = 1.0 - np.maximum(lo, hi)
    bad = ~(hmin > bearing.texture.contact_gap)
    if bad.any():
        t = int(np.flatnonzero(bad)[0])
        exc = FilmContactError(float(hmin[t]), bearing.texture.contact_gap)
        exc.add_note(f"at time sample {t} of {Q.shape[0]}")
        raise exc
    s_count = Q.shape[0]
    p_a = bearing.edge_pressure(om)
    c = _assemble(bearing, e, edot, float(np.sign(om)), p_a)
    rhs_vec = c.rhs.reshape(s_count, -1)[:, m.perm]
    act = np.array(active, dtype=bool, copy=True)
    p = np.zeros_like(c.rhs)
    factors: list = [None] * s_count
    iterations = np.zeros(s_count, dtype=np.intp)
    todo = np.arange(s_count)
    tol = bearing.tol
    for _ in range(bearing.max_iter):
        ab = _bands(bearing, _take(c, todo), act[todo])
        act_vec = act[todo].reshape(len(todo), -1)[:, m.perm]
        b = np.where(act_vec, rhs_vec[todo], 0.0)
        for k, t in enumerate(todo):
            ch = cholesky_banded(ab[k])
            factors[t] = ch
            p[t] = solve_cholesky(ch, b[k])[m.pos]
        iterations[todo] += 1
        pt = p[todo]
        w = _residual(bearing, _take(c, todo), pt)
        wd = w / c.diag[todo]
        scale_p = np.maximum(pt.reshape(len(todo), -1).max(axis=1), np.finfo(float).tiny)
        thr = (tol * scale_p)[:, None, None]
        at = act[todo]
        leave = at & (pt < -thr)
        join = ~at & (wd < -thr)
        changed = (leave | join).reshape(len(todo), -1).any(axis=1)
        act[todo] = (at & ~leave) | join
        todo = todo[changed]
        if todo.size == 0:
            break
    else:
        raise FilmConvergenceError(
            f"active-set LCP not converged after {bearing.max_iter} solves at samples "
            f"{todo.tolist()[:10]}"
        )
    p = np.where(act, np.maximum(p, 0.0), 0.0)

    # forces
    pressure = np.empty((s_count, m.n_zeta + 1, m.n_theta))
    pressure[:, 0] = p_a
    pressure[:, -1] = p_a
    pressure[:, 1:-1] = p
    fs = bearing.force_scale(om)
    F = -(pressure.reshape(s_count, -1) @ m.force_matrix.T) * fs
    F[:, 2:] *= bearing.length

    # adjoint Jacobians
    g = m.adjoint_rhs[None] * act[:, None]  # (S, 4, M-1, N)
    g_vec = g.reshape(s_count, 4, -1)[:, :, m.perm]
    lam = np.empty((s_count, 4, m.n_zeta - 1, m.n_theta))
    for t in range(s_count):
        x = solve_cholesky(factors[t], g_vec[t].T)  # (n, 4)
        lam[t] = np.moveaxis(x[m.pos], -1, 0)
    jn = m.j_next
    dl_t = lam - lam[..., jn]
    a_t = (c.dt_theta * (p - p[:, :, jn]) + c.db_theta)[:, None] * dl_t
    pf = pressure
    lf = np.zeros((s_count, 4, m.n_zeta + 1, m.n_theta))
    lf[:, :, 1:-1] = lam
    a_z = (c.dt_zeta * (pf[:, :-1] - pf[:, 1:]))[:, None] * (lf[:, :, :-1] - lf[:, :, 1:])
    nt, nz = m.n_tf, m.n_zf
    ds = (
        a_t.reshape(s_count, 4, -1) @ m.dh_de[:, :nt].T
        + a_z.reshape(s_count, 4, -1) @ m.dh_de[:, nt : nt + nz].T
    )
    dr = (m.d_theta * m.d_zeta) * (lam.reshape(s_count, 4, -1) @ m.dh_de[:, nt + nz :].T)
    scale_f = np.array([1.0, 1.0, bearing.length, bearing.length]) * fs
    Jq = scale_f[None, :, None] * ds * sc[None, None, :]
    Jd = scale_f[None, :, None] * dr * (sc / abs(om))[None, None, :]
    return BatchResult(F, Jq, Jd, act, iterations)


def _take(c: _BatchCoefficients, idx: NDArray[np.intp]) -> _BatchCoefficients:
    if idx.size == c.diag.shape[0]:
        return c
    return _BatchCoefficients(*(a[idx] for a in c))
