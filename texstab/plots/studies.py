"""Figures of stored studies (paper Figs. 4-6), drawn from the HDF5 file alone.

* continuation (Fig. 4): vibration amplitude along each branch, stable segments
  solid and unstable dashed, located bifurcations marked by kind, the
  period-doubled branches born at the flips (thin, labelled with the flip's
  criticality); and the Floquet multipliers at those bifurcations in the
  complex plane;
* bisect-unbalance (Fig. 5): minimum unbalance for a stable orbit vs speed per
  texture, with the vibration amplitude at that boundary in a second panel;
* texture-sweep (Fig. 6): boundary amplitude and threshold vs hr/C per texture;
* grid: amplitude and spectral radius vs the first grid parameter;
* motion-map: the settled motion's kind and amplitude over (speed, unbalance),
  with a bisect-unbalance store's stability boundary (:mod:`texstab.plots.motion_map`);
* with ``texstab criticality`` results: the Poincare sections of the probing runs
  (:mod:`texstab.plots.criticality`), a second figure.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from texstab.store import PointRecord, ResultStore, point_key

MARKERS = {"neimark-sacker": ("D", "Neimark-Sacker"), "flip": ("s", "flip"), "fold": ("^", "fold")}


def _segments(x: np.ndarray, y: np.ndarray, stable: np.ndarray, ax: plt.Axes, color, label):
    """Solid where stable, dashed where unstable: one polyline per run of equal stability."""
    start = 0
    first = True
    for i in range(1, len(x) + 1):
        if i == len(x) or stable[i] != stable[start]:
            stop = min(i + 1, len(x))  # overlap one point so the runs join
            ax.plot(x[start:stop], y[start:stop], "-" if stable[start] else "--", color=color,
                    lw=1.8, label=label if first else None)
            first = False
            start = i


def continuation_figure(
    records: list[PointRecord], title: str, verdicts: dict[str, str] | None = None
) -> plt.Figure:
    """Fig. 4: amplitude along each stored branch (stable solid) and the bifurcation
    multipliers; ``verdicts`` (:func:`criticality_verdicts`) fill the markers."""
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.8), gridspec_kw={"width_ratios": [3, 2]})
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    parameter = "parameter"
    seen: set[str] = set()
    for i, r in enumerate(r for r in records if "parameter" in r.arrays):
        color = colors[i % len(colors)]
        parameter = r.strings.get("parameter", parameter)
        x = np.asarray(r.arrays["parameter"])
        y = np.asarray(r.arrays["orbit_max"])
        stable = np.asarray(r.arrays.get("stable", np.ones(x.size, dtype=bool)))
        _segments(x * _scale(parameter), y, stable, ax, color, r.params.get("texture", r.key))
        for j in range(int(r.scalars.get("n_doubled", 0))):
            _doubled(r, j, ax, color, parameter, seen)
        bif_p = np.asarray(r.arrays.get("bifurcation_parameter", []))
        kinds = [k for k in r.strings.get("bifurcation_kinds", "").split(",") if k]
        mus = r.arrays.get("bifurcation_multipliers")
        for j, (p, kind) in enumerate(zip(bif_p, kinds, strict=True)):
            marker, name = MARKERS.get(kind, ("o", kind))
            yb = np.interp(p, x, y) if x[0] <= x[-1] else np.interp(p, x[::-1], y[::-1])
            key = point_key({"bifurcation": j, "texture": r.params.get("texture", r.key)})
            verdict = (verdicts or {}).get(key, "none") if verdicts else None
            ax.plot(
                p * _scale(parameter),
                yb,
                marker,
                color=color,
                ms=9,
                mfc=_fill(verdict, color),
                mew=2,
                label=name if name not in seen else None,
            )
            seen.add(name)
            if mus is not None:
                mu = np.asarray(mus[j])
                bx.plot(mu.real, mu.imag, marker, color=color, ms=6, mfc="none")
    ax.set_xlabel(_label(parameter))
    ax.set_ylabel("vibration amplitude max |u - u_mean| / C [-]")
    ax.set_title("branch: solid stable, dashed unstable; markers: located bifurcations"
                 + (CRITICALITY_LEGEND if verdicts else ""), fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    th = np.linspace(0, 2 * np.pi, 361)
    bx.plot(np.cos(th), np.sin(th), "k-", lw=0.8)
    bx.set_aspect("equal")
    bx.set_xlim(-1.3, 1.3)
    bx.set_ylim(-1.3, 1.3)
    bx.set_xlabel("Re(mu)")
    bx.set_ylabel("Im(mu)")
    bx.set_title("Floquet multipliers at the bifurcations")
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def _doubled(r: PointRecord, j: int, ax: plt.Axes, color, parameter: str, seen: set[str]):
    """Period-doubled branch ``j`` of a continuation record (thin line, same colour)."""
    pre = f"doubled_{j}_"
    if pre + "parameter" not in r.arrays:
        return  # the switch failed at this flip (reason in flip_criticality)
    x = np.asarray(r.arrays[pre + "parameter"]) * _scale(parameter)
    y = np.asarray(r.arrays[pre + "orbit_max"])
    stable = np.asarray(r.arrays.get(pre + "stable", np.ones(x.size, dtype=bool)))
    crit = r.strings.get(pre + "criticality", "")
    start = 0
    for i in range(1, x.size + 1):
        if i == x.size or stable[i] != stable[start]:
            stop = min(i + 1, x.size)
            ax.plot(x[start:stop], y[start:stop], "-" if stable[start] else "--", color=color,
                    lw=0.9, alpha=0.8)
            start = i
    mid = x.size // 2
    ax.annotate(f"period 2 from {r.scalars.get(pre + 'flip_parameter', np.nan):.0f} ({crit})",
                (x[mid], y[mid]), fontsize=7, color=color, xytext=(4, -4 - 10 * j),
                textcoords="offset points")
    kinds = [k for k in r.strings.get(pre + "bifurcation_kinds", "").split(",") if k]
    for p, kind in zip(np.asarray(r.arrays[pre + "bifurcation_parameter"]), kinds, strict=True):
        marker, name = MARKERS.get(kind, ("o", kind))
        order = np.argsort(x)
        ax.plot(p * _scale(parameter), np.interp(p * _scale(parameter), x[order], y[order]),
                marker, color=color, ms=6, mfc="white", mew=1.5,
                label=name if name not in seen else None)
        seen.add(name)


#: Study results written by ``texstab criticality`` (texstab.studies.criticality).
CRITICALITY_PREFIX = "criticality "
CRITICALITY_LEGEND = "\nfilled: supercritical, open: subcritical, grey: undetermined"


def criticality_verdicts(store: ResultStore) -> dict[str, str]:
    """Boundary key -> stored verdict (``supercritical``, ``subcritical``, ...)."""
    return {
        name[len(CRITICALITY_PREFIX) :]: store.result(name).strings.get("criticality", "")
        for name in store.result_names()
        if name.startswith(CRITICALITY_PREFIX)
    }


def _fill(verdict: str | None, color) -> object:
    """Marker face: filled supercritical, open subcritical, grey otherwise; white when
    the study's boundaries were not classified (``verdict`` None)."""
    if verdict is None:
        return "white"
    return {"supercritical": color, "subcritical": "white"}.get(verdict, "0.75")


