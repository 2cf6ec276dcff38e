"""Run-up of the reference rotor through its stability threshold: cost, accuracy, ramp rate.

Reference rotor, plain bearings, 0.7 g mm (Fig. 4 settings): the synchronous orbit
is unstable (Neimark-Sacker: oil whirl) at low speed and stable above the last
stability change found by continuation (~2714 rad/s).

1. Baseline (same process): a constant-speed ``simulate`` at 2250 rad/s, 32 steps
   per revolution, 20 revolutions: cost per step.
2. Whirl developed at 1500 rad/s (``simulate`` from the HBM orbit kicked by 0.05 C,
   ``--settle`` revolutions), then the run-up 1500 -> 3000 rad/s over each
   ``--durations`` (s), 32 steps per revolution at 3000 rad/s (the target: <= 5 min
   on one core for the 1500-3000 rad/s run-up): wall time, ratio to the baseline
   per step, whirl-extinction speed (sub-synchronous amplitude < 0.02 C).
3. Accuracy of the step: a ramp 1500 -> 1600 rad/s in 0.1 s from the settled
   whirl at 32 and 64 steps per revolution (largest difference of the
   per-window amplitude, in units of C).
4. The quasi-static threshold speed (``threshold_speed``: HBM + Floquet).

    python benchmarks/system/bench_runup.py [--durations 0.5,1,2] [--settle 150]
"""

from __future__ import annotations

# isort: skip_file
import texstab  # noqa: F401  (first: single-threaded BLAS before numpy loads)

import argparse
import time

import numpy as np

from texstab.config import load_config
from texstab.system.model import RotorBearingSystem
from texstab.system.profile import SpeedRamp
from texstab.system.runup import run_up, threshold_speed
from texstab.system.simulate import simulate

UNBALANCE = 0.7e-6
STEPS = 32


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--durations", default="0.5,1,2")
    parser.add_argument("--settle", type=int, default=150)
    parser.add_argument("--no-threshold", action="store_true")
    args = parser.parse_args()
    system = RotorBearingSystem.from_config(load_config())

    t0 = time.perf_counter()
    base = simulate(system, 2250.0, UNBALANCE, revolutions=20, steps_per_revolution=STEPS,
                    start="hbm")
    t_base = (time.perf_counter() - t0) / (base.t.size - 1)
    print(f"baseline: constant speed, {t_base * 1e3:.2f} ms per step "
          f"({np.mean(base.newton_iterations):.2f} Newton iterations)", flush=True)

    t0 = time.perf_counter()
    settle = simulate(system, 1500.0, UNBALANCE, revolutions=args.settle,
                      steps_per_revolution=STEPS, start="hbm", perturbation=0.05)
    print(f"whirl settled at 1500 rad/s over {args.settle} revolutions in "
          f"{time.perf_counter() - t0:.1f} s; last-revolution amplitude "
          f"{settle.last_revolution_amplitude(0):.4f} C", flush=True)
    rows = []
    for duration in (float(d) for d in args.durations.split(",")):
        ramp = SpeedRamp(1500.0, 3000.0, duration)
        t0 = time.perf_counter()
        run = run_up(system, ramp, UNBALANCE, STEPS, state0=settle.final_state)
        wall = time.perf_counter() - t0
        sim = run.simulation
        per_step = wall / (sim.t.size - 1)
        rows.append((duration, ramp.rate, sim.angles[-1] / (2 * np.pi), sim.t.size - 1, wall,
                     per_step / t_base, run.whirl_speed, sim.message))
        print(f"ramp {duration:g} s ({ramp.rate:.0f} rad/s^2): {rows[-1][2]:.0f} revolutions, "
              f"{rows[-1][3]} steps, {wall:.1f} s ({per_step / t_base:.2f} x baseline per "
              f"step), whirl dies out at {run.whirl_speed} rad/s {sim.message}", flush=True)
    seg = SpeedRamp(1500.0, 1600.0, 0.1)
    fine = run_up(system, seg, UNBALANCE, 2 * STEPS, state0=settle.final_state)
    coarse = run_up(system, seg, UNBALANCE, STEPS, state0=settle.final_state)
    m = min(fine.speed.size, coarse.speed.size)
    diff = np.max(np.abs(fine.amplitude[:m] - coarse.amplitude[:m]))
    print(f"accuracy, ramp 1500-1600 rad/s in 0.1 s from the whirl: {STEPS} vs {2 * STEPS} "
          f"steps/rev, max amplitude difference {diff:.2e} C (amplitude up to "
          f"{fine.amplitude.max():.3f} C)", flush=True)
    if not args.no_threshold:
        t0 = time.perf_counter()
        quasi = threshold_speed(system, UNBALANCE, 1500.0, 3000.0)
        print(f"quasi-static threshold speed {quasi} rad/s "
              f"({time.perf_counter() - t0:.0f} s)", flush=True)
    print("| ramp [s] | rate [rad/s^2] | revolutions | steps | wall [s] | per step / baseline "
          "| whirl dies out [rad/s] |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r[0]:g} | {r[1]:.0f} | {r[2]:.0f} | {r[3]} | {r[4]:.1f} | {r[5]:.2f} | "
              f"{r[6] if r[6] is None else round(r[6], 1)} |")


if __name__ == "__main__":
    main()
