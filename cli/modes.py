"""``texstab modes``: damped natural frequencies over speed and the Campbell diagram."""

from __future__ import annotations

import click
import numpy as np
from rich.table import Table

from texstab.config import Config
from texstab.plots.campbell import campbell_figure, save
from texstab.system.linear import SUPPORTS, campbell

from .common import config_label, config_options, console, emit_json, parse_range


def parse_speeds(text: str) -> np.ndarray:
    """``"A:B:N"`` (N evenly spaced from A to B) or ``"a,b,c"``, in rad/s, finite and >= 0."""
    if ":" in text:
        speeds = parse_range(text, "--speeds")
    else:
        try:
            speeds = np.array([float(v) for v in text.split(",")])
        except ValueError:
            raise click.BadParameter(
                f"{text!r}: write START:STOP:COUNT or a comma list, in rad/s",
                param_hint="--speeds",
            ) from None
    if not np.all(np.isfinite(speeds)) or np.any(speeds < 0.0):
        raise click.BadParameter(
            f"{text!r}: speeds must be finite and >= 0 rad/s", param_hint="--speeds"
        )
    return speeds + 0.0  # -0 is 0


@click.command()
@config_options
@click.option(
    "--speeds",
    default="0:3000:13",
    show_default=True,
    help="Spin speeds in rad/s: START:STOP:COUNT or a comma-separated list.",
)
@click.option(
    "--support",
    type=click.Choice(SUPPORTS),
    default="rigid",
    show_default=True,
    help="free: no bearings; rigid: pinned at the bearing centres; springs: isotropic "
    "springs of --bearing-stiffness at the bearing centres; film: the bearing films "
    "linearised at the static equilibrium at each speed.",
)
@click.option(
    "--bearing-stiffness",
    type=float,
    default=None,
    metavar="N_PER_M",
    help="Bearing spring stiffness in N/m (for --support springs).",
)
@click.option(
    "--modes",
    "n_modes",
    type=int,
    default=6,
    show_default=True,
    help="Number of modes to report per speed.",
)
@click.option("--json", "as_json", is_flag=True, help="Print the results as JSON.")
@click.option(
    "--plot",
    type=click.Path(dir_okay=False),
    default=None,
    help="Write the Campbell diagram to this file (png, pdf, svg).",
)
def modes(
    cfg: Config,
    speeds: str | None,
    support: str,
    bearing_stiffness: float | None,
    n_modes: int,
    as_json: bool,
    plot: str | None,
) -> None:
    """Damped natural frequencies, log decrements and whirl directions over speed.

    Frequencies are in rad/s, ascending at each speed; the log decrement is
    -2 pi Re(lambda)/Im(lambda) (negative: unstable).  Couplings always stay as
    configured.
    """
    if support == "springs" and bearing_stiffness is None:
        raise click.BadParameter(
            "--support springs needs --bearing-stiffness N_PER_M", param_hint="--bearing-stiffness"
        )
    values = parse_speeds(speeds or ("100:3000:30" if support == "film" else "0:3000:13"))
    if np.any(np.diff(values) <= 0.0):
        raise click.BadParameter(
            f"{speeds!r}: a Campbell diagram needs strictly increasing speeds",
            param_hint="--speeds",
        )
    try:
        data = campbell(cfg, values, support, bearing_stiffness, n_modes)
    except ValueError as err:
        raise click.UsageError(str(err)) from None
    if plot:
        fig = campbell_figure(
            data.speeds,
            data.frequencies,
            data.whirl,
            data.log_dec,
            title=f"{config_label(cfg)}: Campbell diagram ({support} supports)",
            critical=data.critical_speeds,
        )
        save(fig, plot)
    if as_json:
        emit_json(
            {
                "speeds": data.speeds,
                "frequencies_rad_s": data.frequencies,
                "whirl": data.whirl,
                "log_dec": data.log_dec,
                "damping_ratio": data.damping_ratio,
                "support": support,
                "critical_speeds_rad_s": data.critical_speeds,
            }
        )
        return
    console.print(
        f"[bold]{config_label(cfg)}[/bold]: modes with {support} supports"
        + (f" ({bearing_stiffness:g} N/m)" if support == "springs" else "")
    )
    t = Table()
    for col in (
        "speed [rad/s]",
        "mode",
        "frequency [rad/s]",
        "whirl",
        "log dec [-]",
        "damping ratio [-]",
    ):
        t.add_column(col, justify="left" if col == "whirl" else "right")
    for w, fs, ds, zs, ws in zip(
        data.speeds, data.frequencies, data.log_dec, data.damping_ratio, data.whirl, strict=True
    ):
        for k, (f, d, z, kind) in enumerate(zip(fs, ds, zs, ws, strict=True)):
            t.add_row(
                f"{w:g}" if k == 0 else "",
                str(k + 1),
                f"{f:.6g}",
                kind,
                f"{d:+.4g}",
                f"{z:+.3g}",
                end_section=k == len(fs) - 1,
            )
    console.print(t)
    if data.critical_speeds.size:
        crit = ", ".join(f"{c:.5g}" for c in data.critical_speeds)
        what = (
            "whirl onset speeds (the least stable mode's growth rate changes sign)"
            if support == "film"
            else "forward critical speeds in range (1x crossings)"
        )
        console.print(f"{what}: {crit} rad/s")
    if plot:
        console.print(f"Campbell diagram written to {plot}")
