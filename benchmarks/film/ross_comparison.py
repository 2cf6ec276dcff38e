"""`texstab bearing --load W` (equilibrium + the 8 coefficients) against ROSS.

ROSS (``ross-rotordynamics==2.3.0``) computes the same thing with ``BearingFluidFlow``:
finite-difference Reynolds solution with the negative pressures clipped (Guembel /
half-Sommerfeld cavitation), equilibrium by ``scipy.optimize.least_squares`` and the
coefficients by a least-squares fit of six perturbed, moving-journal film solutions.
ROSS is never a texstab dependency: install it in a separate virtualenv and run this
script with that interpreter::

    python -m venv /tmp/rossenv
    /tmp/rossenv/bin/pip install -e . ross-rotordynamics==2.3.0 'plotly<7'
    /tmp/rossenv/bin/python benchmarks/film/ross_comparison.py [--quick]

Bearing: the reference rotor's bearing A (R = 2.5 mm, L = 5 mm, C = 10 um, mu = 0.002
Pa s), 2500 rad/s, edges 1 bar above the cavitation pressure (ROSS: p_in = p_out = 1 bar,
cavitation at 0). Comparable grids: texstab 48 x 12 (48 nodes around, 12 axial
intervals) and ROSS ntheta = 49, nz = 13 (the same nodes; ROSS repeats theta = 2 pi).
Two loads:

* 1.75 N: e ~ 0.1, the film does not cavitate, both codes solve the same equations;
* 8.15 N: e ~ 0.5, about a sixth of the film cavitates; the cavitation models differ.

Accuracy is judged against texstab on a fine grid (384 x 96, Swift-Stieber; 192 x 48
with --quick), for eccentricity, attitude and the eight coefficients; ROSS on a finer grid
(nz = 25, ntheta = 97) shows where ROSS's own model converges. Target: texstab >= 100 x
faster at equal or better accuracy.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
import warnings

import numpy as np
from _bench import machine_note, table
from click.testing import CliRunner

from texstab.cli.main import main as texstab_cli
from texstab.film.bearing import FilmBearing
from texstab.film.characteristics import characteristics_at, equilibrium

R, L, C, MU, OMEGA, P_EDGE = 2.5e-3, 5e-3, 1e-5, 0.002, 2500.0, 1e5
LOADS = (1.75, 8.15)
NAMES = ("Kxx", "Kxy", "Kyx", "Kyy", "Cxx", "Cxy", "Cyx", "Cyy")


def texstab_point(load: float, n_theta: int, n_zeta: int) -> dict:
    b = FilmBearing(R, L, C, MU, 0.0, -P_EDGE, n_theta=n_theta, n_zeta=n_zeta, max_iter=400)
    q = equilibrium(b, np.array([0.0, -load]), OMEGA)
    ch = characteristics_at(b, q, OMEGA)
    return {"e": ch.eccentricity, "att": ch.attitude_deg,
            "coef": np.concatenate([ch.stiffness.ravel(), ch.damping.ravel()])}


def ross_point(load: float, nz: int, ntheta: int) -> dict:
    from ross.bearings import fluid_flow as flow
    from ross.bearings.fluid_flow_coefficients import (
        calculate_stiffness_and_damping_coefficients,
    )

    ff = flow.FluidFlow(nz, ntheta, L, OMEGA, P_EDGE, P_EDGE, R, R + C, MU, 860.0, load=load)
    k, d = calculate_stiffness_and_damping_coefficients(ff)
    return {"e": float(ff.eccentricity_ratio), "att": float(np.degrees(ff.attitude_angle)),
            "coef": np.array(k + d, dtype=float)}


def ross_bearing(load: float, nz: int, ntheta: int) -> np.ndarray:
    import ross

    b = ross.BearingFluidFlow(0, nz, ntheta, L, [OMEGA], P_EDGE, P_EDGE, R, R + C, MU, 860.0,
                              load=load)
    return np.array([b.kxx[0], b.kxy[0], b.kyx[0], b.kyy[0],
                     b.cxx[0], b.cxy[0], b.cyx[0], b.cyy[0]], dtype=float)


def timed(func, repeats: int) -> tuple[float, object]:
    out = func()
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = func()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), out


def errors(p: dict, ref: dict) -> tuple[float, float, float, float]:
    """|de|, |d attitude| (deg), max stiffness and damping error relative to the largest
    reference entry of each matrix."""
    k, d = p["coef"][:4] - ref["coef"][:4], p["coef"][4:] - ref["coef"][4:]
    return (abs(p["e"] - ref["e"]), abs(p["att"] - ref["att"]),
            float(np.abs(k).max() / np.abs(ref["coef"][:4]).max()),
            float(np.abs(d).max() / np.abs(ref["coef"][4:]).max()))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="reference 192 x 48, no fine ROSS")
    ap.add_argument("--repeats", type=int, default=3, help="timed ROSS runs per case")
    args = ap.parse_args()
    warnings.simplefilter("ignore")  # ROSS: deprecation of BearingFluidFlow, REFPROP notes
    try:
        import ross  # noqa: F401
    except ImportError as err:
        raise SystemExit(
            f"ROSS is not importable ({err}); run with the interpreter of a virtualenv that "
            "has ross-rotordynamics==2.3.0 (see the module docstring)"
        ) from None
    runner = CliRunner()
    ref_grid = (192, 48) if args.quick else (384, 96)
    for load in LOADS:
        ref = texstab_point(load, *ref_grid)
        t_lib, ts = timed(lambda load=load: texstab_point(load, 48, 12), 15)

        def cli(load=load):
            res = runner.invoke(texstab_cli, ["bearing", "--load", f"{load}", "--json"],
                                catch_exceptions=False)
            assert res.exit_code == 0, res.output
            return json.loads(res.output)

        t_cli, data = timed(cli, 9)
        cli_coef = np.concatenate(
            [np.ravel(data["stiffness_N_m"]), np.ravel(data["damping_N_s_m"])]
        )
        np.testing.assert_allclose(cli_coef, ts["coef"], rtol=1e-6)  # CLI = library
        t_ross, ross_coef = timed(lambda load=load: ross_bearing(load, 13, 49), args.repeats)
        rp = ross_point(load, 13, 49)
        np.testing.assert_allclose(rp["coef"], ross_coef, rtol=1e-9)  # same computation
        points = [("texstab 48 x 12", ts, t_lib), ("ROSS 13 x 49", rp, t_ross)]
        if not args.quick:
            t0 = time.perf_counter()
            rf = ross_point(load, 25, 97)
            points.append(("ROSS 25 x 97", rf, time.perf_counter() - t0))
        print(f"\nload {load} N at {OMEGA:g} rad/s; reference texstab {ref_grid[0]} x "
              f"{ref_grid[1]}: e = {ref['e']:.5f}, attitude = {ref['att']:.3f} deg")
        rows = [(f"reference texstab {ref_grid[0]} x {ref_grid[1]}", f"{ref['e']:.4f}",
                 f"{ref['att']:.2f}", *(f"{v:.5g}" for v in ref["coef"]), "", "", "", "")]
        for name, p, _ in points:
            de, da, ek, ed = errors(p, ref)
            rows.append((name, f"{p['e']:.4f}", f"{p['att']:.2f}",
                         *(f"{v:.5g}" for v in p["coef"]), f"{de:.1e}", f"{da:.2f}",
                         f"{100 * ek:.2f}%", f"{100 * ed:.2f}%"))
        print(table(rows, ("solution", "e/C", "attitude [deg]", *(f"{n} [N/m]" for n in NAMES[:4]),
                           *(f"{n} [N s/m]" for n in NAMES[4:]), "error e", "error att [deg]",
                           "error K", "error D")))
        print(table([
            ("texstab library (equilibrium + characteristics_at), 48 x 12",
             f"{t_lib * 1e3:.1f}", f"{t_ross / t_lib:.0f}"),
            ("`texstab bearing --load W --json` in-process (config, placement, JSON), 48 x 12",
             f"{t_cli * 1e3:.1f}", f"{t_ross / t_cli:.0f}"),
            ("ROSS BearingFluidFlow(load=W), nz = 13, ntheta = 49",
             f"{t_ross * 1e3:.0f}", "1"),
        ], ("computation", "median time [ms]", "ROSS time / this")))
        better = all(a <= b for a, b in zip(errors(ts, ref)[2:], errors(rp, ref)[2:], strict=True))
        speed = t_ross / t_cli
        print(f"target >= 100 x faster at equal or better accuracy: "
              f"{'met' if speed >= 100 and better else 'MISSED'} ({speed:.0f} x for the "
              f"command, {t_ross / t_lib:.0f} x for the library call; texstab K, D errors "
              f"{'<=' if better else '>'} ROSS's)")
    print("\nmachine:", machine_note())


if __name__ == "__main__":
    main()
