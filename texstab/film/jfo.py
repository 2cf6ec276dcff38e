"""Mass-conserving (Jakobsson-Floberg-Olsson) cavitation for steady films.

Steady homogenized Reynolds equation with the film saturation ``theta_s`` in [0, 1]
(fraction of the gap filled by liquid) carried by the Couette flux::

    d/dtheta(A11 dp/dtheta) + beta d/dzeta(A22 dp/dzeta) = s/2 d(theta_s B1)/dtheta,
    p >= 0,   1 - theta_s >= 0,   p (1 - theta_s) = 0,

as the mixed complementarity problem of Giacopini et al. (J. Tribol. 2010): unknowns
``p`` and the void fraction ``r = 1 - theta_s`` on every interior node, ``H p - f = D r``
with ``p, r >= 0``, ``p . r = 0``. ``H`` and ``f`` are the Reynolds operator of
:mod:`~texstab.film.reynolds`; ``D`` is the first-order upwind Couette transport of the
void, ``(D r)_i = s/2 dzeta (r_up(e) B1_e - r_up(w) B1_w)`` (``up`` the upstream node of the
face). In a full film (r = 0) the scheme is exactly the Reynolds one; in a ruptured zone it
transports the liquid fraction, so the discrete mass balance holds on every control
volume (the net flow through the edges of a steady film vanishes to round-off, whereas
the Swift-Stieber condition creates mass where the film reforms).

Solver: active-set iteration on the partition (pressurised nodes carry ``p``, ruptured
nodes carry ``r``), each step one banded LU (LAPACK ``dgbsv``; the mixed matrix is not
symmetric), started from the Reynolds active set. Only steady states (``qdot = 0``): the
transient JFO needs the saturation history.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import get_lapack_funcs

from texstab.film.bearing import FilmBearing
from texstab.film.flow_factors import flow_factors
from texstab.film.mesh import FilmMesh
from texstab.film.reynolds import Coefficients, assemble, plain_film

_GBSV = get_lapack_funcs(("gbsv",), dtype=np.float64)[0]


@dataclass(frozen=True, eq=False)
class JfoSolution:
    """Steady mass-conserving film.

    ``pressure`` (n_zeta+1, n_theta) in units of P (edges hold p_a); ``saturation``
    (n_zeta-1, n_theta) liquid fraction of the interior nodes (1 where pressurised);
    ``active`` pressurised interior nodes; ``force`` (4,) generalised force (N, N, N m,
    N m); ``edge_outflow`` net dimensionless flux out through both edges (0 for a
    mass-conserving steady film); ``iterations``, ``converged``, ``message``.
    """

    pressure: NDArray[np.float64]
    saturation: NDArray[np.float64]
    active: NDArray[np.bool_]
    force: NDArray[np.float64]
    edge_outflow: float
    iterations: int
    converged: bool
    message: str


def _general_band_index(mesh: FilmMesh, rows: NDArray, cols: NDArray, kl: int) -> NDArray:
    """Flat index in LAPACK general band storage ((2 kl + ku + 1), n), ku = kl."""
    n = mesh.n_unknowns
    return (2 * kl + rows - cols) * n + cols


def _void_transport(mesh: FilmMesh, b1_face: NDArray, sign: float) -> tuple[NDArray, NDArray]:
    """Coefficients of ``D``: ``(D r)_i = d_self_i r_i - d_up_i r_up(i)``.

    ``b1_face`` (M-1, N): s/2 dzeta B1 at the theta faces (face j between j and j+1).
    Returns ``d_self`` (M-1, N) and ``d_up`` (M-1, N) with the upstream neighbour of
    node j being j-1 for s > 0 and j+1 for s < 0.
    """
    if sign > 0:
        # outflow through face j (upstream j), inflow through face j-1 (upstream j-1)
        return b1_face, b1_face[:, mesh.j_prev]
    # s < 0: Couette flux s/2 B1 theta_up with up(face j) = j+1; node j: out through its
    # west face j-1 (upstream j), in through the east face j (upstream j+1); b1_face < 0
    return -b1_face[:, mesh.j_prev], -b1_face


def solve_jfo(
    bearing: FilmBearing,
    q: ArrayLike,
    omega: float,
    active: NDArray[np.bool_] | None = None,
    max_iter: int = 100,
) -> JfoSolution:
    """Steady JFO film at journal state ``q`` (4,), speed ``omega`` (rad/s).

    ``active`` (n_zeta-1, n_theta) initial pressurised set (default: that of the
    Reynolds solution). Raises :class:`FilmContactError` on contact.
    """
    om = float(omega)
    if not (np.isfinite(om) and om != 0.0):
        raise ValueError(f"omega must be finite and non-zero, got {omega!r}")
    mesh = bearing.mesh
    e = bearing.eccentricity_state(q)
    bearing._check_contact(e[None])
    sign = float(np.sign(om))
    coef = assemble(
        mesh, bearing.texture, bearing.beta, bearing.edge_pressure(om), e, np.zeros(4), sign
    )
    h_t, _, _ = plain_film(mesh, e)
    b1f = 0.5 * sign * mesh.d_zeta * flow_factors(h_t, bearing.texture, check=False).b1
    d_self, d_up = _void_transport(mesh, b1f, sign)
    if active is None:
        active = bearing.solve(q, np.zeros(4), om).active
    act = np.array(active, dtype=bool, copy=True)

    n = mesh.n_unknowns
    kl = mesh.kd  # the upwind coupling (theta neighbours) lies inside the symmetric band
    pos = mesh.pos
    nxt = np.roll(pos, -1, axis=1)
    idx_diag = _general_band_index(mesh, pos, pos, kl)
    # H entries of column c: rows c (diag), theta neighbours, zeta neighbours
    th_a, th_b = pos, nxt  # theta face between pos and nxt
    idx_th_ab = _general_band_index(mesh, th_a, th_b, kl)
    idx_th_ba = _general_band_index(mesh, th_b, th_a, kl)
    z_a, z_b = pos[:-1], pos[1:]
    idx_z_ab = _general_band_index(mesh, z_a, z_b, kl)
    idx_z_ba = _general_band_index(mesh, z_b, z_a, kl)
    # D entries of column c (void unknown at node c): row c (d_self), row downstream(c)
    down = np.roll(pos, -1, axis=1) if sign > 0 else np.roll(pos, 1, axis=1)
    idx_d_down = _general_band_index(mesh, down, pos, kl)
    d_up_of_down = d_up[:, mesh.j_next] if sign > 0 else d_up[:, mesh.j_prev]

    f_vec = mesh.to_vector(coef.rhs)
    iterations = 0
    p = np.zeros_like(coef.rhs)
    r = np.zeros_like(coef.rhs)
    converged = False
    message = ""
    for it in range(1, max_iter + 1):
        iterations = it
        ab = np.zeros((3 * kl + 1) * n)
        af = act.astype(float)
        nf = 1.0 - af
        # columns of pressurised nodes: H; columns of ruptured nodes: -D
        ab[idx_diag] = np.where(act, coef.diag, -d_self)
        ab[idx_th_ab] = -coef.t_theta * af[:, mesh.j_next]  # row pos, column nxt
        ab[idx_th_ba] = -coef.t_theta * af  # row nxt, column pos
        tz = coef.t_zeta[1:-1]
        ab[idx_z_ab] = -tz * af[1:]
        ab[idx_z_ba] = -tz * af[:-1]
        # D column of a ruptured node c: row down(c) gets -(-d_up) = +d_up(down(c))
        ab[idx_d_down] += nf * d_up_of_down
        _, _, x, info = _GBSV(kl, kl, ab.reshape(3 * kl + 1, n), f_vec[:, None])
        if info != 0:
            message = f"JFO banded LU failed (dgbsv info={info})"
            break
        xg = mesh.to_grid(x[:, 0])
        p = np.where(act, xg, 0.0)
        r = np.where(act, 0.0, xg)
        tol = 1e-10 * max(float(np.max(np.abs(p), initial=0.0)), 1e-300)
        leave = act & (p < -tol)
        join = ~act & (r < -1e-10)
        if not (leave.any() or join.any()):
            converged = True
            message = f"converged in {it} solve(s)"
            break
        act = (act & ~leave) | join
    else:
        message = f"JFO active set not converged after {max_iter} solves"
    if converged and (r > 1.0 + 1e-9).any():
        converged = False
        message = f"negative liquid fraction (max void {float(r.max()):.3g}); {message}"
    p = np.maximum(p, 0.0)
    r = np.clip(r, 0.0, None)
    pressure = np.empty((mesh.n_zeta + 1, mesh.n_theta))
    pressure[0] = pressure[-1] = coef.p_a
    pressure[1:-1] = p
    force = bearing._force_from_pressure(pressure, om)
    outflow = _edge_outflow(coef, p)
    return JfoSolution(pressure, 1.0 - r, act, force, outflow, iterations, converged, message)


def _edge_outflow(coef: Coefficients, p: NDArray[np.float64]) -> float:
    """Net dimensionless flux from the interior out through the first axial faces."""
    pa = coef.p_a
    return float(np.sum(coef.t_zeta[0] * (p[0] - pa)) + np.sum(coef.t_zeta[-1] * (p[-1] - pa)))


def reynolds_mass_defect(bearing: FilmBearing, q: ArrayLike, omega: float) -> float:
    """Net dimensionless edge outflow of the Swift-Stieber solution (the mass it creates)."""
    om = float(omega)
    e = bearing.eccentricity_state(q)
    coef = assemble(
        bearing.mesh,
        bearing.texture,
        bearing.beta,
        bearing.edge_pressure(om),
        e,
        np.zeros(4),
        float(np.sign(om)),
    )
    sol = bearing.solve(q, np.zeros(4), om)
    return _edge_outflow(coef, sol.pressure[1:-1])
