"""Independent closed-form and quadrature references for the film tests.

Nothing here imports texstab: these are the textbook solutions (Sommerfeld long bearing,
Ocvirk short bearing, linearised finite bearing) in the conventions of texstab.film
(h0 = 1 - e_x cos(theta) - e_y sin(theta), pressure in units of P = 12 mu Omega (R/C)^2,
forces in units of P R L, journal spinning from x towards y).
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import quad


def sommerfeld_pressure(theta: np.ndarray, eps: float) -> np.ndarray:
    """Full-Sommerfeld long-bearing pressure (above the edge value) for e = (eps, 0)."""
    c = np.cos(theta)
    return -0.5 * eps * np.sin(theta) * (2 - eps * c) / ((2 + eps**2) * (1 - eps * c) ** 2)


def sommerfeld_load(eps: float) -> float:
    """W / (P R L) of the long bearing: pi eps / ((2 + eps^2) sqrt(1 - eps^2))."""
    return np.pi * eps / ((2 + eps**2) * np.sqrt(1 - eps**2))


def linear_finite_load(eps: float, radius_over_length: float) -> float:
    """Small-eps exact finite-bearing full-film load / (P R L).

    p = p_a + a(zeta) sin(theta), beta a'' - a = eps/2, a(+-1/2) = 0, beta = (R/L)^2.
    """
    k = radius_over_length
    return 0.5 * np.pi * eps * (1 - 2 * k * np.tanh(1 / (2 * k)))


def ocvirk_load(eps: float, length_over_radius: float) -> float:
    """Short-bearing (half-Sommerfeld) load / (P R L)."""
    return (
        length_over_radius**2
        / 48
        * eps
        / (1 - eps**2) ** 2
        * np.sqrt(np.pi**2 * (1 - eps**2) + 16 * eps**2)
    )


def ocvirk_attitude_deg(eps: float) -> float:
    """Short-bearing attitude angle: tan(phi) = pi sqrt(1 - eps^2) / (4 eps)."""
    return float(np.degrees(np.arctan(np.pi * np.sqrt(1 - eps**2) / (4 * eps))))


def short_bearing_force(e: np.ndarray, edot: np.ndarray, length_over_radius: float) -> np.ndarray:
    """Half-Sommerfeld short-bearing force (F_x, F_y) / (P R L) with squeeze.

    e = (e_x, e_y), edot = de/dtau. Short-bearing pressure
    p = (L/R)^2 g (zeta^2 - 1/4) / (2 h^3) with g = dh/dtheta / 2 + dh/dtau, kept where
    positive, i.e. where g = A sin(theta) + B cos(theta) < 0: exactly half the circle.
    Integrated in zeta analytically and in theta by adaptive quadrature on the smooth
    pressurised arc.
    """
    ex, ey = e
    a = 0.5 * ex - edot[1]
    b = -0.5 * ey - edot[0]
    delta = np.arctan2(b, a)  # g = rho sin(theta + delta)
    lo, hi = np.pi - delta, 2 * np.pi - delta
    lr2 = length_over_radius**2

    def p_zeta_integrated(t: float) -> float:
        h = 1 - ex * np.cos(t) - ey * np.sin(t)
        g = a * np.sin(t) + b * np.cos(t)
        return -lr2 * g / (12 * h**3)

    fx = -quad(lambda t: p_zeta_integrated(t) * np.cos(t), lo, hi, epsabs=0, epsrel=1e-13)[0]
    fy = -quad(lambda t: p_zeta_integrated(t) * np.sin(t), lo, hi, epsabs=0, epsrel=1e-13)[0]
    return np.array([fx, fy])


def load_and_attitude(fx: float, fy: float, ex: float = 1.0, ey: float = 0.0) -> tuple:
    """Load magnitude and attitude angle (deg) from the film force on the journal.

    The load is W = -F; the attitude angle is measured from the load line to the line of
    centres in the direction of rotation.
    """
    w = np.hypot(fx, fy)
    phi = np.degrees(np.arctan2(ey, ex) - np.arctan2(-fy, -fx))
    return w, float((phi + 180) % 360 - 180)


def short_bearing_lund(eps: float) -> tuple[np.ndarray, np.ndarray]:
    """Published short-bearing dimensionless stiffness K C / W and damping D C Omega / W.

    Axes (a, b): b along the static load, a = b rotated by -90 deg (against the rotation);
    form as in Friswell et al., Dynamics of Rotating Machines (2010), sec. 5.5.
    """
    e = eps
    h0 = 1 / (np.pi**2 * (1 - e**2) + 16 * e**2) ** 1.5
    s = np.sqrt(1 - e**2)
    k = h0 * np.array(
        [
            [
                4 * (np.pi**2 * (2 - e**2) + 16 * e**2),
                np.pi * (np.pi**2 * (1 - e**2) ** 2 - 16 * e**4) / (e * s),
            ],
            [
                -np.pi
                * (np.pi**2 * (1 - e**2) * (1 + 2 * e**2) + 32 * e**2 * (1 + e**2))
                / (e * s),
                4 * (np.pi**2 * (1 + 2 * e**2) + 32 * e**2 * (1 + e**2) / (1 - e**2)),
            ],
        ]
    )
    buv = -8 * (np.pi**2 * (1 + 2 * e**2) - 16 * e**2)
    d = h0 * np.array(
        [
            [2 * np.pi * s * (np.pi**2 * (1 + 2 * e**2) - 16 * e**2) / e, buv],
            [buv, 2 * np.pi * (np.pi**2 * (1 - e**2) ** 2 + 48 * e**2) / (e * s)],
        ]
    )
    return k, d


def load_frame(load: np.ndarray) -> np.ndarray:
    """Rows: unit vectors a (load rotated by -90 deg) and b (along the load)."""
    b = load / np.hypot(*load)
    a = np.array([b[1], -b[0]])
    return np.array([a, b])


def short_bearing_coefficients_fd(eps: float, lr: float, step: float = 1e-6):
    """K C / W and D C Omega / W of the half-Sommerfeld force by central differences (x, y)."""
    e0 = np.array([eps, 0.0])
    z = np.zeros(2)
    w = np.hypot(*short_bearing_force(e0, z, lr))
    jq = np.zeros((2, 2))
    jd = np.zeros((2, 2))
    for k in range(2):
        d = np.zeros(2)
        d[k] = step
        jq[:, k] = (short_bearing_force(e0 + d, z, lr) - short_bearing_force(e0 - d, z, lr)) / (
            2 * step
        )
        jd[:, k] = (short_bearing_force(e0, d, lr) - short_bearing_force(e0, -d, lr)) / (2 * step)
    return -jq / w, -jd / w
