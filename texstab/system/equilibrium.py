"""Static equilibrium of the rotor on its films and its linear stability.

The equilibrium under gravity is the harmonic-balance problem with no
harmonics (Nh = 0): the rotor is condensed onto the bearing DOFs and Newton
finds the journal positions where the film forces carry the static load.  Its
stability comes from the eigenvalues of the full rotor linearised with the
films' 8 (here 16, with tilt) stiffness and damping coefficients, the
Jacobians of the film forces at the equilibrium.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from texstab.hbm.solver import solve_hbm
from texstab.system.model import RotorBearingSystem, check_cavitation


class EquilibriumError(RuntimeError):
    """No static equilibrium was found (film contact or no convergence)."""


@dataclass(frozen=True, eq=False)
class Equilibrium:
    """Static equilibrium at one speed and the linearised film there.

    Attributes:
        speed: shaft speed (rad/s).
        displacement: (N,) static rotor displacement (m, rad).
        journal: (nb, 4) bearing DOFs ``(ux, uy, sx, sy)`` per bearing.
        eccentricity: (nb,) |u|/C at each bearing centre.
        attitude_deg: (nb,) angle between the load (-y) and the eccentricity vector.
        stiffness: (nb, 4, 4) film stiffness ``-dF/dq`` (N/m, N, N m/rad).
        damping: (nb, 4, 4) film damping ``-dF/dqdot``.
        eigenvalues: (2N,) of the linearised system, sorted by decreasing real part.
        stable: all eigenvalues have negative real parts.
    """

    speed: float
    displacement: np.ndarray
    journal: np.ndarray
    eccentricity: np.ndarray
    attitude_deg: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    eigenvalues: np.ndarray
    stable: bool

    @property
    def growth_rate(self) -> float:
        """Largest real part of the eigenvalues (1/s); positive: unstable."""
        return float(self.eigenvalues[0].real)

    @property
    def critical_frequency(self) -> float:
        """|Im| of the least stable eigenvalue (rad/s): the whirl frequency near onset."""
        return float(abs(self.eigenvalues[0].imag))


def static_equilibrium(
    system: RotorBearingSystem,
    speed: float,
    tol: float = 1e-10,
    max_iter: int = 50,
    initial: np.ndarray | None = None,
) -> Equilibrium:
    """Equilibrium of the rotor under gravity on its films at ``speed`` (rad/s).

    Raises ``ConfigError`` for mass-conserving bearings: the linearisation below has
    the Reynolds film only (:func:`~texstab.system.model.check_cavitation`).
    """
    check_cavitation(system.config, "linearised equilibrium")
    forces = system.forces(speed)
    linear = system.linear(speed)
    x0 = np.zeros((1, system.nl_dofs.size)) if initial is None else np.atleast_2d(initial)[:1]
    r = solve_hbm(
        linear,
        system.static_excitation(),
        forces,
        speed,
        0,
        1,
        x0,
        nl_dofs=system.nl_dofs,
        tol=tol,
        max_iter=max_iter,
    )
    if not r.success:
        raise EquilibriumError(f"no static equilibrium at {speed:g} rad/s: {r.message}")
    x = r.harmonics[0]
    journal = r.harmonics_nl[0].reshape(-1, 4)
    kf = np.empty((len(system.films), 4, 4))
    cf = np.empty_like(kf)
    for i, film in enumerate(system.films):
        _, jq, jv, _ = film.force_and_jacobian(journal[i], np.zeros(4), speed)
        kf[i], cf[i] = -jq, -jv
    lam = linear_eigenvalues(system, speed, kf, cf)
    clearances = np.array([f.clearance for f in system.films])
    ecc = np.hypot(journal[:, 0], journal[:, 1]) / clearances
    attitude = np.degrees(np.arctan2(journal[:, 0], -journal[:, 1]))
    return Equilibrium(
        speed=float(speed),
        displacement=x,
        journal=journal,
        eccentricity=ecc,
        attitude_deg=attitude,
        stiffness=kf,
        damping=cf,
        eigenvalues=lam,
        stable=bool(lam[0].real < 0.0),
    )


def linear_eigenvalues(
    system: RotorBearingSystem, speed: float, stiffness: np.ndarray, damping: np.ndarray
) -> np.ndarray:
    """Eigenvalues of the rotor with linear film coefficients (nb, 4, 4) at the bearings."""
    return linear_modes(system, speed, stiffness, damping)[0]


def linear_modes(
    system: RotorBearingSystem, speed: float, stiffness: np.ndarray, damping: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (2N,) by decreasing real part and state eigenvectors (2N, 2N) ``[x; x']``."""
    k = system.rotor.stiffness(speed).copy()
    c = system.rotor.damping(speed).copy()
    for i in range(len(system.films)):
        idx = system.nl_dofs[4 * i : 4 * i + 4]
        k[np.ix_(idx, idx)] += stiffness[i]
        c[np.ix_(idx, idx)] += damping[i]
    n = k.shape[0]
    minv = sla.solve(system.rotor.M, np.hstack([k, c]), assume_a="pos")
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-minv[:, :n], -minv[:, n:]]])
    lam, vec = sla.eig(a)
    order = np.argsort(-lam.real, kind="stable")
    return lam[order], vec[:, order]


@dataclass(frozen=True)
class OnsetResult:
    """Equilibrium stability over speed and the whirl onset speed(s)."""

    speeds: np.ndarray
    growth_rates: np.ndarray
    whirl_frequencies: np.ndarray
    onset_speeds: np.ndarray


def refine_onset(system: RotorBearingSystem, low: float, high: float, xtol: float = 1e-4) -> float:
    """Speed (rad/s) in [low, high] where the equilibrium growth rate is zero (Brent)."""
    return float(
        _brentq(lambda w: static_equilibrium(system, w).growth_rate, low, high, xtol=xtol * low)
    )


def whirl_onset(
    system: RotorBearingSystem, speeds: Sequence[float], refine: bool = True, xtol: float = 1e-4
) -> OnsetResult:
    """Growth rate of the least stable equilibrium mode over ``speeds`` and its zero crossings.

    Each sign change of the growth rate between neighbouring speeds is refined
    by Brent's method (relative tolerance ``xtol``) when ``refine``.
    """
    speeds = np.asarray(speeds, dtype=float)
    eqs = [static_equilibrium(system, w) for w in speeds]
    rates = np.array([e.growth_rate for e in eqs])
    freqs = np.array([e.critical_frequency for e in eqs])
    onsets = []
    for i in np.flatnonzero(np.sign(rates[:-1]) * np.sign(rates[1:]) < 0):
        a, b = speeds[i], speeds[i + 1]
        if refine:
            onsets.append(
                _brentq(lambda w: static_equilibrium(system, w).growth_rate, a, b, xtol=xtol * a)
            )
        else:
            onsets.append(a - rates[i] * (b - a) / (rates[i + 1] - rates[i]))
    return OnsetResult(
        speeds=speeds, growth_rates=rates, whirl_frequencies=freqs, onset_speeds=np.array(onsets)
    )


def _brentq(f, a: float, b: float, xtol: float) -> float:
    """``scipy.optimize.brentq``, imported on first use (scipy.optimize adds 0.15 s to
    the start-up of every study worker, and only the onset search needs it)."""
    from scipy.optimize import brentq

    return float(brentq(f, a, b, xtol=xtol))
