"""Steady bearing characteristics: load, attitude, Sommerfeld number, film extremes,
cavitated area, friction, side flow and the eight Lund stiffness/damping coefficients.

:func:`characteristics_at` evaluates them all for an aligned journal (no tilt) at steady
state (``qdot = 0``) on the Reynolds film; :func:`film_outputs` the part read off the
force and pressure of either model (used by :mod:`~texstab.film.steady` for the JFO film
and the tilted journal, whose placement and characteristics live there). Friction
is the shear on the (smooth, rotating) journal surface,
``tau = mu U phi / H + (H / 2) dp/dx`` with ``U = Omega R``: in the pressurised region the
film fraction ``phi = 1``; in the cavitated region of the Reynolds (Swift-Stieber) model
the film is taken as striated with a Couette flux conserved from the rupture line,
``phi = h0_rupture / h0`` (clipped to 1) along each axial station, and the Poiseuille
term vanishes (``p`` constant). For textured bearings the Couette term uses the plain
film ``h0`` (the homogenized shear factors are not part of this module): an approximation.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from texstab.film.bearing import FilmBearing, FilmSolution
from texstab.film.errors import FilmContactError, FilmConvergenceError
from texstab.film.flow_factors import flow_factors
from texstab.film.jfo import JfoSolution
from texstab.film.reynolds import edge_outflow, face_flux, min_plain_film, node_film

#: ``sources`` of the Reynolds characteristics of an aligned journal.
REYNOLDS_SOURCES = {"all": "reynolds (Swift-Stieber LCP); exact film Jacobian"}


@dataclass(frozen=True)
class BearingCharacteristics:
    """Steady characteristics of one bearing at one journal state, either cavitation model.

    Attributes (SI units unless stated)
    -----------------------------------
    q:
        Journal state (4,) (m, m, rad, rad); the tilt is zero for an aligned journal.
    omega:
        Speed (rad/s).
    eccentricity:
        Eccentricity ratio ``epsilon = |u| / C``.
    position_angle_deg:
        Angle of the line of centres from the x axis (deg).
    load:
        External load balancing the film ``W = -(F_x, F_y)`` (2,) (N).
    load_magnitude:
        ``|W|`` (N).
    attitude_deg:
        Angle from the load line to the line of centres, in the direction of rotation (deg).
    sommerfeld:
        ``S = (mu N / Pm) (R/C)^2`` with ``N = |Omega|/(2 pi)`` (rev/s), ``Pm = W/(2 R L)``.
    h_min:
        Minimum film ``C (1 - epsilon)`` (m); ``h_min_ratio = 1 - epsilon``.
    p_max:
        Peak pressure relative to cavitation (Pa) and ``p_max_absolute = p_max + p_cav``;
        located at ``p_max_theta`` (rad) and ``p_max_zeta`` (z/L).
    cavitated_fraction:
        Area fraction of the bearing with ``p = 0`` (cavitated).
    friction_torque:
        Shear torque resisting the journal rotation (N m); ``petroff_torque`` the
        concentric Newtonian value ``2 pi mu Omega R^3 L / C``; ``friction_coefficient =
        torque / (|W| R)``.
    side_flow:
        Net volume flow out of both edges (m^3/s) from the pressurised film (flux through
        the first axial face plus the source of the edge half-cell).
    stiffness, damping:
        ``K = -dF/du`` (2, 2) (N/m) and ``D = -dF/du_dot`` (2, 2) (N s/m), ``[i, j]`` with
        ``i, j`` in (x, y); ``stiffness_full``, ``damping_full`` the 4 x 4 generalised ones.
    stiffness_dimensionless, damping_dimensionless:
        ``K C / |W|`` and ``D C |Omega| / |W|``.
    solution:
        The film solution (:class:`FilmSolution`, or :class:`~texstab.film.jfo.JfoSolution`
        for the mass-conserving film): ``pressure`` (n_zeta+1, n_theta) in units of P,
        ``active`` the pressurised interior nodes (n_zeta-1, n_theta).
    cavitation:
        ``"reynolds"`` or ``"jfo"``: the model of the load, pressure and stiffness.
    sources:
        Which model produced which outputs, and why an output is ``None``
        (:func:`~texstab.film.steady.bearing_characteristics`).
    edge_eccentricities:
        Tilted journal: the eccentricity ratios at ``z = -L/2`` and ``+L/2``; ``None``
        for an aligned journal.
    moment:
        Tilted journal: the film moments ``(M_sx, M_sy)`` (N m); ``None`` if aligned.

    Outputs a model cannot give are ``None``: ``damping*`` with the steady JFO film (no
    squeeze term), ``friction_torque``, ``friction_coefficient`` and ``side_flow`` for a
    tilted journal. :func:`characteristics_at` (Reynolds, aligned) gives them all.
    """

    q: NDArray[np.float64]
    omega: float
    eccentricity: float
    position_angle_deg: float
    load: NDArray[np.float64]
    load_magnitude: float
    attitude_deg: float
    sommerfeld: float
    h_min: float
    h_min_ratio: float
    p_max: float
    p_max_absolute: float
    p_max_theta: float
    p_max_zeta: float
    cavitated_fraction: float
    friction_torque: float | None
    petroff_torque: float
    friction_coefficient: float | None
    side_flow: float | None
    stiffness: NDArray[np.float64]
    damping: NDArray[np.float64] | None
    stiffness_full: NDArray[np.float64]
    damping_full: NDArray[np.float64] | None
    stiffness_dimensionless: NDArray[np.float64]
    damping_dimensionless: NDArray[np.float64] | None
    solution: FilmSolution | JfoSolution
    cavitation: str = "reynolds"
    sources: Mapping[str, str] = field(default_factory=lambda: dict(REYNOLDS_SOURCES))
    edge_eccentricities: tuple[float, float] | None = None
    moment: NDArray[np.float64] | None = None


def striated_fill_fraction(
    h_nodes: NDArray[np.float64], active: NDArray[np.bool_], sign: float = 1.0
) -> NDArray:
    """Striated film fraction (M-1, N) of a Swift-Stieber film with plain film
    ``h_nodes`` and pressurised nodes ``active`` (M-1, N): 1 where pressurised, the
    rupture film over the local film downstream on each interior row (a Couette flux
    conserved from the rupture line); downstream is increasing theta for ``sign > 0``
    (``Omega > 0``), decreasing theta otherwise."""
    if sign < 0:
        return striated_fill_fraction(h_nodes[:, ::-1], active[:, ::-1])[:, ::-1]
    phi = np.ones_like(h_nodes)
    n = h_nodes.shape[1]
    for k in range(h_nodes.shape[0]):
        act = active[k]
        if act.all():
            continue
        if not act.any():
            continue  # fully cavitated row: no rupture line, keep phi = 1 (upper bound)
        start = int(np.flatnonzero(act)[-1])
        h_rupt = h_nodes[k, start]
        for step in range(1, n + 1):
            j = (start + step) % n
            if act[j]:
                h_rupt = h_nodes[k, j]
                continue
            phi[k, j] = min(1.0, h_rupt / h_nodes[k, j])
    return phi


def characteristics(
    bearing: FilmBearing, eccentricity: float, position_angle: float, omega: float
) -> BearingCharacteristics:
    """Characteristics at eccentricity ratio ``eccentricity`` and line-of-centres angle
    ``position_angle`` (rad from x towards y), speed ``omega`` (rad/s)."""
    eps = float(eccentricity)
    if not 0.0 <= eps < 1.0:
        raise ValueError(f"eccentricity ratio must be in [0, 1), got {eccentricity!r}")
    c = bearing.clearance
    q = np.array([eps * c * np.cos(position_angle), eps * c * np.sin(position_angle), 0, 0])
    return characteristics_at(bearing, q, omega)


def characteristics_at(bearing: FilmBearing, q: ArrayLike, omega: float) -> BearingCharacteristics:
    """Characteristics at the aligned journal state ``q`` (4,) (tilt entries must be 0)."""
    q = np.asarray(q, dtype=float)
    if q.shape != (4,) or q[2] != 0.0 or q[3] != 0.0:
        raise ValueError("characteristics need an aligned journal q = (u_x, u_y, 0, 0)")
    om = float(omega)
    sol, jq, jd = bearing.linearised(q, np.zeros(4), om)
    R, L, C, mu = bearing.radius, bearing.length, bearing.clearance, bearing.viscosity
    m = bearing.mesh
    sgn = 1.0 if om > 0 else -1.0
    steady = film_outputs(bearing, q, om, sol.force, sol.pressure, sol.active)
    wmag = steady["load_magnitude"]
    area = m.weights[1:-1]

    # friction on the journal
    e = bearing.eccentricity_state(q)
    h_n = m.to_grid(node_film(bearing.operator, e[None])[0])
    phi = striated_fill_fraction(h_n, sol.active, sgn)
    p_int = sol.pressure[1:-1]
    dp = (p_int[:, m.j_next] - p_int[:, m.j_prev]) / (2 * m.d_theta)
    shear = phi / h_n + sgn * 6.0 * h_n * dp
    # edge rows: full film at the edge pressure (no theta gradient)
    z_edge = m.zeta[[0, -1]]
    h_edges = (
        1.0
        - (e[0] + z_edge * e[2])[:, None] * m.cos_node[None, :]
        - (e[1] + z_edge * e[3])[:, None] * m.sin_node[None, :]
    )
    resolved = bearing.texture.resolved
    if resolved is not None:  # the local gap of a texture drawn on the grid
        h_edges += resolved.gap(m.theta[None, :], z_edge[:, None])
    integral = float(np.sum(area * shear) + np.sum(m.weights[[0, -1]] / h_edges))
    torque = mu * abs(om) * R / C * R * R * L * integral
    fcoef = torque / (wmag * R) if wmag > 0 else float("inf")

    # side flow: discrete flux through the first zeta face plus the Couette source of the
    # edge half-cell (exact for the parabolic axial profile of the short bearing), counted
    # where the adjacent interior node is pressurised (no side flow from a ruptured film)
    op = bearing.operator
    coef = bearing.coefficients(e[None], np.zeros((1, 4)), om, derivatives=False)
    out = edge_outflow(op, face_flux(op, coef, m.to_vector(p_int)[None]))[0]  # (2, N)
    h_edge_faces = (
        1.0
        - (e[0] + z_edge * e[2])[:, None] * m.cos_face[None, :]
        - (e[1] + z_edge * e[3])[:, None] * m.sin_face[None, :]
    )
    if resolved is not None:
        h_edge_faces += resolved.gap(m.theta[None, :] + 0.5 * m.d_theta, z_edge[:, None])
    b_edge = flow_factors(h_edge_faces, bearing.texture).b1
    src = 0.5 * sgn * (b_edge - b_edge[:, m.j_prev]) * (0.5 * m.d_zeta)  # (2, N)
    out -= src
    phi_out = np.sum(np.where(sol.active[[0, -1]], out, 0.0))
    side = float(C * abs(om) * R * L * phi_out)

    return assemble(bearing, om, steady, -jq, -jd, sol, torque=float(torque),
                    friction_coefficient=float(fcoef), side_flow=side)


def assemble(
    bearing: FilmBearing,
    omega: float,
    steady: dict,
    stiffness_full: NDArray[np.float64],
    damping_full: NDArray[np.float64] | None,
    solution: FilmSolution | JfoSolution,
    *,
    torque: float | None,
    friction_coefficient: float | None,
    side_flow: float | None,
    **extra,
) -> BearingCharacteristics:
    """:class:`BearingCharacteristics` from the film outputs ``steady``
    (:func:`film_outputs`), the 4 x 4 ``stiffness_full`` ``-dF/dq`` and ``damping_full``
    ``-dF/dqdot`` (or ``None``), friction and side flow; ``extra`` the remaining fields."""
    wmag = steady["load_magnitude"]
    k2 = stiffness_full[:2, :2].copy()
    d2 = None if damping_full is None else damping_full[:2, :2].copy()
    return BearingCharacteristics(
        **steady,
        friction_torque=torque,
        petroff_torque=petroff_torque(bearing, omega),
        friction_coefficient=friction_coefficient,
        side_flow=side_flow,
        stiffness=k2,
        damping=d2,
        stiffness_full=stiffness_full,
        damping_full=damping_full,
        stiffness_dimensionless=dimensionless_stiffness(k2, bearing, wmag),
        damping_dimensionless=None if d2 is None else dimensionless_damping(d2, bearing, omega,
                                                                            wmag),
        solution=solution,
        **extra,
    )


def petroff_torque(bearing: FilmBearing, omega: float) -> float:
    """Friction torque of the centred journal, ``2 pi mu |Omega| R^3 L / C`` (N m)
    (Newtonian Couette shear ``mu Omega R / C`` over the journal surface, no cavitation)."""
    r, length, c = bearing.radius, bearing.length, bearing.clearance
    return float(2 * np.pi * bearing.viscosity * abs(omega) * r**3 * length / c)


def dimensionless_stiffness(
    stiffness: NDArray[np.float64], bearing: FilmBearing, load: float
) -> NDArray[np.float64]:
    """``K C / W`` for stiffness ``K`` (N/m, any shape) at load ``W`` (N); inf if W = 0."""
    if not load > 0:
        return np.full(np.shape(stiffness), np.inf)
    return stiffness * bearing.clearance / load


def dimensionless_damping(
    damping: NDArray[np.float64], bearing: FilmBearing, omega: float, load: float
) -> NDArray[np.float64]:
    """``D C |Omega| / W`` for damping ``D`` (N s/m) at speed ``Omega`` (rad/s), load ``W``."""
    if not load > 0:
        return np.full(np.shape(damping), np.inf)
    return damping * bearing.clearance * abs(omega) / load


def film_outputs(
    bearing: FilmBearing,
    q: NDArray[np.float64],
    omega: float,
    force: NDArray[np.float64],
    pressure: NDArray[np.float64],
    active: NDArray[np.bool_],
) -> dict:
    """The characteristics read off a film of either model at journal state ``q`` (4,):
    position, load and attitude from the force (4,) (N), Sommerfeld number, minimum film,
    peak pressure from ``pressure`` (n_zeta+1, n_theta) (units of P) and the cavitated
    area from ``active`` (n_zeta-1, n_theta); keyword arguments of
    :class:`BearingCharacteristics`."""
    R, L, C, mu = bearing.radius, bearing.length, bearing.clearance, bearing.viscosity
    m = bearing.mesh
    om = float(omega)
    W = -np.asarray(force[:2], dtype=float)
    wmag = float(np.hypot(*W))
    eps = float(np.hypot(q[0], q[1]) / C)
    pos = float(np.arctan2(q[1], q[0]))
    sgn = 1.0 if om > 0 else -1.0
    att = sgn * (pos - np.arctan2(W[1], W[0]))
    att = float(np.degrees((att + np.pi) % (2 * np.pi) - np.pi))
    n_rev = abs(om) / (2 * np.pi)
    pm = wmag / (2 * R * L)
    somm = float(mu * n_rev / pm * (R / C) ** 2) if wmag > 0 else float("inf")
    P = bearing.pressure_scale(om)
    kmax = np.unravel_index(int(np.argmax(pressure)), pressure.shape)
    p_max = float(P * pressure[kmax])
    # cavitated area (interior nodes carry the area of their control volume)
    cav = float(np.sum(m.weights[1:-1] * ~active) / np.sum(m.weights))
    aligned = q[2] == 0.0 and q[3] == 0.0
    h_ratio = 1 - eps if aligned else float(min_plain_film(bearing.eccentricity_state(q)))
    return {
        "q": q,
        "omega": om,
        "eccentricity": eps,
        "position_angle_deg": float(np.degrees(pos)),
        "load": W,
        "load_magnitude": wmag,
        "attitude_deg": att,
        "sommerfeld": somm,
        "h_min": C * h_ratio,
        "h_min_ratio": h_ratio,
        "p_max": p_max,
        "p_max_absolute": p_max + bearing.p_cavitation,
        "p_max_theta": float(m.theta[kmax[1]]),
        "p_max_zeta": float(m.zeta[kmax[0]]),
        "cavitated_fraction": cav,
    }


def equilibrium(
    bearing: FilmBearing,
    load: ArrayLike,
    omega: float,
    q0: ArrayLike | None = None,
    tol: float = 1e-10,
    max_iter: int = 50,
) -> NDArray[np.float64]:
    """Aligned journal position ``q = (u_x, u_y, 0, 0)`` where the film carries ``load``.

    ``load`` (2,) is the external load on the journal (N), balanced when
    ``F(q) + load = 0``. Damped Newton on (u_x, u_y) with the exact film Jacobian, the
    step limited to keep the eccentricity below ``1 - hr/C`` (journal kept inside the
    clearance); ``q0`` optional start (default: a small eccentricity along the load).
    Raises :class:`FilmConvergenceError` if the residual does not fall below
    ``tol * |load|`` in ``max_iter`` iterations.
    """
    Wv = np.asarray(load, dtype=float)
    if Wv.shape != (2,) or not np.all(np.isfinite(Wv)):
        raise ValueError("load must be a finite (2,) vector (N)")
    wn = float(np.hypot(*Wv))
    C = bearing.clearance
    emax = 1.0 - bearing.texture.contact_gap
    if q0 is None:
        u = 0.1 * C * Wv / wn if wn > 0 else np.zeros(2)
    else:
        u = np.asarray(q0, dtype=float)[:2].copy()
    if wn == 0.0:
        return np.zeros(4)
    active = None
    safe = 0.5 * (1.0 + emax)  # never step beyond half-way to contact from eps = emax
    for _ in range(max_iter):
        q = np.array([u[0], u[1], 0.0, 0.0])
        F, J, _, active = bearing.force_and_jacobian(q, np.zeros(4), omega, active)
        r = F[:2] + Wv
        rn = float(np.hypot(*r))
        if rn <= tol * wn:
            return q
        du = np.linalg.solve(J[:2, :2], -r)
        eps_now = float(np.hypot(*u)) / C
        lam = 1.0
        while True:
            un = u + lam * du
            eps_new = float(np.hypot(*un)) / C
            if eps_new < max(emax * safe, eps_now) or eps_new < 0.5 * (eps_now + emax):
                try:
                    Fn = bearing.force(np.array([un[0], un[1], 0.0, 0.0]), np.zeros(4), omega)
                    if float(np.hypot(*(Fn[:2] + Wv))) < rn:
                        break
                except FilmContactError:
                    pass
            lam *= 0.5
            if lam < 1e-4:
                if eps_now > 0.99 * emax:
                    raise FilmConvergenceError(
                        f"bearing equilibrium: the load {wn:.4g} N is not carried before "
                        f"contact (eccentricity {eps_now:.4g}, contact at {emax:.4g})"
                    )
                raise FilmConvergenceError(
                    f"bearing equilibrium: line search failed at eccentricity {eps_now:.4g}"
                )
        u = un
    raise FilmConvergenceError(f"bearing equilibrium not found in {max_iter} Newton steps")
