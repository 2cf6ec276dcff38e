"""Homogenized film against the deterministic one (the texture drawn on the grid): force
error versus the number of texture periods, with cavitation and squeeze velocity at the
reference rotor's edge pressure, and in a full film; and the deterministic film's own
convergence in the cells per period.

Bearing: the reference rotor's (R = 2.5 mm, L = 5 mm, C = 10 um, mu = 0.002 Pa s,
2500 rad/s, edges 1 bar above cavitation: p_a = 0.0267), journal at e = 0.5 (hr = 0.3)
or 0.3 (hr = 0.5) along x moving with de/dtau = (0.1, -0.1) (squeeze and whirl; 15-19 %
of the homogenized film is cavitated). Transverse and longitudinal
sinusoids, hr = 0.3 and 0.5 C, 8 cells per period along the texture (16 in the full
film); the homogenized
reference is solved on the same grid, so the difference is the homogenization error
(plus the micro-discretisation error, measured separately). Results go to
``deterministic_texture.json`` next to this file (a rerun skips finished cases), the
figure to docs/figures/deterministic_homogenization.png:

    nice -n 19 python benchmarks/film/deterministic_texture.py
"""

from __future__ import annotations

# isort: skip_file
from texstab.process import configure_process

configure_process()

import itertools
import json
import time
from pathlib import Path

import numpy as np

from texstab.film import FilmBearing, Texture
from texstab.film.deterministic import DeterministicTexture

R, L, C, MU, OM = 2.5e-3, 5e-3, 10e-6, 0.002, 2500.0
#: journal eccentricity along x per amplitude (the film must clear the texture)
ECC = {0.3: 0.5, 0.5: 0.3}
EDOT = np.array([0.1, -0.1, 0.0, 0.0])  # de/dtau: squeeze and whirl
EDGE = {"cavitating": 1e5, "full film": 50e5}  # p_ambient - p_cavitation, Pa
#: cells per period: 16 in the full film, where the homogenization error falls to the
#: 8-cell micro-discretisation error (0.2 %, see the cells-per-period rows)
CELLS = {"cavitating": 8, "full film": 16}
OUT = Path(__file__).with_name("deterministic_texture.json")
FIG = Path(__file__).resolve().parents[2] / "docs" / "figures" / "deterministic_homogenization.png"
PERIODS = {"transverse": (8, 16, 32, 64, 128, 256), "longitudinal": (8, 16, 32, 64, 128)}
FULL_PERIODS = {"transverse": (8, 16, 32, 64, 128), "longitudinal": (8, 16, 32, 64)}
SHAPE = {"transverse": "sinusoid_transverse", "longitudinal": "sinusoid_longitudinal"}
#: (kind, cells per period, periods) of the finer cavitating series
FINE = (("longitudinal", 32, (8, 16, 32, 64)), ("transverse", 16, (32, 64, 128, 256)))


def grid(kind: str, k: int, cpp: int) -> tuple[int, int]:
    return (k * cpp, 12) if kind == "transverse" else (48, k * cpp)


def force(texture: Texture, kind: str, k: int, cpp: int, dp: float):
    n_theta, n_zeta = grid(kind, k, cpp)
    b = FilmBearing(R, L, C, MU, p_ambient=dp, texture=texture, n_theta=n_theta,
                    n_zeta=n_zeta, max_iter=2000)
    e = np.array([ECC[texture.amplitude], 0.0, 0.0, 0.0])
    s = b.solve(e / b.state_scale, EDOT * C * OM, OM)
    assert s.converged, s.message
    return b.dimensionless_force(s.force, OM)[:2], float(np.mean(~s.active))


def deterministic(kind: str, r: float, k: int, phase: float = 0.0) -> Texture:
    per = (k, 1) if kind == "transverse" else (1, k)
    ph = (phase, 0.0) if kind == "transverse" else (0.0, phase)
    return Texture.deterministic(DeterministicTexture(SHAPE[kind], r, per, phase=ph))


def rel(a, b) -> float:
    return float(np.hypot(*(np.asarray(a) - b)) / np.hypot(*b))


def main() -> None:
    done = json.loads(OUT.read_text()) if OUT.exists() else {}

    def save(key: str, value: dict) -> None:
        done[key] = value
        OUT.write_text(json.dumps(done, indent=1))
        print(key, value, flush=True)

    for film, dp in EDGE.items():
        for kind in ("transverse", "longitudinal"):
            for r in (0.3, 0.5):
                for k in (PERIODS if film == "cavitating" else FULL_PERIODS)[kind]:
                    key = f"{film} {kind} {r} {k}"
                    if key in done:
                        continue
                    t0 = time.perf_counter()
                    cpp = CELLS[film]
                    fh, cav_h = force(Texture(kind, r), kind, k, cpp, dp)
                    fd, cav_d = force(deterministic(kind, r, k), kind, k, cpp, dp)
                    fs, _ = force(deterministic(kind, r, k, 0.5), kind, k, cpp, dp)
                    save(key, {"homogenized": fh.tolist(), "deterministic": fd.tolist(),
                               "half_period_shift": fs.tolist(), "error": rel(fd, fh),
                               "error_shifted": rel(fs, fh), "cavitated_homogenized": cav_h,
                               "cavitated_deterministic": cav_d,
                               "grid": grid(kind, k, cpp), "seconds": time.perf_counter() - t0})
    # finer cells per period where 8 cells limit the cavitating series (the rows below)
    for kind, cpp, ks in FINE:
        for r in (0.3, 0.5):
            for k in ks:
                key = f"cavitating c{cpp} {kind} {r} {k}"
                if key in done:
                    continue
                fh, _ = force(Texture(kind, r), kind, k, cpp, EDGE["cavitating"])
                fd, _ = force(deterministic(kind, r, k), kind, k, cpp, EDGE["cavitating"])
                save(key, {"homogenized": fh.tolist(), "deterministic": fd.tolist(),
                           "error": rel(fd, fh), "grid": grid(kind, k, cpp)})
    # micro-discretisation: cells per period at 32 periods, against 64 cells per period
    for kind in ("transverse", "longitudinal"):
        for cpp in (4, 8, 16, 32, 64):
            key = f"cells {kind} 0.5 32 {cpp}"
            if key not in done:
                f, _ = force(deterministic(kind, 0.5, 32), kind, 32, cpp, EDGE["cavitating"])
                save(key, {"deterministic": f.tolist(), "grid": grid(kind, 32, cpp)})
    table()
    figure()


