"""Linear analyses of a configured rotor: modes over speed for the support options."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from texstab.config import Config
from texstab.rotor.modes import ModalResult, critical_speeds, modes, whirl_components
from texstab.system.build import rotor_model
from texstab.system.equilibrium import linear_modes, refine_onset, static_equilibrium
from texstab.system.model import RotorBearingSystem

SUPPORTS = ("free", "rigid", "springs", "film")


@dataclass(frozen=True)
class CampbellData:
    """Modes over speed, ready to print, store or plot.

    ``frequencies[i]``, ``log_dec[i]`` and ``whirl[i]`` list the modes at
    ``speeds[i]`` in ascending frequency (rad/s); ``critical_speeds`` are the
    crossings of forward-whirl branches with the 1x line (rad/s).
    """

    speeds: np.ndarray
    frequencies: list[list[float]]
    log_dec: list[list[float]]
    damping_ratio: list[list[float]]
    whirl: list[list[str]]
    critical_speeds: np.ndarray
    support: str
    results: tuple[ModalResult, ...]


def campbell(
    cfg: Config,
    speeds: Sequence[float],
    support: str = "rigid",
    bearing_stiffness: float | None = None,
    n_modes: int = 8,
) -> CampbellData:
    """Damped modes of the configured rotor at each speed (rad/s).

    ``support``: ``free`` (bearings removed), ``rigid`` (pinned at the bearing
    centres), ``springs`` (isotropic undamped springs of ``bearing_stiffness``
    N/m at the bearing centres), ``film`` (the films linearised at the static
    equilibrium under gravity at each speed, see :func:`film_campbell`).
    Couplings always stay as configured.
    """
    if support == "film":
        return film_campbell(cfg, speeds, n_modes)
    if support not in SUPPORTS:
        raise ValueError(f"unknown support {support!r}; choose one of {', '.join(SUPPORTS)}")
    if support == "springs" and (bearing_stiffness is None or not bearing_stiffness > 0):
        raise ValueError("support 'springs' needs a positive bearing stiffness (N/m)")
    if support != "free" and not cfg.bearings:
        raise ValueError(f"support {support!r} needs bearings in the configuration")
    model = rotor_model(cfg)
    positions = [] if support == "free" else [b.position for b in cfg.bearings]
    results = modes(
        model,
        np.asarray(speeds, dtype=float),
        supports=support,  # type: ignore[arg-type]
        support_positions=positions,
        support_stiffness=bearing_stiffness or 0.0,
        n_modes=n_modes,
    )
    crit = critical_speeds(results) if len(results) > 1 else np.array([])
    return CampbellData(
        speeds=np.array([r.speed for r in results]),
        frequencies=[r.frequencies.tolist() for r in results],
        log_dec=[r.log_decrements.tolist() for r in results],
        damping_ratio=[r.damping_ratios.tolist() for r in results],
        whirl=[list(r.whirl) for r in results],
        critical_speeds=crit,
        support=support,
        results=results,
    )


def _whirl(shape: np.ndarray, amp_tol: float = 1e-3) -> tuple[str, float]:
    """Whirl direction of a mode shape from its forward/backward circular components."""
    rf, rb = whirl_components(shape)
    total = float(np.sum(rf**2 + rb**2))
    ratio = float(np.sum(rf**2 - rb**2)) / total if total > 0 else 0.0
    significant = (rf + rb) > amp_tol * float((rf + rb).max())
    d = (rf - rb)[significant]
    return ("forward" if np.all(d > 0) else "backward" if np.all(d < 0) else "mixed"), ratio


def film_campbell(
    cfg: Config, speeds: Sequence[float], n_modes: int = 8, max_damping_ratio: float = 0.9
) -> CampbellData:
    """Modes of the rotor on its films linearised at the static equilibrium, per speed.

    At each speed (rad/s, > 0) the equilibrium under gravity is solved on the
    films, their stiffness and damping (16 coefficients per bearing with tilt)
    are added at the bearing DOFs, and the oscillating eigenvalues with a
    damping ratio below ``max_damping_ratio`` are kept in ascending frequency
    (the films' large squeeze damping also makes overdamped and nearly
    overdamped roots, which are not modes of a Campbell diagram).  The least
    stable one at these speeds is the oil whirl mode near half speed; its log
    decrement changes sign at the onset speed: ``critical_speeds`` lists those
    onsets, located by Brent's method on the equilibrium growth rate.
    """
    speeds = np.asarray(speeds, dtype=float)
    if np.any(speeds <= 0):
        raise ValueError(
            "the film support needs positive speeds (the film carries no load at rest)"
        )
    system = RotorBearingSystem.from_config(cfg)
    results = []
    rates = []
    for w in speeds:
        eq = static_equilibrium(system, w)
        lam, vec = linear_modes(system, w, eq.stiffness, eq.damping)
        rates.append(eq.growth_rate)
        n = system.rotor.n_dof
        keep = (lam.imag > 0) & (-lam.real < max_damping_ratio * np.abs(lam))
        lam, vec = lam[keep], vec[:n, keep]
        order = np.argsort(lam.imag, kind="stable")[:n_modes]
        lam, vec = lam[order], vec[:, order]
        kinds, ratios = (
            zip(*(_whirl(vec[:, j]) for j in range(lam.size)), strict=True)
            if lam.size
            else ((), ())
        )
        results.append(
            ModalResult(
                speed=float(w),
                eigenvalues=lam,
                frequencies=lam.imag.copy(),
                damping_ratios=-lam.real / np.abs(lam),
                log_decrements=-2 * np.pi * lam.real / lam.imag,
                whirl=tuple(kinds),
                whirl_ratios=np.array(ratios),
                shapes=vec,
                n_rigid=0,
                growth_rate=eq.growth_rate,
            )
        )
    rates_a = np.array(rates)
    onsets = [
        refine_onset(system, speeds[i], speeds[i + 1])
        for i in np.flatnonzero(np.sign(rates_a[:-1]) * np.sign(rates_a[1:]) < 0)
    ]
    return CampbellData(
        speeds=speeds,
        frequencies=[r.frequencies.tolist() for r in results],
        log_dec=[r.log_decrements.tolist() for r in results],
        damping_ratio=[r.damping_ratios.tolist() for r in results],
        whirl=[list(r.whirl) for r in results],
        critical_speeds=np.array(onsets),
        support="film",
        results=tuple(results),
    )
