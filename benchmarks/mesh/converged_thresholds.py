"""Stability thresholds of the Fig. 5 / Fig. 6 studies on film-mesh sequences.

For each speed, texture and film mesh (reference rotor, default solver settings): the
minimum unbalance for a stable orbit (dichotomy to ``--tolerance``), the boundary
amplitude, the bifurcation type and dominant multiplier just below the threshold, and
the spectral-radius jump across the final bracket, i.e. the change of the spectral radius
over the bracket minus what the smooth trend predicts for that width.  The trend is the
chord of the spectral radius between the outermost points the search solved on either
side when both lie 0.3-5 % from the threshold, else between two extra points at +-2 %.

Textures are written ``plain``, ``transverse 0.3``, ``longitudinal 0.5`` (hr / C); meshes
``n_theta x n_zeta`` (``48x12``).  A case on a mesh starts its bracket at
``(0.995, 1.010) x`` the threshold of the finest coarser mesh already done for the same
speed and texture, and Newton from that case's boundary orbit; without one, from a
neighbouring speed or amplitude (see :func:`start`).  Meshes are run coarse to fine.

Results go to a JSON file (``--output``) as each case finishes; a rerun skips the
finished cases, so an interrupted study loses nothing finished.  The tables, the observed
order and Richardson estimate of the 2:1 sequences are printed by ``--report`` (one row
per speed and texture with ``--compact``), the
least-squares fit over many meshes by ``benchmarks/mesh/threshold_fit.py``.  Reproduce
(docs/reproduction.md, "Mesh convergence")::

    nice -n 19 python benchmarks/mesh/converged_thresholds.py --speeds 2500 3000
    python benchmarks/mesh/converged_thresholds.py --speeds 2500 3000 --report
"""

from __future__ import annotations

# isort: skip_file
import texstab  # noqa: F401  (first: single-threaded BLAS before numpy loads)

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

from texstab.config import load_config
from texstab.studies.points import ThresholdJob, threshold_search
from texstab.system.model import RotorBearingSystem
from texstab.system.operating_point import solve_operating_point

HERE = Path(__file__).resolve().parent
FIG5_TEXTURES = ("plain", "transverse 0.5", "longitudinal 0.5")
MESHES = ("48x12", "96x24", "192x48")
#: Half-width of the chord that gives the smooth trend when the search did not solve one.
TREND = 0.02


def texture_spec(texture: str) -> str:
    """``'plain'`` or ``'<kind> <hr/C>'`` -> the YAML flow mapping of the texture."""
    if texture == "plain":
        return "{kind: smooth}"
    kind, amplitude = texture.split()
    if float(amplitude) == 0.0:
        return "{kind: smooth}"
    return f"{{kind: {kind}, amplitude: {float(amplitude)}}}"


def cells(mesh: str) -> int:
    nt, nz = (int(v) for v in mesh.split("x"))
    return nt * nz


def config(texture: str, mesh: str, overrides: tuple[str, ...] = ()):
    nt, nz = (int(v) for v in mesh.split("x"))
    return load_config(
        None,
        [f"bearings[*].texture={texture_spec(texture)}",
         f"bearings[*].mesh={{n_theta: {nt}, n_zeta: {nz}}}", *overrides],
    )