def _scale(parameter: str) -> float:
    return 1e6 if parameter == "unbalance" else 1.0


def _label(parameter: str) -> str:
    return {
        "speed": "speed [rad/s]",
        "unbalance": "unbalance [g mm]",
        "texture_amplitude": "texture amplitude hr/C [-]",
        "hr": "texture amplitude hr/C [-]",
    }.get(parameter, parameter)


def threshold_figure(store: ResultStore, title: str) -> plt.Figure:
    """Figs. 5 and 6: threshold unbalance and boundary amplitude vs speed or hr/C."""
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(7, 7.5), sharex=True)
    parameter = "speed"
    verdicts = criticality_verdicts(store)
    for name in store.result_names():
        if not name.startswith("curve "):
            continue
        res = store.result(name)
        parameter = res.strings["parameter"]
        x = np.asarray(res.arrays[parameter])
        label = res.strings["texture"]
        kinds = [k for k in res.strings.get("bifurcations", "").split(",")]
        line = ax.plot(x, np.asarray(res.arrays["threshold_kg_m"]) * 1e6, "o-", label=label)[0]
        bx.plot(x, res.arrays["boundary_orbit_max"], "o-", color=line.get_color(), label=label)
        for xi, yi, kind in zip(
            x, np.asarray(res.arrays["threshold_kg_m"]) * 1e6, kinds, strict=False
        ):
            marker = MARKERS.get(kind, ("o", ""))[0]
            key = point_key({"texture": label, parameter: float(xi)})
            verdict = verdicts.get(key, "none") if verdicts else None
            ax.plot(xi, yi, marker, color=line.get_color(), ms=7,
                    mfc=_fill(verdict, line.get_color()))
    ax.set_ylabel("minimum unbalance for stability [g mm]")
    ax.set_title(
        "markers: bifurcation below the threshold (D Neimark-Sacker, s flip, ^ fold)"
        + (CRITICALITY_LEGEND if verdicts else ""),
        fontsize=9,
    )
    bx.set_ylabel("boundary vibration amplitude / C [-]")
    ax.set_xlabel(_label(parameter))
    bx.set_xlabel(_label(parameter))
    for a in (ax, bx):
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def grid_figure(records: list[PointRecord], title: str) -> plt.Figure:
    """A grid study: amplitude and spectral radius against its first parameter, per group."""
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(7, 7), sharex=True)
    ok = [r for r in records if r.ok]
    if ok:
        first = next(iter(ok[0].params))
        others = [p for p in ok[0].params if p != first]
        groups: dict[str, list[PointRecord]] = {}
        for r in ok:
            groups.setdefault(", ".join(f"{p}={r.params[p]}" for p in others), []).append(r)
        for label, rs in groups.items():
            x = [_numeric(r.params[first]) for r in rs]
            ax.plot(x, [r.scalars.get("orbit_max", np.nan) for r in rs], "o-", label=label or None)
            bx.plot(x, [r.scalars.get("spectral_radius", np.nan) for r in rs], "o-")
        bx.axhline(1.0, color="k", lw=0.8)
        ax.set_xlabel(first)
        bx.set_xlabel(first)
        if any(groups):
            ax.legend(fontsize=7)
    ax.set_ylabel("vibration amplitude max |u - u_mean| / C [-]")
    bx.set_ylabel("spectral radius [-]")
    for a in (ax, bx):
        a.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def _numeric(value) -> float:
    if isinstance(value, int | float):
        return float(value)
    from texstab.config.units import parse_quantity

    for dimension in ("angular_speed", "unbalance", "length", "viscosity", "pressure"):
        try:
            return parse_quantity(value, dimension)
        except ValueError:
            continue
    raise ValueError(f"cannot plot the grid value {value!r} on an axis")


