"""Motion map (``motion-map`` studies): the settled motion over the (speed, unbalance) plane.

One panel per texture: each point's marker tells the motion's kind (periodic,
period-2, other period-k, quasi-periodic, unclassified, wall contact), its colour
the vibration amplitude ``orbit_max`` (units of C); the harmonic-balance stability
boundary of a ``bisect-unbalance`` store of the same rotor (its ``curve <texture>``
results), when given, is drawn on it: below that line the synchronous orbit is
unstable.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from texstab.store import PointRecord, ResultStore

#: marker and label per motion kind (``period-k`` beyond 2 share one marker).
KIND_MARKERS = {
    "periodic": ("o", "periodic (1 x)"),
    "period-2": ("s", "period 2"),
    "period-k": ("p", "period k > 2"),
    "quasi-periodic": ("D", "quasi-periodic"),
    "unclassified": ("*", "unclassified / chaotic"),
    "contact": ("X", "wall contact"),
}


def _marker(kind: str) -> tuple[str, str]:
    if kind.startswith("period-") and kind != "period-2":
        return KIND_MARKERS["period-k"]
    return KIND_MARKERS.get(kind, ("o", kind))


def boundary_curves(path: str | Path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Texture -> (speeds rad/s, threshold kg m) of a bisect-unbalance store."""
    with ResultStore.open_read(path) as store:
        if store.kind != "bisect-unbalance":
            raise ValueError(f"{path}: the boundary comes from a bisect-unbalance study, "
                             f"not a {store.kind} study")
        out = {}
        for name in store.result_names():
            if name.startswith("curve "):
                res = store.result(name)
                out[res.strings["texture"]] = (np.asarray(res.arrays["speed"]),
                                               np.asarray(res.arrays["threshold_kg_m"]))
        return out


def motion_map_figure(
    records: list[PointRecord],
    title: str,
    boundaries: dict[str, tuple[np.ndarray, np.ndarray]] | None = None,
) -> plt.Figure:
    """The motion map of each texture (see the module docstring)."""
    textures = list(dict.fromkeys(str(r.params.get("texture")) for r in records))
    fig, axes = plt.subplots(1, max(len(textures), 1), figsize=(5.5 * max(len(textures), 1), 4.8),
                             squeeze=False)
    ok = [r for r in records if r.ok]
    amp = np.array([r.scalars.get("orbit_max", 0.0) for r in ok])
    norm = plt.Normalize(0.0, float(amp.max()) if amp.size and amp.max() > 0 else 1.0)
    cmap = plt.get_cmap("viridis")
    for ax, texture in zip(axes[0], textures, strict=False):
        seen: set[str] = set()
        for r in records:
            if str(r.params.get("texture")) != texture:
                continue
            x, y = float(r.params["speed"]), float(r.params["unbalance"]) * 1e6
            if not r.ok:
                ax.plot(x, y, "x", color="red", ms=8,
                        label="failed" if "failed" not in seen else None)
                seen.add("failed")
                continue
            marker, label = _marker(r.strings.get("motion", ""))
            ax.plot(x, y, marker, ms=10, mec="k",
                    color=cmap(norm(r.scalars.get("orbit_max", 0.0))),
                    label=label if label not in seen else None)
            seen.add(label)
        if boundaries and texture in boundaries:
            s, u = boundaries[texture]
            ax.plot(s, u * 1e6, "k-", lw=1.5, label="HBM stability boundary")
        ax.set_xlabel("speed [rad/s]")
        ax.set_ylabel("unbalance [g mm]")
        ax.set_title(texture, fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap=cmap), ax=axes[0].tolist(),
                 label="vibration amplitude max |u - u_mean| / C [-]")
    fig.suptitle(title)
    return fig