def order(errs: list[float]) -> list[float]:
    return [float(np.log2(a / b)) for a, b in itertools.pairwise(errs)]


def table() -> None:
    done = json.loads(OUT.read_text())
    for film in EDGE:
        print(f"\n{film}: relative force error |F_det - F_hom| / |F_hom| (observed order)\n")
        periods = PERIODS if film == "cavitating" else FULL_PERIODS
        for kind in ("transverse", "longitudinal"):
            print(f"| {kind} hr/C | " + " | ".join(f"{k}" for k in periods[kind]) + " |")
            print("|---|" + "---|" * len(periods[kind]))
            for r in (0.3, 0.5):
                errs = [done[f"{film} {kind} {r} {k}"]["error"] for k in periods[kind]]
                orders = [""] + [f" ({o:.2f})" for o in order(errs)]
                print(f"| {r} | " + " | ".join(f"{100 * e:.3g} %{o}" for e, o in
                                              zip(errs, orders, strict=True)) + " |")
    for kind, cpp, ks in FINE:
        print(f"\ncavitating, {kind}, {cpp} cells per period\n")
        print(f"| {kind} hr/C | " + " | ".join(f"{k}" for k in ks) + " |")
        print("|---|" + "---|" * len(ks))
        for r in (0.3, 0.5):
            errs = [done[f"cavitating c{cpp} {kind} {r} {k}"]["error"] for k in ks]
            orders = [""] + [f" ({o:.2f})" for o in order(errs)]
            print(f"| {r} | " + " | ".join(f"{100 * e:.3g} %{o}" for e, o in
                                          zip(errs, orders, strict=True)) + " |")
    print("\ncells per period at 32 periods, hr = 0.5, cavitating: difference to 64 cells\n")
    for kind in ("transverse", "longitudinal"):
        ref = np.array(done[f"cells {kind} 0.5 32 64"]["deterministic"])
        row = [rel(done[f"cells {kind} 0.5 32 {c}"]["deterministic"], ref) for c in (4, 8, 16, 32)]
        print(f"| {kind} | " + " | ".join(f"{x:.2e}" for x in row) + " |")


def figure() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    done = json.loads(OUT.read_text())
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    styles = {"transverse": "o", "longitudinal": "s"}
    for film, ls in (("cavitating", "-"), ("full film", ":")):
        for kind in ("transverse", "longitudinal"):
            for r, color in ((0.3, "tab:blue"), (0.5, "tab:red")):
                ks = (PERIODS if film == "cavitating" else FULL_PERIODS)[kind]
                errs = [done[f"{film} {kind} {r} {k}"]["error"] for k in ks]
                ax.loglog(ks, errs, ls, marker=styles[kind], color=color, mfc="none" if
                          kind == "longitudinal" else color, ms=5,
                          label=f"{kind} hr={r}, {film}")
    for kind, cpp, ks in FINE:
        for r, color in ((0.3, "tab:blue"), (0.5, "tab:red")):
            have = [k for k in ks if f"cavitating c{cpp} {kind} {r} {k}" in done]
            if not have:
                continue
            errs = [done[f"cavitating c{cpp} {kind} {r} {k}"]["error"] for k in have]
            ax.loglog(have, errs, "--", marker=styles[kind], color=color, ms=4, lw=0.9,
                      mfc="none" if kind == "longitudinal" else color,
                      label=f"{kind} hr={r}, cavitating, {cpp} cells/period")
    k = np.array([8.0, 256.0])
    ax.loglog(k, 1.0 * 8 / k, "k--", lw=0.8, label="order 1")
    ax.loglog(k, 0.05 * (8 / k) ** 2, "k-.", lw=0.8, label="order 2")
    ax.set_xlabel("texture periods (around, or along the axis)")
    ax.set_ylabel("|F_deterministic - F_homogenized| / |F_homogenized|")
    ax.set_title("e = 0.5 (hr 0.3), 0.3 (hr 0.5), squeeze and whirl; edges 1 bar above "
                 "cavitation (p_a = 0.027) or full film", fontsize=8)
    ax.legend(fontsize=5.5, ncol=2)
    ax.grid(True, which="both", lw=0.3)
    fig.tight_layout()
    FIG.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIG, dpi=130)


if __name__ == "__main__":
    main()
