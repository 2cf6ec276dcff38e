"""Which default film mesh and Floquet sampling meets "threshold within 0.3 % of its mesh
limit, no type change", and at what cost (docs/reproduction.md, "Default mesh").

Reference per case (every Fig. 5 and Fig. 6 threshold): the axial sequence 48 x 12,
48 x 24, 48 x 48 with 128 Floquet exponentials (``axial128*.json``; the axial direction
is the one that moves the threshold, the circumferential one hardly: see the page), with
its observed order ``p = log2((T1 - T2) / (T2 - T3))`` and Richardson estimate
``T3 + (T3 - T2) / (2^p - 1)`` where the differences shrink monotonically with
``0.5 <= p <= 6``; else (or where 48 x 12 was not run with 128 exponentials: the Fig. 6
amplitudes) the finest value with ``|T3 - T2|`` as its uncertainty.  Each
candidate setting found in the result files (``mesh / floquet_samples``, 32 = today's
default sampling) is compared with it case by case: worst and median deviation, the
cases it has, whether the type (flip / Neimark-Sacker) is the reference's, and its cost
per operating point relative to today's default from ``default_cost.json``
(``default_cost.py``).  Reproduce::

    python benchmarks/mesh/default_choice.py
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

from threshold_fit import family, fit_thresholds

HERE = Path(__file__).resolve().parent
FIG5 = [(s, t) for s in (2500.0, 2600.0, 2700.0, 2800.0, 2900.0, 3000.0)
        for t in ("plain", "transverse 0.5", "longitudinal 0.5")]
FIG6 = [(2500.0, f"{k} {a}") for k in ("transverse", "longitudinal")
        for a in ("0.05", "0.1", "0.2", "0.3", "0.4")]
CASES = FIG5 + FIG6
AXIAL = ("48x12", "48x24", "48x48")
REFERENCE_SAMPLES = 128
CRITERION = 0.003
#: Largest distance of 96 x 24 and 192 x 48 (32 exponentials) from the fitted limit at
#: 2500 rad/s (docs/reproduction.md, "Why the threshold moves by steps").
FINE_SPREAD = 0.002


def samples(r: dict) -> int:
    """Floquet exponentials of a case: its override, else the default (= samples, 32)."""
    for o in r.get("overrides", []):
        if o.startswith("solver.floquet_samples="):
            return int(o.split("=")[1])
    return 32


def load_all() -> dict[tuple, dict]:
    """Every finished case of the JSON files here, keyed (speed, texture, mesh, samples)."""
    out: dict[tuple, dict] = {}
    for path in sorted(HERE.glob("*.json")):
        data = json.loads(path.read_text())
        if not isinstance(data, list):
            continue
        for r in data:
            if "threshold" in r and len(r.get("overrides", [])) <= 1 \
                    and all(o.startswith("solver.floquet_samples=")
                            for o in r.get("overrides", [])):
                out.setdefault((r["speed"], r["texture"], r["mesh"], samples(r)), r)
    return out


def reference(results: dict, raw: list[dict], speed: float, texture: str):
    """``(T_limit, (low, high), source)`` of a case in g mm, or None.

    Where the ``4 n x n`` family with 128 exponentials has at least 5 meshes (2500 rad/s,
    the Fig. 5 textures): its fitted ``T0`` and 95 % interval
    (``threshold_fit.fit_thresholds``).  Elsewhere the finest of 192 x 48 and 96 x 24
    with the default sampling, +-0.2 %: the largest distance of those two meshes from the
    fitted ``T0`` at 2500 rad/s (-0.08 to +0.18 %, docs/reproduction.md).
    """
    rows = family(raw, speed, texture, (f"solver.floquet_samples={REFERENCE_SAMPLES}",))
    if len(rows) >= 5:
        f = fit_thresholds([12 / r["n_zeta"] for r in rows],
                           [r["threshold"] * 1e6 for r in rows])
        return f.t0, f.t0_range, f"fit of {len(rows)} meshes, 128 exp."
    for mesh in ("192x48", "96x24"):
        r = results.get((speed, texture, mesh, 32))
        if r is not None:
            t = r["threshold"] * 1e6
            return t, (t * (1 - FINE_SPREAD), t * (1 + FINE_SPREAD)), f"{mesh}, 32 exp."
    return None


JUMP_SETTINGS = (("48x12", 32), ("48x24", 32), ("96x24", 32), ("192x48", 32),
                 ("48x12", 128), ("48x24", 128))


def jumps(results: dict) -> str:
    """|Spectral-radius jump| across the final bracket (minus the smooth trend) for every
    case and the settings of :data:`JUMP_SETTINGS` (``-`` where not run)."""
    head = " | ".join(f"{m} / {n}" for m, n in JUMP_SETTINGS)
    lines = [f"| speed | texture | {head} |", "|---|---|" + "---|" * len(JUMP_SETTINGS)]
    for case in CASES:
        cells = []
        for m, n in JUMP_SETTINGS:
            r = results.get((*case, m, n))
            cells.append("-" if r is None or r.get("jump") is None else f"{abs(r['jump']):.1e}")
        lines.append(f"| {case[0]:.0f} | {case[1]} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def load_raw() -> list[dict]:
    out = []
    for path in sorted(HERE.glob("*.json")):
        data = json.loads(path.read_text())
        if isinstance(data, list):
            out.extend(data)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="*", metavar="SETTING",
                    help="also print the reference per case and the deviation of these "
                         "settings (e.g. 48x12/32 48x24/32)")
    ap.add_argument("--jumps", action="store_true",
                    help="also print the spectral-radius jump at the boundary per case and "
                         "setting")
    args = ap.parse_args()
    results = load_all()
    raw = load_raw()
    if args.jumps:
        print(jumps(results) + "\n")
    refs = {c: ref for c in CASES if (ref := reference(results, raw, *c)) is not None}
    # the type of a case: the one on its finest 4:1 mesh with the default sampling
    kinds = {c: next((r["type"] for m in ("192x48", "96x24", "48x12")
                      if (r := results.get((*c, m, 32)))), None) for c in CASES}
    cost_path = HERE / "default_cost.json"
    cost = ({r["candidate"]: r["ratio"] for r in json.loads(cost_path.read_text())["points"]}
            if cost_path.exists() else {})
    cost["48x12/32"] = 1.0
    if args.cases is not None:
        names = args.cases
        print("| speed | texture | limit (g mm) | its range | from | type | "
              + " | ".join(names) + " |\n|---|---|---|---|---|---|" + "---|" * len(names))
        for (speed, texture), (t_lim, (lo, hi), source) in refs.items():
            devs = []
            for name in names:
                mesh, n = name.split("/")
                r = results.get((speed, texture, mesh, int(n)))
                devs.append("-" if r is None else f"{r['threshold'] * 1e6 / t_lim - 1:+.2%}"
                            + ("" if r["type"] == kinds[speed, texture] else f" ({r['type']})"))
            print(f"| {speed:.0f} | {texture} | {t_lim:.5f} | {lo:.5f}-{hi:.5f} | {source} | "
                  f"{kinds[speed, texture]} | " + " | ".join(devs) + " |")
        print()
    settings = sorted({(k[2], k[3]) for k in results},
                      key=lambda s: (int(s[0].split("x")[0]) * int(s[0].split("x")[1]), s[1]))
    print(f"reference: {len(refs)} of {len(CASES)} Fig. 5 / Fig. 6 cases\n")
    print("| setting (mesh / Floquet exponentials) | cases | worst deviation from the limit "
          "| median | within 0.3 % | same type | cost per point vs 48x12/32 |")
    print("|---|---|---|---|---|---|---|")
    for mesh, n in settings:
        devs, same = [], 0
        for case, (t_lim, _, _) in refs.items():
            r = results.get((*case, mesh, n))
            if r is None:
                continue
            devs.append(r["threshold"] * 1e6 / t_lim - 1)
            same += r["type"] == kinds[case]
        if not devs:
            continue
        worst = max(devs, key=abs)
        inside = sum(abs(d) <= CRITERION for d in devs)
        name = f"{mesh}/{n}"
        ratio = f"{cost[name]:.2f}" if name in cost else "-"
        print(f"| {name} | {len(devs)} | {worst:+.2%} | {statistics.median(devs):+.2%} | "
              f"{inside}/{len(devs)} | {same}/{len(devs)} | {ratio} |")


if __name__ == "__main__":
    main()
