"""``texstab simulate``: direct time integration, the cross-check of HBM and Floquet."""

from __future__ import annotations

import click
import numpy as np

from texstab.config import Config
from texstab.plots.campbell import save
from texstab.plots.orbit import simulation_figure
from texstab.plots.runup import runup_figure
from texstab.system.equilibrium import EquilibriumError
from texstab.system.model import RotorBearingSystem
from texstab.system.operating_point import journal_orbits, solve_operating_point
from texstab.system.profile import parse_ramp
from texstab.system.runup import run_up, threshold_speed
from texstab.system.simulate import simulate as run_simulation

from .common import (
    cavitation_config_options,
    config_label,
    console,
    emit_json,
    operating_point_options,
)


@click.command()
@cavitation_config_options
@operating_point_options
@click.option(
    "--revolutions",
    type=int,
    default=100,
    show_default=True,
    help="Shaft revolutions to integrate.",
)
@click.option(
    "--steps",
    "steps",
    type=int,
    default=128,
    show_default=True,
    help="Fixed time steps per revolution.",
)
@click.option(
    "--from",
    "start",
    type=click.Choice(["equilibrium", "hbm"]),
    default="equilibrium",
    show_default=True,
    help="Initial state: static equilibrium at rest, or the HBM orbit.",
)
@click.option(
    "--perturbation",
    type=float,
    default=0.0,
    show_default=True,
    help="Initial offset of every journal along x, as a fraction of its clearance.",
)
@click.option(
    "--ramp",
    default=None,
    metavar="START:STOP",
    help="Run-up (START < STOP) or run-down through a linear speed ramp [rad/s] over "
    "--duration; replaces --speed and --revolutions.",
)
@click.option(
    "--duration",
    type=float,
    default=1.0,
    show_default=True,
    help="--ramp: duration of the ramp [s].",
)
@click.option(
    "--window",
    type=int,
    default=8,
    show_default=True,
    help="--ramp: revolutions per analysis window (amplitudes, spectrum).",
)
@click.option(
    "--whirl-threshold",
    type=float,
    default=0.02,
    show_default=True,
    help="--ramp: sub-synchronous amplitude / C that counts as whirl.",
)
@click.option(
    "--threshold/--no-threshold",
    default=False,
    show_default=True,
    help="--ramp: also compute the quasi-static stability threshold speed (HBM + Floquet).",
)
@click.option("--json", "as_json", is_flag=True, help="Print a summary as JSON.")
@click.option(
    "--plot",
    type=click.Path(dir_okay=False),
    default=None,
    help="Write orbits, Poincare section and eccentricity history to this file.",
)
def simulate(
    cfg: Config,
    speed: float | None,
    unbalance: float | None,
    revolutions: int,
    steps: int,
    start: str,
    perturbation: float,
    ramp: str | None,
    duration: float,
    window: int,
    whirl_threshold: float,
    threshold: bool,
    as_json: bool,
    plot: str | None,
) -> None:
    """Integrate the rotor on its films in time (Newmark, fixed step, Newton on exact Jacobians).

    Compares the last revolution with the HBM orbit at the same point; with --ramp,
    a run-up / run-down: amplitudes and whirl versus speed, waterfall plot.
    """
    if ramp is not None:
        if speed is not None:
            raise click.UsageError("--speed and --ramp exclude each other")
        ctx = click.get_current_context()
        if ctx.get_parameter_source("revolutions") == click.core.ParameterSource.COMMANDLINE:
            raise click.UsageError("--revolutions and --ramp exclude each other (use --duration)")
        _ramp(cfg, ramp, duration, unbalance, steps, start, perturbation, window,
              whirl_threshold, threshold, as_json, plot)
        return
    speed = speed if speed is not None else cfg.speed
    if speed is None:
        raise click.UsageError("no speed: give --speed or set `speed` in the configuration")
    if revolutions < 1 or steps < 8:
        raise click.BadParameter("need --revolutions >= 1 and --steps >= 8")
    if not np.isfinite(perturbation):
        raise click.BadParameter(f"{perturbation} is not finite", param_hint="--perturbation")
    system = RotorBearingSystem.from_config(cfg)
    try:
        sim = run_simulation(
            system,
            speed,
            unbalance,
            revolutions,
            steps,
            start,  # type: ignore[arg-type]
            perturbation,
        )
    except EquilibriumError as err:
        raise click.ClickException(str(err)) from None
    op = solve_operating_point(system, speed, unbalance)
    names = [b.name for b in cfg.bearings]
    # a run that stopped has no "last revolution" of the asked history: no orbit radius
    amps = {n: sim.last_revolution_amplitude(i) for i, n in enumerate(names)} if sim.success else {}
    hbm_amps = {n: op.amplitudes.bearing(n).orbit_radius for n in names} if op.success else {}
    if plot:
        save(
            simulation_figure(
                sim.t,
                sim.bearings,
                sim.poincare,
                sim.clearances,
                names,
                steps,
                journal_orbits(system, op.harmonics) if op.success else None,
                title=f"{config_label(cfg)}: {speed:g} rad/s, simulated",
            ),
            plot,
        )
    summary = {
        "speed_rad_s": speed,
        "ok": sim.success,
        "revolutions": revolutions,
        "revolutions_done": float((sim.t[-1] - sim.t[0]) * speed / (2 * np.pi)),
        "steps_per_revolution": steps,
        "start": start,
        "failure": sim.message,
        "orbit_radius_last_revolution": amps,
        "hbm_orbit_radius": hbm_amps,
        "hbm_stable": op.stable,
        "periodicity_defect": sim.periodicity_defect(),
        "poincare": {
            n: (sim.poincare[:, i, :] / sim.clearances[i]).tolist() for i, n in enumerate(names)
        },
        "n_film_solves": sim.n_film_solves,
        "wall_s": sim.wall_s,
    }
    if not (sim.success and np.isfinite(summary["periodicity_defect"])):
        summary["periodicity_defect"] = None
    if as_json:
        emit_json(summary)
        if not sim.success:
            raise SystemExit(1)
        return
    console.print(
        f"[bold]{config_label(cfg)}[/bold]: {summary['revolutions_done']:.1f} "
        f"revolutions at {speed:g} rad/s from {start}, {steps} steps/rev, "
        f"{sim.wall_s:.1f} s, {sim.n_film_solves} film solves"
    )
    if not sim.success:
        console.print(
            f"[red]failed[/red] after {summary['revolutions_done']:.2f} of {revolutions} "
            f"revolutions: {sim.message}"
        )
        if plot:
            console.print(f"plot of the history up to the failure written to {plot}")
        raise SystemExit(1)
    for n in names:
        ref = (
            f" (HBM: {hbm_amps[n]:.5f}, {'stable' if op.stable else 'unstable'})"
            if hbm_amps
            else ""
        )
        console.print(f"bearing {n}: orbit radius over the last revolution {amps[n]:.5f} C{ref}")
    console.print(
        f"periodicity defect |x(t) - x(t-T)|/C over the last revolution: "
        f"{sim.periodicity_defect():.3e}"
    )
    if plot:
        console.print(f"plot written to {plot}")


