"""Independent references for the coupled-system tests (nothing here imports texstab).

Closed-form short-bearing film forces with squeeze, and a rigid rotor on two such
bearings integrated by :func:`scipy.integrate.solve_ivp`: its periodic unbalance orbit
by shooting and its Floquet multipliers from the integrated variational equation.

Short-bearing (Ocvirk) film, half-Sommerfeld with squeeze (the "pi film"):
Dubois and Ocvirk, NACA Report 1157 (1953); the dynamic (squeeze) form as in Childs,
*Turbomachinery Rotordynamics* (Wiley 1993), ch. 3, San Andres, *Modern Lubrication
Theory* (Texas A&M course notes, short-length journal bearings), and in Cartesian form
Adiletta, Guido and Rossi, Nonlinear Dynamics 10 (1996) 251-269.  Derived again here
(below) and checked against quadrature by the tests.
Derivation in texstab's conventions (film ``h = C (1 - e_x cos th - e_y sin th)``,
journal spinning at ``Omega`` from x towards y, ``theta`` from x): the short-bearing
Reynolds equation ``d/dz (h^3 dp/dz) = 6 mu (Omega dh/dth + 2 dh/dt)`` with
``p(+-L/2) = 0`` gives ``p = 3 mu (Omega h_th + 2 h_t) (z^2 - L^2/4) / h^3``.  With
``e = eps C (cos psi, sin psi)`` and ``phi = th - psi``, ``H = 1 - eps cos phi``::

    Omega h_th + 2 h_t = C g(phi),  g = eps (Omega - 2 psi') sin phi - 2 eps' cos phi
                                      = rho sin(phi - alpha)

    alpha = atan2(2 eps', eps (Omega - 2 psi')).

The pressure is kept where it is positive (``g < 0``: ``phi`` in ``(alpha - pi,
alpha)``, exactly half the circle) and set to the ambient (= cavitation) pressure
elsewhere.  Integrating ``-p n`` over the film (``int (z^2 - L^2/4) dz = -L^3/6``)::

    F_r = K [eps (Omega - 2 psi') I_sc - 2 eps' I_cc]
    F_t = K [eps (Omega - 2 psi') I_ss - 2 eps' I_sc],     K = mu R L^3 / (2 C^2)

along and 90 deg ahead of the line of centres, with ``I_ab = int a(phi) b(phi) / H^3``
over the arc, in closed form from ``J_n = int dphi / H^n``
(``I_cc = (J_3 - 2 J_2 + J_1) / eps^2``, ``I_ss = J_3 - I_cc``,
``I_sc = [1 / (2 eps^2 H) - cos phi / (2 eps H^2)]``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import quad, solve_ivp


def _arc_integrals(eps: np.ndarray, lo: np.ndarray, hi: np.ndarray):
    """``(I_sc, I_cc, I_ss)`` of ``1/H^3`` weights over ``[lo, hi]``, ``H = 1 - eps cos``."""
    s = np.sqrt(1 - eps**2)

    def prim(phi):
        c, sn = np.cos(phi), np.sin(phi)
        h = 1 - eps * c
        # continuous antiderivative of 1/H (no branch jumps): (phi + 2 atan(...)) / s
        j1 = (phi + 2 * np.arctan(eps * sn / (1 + s - eps * c))) / s
        j2 = (eps * sn / h + j1) / s**2
        j3 = (eps * sn / h**2 + 3 * j2 - j1) / (2 * s**2)
        i_sc = 1 / (2 * eps**2 * h) - c / (2 * eps * h**2)
        i_cc = (j3 - 2 * j2 + j1) / eps**2
        return i_sc, i_cc, j3 - i_cc

    a, b = prim(hi), prim(lo)
    return tuple(x - y for x, y in zip(a, b, strict=True))


def short_bearing_force(
    e: np.ndarray, edot: np.ndarray, omega: float, mu: float, radius: float, length: float,
    clearance: float,
) -> np.ndarray:
    """Half-Sommerfeld short-bearing force on the journal (N), shape ``e.shape``.

    ``e`` (..., 2) journal eccentricity in units of the clearance, ``edot`` (..., 2) its
    rate (1/s); ``omega`` spin (rad/s, from x towards y); SI bearing data.
    """
    e = np.asarray(e, dtype=float)
    edot = np.asarray(edot, dtype=float)
    ex, ey = e[..., 0], e[..., 1]
    eps = np.hypot(ex, ey)
    cp, sp = ex / eps, ey / eps
    eps_dot = (ex * edot[..., 0] + ey * edot[..., 1]) / eps
    psi_dot = (ex * edot[..., 1] - ey * edot[..., 0]) / eps**2
    wedge = eps * (omega - 2 * psi_dot)
    alpha = np.arctan2(2 * eps_dot, wedge)
    i_sc, i_cc, i_ss = _arc_integrals(eps, alpha - np.pi, alpha)
    k = mu * radius * length**3 / (2 * clearance**2)
    fr = k * (wedge * i_sc - 2 * eps_dot * i_cc)
    ft = k * (wedge * i_ss - 2 * eps_dot * i_sc)
    return np.stack([fr * cp - ft * sp, fr * sp + ft * cp], axis=-1)


def short_bearing_force_quadrature(
    e, edot, omega, mu, radius, length, clearance
) -> np.ndarray:
    """The same force by adaptive quadrature of the positive short-bearing pressure.

    Checks the closed form: ``p`` integrated over ``z`` analytically and over the whole
    circle numerically, with ``max(p, 0)`` (no arc bookkeeping).
    """
    ex, ey = e
    vx, vy = edot

    def line_load(t: float) -> float:
        h = 1 - ex * np.cos(t) - ey * np.sin(t)
        src = omega * (ex * np.sin(t) - ey * np.cos(t)) - 2 * (vx * np.cos(t) + vy * np.sin(t))
        return max(-src, 0.0) * mu * length**3 / (2 * clearance**2 * h**3)  # int p dz

    opts = dict(epsabs=0, epsrel=1e-12, limit=200, points=None)
    fx = -quad(lambda t: line_load(t) * np.cos(t) * radius, 0, 2 * np.pi, **opts)[0]
    fy = -quad(lambda t: line_load(t) * np.sin(t) * radius, 0, 2 * np.pi, **opts)[0]
    return np.array([fx, fy])


@dataclass(frozen=True)
class RigidRotorOnShortBearings:
    """Rigid symmetric-axis rotor on short bearings: translation of its centre of mass
    ``(X, Y)`` and slopes ``(s_x, s_y) = (dU_x/dz, dU_y/dz)`` (SI).

    Equations of motion (spin ``Omega`` from x towards y, gravity along -y)::

        m (X, Y)''                    = sum_b F_b + U Omega^2 (cos, sin)(Omega t + phase)
                                        - (0, m g)
        Id s'' + Ip Omega (s_y', -s_x') = sum_b z_b F_b + z_u U Omega^2 (cos, sin)(...)

    (angular momentum ``Ip Omega n + Id (b_x', b_y')`` of the tilted spin axis, slopes
    ``s_x = b_y``, ``s_y = -b_x``; ``z`` measured from the centre of mass), with the
    journal of bearing ``b`` at ``(X, Y) + z_b (s_x, s_y)``.
    """

    mass: float
    diametral_inertia: float
    polar_inertia: float
    bearing_z: tuple[float, ...]
    radius: float
    length: float
    clearance: float
    viscosity: float
    gravity: float
    unbalance: float
    unbalance_z: float = 0.0
    phase: float = 0.0

    def journals(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Journal positions and velocities ``(..., nb, 2)`` (m, m/s) of states (..., 8)."""
        z = np.asarray(self.bearing_z)[:, None]
        u = y[..., None, 0:2] + z * y[..., None, 2:4]
        v = y[..., None, 4:6] + z * y[..., None, 6:8]
        return u, v

    def rhs(self, t: float, y: np.ndarray, omega: float) -> np.ndarray:
        """dy/dt for states ``y`` (..., 8) = (X, Y, s_x, s_y) and their rates."""
        u, v = self.journals(y)
        c = self.clearance
        f = short_bearing_force(
            u / c, v / c, omega, self.viscosity, self.radius, self.length, c
        )  # (..., nb, 2)
        z = np.asarray(self.bearing_z)[:, None]
        ang = omega * t + self.phase
        fu = self.unbalance * omega**2 * np.array([np.cos(ang), np.sin(ang)])
        force = f.sum(axis=-2) + fu - np.array([0.0, self.mass * self.gravity])
        moment = (z * f).sum(axis=-2) + self.unbalance_z * fu
        sd = y[..., 6:8]
        gyro = self.polar_inertia * omega * np.stack([sd[..., 1], -sd[..., 0]], axis=-1)
        out = np.empty_like(y)
        out[..., 0:4] = y[..., 4:8]
        out[..., 4:6] = force / self.mass
        out[..., 6:8] = (moment - gyro) / self.diametral_inertia
        return out

    def jacobian(self, t: float, y: np.ndarray, omega: float) -> np.ndarray:
        """d rhs / d y (8, 8) by central differences (steps 1e-7 C, 1e-7 C Omega)."""
        scale = np.array([1, 1, 1 / self.length, 1 / self.length] * 2) * self.clearance
        scale[4:] *= omega
        h = 1e-7 * scale
        pert = np.concatenate([y + np.diag(h), y - np.diag(h)])
        f = self.rhs(t, pert, omega)
        return ((f[:8] - f[8:]) / (2 * h)[:, None]).T

    def scale(self, omega: float) -> np.ndarray:
        """Natural size (8,) of each state: C, C / L for slopes, times Omega for rates."""
        s = np.array([1, 1, 1 / self.length, 1 / self.length] * 2) * self.clearance
        s[4:] *= omega
        return s

    def flow(
        self, y0: np.ndarray, omega: float, t_end: float, variational: bool = False,
        rtol: float = 1e-10,
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """State at ``t_end`` from ``y0`` at t = 0, and the monodromy if ``variational``.

        DOP853 on the states scaled by :meth:`scale` (absolute tolerance ``rtol`` on
        each), the variational equation ``Phi' = (d rhs / d y) Phi`` alongside.
        """
        d = self.scale(omega)
        n = y0.size

        def scaled(t, w):
            y = w[:n] * d
            out = self.rhs(t, y, omega) / d
            if not variational:
                return out
            a = self.jacobian(t, y, omega) * d[None, :] / d[:, None]
            return np.concatenate([out, (a @ w[n:].reshape(n, n)).ravel()])

        w0 = y0 / d
        if variational:
            w0 = np.concatenate([w0, np.eye(n).ravel()])
        sol = solve_ivp(scaled, (0, t_end), w0, method="DOP853", rtol=rtol, atol=rtol)
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed: {sol.message}")
        w = sol.y[:, -1]
        phi = w[n:].reshape(n, n) * d[:, None] / d[None, :] if variational else None
        return w[:n] * d, phi


@dataclass(frozen=True)
class PeriodicOrbit:
    """A periodic orbit of the reference rotor: initial state, monodromy, multipliers."""

    y0: np.ndarray
    period: float
    monodromy: np.ndarray
    multipliers: np.ndarray
    newton_steps: int

    @property
    def spectral_radius(self) -> float:
        return float(np.max(np.abs(self.multipliers)))


def periodic_orbit(
    rotor: RigidRotorOnShortBearings, omega: float, y_guess: np.ndarray, settle: int = 0,
    tol: float = 1e-10, max_steps: int = 12,
) -> PeriodicOrbit:
    """Synchronous orbit by shooting: Newton on ``y(T) - y(0)`` with the monodromy.

    ``settle`` periods of plain integration first bring ``y_guess`` closer.
    Multipliers: eigenvalues of the monodromy of the converged orbit, by modulus.
    """
    period = 2 * np.pi / omega
    y0 = np.asarray(y_guess, dtype=float)
    if settle:
        y0 = rotor.flow(y0, omega, settle * period)[0]
    scale = rotor.scale(omega)
    n = y0.size
    for step in range(1, max_steps + 1):
        y1, phi = rotor.flow(y0, omega, period, variational=True)
        res = y1 - y0
        if np.max(np.abs(res) / scale) < tol:
            mult = np.linalg.eigvals(phi)
            return PeriodicOrbit(y0, period, phi, mult[np.argsort(-np.abs(mult))], step)
        y0 = y0 - np.linalg.solve(phi - np.eye(n), res)
    raise RuntimeError(f"shooting did not converge in {max_steps} steps (residual {res})")


def orbit_states(
    rotor: RigidRotorOnShortBearings, orbit: PeriodicOrbit, omega: float, times: np.ndarray
) -> np.ndarray:
    """States (len(times), 8) on the periodic orbit at ``times`` in ``[0, T)``."""
    d = rotor.scale(omega)
    sol = solve_ivp(
        lambda t, w: rotor.rhs(t, w * d, omega) / d, (0, orbit.period), orbit.y0 / d,
        method="DOP853", rtol=1e-10, atol=1e-10, t_eval=times,
    )
    return sol.y.T * d
