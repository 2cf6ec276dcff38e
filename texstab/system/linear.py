"""Linear analyses of a configured rotor: modes over speed for the support options."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from texstab.config import Config
from texstab.rotor.modes import ModalResult, critical_speeds, modes
from texstab.system.build import rotor_model

SUPPORTS = ("free", "rigid", "springs")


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
    N/m at the bearing centres).  Couplings always stay as configured.
    """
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
