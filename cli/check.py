"""``texstab check``: validate a configuration and summarise its rotor."""

from __future__ import annotations

import click
from rich.table import Table

from texstab.config import Config
from texstab.system.build import check_balance, summarize

from .common import config_label, config_options, console, emit_json


@click.command()
@config_options
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
def check(cfg: Config, as_json: bool) -> None:
    """Validate CONFIG and print a summary of the rotor model.

    Statics use the bearings as rigid pinned supports and the couplings as their
    springs; reactions are vertical, positive upwards, in N.
    """
    s = summarize(cfg)
    if as_json:
        emit_json(
            {
                "name": cfg.name,
                "valid": True,
                "nodes": s.n_nodes,
                "dofs": s.n_dofs,
                "elements": s.n_elements,
                "shaft_mass_kg": s.shaft_mass,
                "disk_masses_kg": s.disk_masses,
                "total_mass_kg": s.total_mass,
                "center_of_gravity_m": s.center_of_gravity,
                "polar_inertia_kg_m2": s.polar_inertia,
                "diametral_inertia_kg_m2": s.diametral_inertia,
                "weight_N": s.weight,
                "bearing_nodes": s.bearing_nodes,
                "bearing_reactions_N": s.bearing_reactions,
                "coupling_reactions_N": s.coupling_reactions,
            }
        )
        return
    console.print(f"[bold]{config_label(cfg)}[/bold]: configuration is valid")
    t = Table(title="rotor model", show_header=False)
    t.add_column("quantity")
    t.add_column("value", justify="right")
    t.add_row("shaft length", f"{cfg.shaft_length * 1e3:.3f} mm")
    t.add_row("nodes / elements / DOFs", f"{s.n_nodes} / {s.n_elements} / {s.n_dofs}")
    t.add_row("shaft mass", f"{s.shaft_mass * 1e3:.3f} g")
    for name, m in s.disk_masses.items():
        t.add_row(f"disk {name} mass", f"{m * 1e3:.3f} g")
    t.add_row("total mass", f"{s.total_mass * 1e3:.3f} g")
    t.add_row("weight", f"{s.weight:.4f} N")
    t.add_row("centre of gravity", f"{s.center_of_gravity * 1e3:.3f} mm")
    t.add_row("polar inertia", f"{s.polar_inertia:.4e} kg m^2")
    t.add_row("diametral inertia (about CG)", f"{s.diametral_inertia:.4e} kg m^2")
    console.print(t)
    def share(force: float) -> str:
        return f"{force / s.weight:.1%}" if s.weight > 0.0 else "-"

    r = Table(title="static reactions (bearings rigid, couplings as springs)")
    for col in ("support", "position [mm]", "node", "vertical reaction [N]", "share of weight"):
        r.add_column(col, justify="right" if col != "support" else "left")
    for b in cfg.bearings:
        f = s.bearing_reactions[b.name]
        r.add_row(
            f"bearing {b.name}",
            f"{b.position * 1e3:.2f}",
            str(s.bearing_nodes[b.name]),
            f"{f:.5f}",
            share(f),
        )
    for c in cfg.couplings:
        f = s.coupling_reactions[c.name]
        r.add_row(
            f"coupling {c.name}", f"{c.position * 1e3:.2f}", "", f"{f:.3e}", share(f)
        )
    console.print(r)
    if s.weight > 0.0:
        console.print(
            f"equilibrium check: |sum of reactions - weight| / weight = {check_balance(s):.1e}"
        )
    else:
        console.print("no weight (gravity 0): no static load on the supports")
    if cfg.bearings:
        t = Table(title="bearings")
        for col in (
            "name",
            "position [mm]",
            "L [mm]",
            "C [um]",
            "L/D",
            "mu [Pa s]",
            "p_amb - p_cav [bar]",
            "texture",
            "mesh",
            "cavitation",
        ):
            t.add_column(col)
        for b in cfg.bearings:
            d = 2 * cfg.shaft_radius_at(b.position)
            tex = (
                b.texture.kind
                if b.texture.kind == "smooth"
                else f"{b.texture.kind} hr/C={b.texture.amplitude:g}"
            )
            t.add_row(
                b.name,
                f"{b.position * 1e3:.2f}",
                f"{b.length * 1e3:g}",
                f"{b.clearance * 1e6:g}",
                f"{b.length / d:.3g}",
                f"{b.viscosity:g}",
                f"{(b.ambient_pressure - b.cavitation_pressure) / 1e5:g}",
                tex,
                f"{b.mesh.n_theta}x{b.mesh.n_zeta}",
                b.cavitation,
            )
        console.print(t)
