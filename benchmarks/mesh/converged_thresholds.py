"""Fig. 5 stability thresholds on a film-mesh sequence: observed order and Richardson estimate.

For each speed and texture (plain, transverse hr = 0.5 C, longitudinal hr = 0.5 C) of the
Fig. 5 study (reference rotor), on the meshes 48 x 12, 96 x 24, 192 x 48 (both
directions refined by 2): the minimum unbalance for a stable orbit (dichotomy to
``--tolerance``), the boundary amplitude, the bifurcation type just below the threshold,
and the spectral-radius jump across the final bracket, i.e. the change of the spectral
radius over the bracket minus what the smooth trend (the chord over +-2 % of the threshold)
predicts for that width.  Then, per case, the observed order
``p = log2((T1 - T2) / (T2 - T3))`` and the Richardson estimate
``T3 + (T3 - T2) / (2^p - 1)`` (none when the differences change sign or grow: not in
the asymptotic range).

Results go to a JSON file as each case finishes; a rerun skips the finished cases, so an
interrupted study loses nothing finished.  Reproduce (docs/reproduction.md)::

    nice -n 19 python benchmarks/mesh/converged_thresholds.py --speeds 2500
    python benchmarks/mesh/converged_thresholds.py --speeds 2500 --report

(``--meshes`` selects a subset, e.g. ``--meshes 48x12 96x24``.)
"""

from __future__ import annotations

# isort: skip_file
import texstab  # noqa: F401  (first: single-threaded BLAS before numpy loads)

import argparse
import json
import math
import time
from pathlib import Path

from texstab.config import load_config
from texstab.studies.points import ThresholdJob, threshold_search
from texstab.system.model import RotorBearingSystem
from texstab.system.operating_point import solve_operating_point

HERE = Path(__file__).resolve().parent
TEXTURES = {
    "plain": "{kind: smooth}",
    "transverse 0.5": "{kind: transverse, amplitude: 0.5}",
    "longitudinal 0.5": "{kind: longitudinal, amplitude: 0.5}",
}
MESHES = ("48x12", "96x24", "192x48")
#: Half-width of the chord that gives the smooth trend of the spectral radius.
TREND = 0.02


def config(texture: str, mesh: str):
    nt, nz = (int(v) for v in mesh.split("x"))
    return load_config(
        None,
        [f"bearings[*].texture={TEXTURES[texture]}",
         f"bearings[*].mesh={{n_theta: {nt}, n_zeta: {nz}}}"],
    )


def one_case(speed: float, texture: str, mesh: str, bracket, tolerance: float) -> dict:
    """Threshold, amplitude, type and spectral-radius jump of one case (SI units)."""
    t0 = time.perf_counter()
    cfg = config(texture, mesh)
    job = ThresholdJob(config=cfg, speed=speed, bracket=tuple(bracket), tolerance=tolerance,
                       method="dichotomy")
    result, solved = threshold_search(job)
    out = {"speed": speed, "texture": texture, "mesh": mesh,
           "points": {f"{u:.9e}": (op.spectral_radius if op.ok else None)
                      for u, op in sorted(solved.items())}}
    if not result.converged:
        out.update(failure=str(result.reason), wall_s=time.perf_counter() - t0)
        return out
    lo, hi = result.bracket
    system = RotorBearingSystem.from_config(cfg)
    trend = {}
    for side, factor in (("below", 1 - TREND), ("above", 1 + TREND)):
        op = solve_operating_point(system, speed, hi * factor, initial=solved[hi].harmonics)
        trend[side] = op.spectral_radius if op.ok else None
    rho_lo, rho_hi = solved[lo].spectral_radius, solved[hi].spectral_radius
    slope = None
    jump = None
    if trend["below"] is not None and trend["above"] is not None:
        slope = (trend["above"] - trend["below"]) / (2 * TREND * hi)
        jump = (rho_hi - rho_lo) - slope * (hi - lo)
    out.update(
        threshold=hi, bracket=[lo, hi], amplitude=solved[hi].amplitudes["orbit_max"],
        type=solved[lo].critical_type, rho_below=rho_lo, rho_above=rho_hi,
        rho_trend=[trend["below"], trend["above"]], slope=slope, jump=jump,
        evaluations=len(solved), wall_s=time.perf_counter() - t0,
    )
    return out


