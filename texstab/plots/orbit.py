"""Orbit and Floquet-multiplier figures of an operating point, and time-integration figures."""

from __future__ import annotations

from collections.abc import Mapping

import matplotlib.pyplot as plt
import numpy as np


def _clearance_circle(ax: plt.Axes) -> None:
    th = np.linspace(0, 2 * np.pi, 361)
    ax.plot(np.cos(th), np.sin(th), color="0.6", lw=0.8)
    ax.set_aspect("equal")
    ax.axhline(0, color="0.85", lw=0.5)
    ax.axvline(0, color="0.85", lw=0.5)


def _zoom(ax: plt.Axes, orbits: Mapping[str, np.ndarray]) -> None:
    pts = np.concatenate([o for o in orbits.values()]) if orbits else np.zeros((1, 2))
    r = max(float(np.abs(pts).max()) * 1.15, 0.05)
    ax.set_xlim(-r, r)
    ax.set_ylim(-r, r)


def orbit_figure(
    journal_orbits: Mapping[str, np.ndarray],
    multipliers: np.ndarray,
    title: str = "",
    stable: bool | None = None,
) -> plt.Figure:
    """Journal orbits (each (Nt, 2) in units of the clearance) and the multipliers.

    Left: orbits ``u_x/C, u_y/C`` of every bearing; right: Floquet multipliers
    in the complex plane with the unit circle.
    """
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4.8))
    for name, orbit in journal_orbits.items():
        closed = np.vstack([orbit, orbit[:1]])
        ax.plot(closed[:, 0], closed[:, 1], lw=1.5, label=f"bearing {name}")
        ax.plot(orbit[0, 0], orbit[0, 1], "o", ms=3, color=ax.lines[-1].get_color())
    _clearance_circle(ax)
    _zoom(ax, journal_orbits)
    ax.set_xlabel("u_x / C [-]")
    ax.set_ylabel("u_y / C [-]")
    ax.set_title("journal orbits (grey circle: clearance, when in view)")
    ax.legend(fontsize=8)
    th = np.linspace(0, 2 * np.pi, 361)
    bx.plot(np.cos(th), np.sin(th), "k-", lw=0.8)
    mu = np.asarray(multipliers)
    if mu.size:
        outside = np.abs(mu) > 1.0
        bx.plot(
            mu[~outside].real, mu[~outside].imag, "o", color="tab:blue", ms=4, label="|mu| <= 1"
        )
        if outside.any():
            bx.plot(
                mu[outside].real, mu[outside].imag, "x", color="tab:red", ms=7, label="|mu| > 1"
            )
        lim = max(1.1, float(np.abs(mu).max()) * 1.1)
        bx.set_xlim(-lim, lim)
        bx.set_ylim(-lim, lim)
        bx.legend(fontsize=8)
    bx.set_aspect("equal")
    bx.set_xlabel("Re(mu)")
    bx.set_ylabel("Im(mu)")
    verdict = {True: "stable", False: "unstable", None: "stability not computed"}[stable]
    bx.set_title(f"Floquet multipliers ({verdict})")
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def simulation_figure(
    t: np.ndarray,
    bearings: np.ndarray,
    poincare: np.ndarray,
    clearances: np.ndarray,
    names: list[str],
    steps_per_revolution: int,
    reference_orbits: Mapping[str, np.ndarray] | None = None,
    title: str = "",
) -> plt.Figure:
    """Time integration: last revolutions' orbits, Poincare section, and |u|/C over time.

    ``bearings`` (n, nb, 4) in m; ``poincare`` (r, nb, 2) in m; optional HBM
    ``reference_orbits`` (Nt, 2) in units of C drawn dashed.
    """
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.5))
    ax, px, tx = axes
    last = min(bearings.shape[0], 5 * steps_per_revolution)
    for i, name in enumerate(names):
        u = bearings[-last:, i, :2] / clearances[i]
        ax.plot(
            u[:, 0],
            u[:, 1],
            lw=1,
            label=f"bearing {name} (last {last // steps_per_revolution} rev)",
        )
        pc = poincare[:, i, :] / clearances[i]
        px.plot(pc[:, 0], pc[:, 1], ".", ms=4, label=f"bearing {name}")
        px.plot(pc[-1, 0], pc[-1, 1], "s", ms=6, mfc="none", color=px.lines[-1].get_color())
        r = np.hypot(bearings[:, i, 0], bearings[:, i, 1]) / clearances[i]
        tx.plot(
            t / (t[steps_per_revolution] - t[0]) if t.size > steps_per_revolution else t,
            r,
            lw=0.8,
            label=f"bearing {name}",
        )
    if reference_orbits:
        for name, orbit in reference_orbits.items():
            closed = np.vstack([orbit, orbit[:1]])
            ax.plot(closed[:, 0], closed[:, 1], "k--", lw=1, label=f"HBM orbit {name}")
    for a in (ax, px):
        _clearance_circle(a)
        a.set_xlabel("u_x / C [-]")
        a.set_ylabel("u_y / C [-]")
        a.legend(fontsize=7)
    _zoom(ax, {"": bearings[-last:, :, :2].reshape(-1, 2) / clearances.max()})
    _zoom(px, {"": poincare.reshape(-1, 2) / clearances.max()})
    ax.set_title("orbits")
    px.set_title("Poincare section (once per revolution)")
    tx.set_xlabel("revolutions [-]")
    tx.set_ylabel("|u| / C [-]")
    tx.set_title("eccentricity over time")
    tx.legend(fontsize=7)
    tx.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    return fig
