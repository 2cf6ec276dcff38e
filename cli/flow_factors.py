"""``texstab flow-factors``: homogenized flow factors of a texture over the film."""

from __future__ import annotations

from typing import Any

import click
import numpy as np
from rich.markup import escape
from rich.table import Table

from texstab.config import ConfigError, TextureConfig
from texstab.config.build import build_dataclass
from texstab.config.schema import CELL_TEXTURES, GROOVE_DIRECTIONS, TEXTURE_KINDS
from texstab.config.source import Source
from texstab.film.errors import FilmContactError
from texstab.film.factor_check import FACTOR_NAMES, FactorSources
from texstab.plots.bearing import flow_factor_figure
from texstab.plots.campbell import save
from texstab.system.build import cell_texture_params, texture_cache_dir

from .common import console, emit_json, parse_range, range_option

OPTION_OF_KEY = {
    "amplitude": "--amplitude",
    "dimple_radius": "--dimple-radius",
    "groove_width": "--groove-width",
    "groove_direction": "--groove-direction",
    "cell_resolution": "--cell-resolution",
    "kind": "--texture",
}

HELP = """Flow factors A11, A22, B1 of a texture against the plain film h0/C.

For every h0 of --h-range: the numerical solution of the homogenization cell
problems, the cubic-spline table interpolation used by the film model (the
table texstab caches on disk), and, for the sinusoidal textures (transverse,
longitudinal, sinusoid_transverse, sinusoid_longitudinal; smooth), the closed
form of the paper's Table 1, with the relative errors.

--json keys: texture, amplitude, params, cell_resolution, contact_gap (plain
film at which the surfaces touch), table_range (first and last table node),
table_nodes, h0, cell, table, closed_form (each {a11, a22, b1} lists over h0;
closed_form null without a closed form), relative_error ({table_vs_cell,
cell_vs_closed_form, table_vs_closed_form}: the maximum over h0 per factor;
null without a closed form).
"""


def _texture_config(raw: dict[str, Any]) -> TextureConfig:
    src = Source(data=raw, origin="command line")
    try:
        tc = build_dataclass(TextureConfig, raw, "texture", src)
    except ConfigError as err:
        key = err.path.rpartition(".")[2]
        hint = OPTION_OF_KEY.get(key, "--texture")
        raise click.BadParameter(err.message, param_hint=hint) from None
    return tc


def _h_range(text: str | None, lo: float, hi: float) -> np.ndarray | None:
    """``--h-range`` as plain films inside the table ``[lo, hi]``; ``None``: the default."""
    if text is None:
        return None
    h = parse_range(text, "--h-range", min_count=2)
    if h[0] < lo - 1e-12 or h[-1] > hi + 1e-12:
        raise click.BadParameter(
            f"{text!r}: the table covers h0/C from {lo:.4g} (contact + margin) to {hi:.4g}",
            param_hint="--h-range",
        )
    return h


@click.command("flow-factors", help=HELP)
@click.option(
    "--texture",
    "kind",
    type=click.Choice(TEXTURE_KINDS),
    required=True,
    help="Texture kind (as `bearings[i].texture.kind`).",
)
@click.option(
    "--amplitude",
    type=float,
    metavar="HR",
    help="Amplitude hr/C (sinusoid amplitude, dimple or groove depth); 0 for smooth.",
)
@click.option("--dimple-radius", type=float, help="dimples: radius / cell side.")
@click.option("--groove-width", type=float, help="grooves: width / period.")
@click.option(
    "--groove-direction",
    type=click.Choice(GROOVE_DIRECTIONS),
    help="grooves: transverse (default) or longitudinal.",
)
@click.option("--cell-resolution", type=int, help="Finite volumes per side of the unit cell "
              "(default 64).")
@range_option(
    "--h-range",
    "Plain films h0/C: N values from A to B (default: from the first table node, just "
    "above contact, to 2, 25 values).",
)
@click.option("--json", "as_json", is_flag=True, help="Print the results as JSON.")
@click.option("--plot", type=click.Path(dir_okay=False), help="Write the figure to this file.")
def flow_factors_command(
    kind: str,
    amplitude: float | None,
    dimple_radius: float | None,
    groove_width: float | None,
    groove_direction: str | None,
    cell_resolution: int | None,
    h_range: str | None,
    as_json: bool,
    plot: str | None,
) -> None:
    if amplitude is None:
        if kind != "smooth":
            raise click.BadParameter(
                f"texture {kind!r} needs an amplitude hr/C", param_hint="--amplitude"
            )
        amplitude = 0.0
    raw: dict[str, Any] = {"kind": kind, "amplitude": amplitude}
    for key, value in (
        ("dimple_radius", dimple_radius),
        ("groove_width", groove_width),
        ("groove_direction", groove_direction),
    ):
        if value is not None:
            raw[key] = value
    if cell_resolution is not None and kind in CELL_TEXTURES:
        raw["cell_resolution"] = cell_resolution
    tc = _texture_config(raw)
    # closed-form kinds are solved as cells too (for the comparison): they take a resolution
    if cell_resolution is not None and cell_resolution < 8:
        raise click.BadParameter("must be at least 8", param_hint="--cell-resolution")
    params = cell_texture_params(tc) if kind in CELL_TEXTURES else {}
    n_cell = 64 if cell_resolution is None else cell_resolution
    try:
        sources = FactorSources.build(kind, tc.amplitude, params, n_cell, texture_cache_dir())
    except ValueError as err:
        raise click.UsageError(f"--texture {kind}: {err}") from None
    table, grid = sources.table, sources.grid
    try:
        cmp = sources.compare(_h_range(h_range, table.contact_gap, table.h_max))
    except FilmContactError as err:
        raise click.BadParameter(str(err), param_hint="--h-range") from None
    h = cmp.h0
    cell, tabled, closed = cmp.cell, cmp.table, cmp.closed_form
    title = f"{kind}, hr/C = {tc.amplitude:g}" + (f" {params}" if params else "")
    if plot:
        save(
            flow_factor_figure(
                h, cell, tabled, closed, table.h0, grid.contact_gap, title=f"flow factors: {title}"
            ),
            plot,
        )
    if as_json:
        emit_json(
            {
                "texture": kind,
                "amplitude": tc.amplitude,
                "params": params,
                "cell_resolution": n_cell,
                "contact_gap": sources.contact_gap,
                "table_range": [table.contact_gap, table.h_max],
                "table_nodes": table.h0,
                "h0": h,
                "cell": cell,
                "table": tabled,
                "closed_form": closed,
                "relative_error": cmp.errors,
            }
        )
        return
    console.print(
        f"[bold]flow factors[/bold]: {escape(title)}; contact at h0/C = "
        f"{sources.contact_gap:.4g}, table from {table.contact_gap:.4g} to "
        f"{table.h_max:.4g} ({table.h0.size} nodes, {n_cell} x {n_cell} cell)"
    )
    t = Table()
    cols = ["h0/C", "A11", "A22", "B1", "table vs cell"]
    if closed is not None:
        cols.append("cell vs closed form")
    for c in cols:
        t.add_column(c, justify="right")
    for i, x in enumerate(h):
        row = [f"{x:.4f}", *(f"{cell[n][i]:.6g}" for n in FACTOR_NAMES)]
        row.append(f"{cmp.table_vs_cell[i]:.2e}")
        if closed is not None:
            row.append(f"{cmp.cell_vs_closed_form[i]:.2e}")
        t.add_row(*row)
    console.print(t)
    console.print(
        "A11, A22, B1: numerical cell solution; errors: max relative error of the three factors"
    )
    if plot:
        console.print(f"figure written to {plot}")
