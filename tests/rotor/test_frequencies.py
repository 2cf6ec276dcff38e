"""Natural frequencies of uniform shafts against closed-form beam theory.

References (independent of the code): Euler-Bernoulli free-free roots of
cos(bL) cosh(bL) = 1 and pinned-pinned (n pi)^2 sqrt(EI/(rho A L^4)); the
Timoshenko pinned-pinned frequency equation (shear + rotary inertia), solved here
as a quadratic in omega^2.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.optimize

from texstab.rotor import Material, ShaftSection, assemble_rotor, modes
from texstab.testing import record_validation

STEEL = Material(E=2.11e11, nu=0.3, rho=7800.0)


def _props(r: float, mat: Material = STEEL) -> tuple[float, float, float, float]:
    """A, I, kappa (Cowper, solid circle, typed independently), G."""
    area = math.pi * r**2
    inertia = math.pi * r**4 / 4.0
    kappa = 6.0 * (1.0 + mat.nu) / (7.0 + 6.0 * mat.nu)
    return area, inertia, kappa, mat.E / (2.0 * (1.0 + mat.nu))


def _free_free_roots(n: int) -> np.ndarray:
    """First n roots of cos(x) cosh(x) = 1, x > 0 (elastic modes)."""
    f = lambda x: math.cos(x) * math.cosh(x) - 1.0  # noqa: E731
    return np.array([scipy.optimize.brentq(f, (k + 0.5) * math.pi - 0.5,
                                           (k + 0.5) * math.pi + 0.5) for k in range(1, n + 1)])


def _timoshenko_pinned(n: int, L: float, r: float, mat: Material = STEEL) -> float:
    """Lower root of (kGA a^2 - rho A w^2)(EI a^2 + kGA - rho I w^2) = (kGA a)^2, a = n pi/L."""
    A, I, k, G = _props(r, mat)
    a = n * math.pi / L
    kGA, EI = k * G * A, mat.E * I
    c2 = mat.rho * A * mat.rho * I
    c1 = -(mat.rho * A * (EI * a**2 + kGA) + mat.rho * I * kGA * a**2)
    c0 = kGA * a**2 * EI * a**2
    # lower root in the cancellation-free form 2 c0 / (-c1 + sqrt(c1^2 - 4 c2 c0))
    w2 = 2.0 * c0 / (-c1 + math.sqrt(c1**2 - 4.0 * c2 * c0))
    return math.sqrt(w2)


def _unique(freqs: np.ndarray) -> np.ndarray:
    """At rest every frequency is double (two planes): keep one of each pair."""
    assert np.allclose(freqs[0::2], freqs[1::2], rtol=1e-9)
    return freqs[0::2]


def test_free_free_euler_bernoulli() -> None:
    L, r = 1.0, 5e-4  # L/D = 1000: shear + rotary inertia corrections < 2e-5
    model = assemble_rotor([ShaftSection(L, r, 0.0, STEEL, L / 60)])
    res = modes(model, 0.0)[0]
    assert res.n_rigid == 4  # two translations, two tilts
    A, I, _, _ = _props(r)
    ref = _free_free_roots(3) ** 2 * math.sqrt(STEEL.E * I / (STEEL.rho * A * L**4))
    got = _unique(res.frequencies)[:3]
    err = np.abs(got / ref - 1.0)
    print("free-free relative errors vs Euler-Bernoulli:", err)
    assert np.all(err < 1e-4)
    record_validation(float(np.max(err)))


def test_pinned_pinned_euler_bernoulli() -> None:
    L, r = 1.0, 5e-4
    model = assemble_rotor([ShaftSection(L, r, 0.0, STEEL, L / 40)])
    res = modes(model, 0.0, supports="rigid", support_positions=[0.0, L])[0]
    A, I, _, _ = _props(r)
    n = np.arange(1, 5)
    ref = (n * math.pi) ** 2 * math.sqrt(STEEL.E * I / (STEEL.rho * A * L**4))
    err = np.abs(_unique(res.frequencies)[:4] / ref - 1.0)
    print("pinned-pinned relative errors vs Euler-Bernoulli:", err)
    assert np.all(err < 1e-4)


def test_stubby_pinned_pinned_timoshenko() -> None:
    L, r = 0.2, 0.02  # L/D = 5: shear and rotary inertia lower mode 1 by ~ 6 %
    model = assemble_rotor([ShaftSection(L, r, 0.0, STEEL, L / 60)])
    res = modes(model, 0.0, supports="rigid", support_positions=[0.0, L])[0]
    ref = np.array([_timoshenko_pinned(n, L, r) for n in (1, 2, 3)])
    A, I, _, _ = _props(r)
    eb = np.array([(n * math.pi) ** 2 * math.sqrt(STEEL.E * I / (STEEL.rho * A * L**4))
                   for n in (1, 2, 3)])
    got = _unique(res.frequencies)[:3]
    err = np.abs(got / ref - 1.0)
    print("stubby Timoshenko relative errors:", err, "EB would be off by", eb / ref - 1.0)
    assert np.all(err < 1e-3)
    assert np.all(eb / ref - 1.0 > 0.02)  # the check is sensitive to shear/rotary inertia
    record_validation(float(np.max(err)))


def _pinned_errors(L: float, r: float, n_el: tuple[int, ...]) -> np.ndarray:
    """(len(n_el), 3) relative errors of modes 1-3 against the Timoshenko equation."""
    ref = np.array([_timoshenko_pinned(n, L, r) for n in (1, 2, 3)])
    errs = []
    for ne in n_el:
        model = assemble_rotor([ShaftSection(L, r, 0.0, STEEL, L / ne)])
        res = modes(model, 0.0, supports="rigid", support_positions=[0.0, L])[0]
        errs.append(np.abs(_unique(res.frequencies)[:3] / ref - 1.0))
    return np.array(errs)


def test_convergence_order_slender() -> None:
    """Slender shaft (element length >> diameter): frequency error ~ h^4.

    The interdependent element is cubic in w (Hermite in the Euler-Bernoulli
    limit) with consistent mass, so eigenvalue errors go as h^(2(p + 1 - m)) = h^4.
    """
    n_el = (4, 8, 16)
    errs = _pinned_errors(1.0, 5e-4, n_el)
    order = np.log2(errs[:-1] / errs[1:])
    print(f"slender: errors (rows {n_el} elements)\n{errs}\nobserved orders\n{order}")
    assert np.all((order > 3.7) & (order < 4.2))


def test_convergence_order_stubby() -> None:
    """Stubby shaft (element length <~ diameter): frequency error ~ h^2.

    The element's shear strain is constant per element (exact only for a constant
    shear force), while in a mode the shear force varies along the shaft: the
    shear-energy error is O(h^2) and dominates once phi = 12EI/(kappa G A h^2) is
    not small, so the asymptotic order drops to 2 (with a small constant).
    """
    n_el = (8, 16, 32)
    errs = _pinned_errors(0.2, 0.02, n_el)
    order = np.log2(errs[:-1] / errs[1:])
    print(f"stubby: errors (rows {n_el} elements)\n{errs}\nobserved orders\n{order}")
    assert np.all((order > 1.9) & (order < 2.3))
