"""Scale of the result store: 20 000 realistic points written through the real store.

Usage: ``python benchmarks/store/bench_scale.py [--points 20000] [--no-fsync]``

Writes a synthetic study point by point (each point the size of a real grid
point, as in ``tests/store/test_write_cost.py``: 11 x 40 complex harmonics,
80 multipliers, a residual history, 3 scalars, 2 strings), with fsync, then
marks it finished and reopens it for resume. Prints and checks the targets of
issue 12:

* per-point write cost (``ResultStore.write``) of the last 1 000 points <= 1.2 x
  that of the first 1 000;
* total store time (every write, every background merge and the final merge)
  <= 5 % of the compute time of the same study at 0.15 s per point on 2
  workers (20 000 x 0.15 / 2 = 1 500 s, so <= 75 s);
* resume (``ResultStore.open_resume``) of the finished file <= 3 s;
* memory of the process bounded: resident size after the last point minus that
  after the first 1 000, compared with the size of the data written.

A durable write costs one disk flush (``fdatasync``), whose latency is the
disk's, not the store's: every 10th point the script also times a bare
append + ``fdatasync`` of a point-sized block to a scratch file in the same
directory (the baseline, interleaved), and prints the store's own cost
(write minus that flush) next to the total. ``--no-fsync`` measures the
store's work alone.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests" / "store"))
from test_write_cost import realistic_record

from texstab.store import ResultStore


def rss_mb() -> float:
    """Resident set size of this process [MB] (Linux /proc)."""
    with open("/proc/self/statm", encoding="ascii") as f:
        pages = int(f.read().split()[1])
    import os

    return pages * os.sysconf("SC_PAGE_SIZE") / 1e6


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=20_000)
    parser.add_argument("--no-fsync", action="store_true")
    parser.add_argument("--dir", default=None, help="directory for the file [default: a temp dir]")
    args = parser.parse_args(argv)
    n = args.points
    window = min(1000, n // 4)
    fsync = not args.no_fsync
    with tempfile.TemporaryDirectory(dir=args.dir) as tmp:
        path = Path(tmp) / "scale.h5"
        rng = np.random.default_rng(0)
        store = ResultStore.create(
            path, kind="grid", study_text="x: 1\n", fingerprint="f", settings={}, fsync=fsync
        )
        times = np.empty(n)
        flush = np.full(n, np.nan)
        rss = []
        scratch = os.open(Path(tmp) / "scratch", os.O_WRONLY | os.O_CREAT | os.O_APPEND)
        block = os.urandom(12_500)  # a point's journal frame
        t0 = time.perf_counter()
        for i in range(n):
            record = realistic_record(i, rng)
            start = time.perf_counter()
            store.write(record)
            times[i] = time.perf_counter() - start
            if fsync and i % 10 == 0:
                start = time.perf_counter()
                os.write(scratch, block)
                os.fdatasync(scratch)
                flush[i] = time.perf_counter() - start
            if i + 1 in (window, n):
                rss.append(rss_mb())
        os.close(scratch)
        loop_s = time.perf_counter() - t0
        start = time.perf_counter()
        store.mark_finished()
        store.close()
        finish_s = time.perf_counter() - start
        total_s = float(times.sum()) + store.merge_s  # merges include the final one
        size_mb = path.stat().st_size / 1e6
        start = time.perf_counter()
        resumed = ResultStore.open_resume(path, "f")
        resume_s = time.perf_counter() - start
        assert len(resumed) == n
        resumed.close()

    first, last = times[:window].mean() * 1e3, times[-window:].mean() * 1e3
    compute_s = n * 0.15 / 2
    print(f"{n} points, fsync={fsync}: file {size_mb:.0f} MB")
    print(f"write(): first {window} {first:.2f} ms/point, last {window} {last:.2f} ms/point "
          f"(ratio {last / first:.2f}, target <= 1.2); max {times.max() * 1e3:.1f} ms")
    if fsync:
        f_first = np.nanmean(flush[:window]) * 1e3
        f_last = np.nanmean(flush[-window:]) * 1e3
        own_first, own_last = first - f_first, last - f_last
        print(f"baseline flush (bare append + fdatasync, same disk, interleaved): first "
              f"{f_first:.2f} ms, last {f_last:.2f} ms; the store's own cost: first "
              f"{own_first:.2f} ms, last {own_last:.2f} ms (ratio {own_last / own_first:.2f})")
    print(f"merges: {store.merges}, {store.merge_s:.1f} s in all (background, and the final "
          f"one {finish_s:.1f} s); loop wall {loop_s:.1f} s")
    print(f"total store time {total_s:.1f} s = {100 * total_s / compute_s:.1f} % of the "
          f"{compute_s:.0f} s compute time at 0.15 s/point on 2 workers (target <= 5 %)")
    print(f"resume (open_resume) of the finished file: {resume_s:.2f} s (target <= 3 s)")
    print(f"resident memory: {rss[0]:.0f} MB after {window} points, {rss[-1]:.0f} MB after "
          f"{n} (growth {rss[-1] - rss[0]:.0f} MB for {size_mb:.0f} MB written)")
    ok = last <= 1.2 * first and total_s <= 0.05 * compute_s and resume_s <= 3.0
    print("targets met" if ok else "TARGETS MISSED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
