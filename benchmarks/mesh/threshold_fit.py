"""Least-squares mesh extrapolation of stability thresholds that move by steps.

The discrete threshold is a step function of the mesh: it jumps whenever a film node
joins or leaves the cavitated set at the boundary orbit, so three meshes refined by 2
give no usable observed order.  Instead, per case (speed, texture), every mesh of the
family ``n_theta = 4 n_zeta`` in the result files (``converged_thresholds.py``) is fitted
by ``T(h) = T0 + C h^p`` with ``h = 12 / n_zeta`` (1 on the 48 x 12 default):

* for each ``p`` on a grid over [0.5, 4], ``T0`` and ``C`` by linear least squares
  (the film's central differences are second order in a full film, the location of the
  cavitation boundary first order: the data, not an assumption, choose);
* ``p_hat`` minimises the residual sum of squares ``S(p)``; the 95 % profile interval of
  ``p`` (within the grid) is where ``S(p) <= S_min (1 + F(1, n-3) / (n-3))``;
* the 95 % interval of ``T0`` is the union over that ``p`` interval of
  ``T0(p) +- t(n-3) se(T0(p))``: it carries both the scatter and the unknown order;
* the residual standard deviation ``s`` (relative to ``T0``) is the discretisation
  "noise" of a single mesh: the size of the steps.

Printed: the fit per case, each mesh's deviation from ``T0`` with its interval, the paper
percentages (the ratio of two textures' thresholds on each mesh, fitted the same
way) with their intervals, and the
spectral-radius jump at the boundary per mesh.  ``--plot`` draws threshold against cells
with the fit and the jump against cells.  Reproduce::

    python benchmarks/mesh/threshold_fit.py --plot docs/figures/mesh-threshold-fit.png
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import stats

HERE = Path(__file__).resolve().parent
FILES = ("converged_thresholds.json", "mesh_family.json", "fig6_thresholds.json",
         "floquet128.json", "floquet128_long.json", "floquet128_trans.json", "fig6_192.json",
         "fig5_192.json", "fig6_192b.json")
#: The paper's percentages: (numerator texture, denominator texture).
PAIRS = (("transverse 0.5", "longitudinal 0.5"), ("longitudinal 0.5", "plain"),
         ("transverse 0.5", "plain"))
#: Grid of trial orders (see the module docstring for the range).
ORDERS = np.round(np.arange(0.5, 4.001, 0.05), 2)


@dataclass(frozen=True)
class Fit:
    """Least-squares fit ``T(h) = T0 + C h^p`` of ``n`` meshes (thresholds in g mm)."""

    n: int
    p: float
    p_range: tuple[float, float]
    t0: float
    t0_range: tuple[float, float]
    c: float
    noise: float  # residual standard deviation / T0

    def smooth(self, h: float) -> float:
        return self.t0 + self.c * h**self.p


def _linear(h: np.ndarray, t: np.ndarray, p: float):
    a = np.column_stack([np.ones_like(h), h**p])
    coef, *_ = np.linalg.lstsq(a, t, rcond=None)
    ssr = float(np.sum((t - a @ coef) ** 2))
    dof = len(t) - 3  # T0, C and p
    cov = ssr / dof * np.linalg.inv(a.T @ a)
    return coef, ssr, float(np.sqrt(cov[0, 0]))


def fit_thresholds(h, t) -> Fit:
    """Fit ``T0 + C h^p`` to thresholds ``t`` on meshes of relative size ``h`` (n >= 5)."""
    h, t = np.asarray(h, float), np.asarray(t, float)
    n = len(t)
    if n < 5:
        raise ValueError(f"need at least 5 meshes for a fit with its interval, got {n}")
    runs = [_linear(h, t, p) for p in ORDERS]
    ssr = np.array([r[1] for r in runs])
    k = int(np.argmin(ssr))
    dof = n - 3
    limit = ssr[k] * (1 + stats.f.ppf(0.95, 1, dof) / dof)
    ok = np.flatnonzero(ssr <= limit)
    tq = stats.t.ppf(0.975, dof)
    lo = min(runs[i][0][0] - tq * runs[i][2] for i in ok)
    hi = max(runs[i][0][0] + tq * runs[i][2] for i in ok)
    t0, c = runs[k][0]
    return Fit(n=n, p=float(ORDERS[k]), p_range=(float(ORDERS[ok.min()]), float(ORDERS[ok.max()])),
               t0=float(t0), t0_range=(float(lo), float(hi)), c=float(c),
               noise=float(np.sqrt(ssr[k] / dof) / t0))


def family(results: list[dict], speed: float, texture: str,
           overrides: tuple[str, ...] = ()) -> list[dict]:
    """Converged cases of the ``4 n_zeta x n_zeta`` family with these solver overrides,
    coarse to fine."""
    rows = []
    for r in results:
        nt, nz = (int(v) for v in r["mesh"].split("x"))
        if (r["speed"], r["texture"]) == (speed, texture) and "threshold" in r \
                and nt == 4 * nz and tuple(r.get("overrides", ())) == tuple(overrides):
            rows.append(r | {"n_zeta": nz})
    return sorted(rows, key=lambda r: r["n_zeta"])


def load(paths) -> list[dict]:
    import json

    out = []
    for p in paths:
        if Path(p).exists():
            out.extend(json.loads(Path(p).read_text()))
    return out


def cases(results: list[dict], minimum: int,
          overrides: tuple[str, ...] = ()) -> dict[tuple[float, str], list[dict]]:
    keys = sorted({(r["speed"], r["texture"]) for r in results})
    out = {}
    for key in keys:
        rows = family(results, *key, overrides)
        if len(rows) >= minimum:
            out[key] = rows
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--inputs", type=Path, nargs="*", default=[HERE / f for f in FILES])
    ap.add_argument("--min-meshes", type=int, default=8,
                    help="fit only cases with at least this many family meshes")
    ap.add_argument("--set", dest="overrides", nargs="*", default=[],
                    help="fit the cases run with these overrides (e.g. "
                         "solver.floquet_samples=128)")
    ap.add_argument("--compare", nargs="*", default=[],
                    help="overrides whose family is also drawn (one string per setting)")
    ap.add_argument("--plot", type=Path, help="write threshold and jump vs cells here")
    args = ap.parse_args()
    results = load(args.inputs)
    chosen = cases(results, args.min_meshes, tuple(args.overrides))
    fits = {}
    print("| speed | texture | meshes | order p (95 %) | T0 (g mm), 95 % | noise s / T0 | "
          "48x12 vs T0 | 96x24 vs T0 | 192x48 vs T0 | types |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for (speed, texture), rows in chosen.items():
        h = np.array([12 / r["n_zeta"] for r in rows])
        t = np.array([r["threshold"] * 1e6 for r in rows])
        f = fit_thresholds(h, t)
        fits[speed, texture] = f
        dev = []
        for m in ("48x12", "96x24", "192x48"):
            r = next((r for r in rows if r["mesh"] == m), None)
            if r is None:
                dev.append("-")
                continue
            v = r["threshold"] * 1e6
            dev.append(f"{v / f.t0 - 1:+.2%} ({v / f.t0_range[1] - 1:+.2%} to "
                       f"{v / f.t0_range[0] - 1:+.2%})")
        types = sorted({r["type"] for r in rows})
        print(f"| {speed:.0f} | {texture} | {f.n} ({rows[0]['mesh']}-{rows[-1]['mesh']}) | "
              f"{f.p:.2f} ({f.p_range[0]:.2f}-{f.p_range[1]:.2f}) | {f.t0:.5f} "
              f"({f.t0_range[0]:.5f}-{f.t0_range[1]:.5f}) | {f.noise:.2%} | "
              + " | ".join(dev) + f" | {', '.join(types)} |")
    print()
    print("| speed | percentage | meshes | fitted limit (95 %) | noise | "
          "48x12, 96x24, 192x48 |")
    print("|---|---|---|---|---|---|")
    for (speed, a), (speed_b, b) in [(ka, kb) for ka in chosen for kb in chosen]:
        if speed_b != speed or (a, b) not in PAIRS:
            continue
        by_mesh = {r["mesh"]: r for r in chosen[speed, b]}
        common = [(r, by_mesh[r["mesh"]]) for r in chosen[speed, a] if r["mesh"] in by_mesh]
        if len(common) < 5:
            continue
        h = np.array([12 / ra["n_zeta"] for ra, _ in common])
        pct = np.array([100 * (ra["threshold"] / rb["threshold"] - 1) for ra, rb in common])
        f = fit_thresholds(h, 100 + pct)  # fitted as a positive quantity, 100 + per cent
        per = {ra["mesh"]: v for (ra, _), v in zip(common, pct, strict=True)}
        print(f"| {speed:.0f} | {a} / {b} - 1 | {len(common)} | {f.t0 - 100:+.2f} % "
              f"({f.t0_range[0] - 100:+.2f} to {f.t0_range[1] - 100:+.2f}) | "
              f"{f.noise * f.t0:.2f} % | "
              + ", ".join(f"{per[m]:+.2f} %" if m in per else "-"
                          for m in ("48x12", "96x24", "192x48")) + " |")
    print()
    print("| speed | texture | |jump| of the spectral radius at the boundary, by mesh |")
    print("|---|---|---|")
    for (speed, texture), rows in chosen.items():
        print(f"| {speed:.0f} | {texture} | " + ", ".join(
            f"{r['mesh']} {abs(r['jump']):.1e}" for r in rows if r.get("jump") is not None)
            + " |")
    if args.plot:
        others = {tuple(c.split()): cases(results, 3, tuple(c.split())) for c in args.compare}
        plot(chosen, fits, args.plot, " ".join(args.overrides) or "default settings", others)


def plot(chosen, fits, path: Path, label: str, others: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = list(fits)
    fig, axes = plt.subplots(2, len(keys), figsize=(4.2 * len(keys), 7.5), squeeze=False)
    for i, key in enumerate(keys):
        rows, f = chosen[key], fits[key]
        nc = np.array([4 * r["n_zeta"] ** 2 for r in rows])
        t = np.array([r["threshold"] * 1e6 for r in rows])
        ax = axes[0, i]
        ax.semilogx(nc, t, "o", label=f"threshold, {label}")
        for j, (setting, other) in enumerate(others.items()):
            if key in other:
                rows_o = other[key]
                ax.semilogx([4 * r["n_zeta"] ** 2 for r in rows_o],
                            [r["threshold"] * 1e6 for r in rows_o], "D", mfc="none",
                            color=f"C{3 + j}", label=f"threshold, {' '.join(setting)}")
                if len(rows_o) >= 5:
                    fo = fit_thresholds([12 / r["n_zeta"] for r in rows_o],
                                        [r["threshold"] * 1e6 for r in rows_o])
                    ho = np.linspace(12 / 96, 12 / rows_o[0]["n_zeta"], 200)
                    ax.semilogx(4 * (12 / ho) ** 2, fo.smooth(ho), "--", color=f"C{3 + j}",
                                label=f"its fit, p = {fo.p:.2f}, T0 = {fo.t0:.4f}")
        hh = np.linspace(12 / max(r["n_zeta"] for r in rows) * 0.5, 12 / rows[0]["n_zeta"], 200)
        ax.semilogx(4 * (12 / hh) ** 2, f.smooth(hh), "-",
                    label=f"T0 + C h^p, p = {f.p:.2f}, T0 = {f.t0:.4f}")
        ax.axhspan(*f.t0_range, color="C2", alpha=0.2, label="T0, 95 %")
        ax.axhline(f.t0, color="C2", lw=1)
        ax.set_title(f"{key[0]:.0f} rad/s, {key[1]}")
        ax.set_xlabel("film cells per bearing")
        ax.set_ylabel("threshold [g mm]")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
        ax = axes[1, i]
        for j, (setting, series) in enumerate([(label, rows)] + [
                (" ".join(k), o[key]) for k, o in others.items() if key in o]):
            jumps = [(4 * r["n_zeta"] ** 2, abs(r["jump"])) for r in series
                     if r.get("jump") is not None]
            if jumps:
                ax.loglog([v[0] for v in jumps], [v[1] for v in jumps], "s" if j == 0 else "D",
                          mfc=None if j == 0 else "none", color="C0" if j == 0 else f"C{2 + j}",
                          label=setting)
        ax.legend(fontsize=7)
        ax.set_xlabel("film cells per bearing")
        ax.set_ylabel("|spectral-radius jump| at the boundary")
        ax.grid(alpha=0.3, which="both")
    fig.suptitle("Stability threshold vs film mesh (4 n_zeta x n_zeta), reference rotor")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    main()
