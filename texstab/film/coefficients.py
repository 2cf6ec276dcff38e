"""The eight stiffness and damping coefficients of one bearing versus speed.

For other rotordynamics tools (e.g. a ROSS ``BearingElement``, whose coefficients
are tables over ``frequency``): at each speed the aligned journal is placed either at
the equilibrium under a given vertical load, or at a given eccentricity ratio on the
line of centres where the film load is vertical (:func:`~texstab.film.steady.load_equilibrium`,
:func:`~texstab.film.steady.vertical_load_angle`, as ``texstab bearing`` places it), and the
linearised film is read off
the exact Reynolds (Swift-Stieber) film Jacobians of
:func:`~texstab.film.characteristics.characteristics_at`.

Conventions: ``x`` horizontal, ``y`` vertical upwards, the load acts on the journal
along ``-y`` (gravity), the journal turns from ``x`` towards ``y``;
``K = -dF/du`` (N/m) and ``C = -dF/du_dot`` (N s/m) so that the film force is
``F = -K u - C u_dot`` about the equilibrium, ``[i, j]`` with ``i, j`` in ``(x, y)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from texstab.film.bearing import FilmBearing
from texstab.film.characteristics import BearingCharacteristics, characteristics, characteristics_at
from texstab.film.errors import FilmConvergenceError
from texstab.film.steady import load_equilibrium, vertical_load_angle

#: Names of the eight coefficients, in the order of :meth:`CoefficientTable.columns`.
COEFFICIENT_NAMES = ("kxx", "kxy", "kyx", "kyy", "cxx", "cxy", "cyx", "cyy")


@dataclass(frozen=True)
class CoefficientTable:
    """Linearised film of one bearing over speed (SI units).

    Attributes:
        speeds: (n,) shaft speeds (rad/s), as given.
        eccentricity: (n,) eccentricity ratio e/C of the journal.
        attitude_deg: (n,) angle from the load line to the line of centres (deg).
        load: (n,) vertical load carried by the film (N).
        stiffness: (n, 2, 2) ``K = -dF/du`` (N/m).
        damping: (n, 2, 2) ``C = -dF/du_dot`` (N s/m).
    """

    speeds: NDArray[np.float64]
    eccentricity: NDArray[np.float64]
    attitude_deg: NDArray[np.float64]
    load: NDArray[np.float64]
    stiffness: NDArray[np.float64]
    damping: NDArray[np.float64]

    def columns(self) -> dict[str, NDArray[np.float64]]:
        """The eight coefficients by name (``kxx`` ... in N/m, ``cxx`` ... in N s/m), (n,) each."""
        out = {}
        for prefix, matrix in (("k", self.stiffness), ("c", self.damping)):
            for i, a in enumerate("xy"):
                for j, b in enumerate("xy"):
                    out[f"{prefix}{a}{b}"] = matrix[:, i, j]
        return {name: out[name] for name in COEFFICIENT_NAMES}


def coefficients_over_speed(
    bearing: FilmBearing,
    speeds: ArrayLike,
    *,
    load: float | None = None,
    eccentricity: float | None = None,
) -> CoefficientTable:
    """Stiffness and damping coefficients at each speed, at a vertical ``load`` (N) or at
    an ``eccentricity`` ratio (give exactly one).

    Each speed starts from the previous one's journal position (a continuation in speed).

    Raises:
        ValueError: not exactly one of ``load``/``eccentricity``, a load that is not
            positive, an eccentricity outside (0, 1), speeds not finite and positive.
        FilmContactError, FilmConvergenceError: the film cannot carry the load (or the
            vertical position is not found) at some speed; the message names it.
    """
    w = np.asarray(speeds, dtype=float).ravel()
    if w.size == 0 or not np.all(np.isfinite(w)) or np.any(w <= 0.0):
        raise ValueError(f"speeds must be finite and positive (rad/s), got {w.tolist()}")
    if (load is None) == (eccentricity is None):
        raise ValueError("give exactly one of load and eccentricity")
    if load is not None and not (np.isfinite(load) and load > 0.0):
        raise ValueError(f"load must be positive and finite (N), got {load!r}")
    if eccentricity is not None and not 0.0 < eccentricity < 1.0:
        raise ValueError(f"eccentricity ratio must lie in (0, 1), got {eccentricity!r}")
    rows: list[BearingCharacteristics] = []
    q = None
    angle = -0.5 * np.pi
    for omega in w:
        try:
            if load is not None:
                q = load_equilibrium(bearing, np.array([0.0, -load]), omega, q0=q)
                ch = characteristics_at(bearing, q, omega)
            else:
                angle = vertical_load_angle(bearing, eccentricity, omega, start=angle)
                ch = characteristics(bearing, eccentricity, angle, omega)
        except FilmConvergenceError as err:
            raise FilmConvergenceError(f"at {omega:g} rad/s: {err}") from None
        rows.append(ch)
    return CoefficientTable(
        speeds=w,
        eccentricity=np.array([r.eccentricity for r in rows]),
        attitude_deg=np.array([r.attitude_deg for r in rows]),
        load=np.array([r.load_magnitude for r in rows]),
        stiffness=np.array([r.stiffness for r in rows]),
        damping=np.array([r.damping for r in rows]),
    )
