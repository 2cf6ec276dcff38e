"""Criticality of all Fig. 5 boundaries on 2 workers, as a ratio to the Fig. 5 study itself.

Runs ``studies/paper-fig5.yaml`` (3 textures x 6 speeds, 18 threshold searches) on 2
workers (the baseline, same process), then ``run_criticality`` on its store on 2
workers: wall times, their ratio (target <= 5), and the verdicts with the
revolutions integrated and the evidence.

    python benchmarks/studies/bench_criticality.py [--store FIG5.h5] [--cpu]

``--store`` classifies an existing Fig. 5 store (a copy of it) instead of running the
study (no ratio is printed then).  ``--cpu`` runs both in this process on one worker
and compares their CPU times (``time.process_time``): the measure that a shared
machine does not distort (the wall time on 2 workers is about half of it when the 18
boundaries balance).
"""

from __future__ import annotations

# isort: skip_file
from texstab.process import configure_process

configure_process()  # first, as the command does: one BLAS thread, heap thresholds

import argparse
import os
import shutil
import statistics
import tempfile
import time
from pathlib import Path

from texstab.config import load_config
from texstab.studies.criticality import run_criticality
from texstab.studies.runner import run_study

ROOT = Path(__file__).resolve().parents[2]


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--store", default=None)
    parser.add_argument("--keep", default=None, help="copy the classified store here")
    parser.add_argument("--study-repeats", type=int, default=3,
                        help="runs of the Fig. 5 study (median: its wall time swings 2 x "
                        "from run to run on a shared machine)")
    parser.add_argument("--cpu", action="store_true",
                        help="both on one worker in this process: CPU times and their ratio")
    args = parser.parse_args()
    workers = 1 if args.cpu else 2
    clock = time.process_time if args.cpu else time.perf_counter
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "fig5.h5"
        study_s = None
        if args.store:
            shutil.copy(args.store, path)
        else:
            yaml = ROOT / "studies" / "paper-fig5.yaml"
            runs = []
            for k in range(max(1, args.study_repeats)):
                out = path if k == 0 else Path(tmp) / f"fig5-{k}.h5"
                t0 = clock()
                run_study(load_config(yaml), yaml.read_text(), out, workers=workers, quiet=True)
                runs.append(clock() - t0)
            study_s = statistics.median(runs)
            print("Fig. 5 study runs [s]: " + ", ".join(f"{r:.1f}" for r in runs))
        load = os.getloadavg()[0]
        t0 = clock()
        results = run_criticality(path, workers=workers, backend="serial" if args.cpu else "loky")
        crit_s = clock() - t0
        load = (load + os.getloadavg()[0]) / 2
        if args.keep:
            shutil.copy(path, args.keep)
    print("| boundary | kind | verdict | evidence | revolutions | wall [s] |")
    print("|---|---|---|---|---|---|")
    for key, r in sorted(results.items()):
        s, sc = r.strings, r.scalars
        if "fit_coefficient" in sc or "integration_fit_coefficient" in sc:
            pre = "" if "fit_coefficient" in sc else "integration_"
            ev = (f"fit ({s.get(pre + 'integration_method', '')}): |mu| "
                  f"{sc.get(pre + 'fit_multiplier_modulus', 0):.4f} (Floquet "
                  f"{sc.get(pre + 'modulus_1', 0):.4f}) at "
                  f"{sc.get(pre + 'fit_multiplier_angle_deg', 0):.1f} deg, coefficient "
                  f"{sc.get(pre + 'fit_coefficient', 0):.3g}, radius predicted "
                  f"{sc.get(pre + 'fit_radius_predicted', float('nan')):.4f} / final "
                  f"{sc.get(pre + 'fit_radius', float('nan')):.4f} / settled "
                  f"{sc.get(pre + 'fit_radius_settled', float('nan')):.4f} C")
            if s.get(pre + "integration_method") == "settled runs":
                ev += (f"; settled runs r {sc.get(pre + 'distance_1', 0):.4f}/"
                       f"{sc.get(pre + 'distance_2', 0):.4f} C, ratio "
                       f"{sc.get(pre + 'ratio', 0):.2f}")
        elif s.get("kind") == "flip":
            ev = (f"doubled branch towards {sc.get('doubled_direction', 0):+.0f}, unstable side "
                  f"{sc.get('flip_unstable_side', 0):+.0f}, stable "
                  f"{s.get('doubled_stable_at_departure', '')}")
        else:
            ev = (f"|mu| {sc.get('modulus_1', 0):.4f}/{sc.get('modulus_2', 0):.4f}, r "
                  f"{sc.get('distance_1', 0):.4f}/{sc.get('distance_2', 0):.4f} C, ratio "
                  f"{sc.get('ratio', 0):.2f}")
        print(f"| {key} | {s.get('kind', '')} | {s.get('criticality', '')} {s.get('reason', '')}"
              f" | {ev} | {sc.get('revolutions', sc.get('integration_revolutions', 0)):.0f} |"
              f" {sc.get('wall_s', 0):.1f} |")
    what = "CPU time on 1 worker" if args.cpu else "wall time on 2 workers"
    print(f"\ncriticality of {len(results)} boundaries, {what}: {crit_s:.1f} s "
          f"(load average {load:.1f})")
    if study_s is not None:
        print(f"Fig. 5 study, {what}: {study_s:.1f} s (median); ratio {crit_s / study_s:.2f} "
              "(target <= 5)")


if __name__ == "__main__":
    main()
