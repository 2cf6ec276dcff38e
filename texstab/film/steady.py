"""Steady operating points of one journal bearing, with either cavitation model, aligned
or tilted: where the journal sits and the characteristics of the film there.

The journal is placed in one of three ways (conventions of
:mod:`~texstab.film.coefficients`: ``x`` horizontal, ``y`` up, the load on the journal
along ``-y``, rotation from ``x`` towards ``y``):

* at an eccentricity ratio, on the line of centres where the film load is vertical
  (:func:`vertical_load_angle`) or at a given attitude from the downward vertical;
* at the equilibrium under a vertical load (:func:`load_equilibrium`);
* tilted: eccentricity ratios ``E1`` at ``z = -L/2`` and ``E2`` at ``z = +L/2`` along one
  line of centres (mean eccentricity at mid-length, tilt ``(E2 - E1) C / L``).

:func:`bearing_characteristics` places the journal and returns its
:class:`~texstab.film.characteristics.BearingCharacteristics`; :func:`design_chart` does it
over a range of eccentricities. What each model gives (also in the result's ``sources``):

* Reynolds (Swift-Stieber) film, aligned journal: everything, with the exact film
  Jacobians (:func:`~texstab.film.characteristics.characteristics_at`);
* Reynolds film, tilted journal: load, moments, pressure, the 4 x 4 exact stiffness and
  damping; no friction or side flow (those are aligned-journal characteristics);
* JFO (mass-conserving) steady film (:func:`~texstab.film.jfo.solve_jfo`): load, attitude,
  pressure and cavitated area; the exact stiffness (:func:`jfo_stiffness`: the tangent of
  the steady mixed complementarity problem with the cavitated zone held fixed); no damping
  (the steady model has no squeeze term: it needs the transient density equation);
  friction torque and side flow of the Reynolds film at the same journal position
  (aligned journal only).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from texstab.film.bearing import FilmBearing
from texstab.film.characteristics import (
    BearingCharacteristics,
    assemble,
    characteristics_at,
    equilibrium,
    film_outputs,
)
from texstab.film.errors import FilmContactError, FilmConvergenceError
from texstab.film.jfo import JfoSolution, solve_jfo
from texstab.film.transient import step, tangent

#: The cavitation models of :func:`bearing_characteristics`.
CAVITATION_MODELS = ("reynolds", "jfo")
JFO_NO_DAMPING = (
    "not available with jfo: the steady mass-conserving model has no squeeze term "
    "(it needs the transient density equation)"
)
JFO_STIFFNESS = "jfo (exact Jacobian of the steady JFO film, cavitated zone held fixed)"


def _model(cavitation: str) -> str:
    if cavitation not in CAVITATION_MODELS:
        raise ValueError(
            f"cavitation must be one of {', '.join(CAVITATION_MODELS)}, got {cavitation!r}"
        )
    return cavitation


def journal_state(
    bearing: FilmBearing,
    eccentricity: float,
    angle: float,
    tilt: tuple[float, float] | None = None,
) -> NDArray[np.float64]:
    """Journal state ``q = (u_x, u_y, s_x, s_y)`` (m, m, rad, rad) at mid-length
    eccentricity ratio ``eccentricity`` on the line of centres at ``angle`` (rad from x
    towards y); ``tilt = (E1, E2)`` the edge eccentricity ratios at ``z = -L/2, +L/2``
    along the same line (then ``eccentricity`` should be their mean)."""
    c = bearing.clearance
    u = eccentricity * c * np.array([np.cos(angle), np.sin(angle)])
    s = np.zeros(2)
    if tilt is not None:
        s = (tilt[1] - tilt[0]) * c / bearing.length * np.array([np.cos(angle), np.sin(angle)])
    return np.array([u[0], u[1], s[0], s[1]])


def jfo_film(
    bearing: FilmBearing, q: ArrayLike, omega: float, active: NDArray[np.bool_] | None = None
) -> JfoSolution:
    """:func:`~texstab.film.jfo.solve_jfo`, raising :class:`FilmConvergenceError` (with the
    solver's message) when the mixed complementarity problem does not converge."""
    sol = solve_jfo(bearing, q, omega, active)
    if not sol.converged:
        raise FilmConvergenceError(f"JFO film: {sol.message}")
    return sol


def film_force(
    bearing: FilmBearing, q: ArrayLike, omega: float, cavitation: str = "reynolds"
) -> NDArray[np.float64]:
    """Steady generalised film force (4,) (N, N, N m, N m) at journal state ``q`` (4,)."""
    if _model(cavitation) == "jfo":
        return jfo_film(bearing, q, omega).force
    return bearing.force(q, np.zeros(4), omega)


def vertical_load_angle(
    bearing: FilmBearing,
    eccentricity: float,
    omega: float,
    *,
    cavitation: str = "reynolds",
    tilt: tuple[float, float] | None = None,
    start: float = -0.5 * np.pi,
    tol: float = 1e-7,
    max_iter: int = 20,
) -> float:
    """Line-of-centres angle (rad from x towards y) at which the steady film load of the
    journal at ``eccentricity`` (tilted by ``tilt``, see :func:`journal_state`) is vertical
    (the film pushing along +y, carrying a load along -y).

    From ``start``, the journal is turned by the angle between the film load and the
    vertical (one film solve per turn) until that angle is below ``tol`` rad; the angle
    returned includes the last turn. The load direction depends on the angle only weakly
    (through the grid and, with JFO, the cavitated zone), so the turns contract fast: a
    few suffice, and with the default ``tol`` the load at the angle returned is vertical
    to about 1e-9 rad or better. Raises :class:`FilmConvergenceError` if
    ``max_iter`` turns do not do it, or when the film carries no load above round-off
    (a centred journal: the load has no direction).
    """
    angle = float(start)
    miss = np.inf
    for _ in range(max_iter):
        f = film_force(bearing, journal_state(bearing, eccentricity, angle, tilt), omega,
                       cavitation)
        _require_load(float(np.hypot(f[0], f[1])), bearing, omega)  # else no direction
        miss = (np.arctan2(-f[1], -f[0]) + 0.5 * np.pi + np.pi) % (2 * np.pi) - np.pi
        angle -= miss
        if abs(miss) < tol:
            return angle
    raise FilmConvergenceError(
        f"no line of centres with a vertical load at eccentricity {eccentricity:g} and "
        f"{omega:g} rad/s after {max_iter} turns (last miss {np.degrees(miss):.2g} deg)"
    )


def _jfo_equilibrium(
    bearing: FilmBearing,
    load: NDArray[np.float64],
    omega: float,
    q0: NDArray[np.float64],
    tol: float = 1e-9,
    max_iter: int = 40,
) -> NDArray[np.float64]:
    """Newton on the JFO force with its exact Jacobian (:func:`jfo_jacobian`), from
    ``q0``, the step halved to stay inside the clearance."""
    u = np.array(q0[:2], dtype=float)
    w = float(np.hypot(*load))
    emax = 1.0 - bearing.texture.contact_gap
    for _ in range(max_iter):
        q = np.array([u[0], u[1], 0.0, 0.0])
        sol = jfo_film(bearing, q, omega)
        r = sol.force[:2] + load
        if np.hypot(*r) <= tol * w:
            return q
        du = np.linalg.solve(jfo_jacobian(bearing, q, omega, sol)[:2, :2], -r)
        lam = 1.0
        while np.hypot(*(u + lam * du)) / bearing.clearance >= 0.5 * (1.0 + emax) * emax:
            lam *= 0.5
            if lam < 1e-6:
                raise FilmConvergenceError("JFO bearing equilibrium: the load is not carried")
        u = u + lam * du
    raise FilmConvergenceError(f"JFO bearing equilibrium not found in {max_iter} Newton steps")


def load_equilibrium(
    bearing: FilmBearing,
    load: ArrayLike,
    omega: float,
    *,
    cavitation: str = "reynolds",
    q0: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Aligned journal state ``q = (u_x, u_y, 0, 0)`` (m) where the steady film carries the
    external ``load`` (2,) (N): ``F(q) + load = 0``.

    Reynolds: damped Newton with the exact film Jacobian
    (:func:`~texstab.film.characteristics.equilibrium`, from ``q0``). JFO: that Reynolds
    equilibrium, then Newton on the JFO force to ``1e-9 |load|`` with its exact Jacobian
    (:func:`jfo_jacobian`). Raises
    :class:`FilmConvergenceError` (or :class:`FilmContactError`) when the load is not
    carried.
    """
    w = np.asarray(load, dtype=float)
    q = equilibrium(bearing, w, omega, q0)
    if _model(cavitation) == "jfo":
        q = _jfo_equilibrium(bearing, w, omega, q)
    return q


def jfo_jacobian(
    bearing: FilmBearing, q: ArrayLike, omega: float, sol: JfoSolution | None = None
) -> NDArray[np.float64]:
    """Exact ``dF/dq`` (4, 4) (N/m, N/rad, N m/m, N m/rad) of the steady JFO force at
    ``q`` (4,), the partition of ``sol`` (the solution at ``q``, solved if not given) held
    fixed.

    The steady JFO films are the steady states of the transient step of
    :mod:`~texstab.film.transient` (:func:`~texstab.film.transient.step` without void
    storage solves exactly the mixed problem of :func:`~texstab.film.jfo.solve_jfo`), so
    its tangent is the derivative of the steady film: one back-substitution per direction
    on the LU factors of the final mixed matrix.
    """
    om = float(omega)
    q = np.asarray(q, dtype=float)
    if sol is None:
        sol = jfo_film(bearing, q, om)
    mesh = bearing.mesh
    e = bearing.eccentricity_state(q)
    steady = step(bearing, om, 1.0, (0.0, 0.0, 0.0), e, np.zeros(4),
                  np.zeros(mesh.n_unknowns), None, mesh.to_vector(sol.active))
    d_de, _ = tangent(bearing, steady, None, None, 4, de=np.eye(4))
    return bearing.force_unit(om)[:, None] * d_de * bearing.state_scale[None, :]


def jfo_stiffness(
    bearing: FilmBearing, q: ArrayLike, omega: float, sol: JfoSolution | None = None
) -> NDArray[np.float64]:
    """``K = -dF/dq`` (4, 4) of the steady JFO film at ``q`` (4,), exact
    (:func:`jfo_jacobian`)."""
    return -jfo_jacobian(bearing, q, omega, sol)


def _require_load(load: float, bearing: FilmBearing, omega: float) -> None:
    """Per-load quantities (S, attitude, K C/W) need a load above round-off."""
    if not load > 1e-9 * bearing.force_scale(omega):
        raise FilmConvergenceError(
            f"the film carries no load here ({load:.3g} N, below round-off of the force "
            f"scale P R L = {bearing.force_scale(omega):.3g} N): the journal is centred"
        )


def characteristics_of_state(
    bearing: FilmBearing, q: ArrayLike, omega: float, cavitation: str = "reynolds",
    tilt: tuple[float, float] | None = None,
) -> BearingCharacteristics:
    """Characteristics at the journal state ``q`` (4,) with either model; ``tilt`` the
    edge eccentricity ratios of a tilted ``q`` (recorded in the result). See the module
    docstring for what each model gives; raises :class:`FilmConvergenceError` when the
    film carries no load above round-off (a centred journal)."""
    q = np.asarray(q, dtype=float)
    om = float(omega)
    zero = np.zeros(4)
    if _model(cavitation) == "reynolds" and tilt is None:
        ch = characteristics_at(bearing, q, om)
        _require_load(ch.load_magnitude, bearing, om)
        return ch
    if cavitation == "reynolds":
        f, jq, jd, act = bearing.force_and_jacobian(q, zero, om)
        sol = bearing.solve(q, zero, om, act)
        k4, d4 = -jq, -jd
        sources = {"all but friction and side flow": "reynolds (Swift-Stieber LCP)"}
    else:
        sol = jfo_film(bearing, q, om)
        f = sol.force
        k4, d4 = jfo_stiffness(bearing, q, om, sol), None
        sources = {
            "load, attitude, sommerfeld, pressure, cavitated_fraction": "jfo (mass-conserving)",
            "stiffness": JFO_STIFFNESS,
            "damping": JFO_NO_DAMPING,
        }
    steady = film_outputs(bearing, q, om, f, sol.pressure, sol.active)
    wmag = steady["load_magnitude"]
    _require_load(wmag, bearing, om)
    torque = fcoef = side = None
    if tilt is None:  # aligned JFO journal: friction and side flow of the Reynolds film
        reyn = characteristics_at(bearing, q, om)
        torque, side = reyn.friction_torque, reyn.side_flow
        fcoef = torque / (wmag * bearing.radius)
        sources["friction_torque_N_m, side_flow_m3_s"] = (
            "reynolds film at the same journal position (friction coefficient with the jfo load)"
        )
    else:
        sources["friction_torque_N_m, friction_coefficient, side_flow_m3_s"] = (
            "not available for a tilted journal (aligned characteristics only)"
        )
    return assemble(
        bearing, om, steady, k4, d4, sol, torque=torque, friction_coefficient=fcoef,
        side_flow=side, cavitation=cavitation, sources=sources,
        edge_eccentricities=None if tilt is None else (float(tilt[0]), float(tilt[1])),
        moment=None if tilt is None else np.asarray(f[2:], dtype=float).copy(),
    )


def bearing_characteristics(
    bearing: FilmBearing,
    omega: float,
    *,
    eccentricity: float | None = None,
    load: float | None = None,
    tilt: tuple[float, float] | None = None,
    attitude_deg: float | None = None,
    cavitation: str = "reynolds",
) -> BearingCharacteristics:
    """Steady characteristics of the bearing at speed ``omega`` (rad/s), with the journal
    placed by exactly one of:

    * ``eccentricity``: ratio e/C in (0, 1), aligned journal;
    * ``load``: a vertical load (N, > 0) on the journal along -y, carried at the
      equilibrium of :func:`load_equilibrium`;
    * ``tilt = (E1, E2)``: edge eccentricity ratios in [0, 1) at ``z = -L/2, +L/2``.

    With ``eccentricity`` or ``tilt`` the line of centres lies at ``attitude_deg`` from
    the downward vertical in the direction of rotation, or by default where the film load
    is vertical (:func:`vertical_load_angle`). ``cavitation`` is
    ``"reynolds"`` or ``"jfo"``; outputs a model cannot give are ``None`` with the reason
    in ``sources`` (module docstring).

    Raises:
        ValueError: not exactly one placement, a placement out of range, ``attitude_deg``
            with ``load``, an unknown cavitation model, ``omega`` not finite and positive.
        FilmContactError, FilmConvergenceError: the film cannot carry the load, touches,
            fails to converge, or carries no load (a centred journal).
    """
    om = float(omega)
    if not (np.isfinite(om) and om > 0):
        raise ValueError(f"omega must be finite and positive (rad/s), got {omega!r}")
    _model(cavitation)
    given = [k for k, v in (("eccentricity", eccentricity), ("load", load), ("tilt", tilt))
             if v is not None]
    if len(given) != 1:
        raise ValueError(f"give exactly one of eccentricity, load, tilt (got {given or 'none'})")
    if load is not None:
        if attitude_deg is not None:
            raise ValueError("attitude_deg goes with eccentricity or tilt, not load")
        if not (np.isfinite(load) and load > 0):
            raise ValueError(f"load must be positive and finite (N), got {load!r}")
        q = load_equilibrium(bearing, np.array([0.0, -load]), om, cavitation=cavitation)
        return characteristics_of_state(bearing, q, om, cavitation)
    if tilt is not None:
        e1, e2 = (float(v) for v in tilt)
        if not (0.0 <= e1 < 1.0 and 0.0 <= e2 < 1.0):
            raise ValueError(f"edge eccentricity ratios must lie in [0, 1), got {tilt!r}")
        tilt = (e1, e2)
        eps = 0.5 * (e1 + e2)
    else:
        eps = float(eccentricity)
        if not 0.0 < eps < 1.0:
            raise ValueError(f"eccentricity ratio must lie in (0, 1), got {eccentricity!r}")
    if attitude_deg is not None:
        if not np.isfinite(attitude_deg):
            raise ValueError(f"attitude_deg must be finite, got {attitude_deg!r}")
        angle = np.radians(attitude_deg) - 0.5 * np.pi
    else:
        angle = vertical_load_angle(bearing, eps, om, cavitation=cavitation, tilt=tilt)
    q = journal_state(bearing, eps, angle, tilt)
    return characteristics_of_state(bearing, q, om, cavitation, tilt)


def design_chart(
    bearing: FilmBearing,
    eccentricities: Sequence[float] | NDArray[np.float64],
    omega: float,
    cavitation: str = "reynolds",
) -> tuple[BearingCharacteristics, ...]:
    """:func:`bearing_characteristics` at each eccentricity ratio, the film load vertical:
    the data of a design chart (Sommerfeld number, attitude, stiffness and damping versus
    eccentricity). A :class:`FilmContactError` or :class:`FilmConvergenceError` names the
    eccentricity it happened at."""
    points = []
    for eps in np.asarray(eccentricities, dtype=float).ravel():
        try:
            points.append(
                bearing_characteristics(bearing, omega, eccentricity=float(eps),
                                        cavitation=cavitation)
            )
        except (FilmContactError, FilmConvergenceError) as err:
            err.args = (f"at eccentricity {eps:.4g}: {err}",)  # same type, point named
            raise
    return tuple(points)
