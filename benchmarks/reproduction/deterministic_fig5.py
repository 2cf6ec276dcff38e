"""Fig. 5 thresholds at 2500 rad/s: deterministic textures (16, 32, 64 periods) against the
homogenized ones (transverse and longitudinal, hr = 0.5 C, the reference rotor).

Each case is a threshold search (Illinois on spectral radius - 1, relative tolerance
2e-3) on the built-in reference rotor with the texture on both bearings; results are
appended to ``deterministic_fig5.json`` next to this file as each case finishes (a rerun
skips the finished cases), then printed as the markdown table of docs/reproduction.md:

    nice -n 19 python benchmarks/reproduction/deterministic_fig5.py
"""

from __future__ import annotations

# isort: skip_file
from texstab.process import configure_process

configure_process()  # first, as the command does: one BLAS thread, heap thresholds

import json
import time
from pathlib import Path

from texstab.config import load_config
from texstab.studies.points import ThresholdJob, threshold_search

SPEED = 2500.0
OUT = Path(__file__).with_name("deterministic_fig5.json")
DET = "{{kind: {kind}, amplitude: 0.5, model: deterministic, periods: {k}}}"
HOM = "{{kind: {kind}, amplitude: 0.5}}"
#: (label, texture, mesh override or None), cheapest first
CASES = [
    ("transverse homogenized 48x12", HOM.format(kind="transverse"), None),
    ("transverse homogenized 512x12", HOM.format(kind="transverse"), "{n_theta: 512, n_zeta: 12}"),
    *[(f"transverse deterministic {k}", DET.format(kind="transverse", k=k), None)
      for k in (16, 32, 64)],
    ("longitudinal homogenized 48x12", HOM.format(kind="longitudinal"), None),
    *[(f"longitudinal deterministic {k}", DET.format(kind="longitudinal", k=k), None)
      for k in (16, 32, 64)],
    ("longitudinal homogenized 48x256", HOM.format(kind="longitudinal"),
     "{n_theta: 48, n_zeta: 256}"),
]


def run_case(texture: str, mesh: str | None) -> dict:
    overrides = [f"bearings[*].texture={texture}"]
    if mesh is not None:
        overrides.append(f"bearings[*].mesh={mesh}")
    cfg = load_config(None, overrides)
    job = ThresholdJob(config=cfg, speed=SPEED, bracket=(0.3e-6, 1.5e-6), tolerance=2e-3,
                       method="illinois")
    t0 = time.perf_counter()
    result, solved = threshold_search(job)
    out = {"grid": list(cfg.bearings[0].grid), "seconds": time.perf_counter() - t0,
           "points": len(solved), "converged": bool(result.success)}
    if not result.success:
        out["reason"] = str(result.message)
        return out
    lo, hi = result.bracket
    op = solved[hi]
    out.update(threshold_g_mm=hi * 1e6, low_g_mm=lo * 1e6, amplitude=op.amplitudes.orbit_max,
               type=solved[lo].bifurcation, radius_low=solved[lo].spectral_radius,
               radius_high=op.spectral_radius)
    return out


def main() -> None:
    done = json.loads(OUT.read_text()) if OUT.exists() else {}
    for label, texture, mesh in CASES:
        if label in done:
            continue
        done[label] = run_case(texture, mesh)
        OUT.write_text(json.dumps(done, indent=1))
        print(label, done[label], flush=True)
    print("| texture | film grid | threshold [g mm] | vs homogenized | boundary amplitude "
          "orbit_max | type below | search time [s] |")
    print("|---|---|---|---|---|---|---|")
    for label, _, _ in CASES:
        r = done[label]
        kind = label.split()[0]
        ref = done[f"{kind} homogenized 48x12"].get("threshold_g_mm")
        if not r["converged"]:
            print(f"| {label} | {r['grid'][0]}x{r['grid'][1]} | failed: {r['reason']} | | | | |")
            continue
        rel = f"{100 * (r['threshold_g_mm'] / ref - 1):+.1f} %" if ref else ""
        print(f"| {label} | {r['grid'][0]}x{r['grid'][1]} | {r['threshold_g_mm']:.4f} | {rel} | "
              f"{r['amplitude']:.4f} | {r['type']} | {r['seconds']:.0f} |")


if __name__ == "__main__":
    main()