def one_case(speed: float, texture: str, mesh: str, bracket, tolerance: float,
             warm=None, overrides: tuple[str, ...] = ()) -> dict:
    """Threshold, amplitude, type and spectral-radius jump of one case (SI units)."""
    t0 = time.perf_counter()
    cfg = config(texture, mesh, overrides)
    job = ThresholdJob(config=cfg, speed=speed, bracket=tuple(bracket), tolerance=tolerance,
                       method="dichotomy",
                       warm=None if warm is None else np.asarray(warm, dtype=float))
    result, solved = threshold_search(job)
    out = {"speed": speed, "texture": texture, "mesh": mesh,
           "points": {f"{u:.9e}": (op.spectral_radius if op.success else None)
                      for u, op in sorted(solved.items())}}
    if overrides:
        out["overrides"] = list(overrides)
    if not result.success:
        out.update(failure=str(result.message), wall_s=time.perf_counter() - t0)
        return out
    lo, hi = result.bracket
    system = RotorBearingSystem.from_config(cfg)
    ok = {u: op.spectral_radius for u, op in solved.items() if op.success}
    below = [u for u in ok if 1 - 0.05 <= u / hi <= 1 - 0.003]
    above = [u for u in ok if 1 + 0.003 <= u / hi <= 1 + 0.05]
    if below and above:
        ends = (min(below), max(above))
        trend = [ok[ends[0]], ok[ends[1]]]
    else:
        ends = (hi * (1 - TREND), hi * (1 + TREND))
        trend = []
        for u in ends:
            op = solve_operating_point(system, speed, u, initial=solved[hi].harmonics)
            trend.append(op.spectral_radius if op.success else None)
    slope = jump = None
    if None not in trend:
        slope = (trend[1] - trend[0]) / (ends[1] - ends[0])
        jump = (ok[hi] - ok[lo]) - slope * (hi - lo)
    mult = np.asarray(solved[lo].multipliers)
    lead = complex(mult[np.argmax(np.abs(mult))]) if mult.size else None
    out.update(
        threshold=hi, bracket=[lo, hi], amplitude=solved[hi].amplitudes.orbit_max,
        type=solved[lo].bifurcation, rho_below=ok[lo], rho_above=ok[hi],
        rho_trend=trend, trend_ends=list(ends), slope=slope, jump=jump,
        multiplier_deg=None if lead is None else math.degrees(abs(np.angle(lead))),
        warm=solved[hi].harmonics[:, system.nl_dofs].tolist(),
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


def load(paths) -> list[dict]:
    """All results of the given JSON files (missing files are empty)."""
    out = []
    for p in paths:
        if Path(p).exists():
            out.extend(json.loads(Path(p).read_text()))
    return out


def find(results: list[dict], speed: float, texture: str, mesh: str,
         overrides: tuple[str, ...] = ()) -> dict | None:
    """The case of ``speed``, ``texture`` and ``mesh`` run with exactly ``overrides``."""
    for r in results:
        if (r["speed"], r["texture"], r["mesh"]) == (speed, texture, mesh) \
                and r.get("overrides", []) == list(overrides):
            return r
    return None


def report(results: list[dict], speeds, textures, meshes, overrides=()) -> str:
    lines = ["| speed | texture | mesh | threshold (g mm) | amplitude (C) | type (angle) | "
             "rho below / above | jump / trend over the bracket | wall (s) |",
             "|---|---|---|---|---|---|---|---|---|"]
    summary = ["", "| speed | texture | thresholds (g mm) | observed order | Richardson (g mm) | "
               "finest vs Richardson | types |", "|---|---|---|---|---|---|---|"]
    for speed in speeds:
        for texture in textures:
            rows = [r for m in meshes if (r := find(results, speed, texture, m, overrides))]
            for r in rows:
                if "threshold" not in r:
                    lines.append(f"| {speed:.0f} | {texture} | {r['mesh']} | failed: "
                                 f"{r['failure']} | | | | | {r['wall_s']:.0f} |")
                    continue
                lo, hi = r["bracket"]
                ratio = ("" if r["jump"] is None or r["slope"] == 0 else
                         f"{r['jump']:+.2e} / {r['slope'] * (hi - lo):+.2e}")
                angle = ("" if r.get("multiplier_deg") is None
                         else f" ({r['multiplier_deg']:.0f} deg)")
                lines.append(
                    f"| {speed:.0f} | {texture} | {r['mesh']} | {hi * 1e6:.5f} | "
                    f"{r['amplitude']:.4f} | {r['type']}{angle} | {r['rho_below']:.5f} / "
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


def start(results: list[dict], speed: float, texture: str, mesh: str,
          overrides: tuple[str, ...] = ()) -> tuple[tuple[float, float], list | None]:
    """Starting bracket (kg m) and Newton start of a case from the finished ones.

    From the finest coarser mesh of the same speed and texture: ``(0.995, 1.010) x`` its
    threshold (neighbouring meshes differ by -0.3 to +0.6 %) and its boundary orbit.
    Else from the same mesh at the nearest other speed, scaled by ``(speed' / speed)^2``
    (the Fig. 5 thresholds fall about so), ``x (0.97, 1.03)``; else from the nearest
    amplitude of the same texture kind on the same mesh, ``x (0.95, 1.05)``; else
    0.3-1.5 g mm.  The search widens a bracket that misses the threshold.
    """
    done = [r for r in results if "threshold" in r and r.get("overrides", []) == list(overrides)]
    coarser = [r for r in done if (r["speed"], r["texture"]) == (speed, texture)
               and cells(r["mesh"]) < cells(mesh)]
    if coarser:
        prev = max(coarser, key=lambda r: cells(r["mesh"]))
        return (0.995 * prev["threshold"], 1.010 * prev["threshold"]), prev.get("warm")
    speeds = [r for r in done if (r["texture"], r["mesh"]) == (texture, mesh)]
    if speeds:
        prev = min(speeds, key=lambda r: abs(r["speed"] - speed))
        t = prev["threshold"] * (prev["speed"] / speed) ** 2
        return (0.97 * t, 1.03 * t), None
    kind = texture.split()[0]
    level = 0.0 if kind == "plain" else float(texture.split()[1])
    same = [r for r in done if (r["speed"], r["mesh"]) == (speed, mesh)
            and r["texture"].split()[0] in (kind, "plain")]
    if same:
        def amplitude(r):
            return 0.0 if r["texture"] == "plain" else float(r["texture"].split()[1])
        prev = min(same, key=lambda r: abs(amplitude(r) - level))
        return (0.95 * prev["threshold"], 1.05 * prev["threshold"]), None
    return (0.3e-6, 1.5e-6), None


def compact(results: list[dict], speeds, textures, meshes, overrides=()) -> str:
    """One row per speed and texture: thresholds, amplitudes and types on each mesh, the
    change from the first mesh to each other one; then the texture percentages."""
    head = " / ".join(meshes)
    lines = [f"| speed | texture | threshold (g mm), {head} | change from {meshes[0]} | "
             f"amplitude (C) | type (angle of the critical multiplier) |",
             "|---|---|---|---|---|---|"]
    for speed in speeds:
        for texture in textures:
            rows = [find(results, speed, texture, m, overrides) for m in meshes]
            if not any(r and "threshold" in r for r in rows):
                continue
            t = [r["threshold"] * 1e6 if r and "threshold" in r else None for r in rows]
            a = [f"{r['amplitude']:.4f}" if r and "threshold" in r else "-" for r in rows]
            names = [r["type"] for r in rows if r and "threshold" in r]
            deg = [f"{r['multiplier_deg']:.0f}" for r in rows
                   if r and r.get("multiplier_deg") is not None]
            ty = [" / ".join(dict.fromkeys(names)) + (f" ({', '.join(deg)} deg)" if deg else "")]
            change = [f"{v / t[0] - 1:+.2%}" for v in t[1:] if v is not None and t[0]]
            lines.append(f"| {speed:.0f} | {texture} | "
                         + " / ".join("-" if v is None else f"{v:.5f}" for v in t)
                         + f" | {', '.join(change) or '-'} | {' / '.join(a)} | "
                         + ty[0] + " |")
    pairs = [(a, b) for a, b in (("transverse 0.5", "longitudinal 0.5"),
                                 ("longitudinal 0.5", "plain"), ("transverse 0.5", "plain"))
             if a in textures and b in textures]
    if pairs:
        lines += ["", "| speed | " + " | ".join(f"{a} / {b} - 1, {head}" for a, b in pairs)
                  + " |", "|---|" + "---|" * len(pairs)]
        for speed in speeds:
            cells_ = []
            for a, b in pairs:
                vals = []
                for m in meshes:
                    ra = find(results, speed, a, m, overrides)
                    rb = find(results, speed, b, m, overrides)
                    vals.append(f"{ra['threshold'] / rb['threshold'] - 1:+.2%}"
                                if ra and rb and "threshold" in ra and "threshold" in rb
                                else "-")
                cells_.append(" / ".join(vals))
            lines.append(f"| {speed:.0f} | " + " | ".join(cells_) + " |")
    return "\n".join(lines)


def run(results: list[dict], output: Path, speeds, textures, meshes, tolerance: float,
        overrides: tuple[str, ...] = ()) -> None:
    """Run the missing cases coarse mesh first, saving ``output`` after each one."""
    mine = load([output])
    for mesh in sorted(meshes, key=cells):
        for speed in speeds:
            for texture in textures:
                key = (speed, texture, mesh)
                if any((r["speed"], r["texture"], r["mesh"]) == key
                       and r.get("overrides", []) == list(overrides) for r in results):
                    continue
                bracket, warm = start(results, speed, texture, mesh, overrides)
                r = one_case(speed, texture, mesh, bracket, tolerance, warm, overrides)
                results.append(r)
                mine.append(r)
                output.write_text(json.dumps(mine, indent=1))
                print(f"{speed:.0f} rad/s, {texture}, {mesh}: "
                      + (f"{r['threshold'] * 1e6:.5f} g mm, {r['type']}, "
                         f"jump {r['jump']}, {r['evaluations']} solves, {r['wall_s']:.0f} s"
                         if "threshold" in r else f"failed: {r['failure']}"), flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speeds", type=float, nargs="+", default=[2500.0])
    ap.add_argument("--meshes", nargs="+", default=list(MESHES))
    ap.add_argument("--textures", nargs="+", default=list(FIG5_TEXTURES),
                    help="'plain' or '<transverse|longitudinal> <hr/C>' (quote each)")
    ap.add_argument("--tolerance", type=float, default=2e-4,
                    help="relative width of the final threshold bracket")
    ap.add_argument("--set", dest="overrides", nargs="*", default=[],
                    help="extra configuration overrides (recorded with the case)")
    ap.add_argument("--output", type=Path, default=HERE / "converged_thresholds.json")
    ap.add_argument("--inputs", type=Path, nargs="*", default=[],
                    help="further result files whose cases are reused (brackets) and reported")
    ap.add_argument("--report", action="store_true", help="only print the tables")
    ap.add_argument("--compact", action="store_true",
                    help="print one row per speed and texture instead (with --report)")
    args = ap.parse_args()
    results = load([args.output, *args.inputs])
    if not args.report:
        run(results, args.output, args.speeds, args.textures, args.meshes, args.tolerance,
            tuple(args.overrides))
    table = compact if args.compact else report
    print(table(results, args.speeds, args.textures, args.meshes, tuple(args.overrides)))


if __name__ == "__main__":
    main()
