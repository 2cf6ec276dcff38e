"""``texstab solve``: the synchronous unbalance response at one operating point."""

from __future__ import annotations

import dataclasses

import click
from rich.table import Table

from texstab.config import Config
from texstab.plots.campbell import save
from texstab.plots.orbit import orbit_figure
from texstab.system.model import RotorBearingSystem
from texstab.system.operating_point import journal_orbits, solve_operating_point

from .common import (
    cavitation_config_options,
    config_label,
    console,
    emit_json,
    operating_point_options,
)

#: The documented JSON keys of a bearing's orbit measures (docs/commands.md).
_BEARING_KEYS = (
    "max_eccentricity",
    "orbit_radius",
    "peak_to_peak_x_m",
    "peak_to_peak_y_m",
    "h_min",
)


def solver_options(func):
    """--harmonics and --samples overriding the configuration's solver settings."""
    func = click.option(
        "--samples",
        type=int,
        default=None,
        help="AFT time samples per period Nt (default: solver.samples).",
    )(func)
    return click.option(
        "--harmonics",
        type=int,
        default=None,
        help="Number of harmonics Nh (default: solver.harmonics).",
    )(func)


def resolved_solver(cfg: Config, harmonics: int | None, samples: int | None):
    s = cfg.solver
    nh = harmonics if harmonics is not None else s.harmonics
    nt = samples if samples is not None else max(s.samples, 2 * nh + 1)
    if nh < 1 or nt < 2 * nh + 1:
        raise click.BadParameter(f"need --harmonics >= 1 and --samples >= 2 Nh + 1 = {2 * nh + 1}")
    return dataclasses.replace(s, harmonics=nh, samples=nt)


@click.command()
@cavitation_config_options
@operating_point_options
@solver_options
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON.")
@click.option(
    "--plot",
    type=click.Path(dir_okay=False),
    default=None,
    help="Write the orbits and the multipliers to this file.",
)
def solve(
    cfg: Config,
    speed: float | None,
    unbalance: float | None,
    harmonics: int | None,
    samples: int | None,
    as_json: bool,
    plot: str | None,
) -> None:
    """Periodic unbalance response by harmonic balance and its Floquet stability."""
    speed = speed if speed is not None else cfg.speed
    if speed is None:
        raise click.UsageError("no speed: give --speed or set `speed` in the configuration")
    solver = resolved_solver(cfg, harmonics, samples)
    system = RotorBearingSystem.from_config(cfg)
    op = solve_operating_point(system, speed, unbalance, solver)
    u = (
        op.unbalance
        if op.unbalance is not None
        else (cfg.unbalance[0].magnitude if cfg.unbalance else 0.0)
    )
    amplitudes = op.amplitudes
    if amplitudes is None:  # a failed point: the documented keys, without values
        amp = {b.name: dict.fromkeys(_BEARING_KEYS) for b in cfg.bearings}
        disks = {d.name: {"orbit_radius_m": None} for d in cfg.disks}
    else:
        amp = {
            a.name: dict(
                zip(
                    _BEARING_KEYS,
                    (a.max_eccentricity, a.orbit_radius, a.peak_to_peak_x, a.peak_to_peak_y,
                     a.h_min),
                    strict=True,
                )
            )
            for a in amplitudes.bearings
        }
        disks = {d.name: {"orbit_radius_m": d.orbit_radius} for d in amplitudes.disks}
    if plot and op.success:
        save(
            orbit_figure(
                journal_orbits(system, op.harmonics),
                op.multipliers,
                title=f"{config_label(cfg)}: {speed:g} rad/s, unbalance {u * 1e6:.4g} g mm",
                stable=op.stable,
            ),
            plot,
        )
    if as_json:
        emit_json(
            {
                "speed_rad_s": speed,
                "unbalance_kg_m": u,
                "cavitation": {b.name: b.cavitation for b in cfg.bearings},
                # the documented keys: converged = the harmonic balance converged
                "converged": op.status in ("converged", "stability failed"),
                "failure": "" if op.success else op.message,
                "stable": op.stable,
                "multipliers": [[m.real, m.imag] for m in op.multipliers],
                "spectral_radius": op.spectral_radius if op.success else None,
                "critical_type": op.bifurcation,
                "amplitude": {
                    "bearings": amp,
                    "disks": disks,
                    "h_min": amplitudes.h_min if amplitudes is not None else None,
                },
                "harmonics": solver.harmonics,
                "samples": solver.samples,
                "iterations": op.nit,
                "residual_norms": op.residual_norms.tolist(),
                "n_film_solves": op.n_film_solves,
                "wall_s": op.wall_s,
            }
        )
        if not op.success:
            raise SystemExit(1)
        return
    head = f"[bold]{config_label(cfg)}[/bold] at {speed:g} rad/s, unbalance {u * 1e6:.4g} g mm"
    models = ", ".join(sorted({b.cavitation for b in cfg.bearings}))
    console.print(head + f" (Nh = {solver.harmonics}, Nt = {solver.samples}, cavitation {models})")
    if not op.success:
        console.print(f"[red]failed[/red]: {op.message}")
        raise SystemExit(1)
    verdict = "[green]stable[/green]" if op.stable else f"[red]unstable[/red] ({op.bifurcation})"
    console.print(
        f"harmonic balance converged in {op.nit} iterations, "
        f"{op.n_film_solves} film solves, {op.wall_s:.2f} s"
    )
    console.print(f"orbit is {verdict}: spectral radius {op.spectral_radius:.6f}")
    t = Table(title="journal orbits")
    for col in ("bearing", "max |u|/C", "orbit radius/C", "p-p x [um]", "p-p y [um]", "h_min/C"):
        t.add_column(col, justify="right")
    for name, a in amp.items():
        t.add_row(
            name,
            f"{a['max_eccentricity']:.4f}",
            f"{a['orbit_radius']:.4f}",
            f"{a['peak_to_peak_x_m'] * 1e6:.4f}",
            f"{a['peak_to_peak_y_m'] * 1e6:.4f}",
            f"{a['h_min']:.4f}",
        )
    console.print(t)
    for name, d in disks.items():
        console.print(f"disk {name}: orbit radius {d['orbit_radius_m'] * 1e6:.4f} um")
    mu = ", ".join(f"{m.real:+.4f}{m.imag:+.4f}j" for m in op.multipliers[:4])
    console.print(f"leading multipliers: {mu}")
    if plot:
        console.print(f"orbit plot written to {plot}")

