"""Campbell diagram: whirl frequencies and log decrements against spin speed."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

WHIRL_STYLE = {"forward": ("tab:red", "^"), "backward": ("tab:blue", "v"), "mixed": ("0.4", "o")}


def campbell_figure(
    speeds: Sequence[float],
    frequencies: Sequence[Sequence[float]],
    whirl: Sequence[Sequence[str]],
    log_dec: Sequence[Sequence[float]],
    title: str = "",
    critical: Sequence[float] = (),
) -> plt.Figure:
    """Two panels: frequency (rad/s) vs speed (rad/s) with the 1x line, and log decrement.

    Each mode is a marker coloured by whirl direction (forward red, backward blue).
    """
    fig, (ax, bx) = plt.subplots(
        2, 1, figsize=(7, 7), sharex=True, gridspec_kw={"height_ratios": [2, 1]}
    )
    speeds = np.asarray(speeds, dtype=float)
    seen: set[str] = set()
    for w, freqs, kinds, decs in zip(speeds, frequencies, whirl, log_dec, strict=True):
        for f, kind, d in zip(freqs, kinds, decs, strict=True):
            color, marker = WHIRL_STYLE[kind]
            label = kind if kind not in seen else None
            seen.add(kind)
            ax.plot(w, f, marker, color=color, ms=4, label=label)
            bx.plot(w, d, marker, color=color, ms=4)
    fmax = max((max(f) for f in frequencies if f), default=1.0)
    top = min(fmax, 1.2 * max(speeds.max(), 1.0)) if speeds.size else fmax
    ax.plot(speeds, speeds, "k--", lw=1, label="1x")
    for c in critical:
        ax.axvline(c, color="0.6", lw=0.8, ls=":")
    ax.set_ylim(0, max(top, fmax) * 1.05)
    ax.set_ylabel("whirl frequency [rad/s]")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(title or "Campbell diagram")
    ax.grid(alpha=0.3)
    bx.axhline(0.0, color="k", lw=0.8)
    bx.set_xlabel("spin speed [rad/s]")
    bx.set_ylabel("log decrement [-]")
    bx.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def save(fig: plt.Figure, path: str | Path) -> Path:
    """Write a figure (format from the suffix) and close it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return path
