"""Run-up / run-down figure: amplitudes versus speed and the waterfall (spectrogram).

Left: per bearing, the orbit amplitude, its synchronous (1x) and sub-synchronous
parts versus speed, the whirl threshold level, the speed where the whirl dies out
(run-up) or appears (run-down) and, when given, the quasi-static stability
threshold speed. Right: the spectrum of the first journal's complex displacement
per window, frequency versus speed, colour the amplitude (log scale), with the
1x line ``f = Omega`` and the half-speed line ``f = Omega / 2`` drawn for reference
(oil whirl sits just below it).
"""

from __future__ import annotations

from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import LogNorm


def runup_figure(
    run: Any, names: tuple[str, ...], title: str, threshold_speed: float | None = None
) -> plt.Figure:
    """The two panels of a ramp (see module docstring).

    ``run`` is a :class:`texstab.system.runup.RunUp` (plots import no solver module:
    only its arrays are read).
    """
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 5), gridspec_kw={"width_ratios": [1, 1.2]})
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for b, name in enumerate(names):
        c = colors[b % len(colors)]
        ax.plot(run.speed, run.amplitude[:, b], "-", color=c, lw=1.8, label=f"{name}: amplitude")
        ax.plot(run.speed, run.synchronous[:, b], "--", color=c, lw=1.2, label=f"{name}: 1x")
        ax.plot(run.speed, run.subsynchronous[:, b], ":", color=c, lw=1.5,
                label=f"{name}: sub-synchronous")
    ax.axhline(run.whirl_threshold, color="0.5", lw=0.8)
    if run.whirl_speed is not None:
        ax.axvline(run.whirl_speed, color="k", lw=1.0,
                   label=f"whirl {'dies out' if run.ramp.rate > 0 else 'appears'}: "
                   f"{run.whirl_speed:.0f} rad/s")
    if threshold_speed is not None:
        ax.axvline(threshold_speed, color="r", lw=1.0, ls="--",
                   label=f"quasi-static threshold: {threshold_speed:.0f} rad/s")
    ax.set_xlabel("speed [rad/s]")
    ax.set_ylabel("journal motion / C [-]")
    ax.set_title(f"ramp {run.ramp.start:g} -> {run.ramp.stop:g} rad/s in {run.ramp.duration:g} s "
                 f"({run.ramp.rate:.3g} rad/s^2)", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    spec = np.maximum(run.spectrogram, 1e-6)
    keep = run.frequencies >= 0.0
    mesh = bx.pcolormesh(run.frequencies[keep], run.speed, spec[:, keep], shading="nearest",
                         norm=LogNorm(vmin=max(spec.max() * 1e-4, 1e-6), vmax=spec.max()))
    fig.colorbar(mesh, ax=bx, label=f"amplitude / C, bearing {names[0]} (forward whirl)")
    w = np.array([run.speed.min(), run.speed.max()])
    bx.plot(w, w, "w--", lw=1.0, label="1x")
    bx.plot(w / 2, w, "w:", lw=1.0, label="0.5x")
    bx.set_xlim(0, 1.5 * w.max())
    bx.set_xlabel("frequency [rad/s]")
    bx.set_ylabel("speed [rad/s]")
    bx.set_title("waterfall (spectrum per window)", fontsize=9)
    bx.legend(fontsize=7, loc="lower right")
    fig.suptitle(title)
    fig.tight_layout()
    return fig
