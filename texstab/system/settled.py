"""What the rotor settles to at one (speed, unbalance): time integration and its section.

The run starts on the harmonic-balance orbit (stable or not) displaced by
``perturbation`` clearances (a rigid translation along x, as ``simulate``'s
``perturbation``), or from the static equilibrium at rest if the harmonic
balance has no orbit there, and lasts ``revolutions`` revolutions; the last
``keep`` of them are the settled motion.  Its kind comes from the journal
Poincare section (once per revolution, ``(u_x, u_y) / C`` of every bearing) by
:func:`texstab.hbm.motion.classify_section`; its size from the journal
trajectories over those revolutions: the largest eccentricity ratio ``|u|/C``,
the smallest plain film ``1 - |u|/C`` at the bearing edges (tilt included, as
:func:`~texstab.system.operating_point.orbit_amplitudes`), the largest vibration
about the mean, and the whirl frequency (dominant sub-synchronous line of the
journal spectrum, as a fraction of the speed).  A run that reaches the bearing
wall stops there: its motion is ``contact``; a run whose Newton iterations fail
raises (a study records the point as failed).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from texstab.hbm.motion import MotionKind, classify_section
from texstab.system.equilibrium import EquilibriumError
from texstab.system.model import RotorBearingSystem
from texstab.system.simulate import Simulation, simulate


@dataclass(frozen=True, eq=False)
class SettledMotion:
    """The settled motion at one operating point (SI; ratios in units of the clearance).

    Attributes:
        kind: ``periodic``, ``period-<k>``, ``quasi-periodic``, ``unclassified`` or
            ``contact`` (the run reached the wall; measures over what was integrated).
        period: revolutions per repetition (0: not periodic).
        start: ``'hbm'`` or ``'equilibrium'`` (no orbit to start from).
        ecc_max: largest ``|u|/C`` over the bearings; h_min: smallest film ``/C``.
        orbit_max: largest ``max |u - mean u| / C``.
        whirl_ratio: dominant sub-synchronous frequency / speed (0 if none above
            1 % of the synchronous line; resolution 1 / keep, the two bins next to 0 and
            to 1 x excluded).
        section: (keep + 1, 2 nb) journal Poincare points / C.
        verdict: the classifier's :class:`~texstab.hbm.motion.MotionKind` (None at contact).
        failure: the integration's stop reason ('' if it completed).
    """

    kind: str
    period: int
    start: str
    ecc_max: float
    h_min: float
    orbit_max: float
    whirl_ratio: float
    section: np.ndarray
    verdict: MotionKind | None
    failure: str
    revolutions: int
    wall_s: float


def _measures(system: RotorBearingSystem, sim: Simulation, keep: int) -> tuple[float, ...]:
    k = sim.steps_per_revolution * keep
    b = sim.bearings[-k - 1 :]
    ecc, h, orbit = 0.0, np.inf, 0.0
    for i, film in enumerate(system.films):
        ux, uy, sx, sy = b[:, i, 0], b[:, i, 1], b[:, i, 2], b[:, i, 3]
        c = film.clearance
        ecc = max(ecc, float(np.hypot(ux, uy).max() / c))
        orbit = max(orbit, float(np.hypot(ux - ux.mean(), uy - uy.mean()).max() / c))
        for z in (-0.5, 0.5):
            edge = np.hypot(ux + z * film.length * sx, uy + z * film.length * sy)
            h = min(h, 1.0 - float(edge.max()) / c)
    u = b[:, 0, 0] + 1j * b[:, 0, 1]
    spec = np.abs(np.fft.fft((u - u.mean()) * np.hanning(u.size)))
    freq = np.abs(np.fft.fftfreq(u.size, d=1.0 / sim.steps_per_revolution))  # per revolution
    sync = spec[np.argmin(np.abs(freq - 1.0))]
    bin_width = 1.0 / keep  # per revolution; the Hann window leaks into the next bin only
    sub = (freq > 1.5 * bin_width) & (freq < 1.0 - 1.5 * bin_width)
    whirl = 0.0
    if np.any(sub) and spec[sub].max() > 0.01 * max(sync, 1e-300):
        whirl = float(freq[sub][np.argmax(spec[sub])])
    return ecc, h, orbit, whirl


def settled_motion(
    system: RotorBearingSystem,
    speed: float,
    unbalance: float | None,
    *,
    revolutions: int = 200,
    keep: int = 64,
    steps_per_revolution: int = 32,
    perturbation: float = 0.02,
    tol: float = 1e-3,
) -> SettledMotion:
    """Integrate and classify the motion at (``speed`` rad/s, ``unbalance`` kg m).

    Args:
        revolutions: whole run; keep: last revolutions analysed (``< revolutions``).
        perturbation: initial offset from the orbit, fraction of the clearance.
        tol: repetition tolerance of the section (fraction of the clearance).
    """
    if not 0 < keep < revolutions:
        raise ValueError(f"keep must be in (0, revolutions), got {keep} of {revolutions}")
    t0 = time.perf_counter()
    start = "hbm"
    try:
        sim = simulate(system, speed, unbalance, revolutions, steps_per_revolution,
                       start="hbm", perturbation=perturbation)
    except EquilibriumError:
        start = "equilibrium"
        sim = simulate(system, speed, unbalance, revolutions, steps_per_revolution,
                       start="equilibrium")
    n_rev = (sim.t.size - 1) // steps_per_revolution
    clear = np.repeat(sim.clearances, 2)
    section = sim.poincare.reshape(sim.poincare.shape[0], -1)[-keep - 1 :] / clear
    measured = min(keep, max(n_rev, 1))
    ecc, h, orbit, whirl = _measures(system, sim, measured)
    if not sim.success:
        if "film contact" not in sim.message:  # Newton failed: not a motion, a failure
            raise RuntimeError(f"the integration stopped: {sim.message}")
        return SettledMotion("contact", 0, start, ecc, h, orbit, whirl, section, None,
                             sim.message, n_rev, time.perf_counter() - t0)
    verdict = classify_section(section, tol)
    return SettledMotion(verdict.kind, verdict.period, start, ecc, h, orbit, whirl, section,
                         verdict, "", n_rev, time.perf_counter() - t0)
