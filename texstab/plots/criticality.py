"""The evidence of a boundary's criticality (``texstab criticality`` results): the
Poincare sections of the two probing runs on the unstable side, journal A, in units of
the clearance, with their settled distances from the orbit."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from texstab.store import StudyResult


def sections_figure(results: list[StudyResult], title: str) -> plt.Figure:
    """One panel per boundary with time-integration evidence: both runs' sections."""
    shown = [r for r in results if "section_1" in r.arrays or "integration_section_1" in r.arrays]
    n = max(len(shown), 1)
    cols = min(n, 3)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 4.0 * rows), squeeze=False)
    for ax, r in zip(axes.ravel(), shown, strict=False):
        pre = "" if "section_1" in r.arrays else "integration_"
        fitted = r.strings.get(f"{pre}integration_method") == "normal form of the transient"
        runs = (("o", "transient"), (".", "check run")) if fitted else (
            ("o", "delta"), (".", "4 delta"))
        for i, (style, label) in enumerate(runs):
            if f"{pre}section_{i + 1}" not in r.arrays:
                continue
            sec = np.asarray(r.arrays[f"{pre}section_{i + 1}"])
            keep = sec[-max(sec.shape[0] // 3, 1):]
            ax.plot(sec[:, 0], sec[:, 1], "-", lw=0.3, alpha=0.5)
            if fitted:
                radius = r.scalars.get(f"{pre}fit_radius_settled" if i else
                                       f"{pre}fit_radius_predicted", np.nan)
                text = f"{label}: radius {radius:.3f} C"
            else:
                mu = r.scalars.get(f"{pre}modulus_{i + 1}", np.nan)
                d = r.scalars.get(f"{pre}distance_{i + 1}", np.nan)
                text = f"{label}: |mu| {mu:.3f}, r {d:.3f} C"
            ax.plot(keep[:, 0], keep[:, 1], style, ms=3, label=text)
        ax.plot(*np.asarray(r.arrays[f"{pre}section_1"])[0, :2], "k+", ms=10, label="orbit")
        name = r.name.removeprefix("criticality ")
        ax.set_title(f"{name}\n{r.strings.get('criticality', '')}", fontsize=8)
        ax.set_xlabel("u_x / C (journal A)")
        ax.set_ylabel("u_y / C")
        ax.set_aspect("equal", adjustable="datalim")
        ax.legend(fontsize=6)
        ax.grid(alpha=0.3)
    for ax in axes.ravel()[len(shown):]:
        ax.set_visible(False)
    fig.suptitle(title)
    fig.tight_layout()
    return fig
