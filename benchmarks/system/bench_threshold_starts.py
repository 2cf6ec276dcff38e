"""One Fig. 5 threshold search (reference rotor, 2500 rad/s, defaults: the 48 x 24 film,
0.1 %) with the predicted LCP starts against the same kernel with the starting sets of
the code before them (``_baseline.unpredicted_kernel``), alternating in this process, in
process CPU time; both find the same threshold (checked to 1e-9). Also reported: the LCP
systems, factorisations and film states of one search (the states are the same).

    python benchmarks/system/bench_threshold_starts.py [--repeats 5]
"""

from __future__ import annotations

# isort: skip_file
from texstab.process import configure_process

configure_process()  # first, as the command does: one BLAS thread, heap thresholds

import argparse
import statistics
import sys
import time
from contextlib import nullcontext
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "film"))

from _baseline import unpredicted_kernel
from _bench import machine_note

from texstab.config import load_config
from texstab.film.bearing import FilmBearing
from texstab.system.threshold import ThresholdJob, threshold_search

SPEED = 2500.0
BRACKET = (0.5e-6, 1.5e-6)  # kg m


def search(context) -> tuple[float, float, list[int]]:
    """CPU time, threshold and (LCP systems, factorisations, film states) of one search."""
    job = ThresholdJob(load_config(None, []), SPEED, BRACKET, 1e-3, "illinois")
    count = [0, 0, 0]
    states = FilmBearing._states

    def counting(*args, **kwargs):
        st = states(*args, **kwargs)
        count[0] += int(st.iterations.sum())
        count[1] += int(st.factorisations.sum())
        count[2] += st.iterations.size
        return st

    FilmBearing._states = counting
    try:
        c0 = time.process_time()
        with context():
            res, _ = threshold_search(job)
        cpu = time.process_time() - c0
    finally:
        FilmBearing._states = states
    assert res.success
    return cpu, res.threshold, count


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    paths = {"predicted": nullcontext, "unpredicted": unpredicted_kernel}
    first = {name: search(ctx) for name, ctx in paths.items()}
    t_new, t_old = first["predicted"][1], first["unpredicted"][1]
    assert abs(t_new - t_old) <= 1e-9 * t_old, (t_new, t_old)
    cpu = {name: [] for name in paths}
    for k in range(args.repeats):
        for name in list(paths)[k % 2:] + list(paths)[: k % 2]:
            cpu[name].append(search(paths[name])[0])
    ratio = statistics.median(a / b for a, b in zip(cpu["predicted"], cpu["unpredicted"],
                                                     strict=True))  # fmt: skip
    print(f"threshold {t_new:.6e} kg m (both paths)")
    print("| starts | LCP systems / factorisations / film states | CPU [s] (median) |")
    print("|---|---|---|")
    for name in paths:
        systems, factorisations, states = first[name][2]
        print(f"| {name} | {systems} / {factorisations} / {states} "
              f"| {statistics.median(cpu[name]):.2f} |")
    print(f"predicted / unpredicted CPU: {ratio:.2f} (median of {args.repeats} pairs)")
    print("machine:", machine_note())


if __name__ == "__main__":
    main()
