"""Direct time integration of the rotor on its films: the cross-check of HBM and Floquet.

Scheme: Newmark average acceleration (trapezoidal rule, beta = 1/4, gamma =
1/2; second order, A-stable, no numerical damping) with a fixed number of
steps per revolution and Newton iterations at each step on the exact film
Jacobians.  The film force is only piecewise smooth (the cavitation active set
changes along the orbit), which makes adaptive general-purpose integrators
crawl; a fixed step with Newton is robust and its accuracy is checked against
scipy's Radau at a tight tolerance in the tests.

Newton's matrix is ``S0 - P^T (dt/2 J_v + dt^2/4 J_x) P`` with the constant
``S0 = M + dt/2 C + dt^2/4 K`` factorised once; the film part is a rank-8
correction on the bearing DOFs, applied with the Woodbury identity, so each
iteration costs one back-substitution and an 8x8 solve besides the film.
"""

from __future__ import annotations

import time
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

    def last_revolution_amplitude(self, bearing: int = 0) -> float:
        """max |u - mean u| / C over the last revolution at a bearing (the HBM ``orbit_*``)."""
        k = self.steps_per_revolution
        u = self.bearings[-k:, bearing, :2]
        return float(np.hypot(*(u - u.mean(axis=0)).T).max() / self.clearances[bearing])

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
    state0: tuple[np.ndarray, np.ndarray] | None = None,
) -> Simulation:
    """Integrate the rotor-bearing system over ``revolutions`` shaft revolutions.

    Args:
        system: the rotor-bearing system.
        speed: shaft speed (rad/s); unbalance: first unbalance magnitude (kg m).
        revolutions: number of revolutions; steps_per_revolution: fixed steps per revolution.
        start: initial state: static equilibrium at rest, or on the HBM orbit.
        perturbation: initial displacement added at every bearing along +x, as a
            fraction of its clearance (to kick an orbit off an unstable solution).
        tol: Newton tolerance on the bearing displacement increment, fraction of C.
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
    for i in range(nb):
        x[nl[4 * i]] += perturbation * clear[i]
    M = rotor.M
    C = rotor.damping(speed)
    K = rotor.stiffness(speed)
    f_static = system.static_excitation().harmonics[0]
    fc, fs = system.unbalance_harmonics(speed, unbalance)
    period = 2.0 * np.pi / speed
    dt = period / steps_per_revolution
    n_steps = revolutions * steps_per_revolution
    s0 = sla.lu_factor(M + 0.5 * dt * C + 0.25 * dt * dt * K)
    p = np.zeros((n, nl.size))
    p[nl, np.arange(nl.size)] = 1.0
    s0_inv_p = sla.lu_solve(s0, p)  # (N, 8)
    s0_inv_p_nl = s0_inv_p[nl]  # (8, 8)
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

    try:
        fn, _, _ = film(x, v)
        fnl = np.zeros(n)
        fnl[nl] = fn
        a = sla.solve(M, external(0.0) + fnl - C @ v - K @ x, assume_a="pos")
        record(0)
        done = 0
        for k in range(n_steps):
            t1 = times[k + 1]
            a1 = a.copy()
            x_pred = x + dt * v + 0.25 * dt * dt * a
            v_pred = v + 0.5 * dt * a
            f1 = external(t1)
            for it in range(1, max_newton + 1):
                x1 = x_pred + 0.25 * dt * dt * a1
                v1 = v_pred + 0.5 * dt * a1
                fn, jx, jv = film(x1, v1)
                r = M @ a1 + C @ v1 + K @ x1 - f1
                r[nl] -= fn
                j = 0.5 * dt * jv + 0.25 * dt * dt * jx  # film part of Newton's matrix (8, 8)
                y = sla.lu_solve(s0, r)
                # Woodbury: (S0 - P J P^T)^-1 r = y + S0^-1 P (I - J P^T S0^-1 P)^-1 J y_nl
                corr = np.linalg.solve(np.eye(nl.size) - j @ s0_inv_p_nl, j @ y[nl])
                da = y + s0_inv_p @ corr
                a1 = a1 - da
                iters[k] = it
                step = 0.25 * dt * dt * np.abs(da[nl]).reshape(nb, 4)[:, :2].max(axis=1)
                if np.all(step <= tol * clear):
                    break
            else:
                raise RuntimeError(
                    f"Newton did not converge at t = {t1:.6g} s (revolution {t1 / period:.2f})"
                )
            x = x_pred + 0.25 * dt * dt * a1
            v = v_pred + 0.5 * dt * a1
            a = a1
            record(k + 1)
            done = k + 1
    except (FilmContactError, RuntimeError) as err:
        failure = (
            f"stopped at t = {times[done]:.6g} s: {err}" if "t =" not in str(err) else str(err)
        )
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