def richardson(values: list[float]) -> tuple[float | None, float | None]:
    """Observed order and extrapolated value from three values on meshes refined by 2."""
    t1, t2, t3 = values
    d1, d2 = t1 - t2, t2 - t3
    if d1 == 0 or d2 == 0 or (d1 > 0) != (d2 > 0):
        return None, None
    p = math.log2(d1 / d2)
    if p <= 0:  # the differences do not shrink: no extrapolation
        return p, None
    return p, t3 - d2 / (2**p - 1)


def report(results: list[dict], speeds, meshes) -> str:
    lines = ["| speed | texture | mesh | threshold (g mm) | amplitude (C) | type | "
             "rho below / above | jump / trend over the bracket | wall (s) |",
             "|---|---|---|---|---|---|---|---|---|"]
    summary = ["", "| speed | texture | thresholds (g mm) | observed order | Richardson (g mm) | "
               "finest vs Richardson | types |", "|---|---|---|---|---|---|---|"]
    for speed in speeds:
        for texture in TEXTURES:
            rows = [r for m in meshes for r in results
                    if r["speed"] == speed and r["texture"] == texture and r["mesh"] == m]
            for r in rows:
                if "threshold" not in r:
                    lines.append(f"| {speed:.0f} | {texture} | {r['mesh']} | failed: "
                                 f"{r['failure']} | | | | | {r['wall_s']:.0f} |")
                    continue
                lo, hi = r["bracket"]
                ratio = ("" if r["jump"] is None or r["slope"] == 0 else
                         f"{r['jump']:+.2e} / {r['slope'] * (hi - lo):+.2e}")
                lines.append(
                    f"| {speed:.0f} | {texture} | {r['mesh']} | {hi * 1e6:.5f} | "
                    f"{r['amplitude']:.4f} | {r['type']} | {r['rho_below']:.5f} / "
                    f"{r['rho_above']:.5f} | {ratio} | {r['wall_s']:.0f} |")
            ok = [r for r in rows if "threshold" in r]
            if len(ok) == 3 and len(meshes) == 3:
                t = [r["threshold"] * 1e6 for r in ok]
                p, ext = richardson(t)
                types = ", ".join(r["type"] for r in ok)
                values = ", ".join(f"{v:.5f}" for v in t)
                if p is None:
                    summary.append(f"| {speed:.0f} | {texture} | {values} | not monotone | - | - "
                                   f"| {types} |")
                elif ext is None:
                    summary.append(f"| {speed:.0f} | {texture} | {values} | {p:.2f} (differences "
                                   f"grow) | - | - | {types} |")
                else:
                    summary.append(
                        f"| {speed:.0f} | {texture} | {values} | {p:.2f} | {ext:.5f} | "
                        f"{t[-1] / ext - 1:+.2%} | {types} |")
    return "\n".join(lines + summary)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speeds", type=float, nargs="+", default=[2500.0])
    ap.add_argument("--meshes", nargs="+", default=list(MESHES))
    ap.add_argument("--textures", nargs="+", default=list(TEXTURES), choices=list(TEXTURES))
    ap.add_argument("--tolerance", type=float, default=2e-4,
                    help="relative width of the final threshold bracket")
    ap.add_argument("--output", type=Path, default=HERE / "converged_thresholds.json")
    ap.add_argument("--report", action="store_true", help="only print the tables")
    args = ap.parse_args()
    results = json.loads(args.output.read_text()) if args.output.exists() else []
    done = {(r["speed"], r["texture"], r["mesh"]) for r in results}
    if not args.report:
        for speed in args.speeds:
            for texture in args.textures:
                previous = None
                for mesh in args.meshes:
                    key = (speed, texture, mesh)
                    found = [r for r in results if (r["speed"], r["texture"], r["mesh"]) == key]
                    if found:
                        previous = found[0].get("threshold", previous)
                        continue
                    bracket = ((0.97 * previous, 1.03 * previous) if previous
                               else (0.3e-6, 1.5e-6))
                    r = one_case(speed, texture, mesh, bracket, args.tolerance)
                    results.append(r)
                    done.add(key)
                    args.output.write_text(json.dumps(results, indent=1))
                    previous = r.get("threshold", previous)
                    print(f"{speed:.0f} rad/s, {texture}, {mesh}: "
                          + (f"{r['threshold'] * 1e6:.5f} g mm, {r['type']}, "
                             f"jump {r['jump']}, {r['wall_s']:.0f} s" if "threshold" in r
                             else f"failed: {r['failure']}"), flush=True)
    print(report(results, args.speeds, args.meshes))


if __name__ == "__main__":
    main()
