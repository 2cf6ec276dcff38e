"""Run-up and run-down: time integration through a speed ramp and what a test rig measures.

The rotor is integrated (:func:`texstab.system.simulate.simulate` with a
:class:`~texstab.system.profile.SpeedRamp`: gyroscopic and circulatory matrices,
film surface speed and unbalance force, including its ``Omega'`` term, at the
instantaneous speed). The journal motion is then cut into windows of
``window_revolutions`` shaft revolutions (by spin angle ``phi``); in each, per
bearing, the complex displacement ``z = (u_x + i u_y) / C`` is fitted by least
squares with ``z0 + A e^{i phi} + B e^{-i phi}``:

* ``synchronous``: ``|A| + |B|``, the largest radius of the fitted 1x ellipse;
* ``subsynchronous``: the largest ``|z - fit|`` over the window, the non-synchronous
  (oil whirl) motion;
* ``amplitude``: the largest ``|z - mean z|``, the orbit amplitude of the studies.

The whirl speed is where ``subsynchronous`` (largest over the bearings) crosses
``whirl_threshold`` for the last time: on a run-up the speed from which the whirl
has died out, on a run-down the speed at which it appears. The spectrogram is the
Hann-windowed FFT of ``z`` of the first bearing per window (positive frequencies:
forward whirl), frequencies in rad/s.

Not modelled: the ``Omega'``-proportional gyroscopic stiffness (for a disk
``I_p Omega' theta``), smaller than the gyroscopic term ``I_p Omega theta'`` by
``Omega' / Omega^2`` (< 1e-3 for the ramps of interest here).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from texstab.system.model import RotorBearingSystem
from texstab.system.profile import SpeedRamp
from texstab.system.simulate import Simulation, simulate


@dataclass(frozen=True, eq=False)
class RunUp:
    """A simulated ramp and its per-window measures (SI units, amplitudes / C).

    Attributes:
        ramp: the speed profile.
        unbalance: first unbalance magnitude (kg m), None: configured.
        simulation: the time history.
        speed: (w,) mean speed of each window (rad/s).
        amplitude, synchronous, subsynchronous: (w, nb) per window and bearing (see module).
        frequencies: (f,) spectrogram frequencies (rad/s), negative = backward whirl.
        spectrogram: (w, f) amplitude spectrum of the first bearing's z (units of C).
        whirl_threshold: subsynchronous level (units of C) that counts as whirl.
        whirl_speed: see module docstring; None if the whirl never crosses the level.
        window_revolutions: revolutions per window.
    """

    ramp: SpeedRamp
    unbalance: float | None
    simulation: Simulation
    speed: np.ndarray
    amplitude: np.ndarray
    synchronous: np.ndarray
    subsynchronous: np.ndarray
    frequencies: np.ndarray
    spectrogram: np.ndarray
    whirl_threshold: float
    whirl_speed: float | None
    window_revolutions: int


def window_measures(
    angles: np.ndarray, z: np.ndarray, window_revolutions: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Window index bounds and the amplitude, synchronous and sub-synchronous parts.

    Args:
        angles: (n,) spin angle (rad), increasing.
        z: (n, nb) complex journal displacement / C.
        window_revolutions: revolutions per window.

    Returns:
        ``(bounds (w + 1,), amplitude (w, nb), synchronous (w, nb), subsynchronous (w, nb))``.
    """
    marks = np.arange(0.0, angles[-1] + 1e-12, 2.0 * np.pi * window_revolutions)
    bounds = np.searchsorted(angles, marks)
    if bounds.size < 2:
        raise ValueError("the run is shorter than one window")
    nw, nb = bounds.size - 1, z.shape[1]
    amp, sync, sub = (np.zeros((nw, nb)) for _ in range(3))
    for i in range(nw):
        sl = slice(bounds[i], bounds[i + 1])
        e = np.exp(1j * angles[sl])
        basis = np.stack([np.ones_like(e), e, e.conj()], axis=1)
        coef, *_ = np.linalg.lstsq(basis, z[sl], rcond=None)
        res = z[sl] - basis @ coef
        amp[i] = np.abs(z[sl] - z[sl].mean(axis=0)).max(axis=0)
        sync[i] = np.abs(coef[1]) + np.abs(coef[2])
        sub[i] = np.abs(res).max(axis=0)
    return bounds, amp, sync, sub


