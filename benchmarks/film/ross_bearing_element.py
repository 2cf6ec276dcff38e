"""The ROSS recipe of docs/commands.md checked in ROSS: `bearing --speeds` -> BearingElement.

Builds ROSS ``BearingElement``s from ``texstab bearing --load W --speeds A:B:N --json``
exactly as the recipe says, then checks

1. that each element returns the tabulated coefficients at the tabulated speeds (the
   keyword mapping and the units), and
2. that a ROSS model of the reference rotor on those two elements has the damped
   natural frequencies, log decrements and whirl directions of ``texstab modes
   --support film`` (which linearises the film itself), at 2500 rad/s.  ROSS's bearing
   element has no angular (tilt) film terms and no rotating internal damping, and the
   drive coupling is not a ROSS element: the comparison is made with the coupling
   removed and internal damping set to zero on both sides.

ROSS is never a texstab dependency: run this with the interpreter of a separate
virtualenv (as benchmarks/film/ross_comparison.py)::

    python -m venv /tmp/rossenv
    /tmp/rossenv/bin/pip install -e . ross-rotordynamics==2.3.0 'plotly<7'
    /tmp/rossenv/bin/python benchmarks/film/ross_bearing_element.py
"""

from __future__ import annotations

import json
import warnings

import numpy as np
from click.testing import CliRunner

from texstab.cli.main import main as texstab_cli

SPEED = 2500.0
SETS = ("--set", "couplings=[]", "--set", "materials.steel.internal_damping=0 s")


def texstab_json(*args: str) -> dict:
    res = CliRunner().invoke(texstab_cli, [*args, *SETS, "--json"], catch_exceptions=False)
    assert res.exit_code == 0, res.output
    return json.loads(res.output)


def bearing_element(ross, node: int, d: dict):
    """The recipe of docs/commands.md ("Coefficients for other tools")."""
    return ross.BearingElement(
        n=node,
        frequency=d["speed_rad_s"],
        kxx=d["kxx_N_m"], kxy=d["kxy_N_m"], kyx=d["kyx_N_m"], kyy=d["kyy_N_m"],
        cxx=d["cxx_N_s_m"], cxy=d["cxy_N_s_m"], cyx=d["cyx_N_s_m"], cyy=d["cyy_N_s_m"],
        tag=d["bearing"],
    )


def texstab_translational_film() -> tuple[np.ndarray, np.ndarray]:
    """texstab's damped frequencies and log decrements with the 4 x 4 film truncated to
    its translational 2 x 2 block (what a ROSS BearingElement holds)."""
    from texstab.config import load_config
    from texstab.system.equilibrium import linear_eigenvalues, static_equilibrium
    from texstab.system.model import RotorBearingSystem

    system = RotorBearingSystem.from_config(load_config(None, SETS[1::2]))
    eq = static_equilibrium(system, SPEED)
    k, c = np.zeros_like(eq.stiffness), np.zeros_like(eq.damping)
    k[:, :2, :2], c[:, :2, :2] = eq.stiffness[:, :2, :2], eq.damping[:, :2, :2]
    lam = linear_eigenvalues(system, SPEED, k, c)
    lam = lam[lam.imag > 0]
    return lam.imag, -2.0 * np.pi * lam.real / lam.imag


def main() -> None:
    warnings.simplefilter("ignore")  # ROSS: REFPROP notes, deprecations
    import ross

    check = texstab_json("check")
    modes = texstab_json("modes", "--support", "film", "--speeds", f"{SPEED:g}")
    elements = []
    for name, node in zip(("A", "B"), (check["bearing_nodes"]["A"], check["bearing_nodes"]["B"]),
                          strict=True):
        load = check["bearing_reactions_N"][name]
        d = texstab_json("bearing", "--bearing", name, "--load", f"{load!r}", "--speeds",
                         "1500:3500:5")
        b = bearing_element(ross, node, d)
        worst = 0.0
        for i, w in enumerate(d["speed_rad_s"]):  # 1. the mapping
            for matrix, prefix, unit in ((b.K(w), "k", "N_m"), (b.C(w), "c", "N_s_m")):
                got = np.asarray(matrix)[:2, :2]
                want = np.array([[d[f"{prefix}{a}{c}_{unit}"][i] for c in "xy"] for a in "xy"])
                worst = max(worst, float(np.abs(got - want).max() / np.abs(want).max()))
        assert worst < 1e-5, worst
        print(f"bearing {name}: node {node}, load {load:.5f} N, e/C at {SPEED:g} rad/s "
              f"{np.interp(SPEED, d['speed_rad_s'], d['eccentricity']):.4f}; "
              f"BearingElement.K, .C at the tabulated speeds = the table to {worst:.1e} "
              "(ROSS interpolates)")
        elements.append(b)

    steel = ross.Material(name="steel_texstab", rho=7800.0, E=211e9, Poisson=0.3)
    alu = ross.Material(name="alu_texstab", rho=2700.0, E=70e9, Poisson=0.33)
    n_el = check["elements"]
    length = 0.130 / n_el
    shaft = [ross.ShaftElement(L=length, idl=0.0, odl=0.005, material=steel, n=i,
                               shear_effects=True, rotary_inertia=True, gyroscopic=True)
             for i in range(n_el)]
    disk_node = round(0.065 / length)
    disk = ross.DiskElement.from_geometry(n=disk_node, material=alu, width=0.005, i_d=0.005,
                                          o_d=0.015)
    rotor = ross.Rotor(shaft, [disk], elements)
    modal = rotor.run_modal(speed=SPEED, num_modes=24)
    wd = np.asarray(modal.wd)
    ld = np.asarray(modal.log_dec)
    whirl = list(modal.whirl_direction())
    t_w = np.asarray(modes["frequencies_rad_s"][0])
    t_ld = np.asarray(modes["log_dec"][0])
    t_whirl = modes["whirl"][0]
    w2, ld2 = texstab_translational_film()
    print(f"\nreference rotor without coupling or internal damping at {SPEED:g} rad/s")
    print("| mode | texstab wd [rad/s] | ROSS wd [rad/s] | rel. diff | texstab log dec | "
          "ROSS log dec | texstab log dec, 2 x 2 film | whirl texstab / ROSS |")
    print("|---|---|---|---|---|---|---|---|")
    for i in range(len(t_w)):
        j = int(np.argmin(np.abs(wd - t_w[i])))
        m = int(np.argmin(np.abs(w2 - t_w[i])))
        print(f"| {i + 1} | {t_w[i]:.2f} | {wd[j]:.2f} | {wd[j] / t_w[i] - 1:+.2e} | "
              f"{t_ld[i]:.4f} | {ld[j]:.4f} | {ld2[m]:.4f} | {t_whirl[i]} / {whirl[j]} |")
    print(f"\nROSS {ross.__version__}, texstab bearing mesh as configured")


if __name__ == "__main__":
    main()