def _ramp(
    cfg: Config,
    text: str,
    duration: float,
    unbalance: float | None,
    steps: int,
    start: str,
    perturbation: float,
    window: int,
    whirl_threshold: float,
    threshold: bool,
    as_json: bool,
    plot: str | None,
) -> None:
    """``simulate --ramp``: the run and its summary."""
    try:
        profile = parse_ramp(text, duration)
    except ValueError as err:
        raise click.BadParameter(str(err), param_hint="--ramp") from None
    if steps < 8:
        raise click.BadParameter("need --steps >= 8")
    system = RotorBearingSystem.from_config(cfg)
    try:
        run = run_up(system, profile, unbalance, steps, start, window,  # type: ignore[arg-type]
                     whirl_threshold, perturbation)
    except (EquilibriumError, ValueError) as err:
        raise click.ClickException(str(err)) from None
    quasi = threshold_speed(system, unbalance, profile.start, profile.stop) if threshold else None
    names = tuple(b.name for b in cfg.bearings)
    sim = run.simulation
    summary = {
        "ramp_rad_s": [profile.start, profile.stop],
        "duration_s": profile.duration,
        "rate_rad_s2": profile.rate,
        "revolutions": float(sim.angles[-1] / (2 * np.pi)),
        "steps_per_revolution_at_top_speed": steps,
        "start": start,
        "failure": sim.message,
        "whirl_threshold_C": whirl_threshold,
        "whirl_speed_rad_s": run.whirl_speed,
        "quasi_static_threshold_rad_s": quasi,
        "speed_rad_s": run.speed.tolist(),
        "amplitude_C": {n: run.amplitude[:, i].tolist() for i, n in enumerate(names)},
        "synchronous_C": {n: run.synchronous[:, i].tolist() for i, n in enumerate(names)},
        "subsynchronous_C": {n: run.subsynchronous[:, i].tolist() for i, n in enumerate(names)},
        "n_film_solves": sim.n_film_solves,
        "wall_s": sim.wall_s,
    }
    if plot:
        save(runup_figure(run, names, f"{config_label(cfg)}: ramp, simulated", quasi), plot)
    if as_json:
        emit_json(summary)
        return
    kind = "run-up" if profile.rate > 0 else "run-down"
    console.print(
        f"[bold]{config_label(cfg)}[/bold]: {kind} {profile.start:g} -> {profile.stop:g} rad/s "
        f"in {profile.duration:g} s ({profile.rate:.4g} rad/s^2, "
        f"{summary['revolutions']:.0f} revolutions) from {start}, {steps} steps/rev at top "
        f"speed, {sim.wall_s:.1f} s, {sim.n_film_solves} film solves"
    )
    if sim.message:
        console.print(f"[red]{sim.message}[/red]")
    if run.whirl_speed is not None:
        event = "dies out" if profile.rate > 0 else "appears"
        whirl = f"{event} at {run.whirl_speed:.1f} rad/s"
    else:
        present = bool(run.subsynchronous.max(axis=1)[-1] > whirl_threshold)
        whirl = "present over the whole ramp" if present else "absent over the whole ramp"
    console.print(
        f"sub-synchronous whirl (> {whirl_threshold:g} C) {whirl}"
        + (f"; quasi-static threshold {quasi:.1f} rad/s" if quasi is not None else "")
    )
    if plot:
        console.print(f"plot written to {plot}")