def spectrogram(
    t: np.ndarray, z: np.ndarray, bounds: np.ndarray, revolutions: int, speed: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Amplitude spectra of the complex signal ``z`` (n,) around each analysis window.

    Segments of ``revolutions`` revolutions at the mean speed (fixed length in time,
    the step being fixed), centred on each window and clipped to the run, mean
    removed, Hann-weighted, zero padded to 4x; scaled so that a circular whirl
    ``r e^{i w t}`` shows a peak ``r`` at ``+w``.

    Returns:
        ``(frequencies (f,) rad/s increasing, spectra (w, f))``.
    """
    dt = float(t[1] - t[0])
    length = int(min(t.size, max(16, round(revolutions * 2 * np.pi / (speed.mean() * dt)))))
    nfft = 4 * length
    hann = np.hanning(length)
    freqs = 2.0 * np.pi * np.fft.fftshift(np.fft.fftfreq(nfft, d=dt))
    spec = np.empty((bounds.size - 1, nfft))
    for i in range(bounds.size - 1):
        centre = (bounds[i] + bounds[i + 1]) // 2
        first = int(np.clip(centre - length // 2, 0, t.size - length))
        seg = z[first : first + length]
        seg = (seg - seg.mean()) * hann
        spec[i] = np.abs(np.fft.fftshift(np.fft.fft(seg, nfft))) / hann.sum()
    return freqs, spec


def whirl_crossing(speed: np.ndarray, level: np.ndarray, threshold: float) -> float | None:
    """Speed where ``level`` crosses ``threshold`` for the last time (linear interpolation
    between windows); None if it never crosses."""
    above = level > threshold
    change = np.flatnonzero(above[1:] != above[:-1])
    if change.size == 0:
        return None
    i = int(change[-1])
    f0, f1 = level[i] - threshold, level[i + 1] - threshold
    return float(speed[i] + (speed[i + 1] - speed[i]) * f0 / (f0 - f1))


def run_up(
    system: RotorBearingSystem,
    ramp: SpeedRamp,
    unbalance: float | None = None,
    steps_per_revolution: int = 32,
    start: Literal["equilibrium", "hbm"] = "hbm",
    window_revolutions: int = 8,
    whirl_threshold: float = 0.02,
    perturbation: float = 0.0,
    state0: tuple[np.ndarray, np.ndarray] | None = None,
    spectrum_revolutions: int = 32,
) -> RunUp:
    """Integrate through ``ramp`` and measure the whirl (see the module docstring).

    Args:
        system: the rotor-bearing system.
        ramp: speed profile (``stop > start``: run-up).
        unbalance: first unbalance magnitude (kg m); None: configured.
        steps_per_revolution: fixed steps per revolution at the ramp's highest speed.
        start: initial state at ``ramp.start``: the static equilibrium (from rest
            vibration-wise) or the HBM orbit (a steady state).
        window_revolutions: revolutions per analysis window (>= 2).
        whirl_threshold: sub-synchronous amplitude / C counting as whirl.
        perturbation: initial rigid offset along x, fraction of the clearance.
        state0: explicit initial (x, v) (N,) instead of ``start`` (e.g. the end of a
            constant-speed :func:`simulate` on which a whirl has developed).
        spectrum_revolutions: length of the spectrum segments in revolutions (at the
            mean speed), centred on the analysis windows: resolution ``Omega / n``.
    """
    if window_revolutions < 2:
        raise ValueError(f"window_revolutions must be >= 2, got {window_revolutions}")
    if not whirl_threshold > 0:
        raise ValueError(f"whirl_threshold must be positive, got {whirl_threshold}")
    sim = simulate(
        system,
        ramp.start,
        unbalance,
        steps_per_revolution=steps_per_revolution,
        start=start,
        perturbation=perturbation,
        profile=ramp,
        state0=state0,
    )
    z = (sim.bearings[:, :, 0] + 1j * sim.bearings[:, :, 1]) / sim.clearances[None, :]
    bounds, amp, sync, sub = window_measures(sim.angles, z, window_revolutions)
    speed = np.array(
        [sim.speeds[bounds[i] : bounds[i + 1]].mean() for i in range(bounds.size - 1)]
    )
    freqs, spec = spectrogram(sim.t, z[:, 0], bounds, spectrum_revolutions, speed)
    return RunUp(
        ramp=ramp,
        unbalance=unbalance,
        simulation=sim,
        speed=speed,
        amplitude=amp,
        synchronous=sync,
        subsynchronous=sub,
        frequencies=freqs,
        spectrogram=spec,
        whirl_threshold=whirl_threshold,
        whirl_speed=whirl_crossing(speed, sub.max(axis=1), whirl_threshold),
        window_revolutions=window_revolutions,
    )


def threshold_speed(
    system: RotorBearingSystem,
    unbalance: float | None,
    low: float,
    high: float,
    n_grid: int = 16,
    xtol: float = 0.5,
) -> float | None:
    """Quasi-static stability threshold in speed: where the synchronous orbit changes
    stability for the last time in ``[low, high]`` (rad/s).

    Harmonic balance + Floquet (:func:`solve_operating_point`) on ``n_grid`` speeds,
    warm-started, then Brent's method on ``spectral_radius - 1`` in the last interval
    with a change, to ``xtol`` rad/s. None if the stability never changes there.

    Raises:
        RuntimeError: naming the speed where the orbit could not be solved.
    """
    from scipy.optimize import brentq

    from texstab.system.operating_point import solve_operating_point

    cache: dict[float, np.ndarray] = {}
    guess: list[np.ndarray | None] = [None]

    def margin(speed: float) -> float:
        op = solve_operating_point(system, speed, unbalance, initial=guess[0])
        if not op.success:
            raise RuntimeError(f"no synchronous orbit at {speed:.6g} rad/s: {op.message}")
        guess[0] = op.harmonics
        cache[speed] = op.harmonics
        return op.spectral_radius - 1.0

    grid = np.linspace(min(low, high), max(low, high), n_grid)
    values = np.array([margin(w) for w in grid])
    change = np.flatnonzero(np.sign(values[1:]) != np.sign(values[:-1]))
    if change.size == 0:
        return None
    i = int(change[-1])
    guess[0] = cache[grid[i]]
    return float(brentq(margin, grid[i], grid[i + 1], xtol=xtol))