def plot_store(
    path: str | Path, out_dir: str | Path, fmt: str = "png", boundary: str | Path | None = None
) -> list[Path]:
    """Draw the figures of a study file into ``out_dir``; returns the files written.

    ``boundary``: a bisect-unbalance store whose stability boundary a motion map shows.
    """
    path = Path(path)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with ResultStore.open_read(path) as store:
        kind = store.kind
        title = f"{path.stem} ({kind})"
        if kind == "continuation":
            fig = continuation_figure(store.records(), title, criticality_verdicts(store))
        elif kind in ("bisect-unbalance", "texture-sweep"):
            fig = threshold_figure(store, title)
        elif kind == "grid":
            fig = grid_figure(store.records(), title)
        elif kind == "motion-map":
            from texstab.plots.motion_map import boundary_curves, motion_map_figure

            curves = boundary_curves(boundary) if boundary is not None else None
            fig = motion_map_figure(store.records(), title, curves)
        else:
            raise ValueError(f"no figure for study kind {kind!r}")
        if boundary is not None and kind != "motion-map":
            raise ValueError("--boundary is drawn on a motion-map study only")
        evidence = [store.result(n) for n in store.result_names()
                    if n.startswith(CRITICALITY_PREFIX)]
    target = out_dir / f"{path.stem}-{kind}.{fmt}"
    fig.savefig(target, dpi=150)
    plt.close(fig)
    files = [target]
    if any("section_1" in r.arrays or "integration_section_1" in r.arrays for r in evidence):
        from texstab.plots.criticality import sections_figure

        fig = sections_figure(evidence, f"{path.stem}: Poincare sections on the unstable side")
        files.append(out_dir / f"{path.stem}-criticality.{fmt}")
        fig.savefig(files[-1], dpi=150)
        plt.close(fig)
    return files
