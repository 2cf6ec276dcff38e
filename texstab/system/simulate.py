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

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import scipy.linalg as sla

from texstab.film.errors import FilmContactError
from texstab.hbm.fourier import nabla_matrix, synthesis_matrix
from texstab.system.equilibrium import EquilibriumError, static_equilibrium
from texstab.system.model import RotorBearingSystem
from texstab.system.operating_point import solve_operating_point


@dataclass(frozen=True, eq=False)
class Simulation:
    """A time history (SI units).

    Attributes:
        speed, unbalance: operating point (rad/s, kg m).
        t: (n,) times (s), ``steps_per_revolution`` per revolution.
        bearings: (n, nb, 4) bearing DOFs ``(ux, uy, sx, sy)``.
        disks: (n, nd, 2) disk centre displacements ``(ux, uy)``.
        poincare: (r + 1, nb, 2) bearing ``(ux, uy)`` once per revolution (t = k T).
        failure: '' if the run completed, else why and when it stopped.
        newton_iterations: (n - 1,) iterations per step.
        n_film_solves: film solves spent; wall_s: wall time (s).
    """

    speed: float
    unbalance: float | None
    t: np.ndarray
    bearings: np.ndarray
    disks: np.ndarray
    poincare: np.ndarray
    failure: str
    newton_iterations: np.ndarray
    n_film_solves: int
    wall_s: float
    steps_per_revolution: int
    clearances: np.ndarray

    @property
    def ok(self) -> bool:
        """The run completed all its revolutions (``failure`` is empty)."""
        return not self.failure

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
    if not op.ok:
        raise EquilibriumError(f"cannot start from the HBM orbit: {op.failure}")
    nh = (op.harmonics.shape[0] - 1) // 2
    e0 = synthesis_matrix(nh, np.zeros(1))
    x0 = (e0 @ op.harmonics)[0]
    v0 = (e0 @ (speed * nabla_matrix(nh) @ op.harmonics))[0]
    return x0, v0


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
    """
    t0 = time.perf_counter()
    rotor = system.rotor
    n = rotor.n_dof
    nl = system.nl_dofs
    nb = len(system.films)
    clear = np.array([f.clearance for f in system.films])
    x, v = state0 if state0 is not None else initial_state(system, speed, unbalance, start)
    x = np.array(x, dtype=float)
    v = np.array(v, dtype=float)
    x[0::4] += perturbation * clear.min()  # rigid translation: no spurious shaft bending
    M = rotor.M
    C = rotor.damping(speed)
    K = rotor.stiffness(speed)
    f_static = system.static_excitation().harmonics[0]
    fc, fs = system.unbalance_harmonics(speed, unbalance)
    period = 2.0 * np.pi / speed
    dt = period / steps_per_revolution
    n_steps = revolutions * steps_per_revolution
    am = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0)
    af = rho_inf / (rho_inf + 1.0)
    gamma = 0.5 - am + af
    beta = 0.25 * (1.0 - am + af) ** 2
    s0 = sla.lu_factor((1 - am) * M + (1 - af) * (gamma * dt * C + beta * dt * dt * K))
    p = np.zeros((n, nl.size))
    p[nl, np.arange(nl.size)] = 1.0
    s0_inv_p = sla.lu_solve(s0, p)  # (N, 8)
    s0_inv_p_nl = s0_inv_p[nl]  # (8, 8)
    eye = np.eye(nl.size)
    disk_nodes = [rotor.node_at(d.position) for d in system.config.disks]
    active: list[np.ndarray | None] = [None] * nb
    film_calls = 0

    def film(xq: np.ndarray, vq: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        nonlocal film_calls
        f = np.zeros(nl.size)
        jx = np.zeros((nl.size, nl.size))
        jv = np.zeros((nl.size, nl.size))
        for i, b in enumerate(system.films):
            sl = slice(4 * i, 4 * i + 4)
            fi, jq, jd, active[i] = b.force_and_jacobian(xq[nl[sl]], vq[nl[sl]], speed, active[i])
            f[sl], jx[sl, sl], jv[sl, sl] = fi, jq, jd
            film_calls += 1
        return f, jx, jv

    def external(t: float) -> np.ndarray:
        return f_static + fc * np.cos(speed * t) + fs * np.sin(speed * t)

    times = np.arange(n_steps + 1) * dt
    hist_b = np.empty((n_steps + 1, nb, 4))
    hist_d = np.empty((n_steps + 1, len(disk_nodes), 2))
    iters = np.zeros(n_steps, dtype=int)
    failure = ""

    def record(k: int) -> None:
        hist_b[k] = x[nl].reshape(nb, 4)
        for j, node in enumerate(disk_nodes):
            hist_d[k, j] = x[4 * node : 4 * node + 2]

    done = 0
    try:
        fn, _, _ = film(x, v)
        fnl = np.zeros(n)
        fnl[nl] = fn
        a = sla.solve(M, external(0.0) + fnl - C @ v - K @ x, assume_a="pos")
        record(0)
        for k in range(n_steps):
            t_alpha = times[k] + (1 - af) * dt
            f_alpha = external(t_alpha)
            x_pred = x + dt * v + (0.5 - beta) * dt * dt * a
            v_pred = v + (1 - gamma) * dt * a
            # initial iterate: the displacement extrapolated at constant velocity (the
            # journals are strongly overdamped by the film, so a predictor using the
            # previous acceleration can overshoot by a fraction of the clearance)
            a1 = -(0.5 - beta) / beta * a
            da = np.zeros(n)
            for it in range(1, max_newton + 1):
                for halving in range(12):
                    x1 = x_pred + beta * dt * dt * a1
                    v1 = v_pred + gamma * dt * a1
                    xa = (1 - af) * x1 + af * x
                    va = (1 - af) * v1 + af * v
                    try:
                        fn, jx, jv = film(xa, va)
                        break
                    except FilmContactError:
                        if it == 1 and halving == 0:
                            raise
                        da *= 0.5  # back off a Newton step that ran into the bearing wall
                        a1 = a1 + da
                else:
                    raise RuntimeError(
                        f"Newton steps kept touching the bearing at t = {times[k + 1]:.6g} s"
                    )
                r = M @ ((1 - am) * a1 + am * a) + C @ va + K @ xa - f_alpha
                r[nl] -= fn
                j = (1 - af) * (gamma * dt * jv + beta * dt * dt * jx)
                y = sla.lu_solve(s0, r)
                # Woodbury: (S0 - P J P^T)^-1 r = y + S0^-1 P (I - J P^T S0^-1 P)^-1 J y_nl
                da = y + s0_inv_p @ np.linalg.solve(eye - j @ s0_inv_p_nl, j @ y[nl])
                a1 = a1 - da
                iters[k] = it
                step = beta * dt * dt * np.abs(da[nl]).reshape(nb, 4)[:, :2].max(axis=1)
                if np.all(step <= tol * clear):
                    break
            else:
                raise RuntimeError(
                    f"Newton did not converge at t = {times[k + 1]:.6g} s "
                    f"(revolution {times[k + 1] / period:.2f})"
                )
            x = x_pred + beta * dt * dt * a1
            v = v_pred + gamma * dt * a1
            a = a1
            record(k + 1)
            done = k + 1
    except (FilmContactError, RuntimeError) as err:
        failure = str(err) if "t =" in str(err) else f"stopped at t = {times[done]:.6g} s: {err}"
        times, hist_b, hist_d, iters = (
            times[: done + 1],
            hist_b[: done + 1],
            hist_d[: done + 1],
            iters[:done],
        )
    poincare = hist_b[::steps_per_revolution, :, :2]
    return Simulation(
        speed=float(speed),
        unbalance=unbalance,
        t=times,
        bearings=hist_b,
        disks=hist_d,
        poincare=poincare,
        failure=failure,
        newton_iterations=iters,
        n_film_solves=film_calls,
        wall_s=time.perf_counter() - t0,
        steps_per_revolution=steps_per_revolution,
        clearances=clear,
    )
