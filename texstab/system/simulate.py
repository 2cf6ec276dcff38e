"""Direct time integration of the rotor on its films: the cross-check of HBM and Floquet.

Scheme: generalized-alpha (Chung & Hulbert, J. Appl. Mech. 60, 1993) with a
fixed number of steps per revolution and Newton iterations at each step on
the exact film Jacobians.  It is second order and, with the spectral radius at
infinity ``rho_inf < 1`` (default 0.8), damps the stiff shaft modes (up to
1e6 rad/s with millimetre elements) that the undamped trapezoidal rule would
leave ringing at every step after a start-up transient; ``rho_inf = 1`` is the
trapezoidal (average acceleration Newmark) rule.  The film force is only
piecewise smooth (the cavitation active set changes along the orbit), which
makes adaptive general-purpose integrators crawl; a fixed step with Newton is
robust, and its accuracy is checked against scipy's Radau in the tests.

Balance at the intermediate point ``t_{n+1-af}``::

    M a_{n+1-am} + C v_{n+1-af} + K x_{n+1-af} = f(t_{n+1-af}) + P F(P x_{n+1-af}, P v_{n+1-af})

with Newmark updates for ``x_{n+1}, v_{n+1}`` in the unknown ``a_{n+1}``.
Newton's matrix is ``S0 - P J P^T`` with the constant
``S0 = (1-am) M + (1-af) (gamma dt C + beta dt^2 K)`` factorised once and the
film part ``J = (1-af)(gamma dt J_v + beta dt^2 J_x)`` a rank-8 correction on the
bearing DOFs applied with the Woodbury identity: each iteration costs one
back-substitution and an 8x8 solve besides the film.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import scipy.linalg as sla

from texstab._exports import deprecated_attributes
from texstab.film.errors import FilmContactError
from texstab.hbm.fourier import nabla_matrix, synthesis_matrix
from texstab.system.equilibrium import EquilibriumError, static_equilibrium
from texstab.system.jfo import FilmHistory
from texstab.system.model import RotorBearingSystem
from texstab.system.operating_point import solve_operating_point
from texstab.system.profile import ConstantSpeed, SpeedRamp


@deprecated_attributes
@dataclass(frozen=True, eq=False)
class Simulation:
    """A time history (SI units).

    ``success``/``message`` as every result (docs/results.md); ``ok``/``failure`` are
    deprecated read-only aliases.

    Attributes:
        speed, unbalance: operating point (rad/s, kg m).
        t: (n,) times (s), ``steps_per_revolution`` per revolution.
        bearings: (n, nb, 4) bearing DOFs ``(ux, uy, sx, sy)``.
        disks: (n, nd, 2) disk centre displacements ``(ux, uy)``.
        poincare: (r + 1, nb, 2) bearing ``(ux, uy)`` once per revolution (t = k T).
        message: '' if the run completed (``success``), else why and when it stopped.
        speeds, angles: (n,) spin speed (rad/s) and spin angle (rad) at ``t`` (a ramp
            has ``steps_per_revolution`` steps per revolution at its highest speed; the
            per-revolution methods below assume a constant speed).
        final_state: full (x, v) (N,) after the last completed step (to continue a run).
        section_states: (r + 1, 2N) full states ``(x, v)`` once per revolution
            (``t = k T``) at constant speed: the Poincare map's points of one continuous
            run (None for a ramp).
        newton_iterations: (n - 1,) iterations per step.
        n_film_solves: film solves spent; wall_s: wall time (s).
    """

    speed: float
    unbalance: float | None
    t: np.ndarray
    bearings: np.ndarray
    disks: np.ndarray
    poincare: np.ndarray
    message: str
    newton_iterations: np.ndarray
    n_film_solves: int
    wall_s: float
    steps_per_revolution: int
    clearances: np.ndarray
    speeds: np.ndarray | None = None
    angles: np.ndarray | None = None
    final_state: tuple[np.ndarray, np.ndarray] | None = None
    section_states: np.ndarray | None = None

    @property
    def success(self) -> bool:
        """The run completed all its revolutions (``message`` is empty)."""
        return not self.message

    def last_revolution_amplitude(self, bearing: int = 0) -> float:
        """max |u - mean u| / C over the last revolution at a bearing (the HBM ``orbit_*``)."""
        k = self.steps_per_revolution
        u = self.bearings[-k:, bearing, :2]
        return float(np.hypot(*(u - u.mean(axis=0)).T).max() / self.clearances[bearing])

    def revolution_amplitudes(self, bearing: int = 0) -> np.ndarray:
        """max |u - mean u| / C over each whole revolution at a bearing, shape (r,)."""
        k = self.steps_per_revolution
        n_rev = (self.t.size - 1) // k
        u = self.bearings[: n_rev * k, bearing, :2].reshape(n_rev, k, 2)
        d = u - u.mean(axis=1, keepdims=True)
        return np.hypot(d[..., 0], d[..., 1]).max(axis=1) / self.clearances[bearing]

    def settled_after(self, targets: Sequence[float], rtol: float) -> int | None:
        """Revolutions after which every later revolution's amplitude at every bearing is
        within ``rtol`` of ``targets`` (one per bearing, e.g. the HBM ``orbit_*``);
        None if the run never settles."""
        ok = np.all(
            [np.abs(self.revolution_amplitudes(b) / t - 1) < rtol for b, t in enumerate(targets)],
            axis=0,
        )
        bad = np.flatnonzero(~ok)
        n = 0 if bad.size == 0 else int(bad[-1]) + 1
        return n + 1 if n < ok.size else None

    def periodicity_defect(self) -> float:
        """max |x(t) - x(t - T)| / C over the last revolution (0 on a periodic orbit)."""
        k = self.steps_per_revolution
        if self.t.size < 2 * k + 1:
            return float("inf")
        d = self.bearings[-k:, :, :2] - self.bearings[-2 * k : -k, :, :2]
        return float(np.max(np.hypot(d[..., 0], d[..., 1]) / self.clearances[None, :]))


def initial_state(
    system: RotorBearingSystem,
    speed: float,
    unbalance: float | None,
    start: Literal["equilibrium", "hbm"],
) -> tuple[np.ndarray, np.ndarray]:
    """Displacement and velocity (N,) at t = 0: the static equilibrium at rest, or the HBM orbit."""
    if start == "equilibrium":
        return static_equilibrium(system, speed).displacement.copy(), np.zeros(system.rotor.n_dof)
    op = solve_operating_point(system, speed, unbalance, stability=False)
    if not op.success:
        raise EquilibriumError(f"cannot start from the HBM orbit: {op.message}")
    nh = (op.harmonics.shape[0] - 1) // 2
    e0 = synthesis_matrix(nh, np.zeros(1))
    x0 = (e0 @ op.harmonics)[0]
    v0 = (e0 @ (speed * nabla_matrix(nh) @ op.harmonics))[0]
    return x0, v0


@dataclass(frozen=True, eq=False)
class Integration:
    """Raw history of :func:`integrate` (SI units).

    Attributes:
        t: (n,) times (s).
        recorded: (n, len(record)) the recorded DOFs.
        speeds, angles: (n,) spin speed (rad/s) and spin angle (rad) at ``t``.
        failure: '' if every step converged, else why and when it stopped.
        newton_iterations: (n - 1,) iterations per step.
        n_force_calls: calls of the bearing force.
        final_state: (x, v) (N,) after the last completed step.
        states: (m, 2N) full states ``(x, v)`` at steps ``0, every, 2 every, ...``
            (``every`` of :func:`integrate`; empty (0, 2N) if 0).
    """

    t: np.ndarray
    recorded: np.ndarray
    speeds: np.ndarray
    angles: np.ndarray
    failure: str
    newton_iterations: np.ndarray
    n_force_calls: int
    final_state: tuple[np.ndarray, np.ndarray]
    states: np.ndarray


def unbalance_load(
    cos_unit: np.ndarray, sin_unit: np.ndarray, speed: float, acceleration: float, angle: float
) -> np.ndarray:
    """Unbalance force (N,) at a time-varying spin speed.

    ``cos_unit, sin_unit`` are the parts at unit speed (``f = c cos(phi) + s sin(phi)``
    times ``Omega^2`` at constant speed). The unbalance sits at ``phi + phase``; its
    inertia force is ``-m e`` times its acceleration, which adds the tangential
    term ``Omega'``::

        f = c (Omega^2 cos phi + Omega' sin phi) + s (Omega^2 sin phi - Omega' cos phi)

    (for ``c = m e (1, 0)``, ``s = m e (0, 1)``: ``m e (Omega^2 cos phi + Omega' sin phi,
    Omega^2 sin phi - Omega' cos phi)``).
    """
    cp, sp = math.cos(angle), math.sin(angle)
    w2 = speed * speed
    return cos_unit * (w2 * cp + acceleration * sp) + sin_unit * (w2 * sp - acceleration * cp)


def integrate(
    mass: np.ndarray,
    damping: Callable[[float], np.ndarray],
    stiffness: Callable[[float], np.ndarray],
    nl_dofs: np.ndarray,
    bearing_force: Callable[
        [np.ndarray, np.ndarray, float], tuple[np.ndarray, np.ndarray, np.ndarray]
    ],
    external: Callable[[float, float, float, float], np.ndarray],
    profile: ConstantSpeed | SpeedRamp,
    x0: np.ndarray,
    v0: np.ndarray,
    dt: float,
    n_steps: int,
    record: np.ndarray,
    newton_scale: np.ndarray,
    tol: float = 1e-10,
    max_newton: int = 25,
    rho_inf: float = 0.8,
    history: FilmHistory | None = None,
    every: int = 0,
) -> Integration:
    """Generalized-alpha integration of ``M x'' + C(W) x' + K(W) x = f(t) + P^T F(P x, P x', W)``.

    ``W = Omega(t)`` from ``profile``; ``C`` and ``K`` are refactorised whenever the
    speed changes (a run-up) and reused at constant speed.

    Args:
        mass: (N, N) ``M``, symmetric positive definite.
        damping, stiffness: ``C(W)``, ``K(W)`` (N, N) at spin speed ``W``.
        nl_dofs: (n,) DOFs of the bearing force (may be empty).
        bearing_force: ``(x_nl, v_nl, W) -> (F (n,), dF/dx (n, n), dF/dv (n, n))``; raises
            ``FilmContactError`` at the bearing wall.
        external: ``(t, W, W', phi) -> f (N,)``.
        profile: spin speed in time.
        x0, v0: (N,) initial state.
        dt, n_steps: fixed step (s) and number of steps.
        record: DOFs stored at every step.
        newton_scale: (n,) Newton converges when ``beta dt^2 |da|`` on every bearing DOF
            is ``<= tol * newton_scale`` (``inf``: not checked).
        history: films with a state (mass-conserving), used instead of
            ``bearing_force``: evaluated at the end of each step
            (:meth:`FilmHistory.trial`), the force of the generalized-alpha balance
            being ``(1 - af) F_{n+1} + af F_n`` (the rule of its external loads), and
            committed once the step converged.
        every: keep the full state every ``every`` steps (0: never).
    """
    n = mass.shape[0]
    nl = np.asarray(nl_dofs, dtype=int)
    x = np.array(x0, dtype=float)
    v = np.array(v0, dtype=float)
    am = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0)
    af = rho_inf / (rho_inf + 1.0)
    gamma = 0.5 - am + af
    beta = 0.25 * (1.0 - am + af) ** 2
    p = np.zeros((n, nl.size))
    p[nl, np.arange(nl.size)] = 1.0
    eye = np.eye(nl.size)
    calls = 0
    factor: dict[str, object] = {"speed": None}

    def matrices(speed: float):
        """``C, K``, LU of ``S0``, ``S0^-1 P`` and its bearing rows at ``speed``."""
        if factor["speed"] != speed:
            c, k = damping(speed), stiffness(speed)
            s0 = sla.lu_factor((1 - am) * mass + (1 - af) * (gamma * dt * c + beta * dt * dt * k))
            s0_inv_p = sla.lu_solve(s0, p)
            factor.update(speed=speed, value=(c, k, s0, s0_inv_p, s0_inv_p[nl]))
        return factor["value"]

    def force(xq: np.ndarray, vq: np.ndarray, speed: float):
        nonlocal calls
        calls += 1
        return bearing_force(xq[nl], vq[nl], speed)

    def end_force(x1: np.ndarray, v1: np.ndarray, speed: float):
        nonlocal calls
        calls += 1
        assert history is not None
        return history.trial(x1[nl], v1[nl], speed, dt)

    def load(t: float) -> np.ndarray:
        return external(
            t, profile.speed_at(t), profile.acceleration_at(t), profile.angle_at(t)
        )

    times = np.arange(n_steps + 1) * dt
    hist = np.empty((n_steps + 1, len(record)))
    iters = np.zeros(n_steps, dtype=int)
    failure = ""
    done = 0
    states: list[np.ndarray] = []
    try:
        w0 = profile.speed_at(0.0)
        if history is None:
            fn, _, _ = force(x, v, w0)
        else:  # the films' state at t = 0 (independent of the step) and its force
            calls += 1
            fn = history.start(x[nl], v[nl], w0, 2.0 * np.pi / abs(w0))
        f_end = fn
        fnl = np.zeros(n)
        fnl[nl] = fn
        c0, k0 = damping(w0), stiffness(w0)
        a = sla.solve(mass, load(0.0) + fnl - c0 @ v - k0 @ x, assume_a="pos")
        hist[0] = x[record]
        if every:
            states.append(np.concatenate([x, v]))
        a_prev = a
        for k in range(n_steps):
            t_alpha = times[k] + (1 - af) * dt
            speed = profile.speed_at(t_alpha)
            c_mat, k_mat, s0, s0_inv_p, s0_inv_p_nl = matrices(speed)
            f_alpha = load(t_alpha)
            x_pred = x + dt * v + (0.5 - beta) * dt * dt * a
            v_pred = v + (1 - gamma) * dt * a
            # initial iterate: the acceleration extrapolated linearly from the last two
            # steps (an O(dt^2) guess once the motion is smooth: about one Newton
            # iteration fewer per step); on the first two steps, whose accelerations
            # include the start's (a kicked state's can be huge), and whenever that
            # guess reaches the bearing wall, the displacement extrapolated at constant
            # velocity (the journals are strongly overdamped by the film, so a predictor
            # using the previous acceleration can overshoot by a fraction of the clearance)
            steady = -(0.5 - beta) / beta * a
            extrapolated = k >= 2
            a1 = 2.0 * a - a_prev if extrapolated else steady
            restart = 0
            da = np.zeros(n)
            size_prev = np.inf
            for it in range(1, max_newton + 1):
                for halving in range(12):
                    x1 = x_pred + beta * dt * dt * a1
                    v1 = v_pred + gamma * dt * a1
                    xa = (1 - af) * x1 + af * x
                    va = (1 - af) * v1 + af * v
                    try:
                        if history is None:
                            fn, jx, jv = force(xa, va, speed)
                        else:
                            f_trial, jx, jv = end_force(x1, v1, profile.speed_at(times[k + 1]))
                            fn = (1 - af) * f_trial + af * f_end
                        break
                    except FilmContactError:
                        if it == 1 and halving == restart:  # the step's start touched
                            if not extrapolated:
                                raise
                            extrapolated, a1, restart = False, steady, halving + 1
                            continue
                        da *= 0.5  # back off a Newton step that ran into the bearing wall
                        a1 = a1 + da
                else:
                    raise RuntimeError(
                        f"Newton steps kept touching the bearing at t = {times[k + 1]:.6g} s"
                    )
                r = mass @ ((1 - am) * a1 + am * a) + c_mat @ va + k_mat @ xa - f_alpha
                r[nl] -= fn
                j = (1 - af) * (gamma * dt * jv + beta * dt * dt * jx)
                y = sla.lu_solve(s0, r)
                # Woodbury: (S0 - P J P^T)^-1 r = y + S0^-1 P (I - J P^T S0^-1 P)^-1 J y_nl
                da = y + s0_inv_p @ np.linalg.solve(eye - j @ s0_inv_p_nl, j @ y[nl])
                a1 = a1 - da
                iters[k] = it
                # converged when the last correction, or the error it leaves as
                # estimated from the contraction theta of the last two (Hairer &
                # Wanner, Solving ODEs II, IV.8: theta / (1 - theta) |da|), is within tol
                size = float(np.max(beta * dt * dt * np.abs(da[nl]) / newton_scale))
                theta = size / size_prev  # 0 on the first iteration: not an estimate
                if size <= tol or (0.0 < theta < 1.0 and theta / (1.0 - theta) * size <= tol):
                    break
                size_prev = size
            else:
                raise RuntimeError(
                    f"Newton did not converge at t = {times[k + 1]:.6g} s "
                    f"(speed {profile.speed_at(times[k + 1]):.6g} rad/s)"
                )
            x = x_pred + beta * dt * dt * a1
            v = v_pred + gamma * dt * a1
            a_prev, a = a, a1
            if history is not None:
                history.commit()
                f_end = f_trial
            hist[k + 1] = x[record]
            done = k + 1
            if every and done % every == 0:
                states.append(np.concatenate([x, v]))
    except (FilmContactError, RuntimeError) as err:
        failure = str(err) if "t =" in str(err) else f"stopped at t = {times[done]:.6g} s: {err}"
        times, hist, iters = times[: done + 1], hist[: done + 1], iters[:done]
    return Integration(
        t=times,
        recorded=hist,
        speeds=np.array([profile.speed_at(t) for t in times]),
        angles=np.array([profile.angle_at(t) for t in times]),
        failure=failure,
        newton_iterations=iters,
        n_force_calls=calls,
        final_state=(x, v),
        states=np.array(states).reshape(-1, 2 * n),
    )


def simulate(
    system: RotorBearingSystem,
    speed: float,
    unbalance: float | None = None,
    revolutions: int = 50,
    steps_per_revolution: int = 128,
    start: Literal["equilibrium", "hbm"] = "equilibrium",
    perturbation: float = 0.0,
    tol: float = 1e-10,
    max_newton: int = 25,
    rho_inf: float = 0.8,
    state0: tuple[np.ndarray, np.ndarray] | None = None,
    profile: SpeedRamp | None = None,
) -> Simulation:
    """Integrate the rotor-bearing system over ``revolutions`` shaft revolutions.

    Args:
        system: the rotor-bearing system.
        speed: shaft speed (rad/s); unbalance: first unbalance magnitude (kg m).
        revolutions: number of revolutions; steps_per_revolution: fixed steps per revolution.
        start: initial state: static equilibrium at rest, or on the HBM orbit.
        perturbation: initial rigid translation of the whole rotor along +x, as a
            fraction of the smallest clearance (to kick an orbit off an unstable solution).
        tol: Newton tolerance on the bearing displacement increment, fraction of C.
        rho_inf: generalized-alpha spectral radius at infinite frequency, in [0, 1].
        state0: explicit (x0, v0) (N,) instead of ``start``.
        profile: a speed ramp (run-up / run-down) instead of the constant ``speed``:
            ``speed`` must then be ``profile.start`` (the initial state's speed), the
            run lasts ``profile.duration`` and ``revolutions`` is ignored; the step is
            fixed, at least ``steps_per_revolution`` per revolution at the highest speed.
            Gyroscopic and circulatory matrices, film surface speed and unbalance
            (with its ``Omega'`` term, :func:`unbalance_load`) follow ``Omega(t)``.
    """
    t0 = time.perf_counter()
    rotor = system.rotor
    nl = system.nl_dofs
    nb = len(system.films)
    clear = np.array([f.clearance for f in system.films])
    memory = any(c == "jfo" for c in system.cavitation)
    if memory and state0 is None and start == "equilibrium":
        raise EquilibriumError(
            "a simulation with mass-conserving (jfo) films starts from the HBM orbit "
            "(start='hbm', --from hbm) or an explicit state: the static equilibrium "
            "of a JFO film is not linearised yet"
        )
    if profile is not None and speed != profile.start:
        raise ValueError(f"speed {speed} must be the ramp's start speed {profile.start}")
    x, v = state0 if state0 is not None else initial_state(system, speed, unbalance, start)
    x = np.array(x, dtype=float)
    v = np.array(v, dtype=float)
    x[0::4] += perturbation * clear.min()  # rigid translation: no spurious shaft bending
    f_static = system.static_excitation().harmonics[0]
    fc, fs = system.unbalance_harmonics(1.0, unbalance)
    active: list[np.ndarray | None] = [None] * nb

    def film(xq: np.ndarray, vq: np.ndarray, w: float):
        f = np.zeros(nl.size)
        jx = np.zeros((nl.size, nl.size))
        jv = np.zeros((nl.size, nl.size))
        for i, b in enumerate(system.films):
            sl = slice(4 * i, 4 * i + 4)
            f[sl], jx[sl, sl], jv[sl, sl], active[i] = b.force_and_jacobian(
                xq[sl], vq[sl], w, active[i]
            )
        return f, jx, jv

    def external(t: float, w: float, dw: float, phi: float) -> np.ndarray:
        return f_static + unbalance_load(fc, fs, w, dw, phi)

    law = profile if profile is not None else ConstantSpeed(speed)
    period = 2.0 * np.pi / law.max_speed
    dt = period / steps_per_revolution
    if profile is None:
        n_steps = revolutions * steps_per_revolution
    else:  # at most the nominal step, ending exactly at the end of the ramp
        n_steps = math.ceil(profile.duration / dt - 1e-9)
        dt = profile.duration / n_steps
    disk_nodes = [rotor.node_at(d.position) for d in system.config.disks]
    disk_dofs = [4 * node + k for node in disk_nodes for k in range(2)]
    record = np.concatenate([nl, np.array(disk_dofs, dtype=int)])
    scale = np.repeat(clear, 4)
    scale[2::4] = scale[3::4] = np.inf  # converged on the journal displacements
    run = integrate(
        rotor.M,
        rotor.damping,
        rotor.stiffness,
        nl,
        film,
        external,
        law,
        x,
        v,
        dt,
        n_steps,
        record,
        scale,
        tol=tol,
        max_newton=max_newton,
        rho_inf=rho_inf,
        history=FilmHistory(system.films, system.cavitation) if memory else None,
        every=steps_per_revolution if profile is None else 0,
    )
    hist_b = run.recorded[:, : nl.size].reshape(-1, nb, 4)
    hist_d = run.recorded[:, nl.size :].reshape(-1, len(disk_nodes), 2)
    if profile is None:
        poincare = hist_b[::steps_per_revolution, :, :2]
    else:  # nearest sample to each completed revolution of the spin angle
        marks = np.arange(0.0, run.angles[-1] + 1e-12, 2.0 * np.pi)
        poincare = hist_b[np.searchsorted(run.angles, marks).clip(0, run.t.size - 1), :, :2]
    return Simulation(
        speed=float(speed),
        unbalance=unbalance,
        t=run.t,
        bearings=hist_b,
        disks=hist_d,
        poincare=poincare,
        message=run.failure,
        newton_iterations=run.newton_iterations,
        n_film_solves=run.n_force_calls * nb,
        wall_s=time.perf_counter() - t0,
        steps_per_revolution=steps_per_revolution,
        clearances=clear,
        speeds=run.speeds,
        angles=run.angles,
        final_state=run.final_state,
        section_states=run.states if profile is None else None,
    )
