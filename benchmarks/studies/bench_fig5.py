"""Fig. 5 study (2 textures x 6 speeds 2500-3000 rad/s, threshold to 1 %) on 1 and 2 workers.

Targets: <= 60 s on 2 workers, speed-up over 1 worker >= 1.8x.

    python benchmarks/studies/bench_fig5.py
"""

from __future__ import annotations

# isort: skip_file
from texstab.process import configure_process

configure_process()  # first, as the command does: one BLAS thread, heap thresholds

import tempfile
import time
from pathlib import Path

from texstab.config.build import build_config, load_source
from texstab.studies.runner import run_study

STUDY = ("study={kind: bisect-unbalance, speeds: {start: 2500 rad/s, stop: 3000 rad/s, "
         "count: 6}, textures: [{kind: transverse, amplitude: 0.5}, "
         "{kind: longitudinal, amplitude: 0.5}], unbalance_low: 0.3 g*mm, "
         "unbalance_high: 1.5 g*mm, tolerance: 0.01}")


def main() -> None:
    src = load_source(None, [STUDY])
    cfg = build_config(src)
    times = {}
    with tempfile.TemporaryDirectory() as tmp:
        for workers in (2, 1):
            t0 = time.perf_counter()
            run_study(cfg, STUDY, Path(tmp) / f"w{workers}.h5", workers=workers,
                      backend="loky" if workers > 1 else "serial", quiet=True, src=src)
            times[workers] = time.perf_counter() - t0
    print("| workers | wall time [s] |")
    print("|---|---|")
    for w in (1, 2):
        print(f"| {w} | {times[w]:.1f} |")
    print(f"\nspeed-up 2 vs 1 worker: {times[1] / times[2]:.2f} (target >= 1.8); "
          f"2-worker time {'meets' if times[2] <= 60 else 'misses'} the 60 s target")


if __name__ == "__main__":
    main()
