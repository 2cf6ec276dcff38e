"""``texstab bearing``: steady characteristics of one configured journal bearing."""

from __future__ import annotations

from typing import Any

import click
import numpy as np
from rich.markup import escape
from rich.table import Table

from texstab.config import Config, ConfigError, build_config, load_source
from texstab.config.source import apply_override
from texstab.film.characteristics import BearingCharacteristics
from texstab.film.coefficients import coefficients_over_speed
from texstab.film.errors import FilmContactError, FilmConvergenceError
from texstab.film.steady import CAVITATION_MODELS, bearing_characteristics, design_chart
from texstab.plots.bearing import design_chart_figure, pressure_figure
from texstab.plots.campbell import save
from texstab.system.build import film_bearing

from .common import (
    Quantity,
    config_label,
    console,
    emit_json,
    parse_range,
    range_option,
    set_option,
)

COEFFICIENTS = ("Kxx", "Kxy", "Kyx", "Kyy", "Cxx", "Cxy", "Cyx", "Cyy")

HELP = """Steady characteristics of one journal bearing of the configuration.

Place the journal with exactly one of:

\b
  --eccentricity E     eccentricity ratio e/C; the line of centres at --attitude
                       DEG from the downward vertical (-y) in the direction of
                       rotation, or by default where the film load is vertical
  --load W             a vertical load W (N) on the journal along -y, carried at
                       the equilibrium found by Newton on the film force
  --tilt E1:E2         a tilted journal with eccentricity ratios E1 at z = -L/2
                       and E2 at z = +L/2 along one line of centres
  --sweep-eccentricity A:B:N
                       the design chart over N eccentricities from A to B

--json prints bearing, speed_rad_s, cavitation, texture, mesh and
pressure_scale_Pa (P = 12 mu Omega (R/C)^2), then, per point: eccentricity,
position_angle_deg (line of centres from x towards y), attitude_deg (load line
to line of centres, in the direction of rotation), load_N, load_vector_N (the
external load balanced by the film), sommerfeld (mu N/Pm (R/C)^2, N in rev/s,
Pm = W/(2RL)), h_min (units of C), h_min_m, p_max_Pa (peak film pressure above
the cavitation pressure), p_max_gauge_Pa, p_max_theta_deg, p_max_zeta (z/L),
cavitated_fraction, friction_torque_N_m, petroff_torque_N_m,
friction_coefficient (torque/(W R)), side_flow_m3_s, stiffness_N_m and
damping_N_s_m ([[xx, xy], [yx, yy]], K = -dF/du), stiffness_dimensionless
(K C/W), damping_dimensionless (D C Omega/W), coefficients_dimensionless (the 8
Lund coefficients by name) and sources (which model produced each output).
--tilt adds edge_eccentricities, moment_N_m and the 4 x 4 stiffness_full_N_m /
damping_full (q = u_x, u_y, s_x, s_y). A sweep prints {"points": [...]} with
the same keys. Outputs a model cannot give are null, with the reason in sources.

With --load or --eccentricity, --speeds A:B:N gives the eight stiffness and
damping coefficients at N speeds from A to B rad/s instead (Reynolds film): a
table, or --csv / --json with the columns speed_rad_s, eccentricity,
attitude_deg, load_N, kxx_N_m ... kyy_N_m, cxx_N_s_m ... cyy_N_s_m
(docs/commands.md, with a recipe for a ROSS BearingElement).
"""


def _open_range(text: str, option: str, lo: float, hi: float) -> np.ndarray:
    """``"A:B:N"`` -> N values from A to B, all in the open interval (lo, hi)."""
    values = parse_range(text, option)
    if not ((values > lo) & (values < hi)).all():
        raise click.BadParameter(
            f"{text!r}: every value must lie in ({lo:g}, {hi:g})", param_hint=option
        )
    return values


def _pair(text: str, option: str) -> tuple[float, float]:
    try:
        a, b = (float(v) for v in text.split(":"))
    except ValueError:
        raise click.BadParameter(f"{text!r}: write E1:E2", param_hint=option) from None
    if not (0.0 <= a < 1.0 and 0.0 <= b < 1.0):
        raise click.BadParameter(
            f"{text!r}: edge eccentricity ratios must lie in [0, 1)", param_hint=option
        )
    return a, b


def _load(
    config: str | None, overrides: tuple[str, ...], name: str | None, texture: str | None
) -> tuple[Config, int]:
    """The configuration with ``--set`` and then ``--texture KIND[:AMPLITUDE]`` applied to
    the chosen bearing, validated once, and that bearing's index."""
    src = load_source(config, overrides)
    raw = src.data.get("bearings") if isinstance(src.data, dict) else None
    raw = raw if isinstance(raw, list) else []
    # the names validate() gives: the configured one, else A, B, C, ... by position
    names = [
        (b.get("name") if isinstance(b, dict) else None) or chr(ord("A") + i)
        for i, b in enumerate(raw)
    ]
    if not names:
        raise click.UsageError("the configuration has no bearings")
    if name is None:
        index = 0
    elif name in names:
        index = names.index(name)
    else:
        raise click.BadParameter(
            f"no bearing {name!r}; defined: {', '.join(names)}", param_hint="--bearing"
        )
    if texture is None:
        return build_config(src), index
    kind, _, amp = texture.partition(":")
    try:
        apply_override(src, f"bearings[{index}].texture.kind={kind.strip()}")
        apply_override(src, f"bearings[{index}].texture.amplitude={amp.strip() or 0}")
    except ConfigError as err:
        raise click.BadParameter(str(err), param_hint="--texture") from None
    try:
        return build_config(src), index
    except ConfigError as err:
        if err.path.startswith(f"bearings[{index}].texture"):
            raise click.BadParameter(f"{err.path}: {err.message}", param_hint="--texture") from None
        raise


def _matrix(m: np.ndarray | None) -> Any:
    return None if m is None else np.asarray(m).tolist()


def _point(ch: BearingCharacteristics) -> dict[str, Any]:
    """The JSON object of one point (keys as in HELP)."""
    out: dict[str, Any] = {
        "eccentricity": ch.eccentricity,
        "position_angle_deg": ch.position_angle_deg,
        "attitude_deg": ch.attitude_deg,
        "load_N": ch.load_magnitude,
        "load_vector_N": ch.load.tolist(),
        "sommerfeld": ch.sommerfeld,
        "h_min": ch.h_min_ratio,
        "h_min_m": ch.h_min,
        "p_max_Pa": ch.p_max,
        "p_max_gauge_Pa": ch.p_max_absolute,
        "p_max_theta_deg": float(np.degrees(ch.p_max_theta)),
        "p_max_zeta": ch.p_max_zeta,
        "cavitated_fraction": ch.cavitated_fraction,
        "friction_torque_N_m": ch.friction_torque,
    }
    if ch.edge_eccentricities is None:
        out["petroff_torque_N_m"] = ch.petroff_torque
    out["friction_coefficient"] = ch.friction_coefficient
    out["side_flow_m3_s"] = ch.side_flow
    if ch.edge_eccentricities is not None:  # the tilted journal's keys, in their order
        out["petroff_torque_N_m"] = ch.petroff_torque
        out["edge_eccentricities"] = list(ch.edge_eccentricities)
        out["moment_N_m"] = ch.moment.tolist()
        out["stiffness_full_N_m"] = ch.stiffness_full.tolist()
        out["damping_full"] = _matrix(ch.damping_full)
    out["stiffness_N_m"] = ch.stiffness.tolist()
    out["damping_N_s_m"] = _matrix(ch.damping)
    kd, dd = ch.stiffness_dimensionless, ch.damping_dimensionless
    names = dict(zip(COEFFICIENTS[:4], kd.ravel().tolist(), strict=True))
    dvals = [None] * 4 if dd is None else dd.ravel().tolist()
    names.update(dict(zip(COEFFICIENTS[4:], dvals, strict=True)))
    out["stiffness_dimensionless"] = kd.tolist()
    out["damping_dimensionless"] = _matrix(dd)
    out["coefficients_dimensionless"] = names
    out["sources"] = dict(ch.sources)
    return out


def _check_finite(data: Any, what: str) -> None:
    flat = []

    def walk(v: Any) -> None:
        if isinstance(v, dict):
            for x in v.values():
                walk(x)
        elif isinstance(v, list | tuple):
            for x in v:
                walk(x)
        elif isinstance(v, float):
            flat.append(v)

    walk(data)
    if not np.isfinite(flat).all():
        raise click.UsageError(f"{what}: non-finite result (the film carries no load?)")


def _fail(option: str, err: Exception) -> click.UsageError:
    return click.UsageError(f"{option}: {err}")


@click.command(help=HELP)
@click.argument("config", required=False, type=click.Path(dir_okay=False))
@set_option
@click.option("--bearing", "name", help="Bearing name (default: the first one).")
@click.option("--eccentricity", type=float, help="Eccentricity ratio e/C in (0, 1).")
@click.option(
    "--attitude",
    type=float,
    metavar="DEG",
    help="With --eccentricity or --tilt: line of centres at DEG from the downward vertical, "
    "in the direction of rotation (default: where the film load is vertical).",
)
@click.option(
    "--load",
    type=Quantity("force", "N"),
    help="Vertical load on the journal along -y, in N (or with a unit).",
)
@click.option("--tilt", metavar="E1:E2", help="Edge eccentricity ratios.")
@range_option("--sweep-eccentricity", "Design chart over N eccentricity ratios from A to B.",
              "sweep")
@click.option(
    "--speed",
    type=Quantity("angular_speed", "rad/s"),
    help="Shaft speed in rad/s (or with a unit, e.g. 24000rpm); default: config speed.",
)
@range_option(
    "--speeds",
    "With --load or --eccentricity: the eight stiffness and damping coefficients at "
    "N speeds from A to B rad/s, as a table (--json, --csv); see docs/commands.md.",
)
@click.option("--csv", "as_csv", is_flag=True, help="With --speeds: print the table as CSV.")
@click.option(
    "--cavitation",
    type=click.Choice(CAVITATION_MODELS),
    help="Cavitation model (default: the bearing's `cavitation`). jfo: mass-conserving "
    "steady film; its exact stiffness, no damping.",
)
@click.option(
    "--texture",
    metavar="KIND[:AMPLITUDE]",
    help="Replace the bearing's texture kind and amplitude hr/C, e.g. transverse:0.5 "
    "(applied after --set, so --set can give the texture's other parameters).",
)
@click.option("--json", "as_json", is_flag=True, help="Print the results as JSON.")
@click.option(
    "--plot",
    type=click.Path(dir_okay=False),
    help="Write the pressure field (or, with a sweep, the design chart) to this file.",
)
def bearing(
    config: str | None,
    overrides: tuple[str, ...],
    name: str | None,
    eccentricity: float | None,
    attitude: float | None,
    load: float | None,
    tilt: str | None,
    sweep: str | None,
    speed: float | None,
    speeds: str | None,
    as_csv: bool,
    cavitation: str | None,
    texture: str | None,
    as_json: bool,
    plot: str | None,
) -> None:
    chosen = [
        k
        for k, v in (
            ("--eccentricity", eccentricity),
            ("--load", load),
            ("--tilt", tilt),
            ("--sweep-eccentricity", sweep),
        )
        if v is not None
    ]
    if len(chosen) != 1:
        raise click.UsageError(
            "give exactly one of --eccentricity, --load, --tilt, --sweep-eccentricity"
            + (f" (got {', '.join(chosen)})" if chosen else "")
        )
    if attitude is not None and (load is not None or sweep is not None):
        raise click.BadParameter("goes with --eccentricity or --tilt only", param_hint="--attitude")
    if attitude is not None and not np.isfinite(attitude):
        raise click.BadParameter(f"{attitude} is not finite", param_hint="--attitude")
    if speeds is not None or as_csv:
        _speed_table(config, overrides, name, texture, speeds, load, eccentricity, chosen[0],
                     speed, cavitation, attitude, as_json, as_csv, plot)
        return
    cfg, index = _load(config, overrides, name, texture)
    omega = speed if speed is not None else cfg.speed
    if omega is None:
        raise click.UsageError("no speed: give --speed or set `speed` in the configuration")
    if not omega > 0:
        raise click.BadParameter("must be positive", param_hint="--speed")
    bc = cfg.bearings[index]
    model = cavitation or bc.cavitation
    try:
        film = film_bearing(cfg, index)
    except ValueError as err:
        raise click.UsageError(f"bearings[{index}].texture: {err}") from None
    head = {
        "bearing": bc.name,
        "speed_rad_s": omega,
        "cavitation": model,
        "texture": {"kind": bc.texture.kind, "amplitude": bc.texture.amplitude},
        "mesh": {"n_theta": film.n_theta, "n_zeta": film.n_zeta},
        "pressure_scale_Pa": film.pressure_scale(omega),
    }
    label = f"{config_label(cfg)}, bearing {bc.name}, {omega:g} rad/s, {model}"
    if bc.texture.kind != "smooth":
        label += f", {bc.texture.label} texture"
    if tilt is not None:
        label += f", tilted journal e1:e2 = {tilt}"
    if sweep is not None:
        _sweep(
            film,
            _open_range(sweep, "--sweep-eccentricity", 0.0, 1.0),
            omega,
            model,
            head,
            label,
            as_json,
            plot,
        )
        return
    option = chosen[0]
    edges = _pair(tilt, "--tilt") if tilt is not None else None
    if load is not None and not load > 0:
        raise click.BadParameter("must be positive", param_hint="--load")
    if eccentricity is not None and not 0.0 < eccentricity < 1.0:
        raise click.BadParameter("must lie in (0, 1)", param_hint="--eccentricity")
    try:
        ch = bearing_characteristics(
            film, omega, eccentricity=eccentricity, load=load, tilt=edges,
            attitude_deg=attitude, cavitation=model,
        )
    except (FilmContactError, FilmConvergenceError) as err:
        raise _fail(option, err) from None
    point = _point(ch)
    _check_finite(point, option)
    if plot:
        _pressure_plot(film, ch.solution.pressure, ~ch.solution.active, omega, label, plot)
    if as_json:
        emit_json({**head, **point})
        return
    _print_point(head, point, label)
    if plot:
        console.print(f"pressure field written to {plot}")


def _speed_table(config, overrides, name, texture, speeds, load, eccentricity, option,
                 speed, cavitation, attitude, as_json, as_csv, plot) -> None:
    """``--speeds``: the coefficients versus speed (texstab.film.coefficients)."""
    if speeds is None:
        raise click.UsageError("--csv goes with --speeds")
    if option not in ("--load", "--eccentricity"):
        raise click.BadParameter(f"goes with --load or --eccentricity, not {option}",
                                 param_hint="--speeds")
    for given, what in ((speed, "--speed"), (attitude, "--attitude"), (plot, "--plot")):
        if given is not None:
            raise click.BadParameter(f"not with {what}", param_hint="--speeds")
    if as_json and as_csv:
        raise click.UsageError("give one of --json and --csv")
    values = _open_range(speeds, "--speeds", 0.0, np.inf)
    if load is not None and not load > 0:
        raise click.BadParameter("must be positive", param_hint="--load")
    if eccentricity is not None and not 0.0 < eccentricity < 1.0:
        raise click.BadParameter("must lie in (0, 1)", param_hint="--eccentricity")
    cfg, index = _load(config, overrides, name, texture)
    bc = cfg.bearings[index]
    if (cavitation or bc.cavitation) != "reynolds":
        raise click.BadParameter(
            "the coefficients need the Reynolds film (jfo has no damping)", param_hint="--speeds"
        )
    film = film_bearing(cfg, index)
    try:
        table = coefficients_over_speed(film, values, load=load, eccentricity=eccentricity)
    except (FilmContactError, FilmConvergenceError) as err:
        raise _fail(option, err) from None
    columns = {
        "speed_rad_s": table.speeds,
        "eccentricity": table.eccentricity,
        "attitude_deg": table.attitude_deg,
        "load_N": table.load,
        **{
            f"{k}_{'N_m' if k[0] == 'k' else 'N_s_m'}": v for k, v in table.columns().items()
        },
    }
    for key, column in columns.items():
        if not np.all(np.isfinite(column)):
            raise click.ClickException(f"{option}: non-finite {key} (film solve failed)")
    if as_json:
        emit_json(
            {
                "bearing": bc.name,
                "cavitation": "reynolds",
                "texture": {"kind": bc.texture.kind, "amplitude": bc.texture.amplitude},
                "mesh": {"n_theta": film.n_theta, "n_zeta": film.n_zeta},
                "at": {"load_N": load} if load is not None else {"eccentricity": eccentricity},
                **columns,
            }
        )
        return
    if as_csv:
        click.echo(",".join(columns))
        for row in zip(*columns.values(), strict=True):
            click.echo(",".join(f"{v:.10g}" for v in row))
        return
    at = f"load {load:g} N" if load is not None else f"eccentricity {eccentricity:g}"
    coeffs = table.columns()
    parts = ((COEFFICIENTS[:4], "stiffness [N/m]"), (COEFFICIENTS[4:], "damping [N s/m]"))
    for names, unit in parts:
        t = Table(title=f"{config_label(cfg)}, bearing {bc.name}, {at}: {unit}")
        for col in ("speed [rad/s]", "e/C", "attitude [deg]", *names):
            t.add_column(col, justify="right")
        for i, w in enumerate(table.speeds):
            t.add_row(
                f"{w:g}",
                f"{table.eccentricity[i]:.4f}",
                f"{table.attitude_deg[i]:.2f}",
                *(f"{coeffs[k.lower()][i]:.4g}" for k in names),
            )
        console.print(t)


def _pressure_plot(film, pressure, cav, omega, label, plot) -> None:
    m = film.mesh
    full = np.zeros(pressure.shape, dtype=bool)
    full[1:-1] = cav
    gauge = (film.pressure_scale(omega) * pressure + film.p_cavitation) / 1e5
    z = (m.zeta * film.length) * 1e3
    save(
        pressure_figure(
            m.theta, z, gauge, full, title=label, pressure_label="gauge pressure [bar]"
        ),
        plot,
    )


def _sweep(film, values, omega, model, head, label, as_json, plot) -> None:
    try:
        points = [_point(ch) for ch in design_chart(film, values, omega, model)]
    except (FilmContactError, FilmConvergenceError) as err:
        raise _fail("--sweep-eccentricity", err) from None
    for eps, point in zip(values, points, strict=True):
        _check_finite(point, f"--sweep-eccentricity at {eps:.4g}")
    if plot:
        damping = None if model == "jfo" else [p["damping_dimensionless"] for p in points]
        save(
            design_chart_figure(
                values,
                [p["sommerfeld"] for p in points],
                [p["attitude_deg"] for p in points],
                [p["stiffness_dimensionless"] for p in points],
                damping,
                title=f"{label}: design chart",
            ),
            plot,
        )
    if as_json:
        emit_json({**head, "points": points})
        return
    console.print(f"[bold]{label}[/bold]: design chart (load vertical, along -y)")
    main = Table()
    for c in ("e/C", "S", "W [N]", "attitude [deg]", "h_min/C", "p_max [MPa]", "f"):
        main.add_column(escape(c), justify="right")
    for p in points:
        main.add_row(
            f"{p['eccentricity']:.3f}",
            f"{p['sommerfeld']:.4g}",
            f"{p['load_N']:.4g}",
            f"{p['attitude_deg']:.2f}",
            f"{p['h_min']:.3f}",
            f"{p['p_max_Pa'] / 1e6:.4g}",
            f"{p['friction_coefficient']:.4g}",
        )
    console.print(main)
    for title, names in (
        ("stiffness K C/W", COEFFICIENTS[:4]),
        ("damping D C Omega/W", COEFFICIENTS[4:]),
    ):
        t = Table(title=title)
        t.add_column("e/C", justify="right")
        for n in names:
            t.add_column(n, justify="right")
        for p in points:
            co = p["coefficients_dimensionless"]
            t.add_row(f"{p['eccentricity']:.3f}", *(_fmt(co[n], ".4g") for n in names))
        console.print(t)
    console.print("f = friction torque / (W R); p_max above the cavitation pressure")
    _print_sources(points[0]["sources"])
    if plot:
        console.print(f"design chart written to {plot}")


def _print_sources(sources: dict[str, str]) -> None:
    for what, src in sources.items():
        console.print(f"[dim]{escape(what)}: {escape(src)}[/dim]")


def _fmt(v: Any, spec: str) -> str:
    return "n/a" if v is None else format(v, spec)


def _print_point(head: dict[str, Any], p: dict[str, Any], label: str) -> None:
    console.print(
        f"[bold]{label}[/bold] (texture {head['texture']['kind']}"
        f" {head['texture']['amplitude']:g}, grid {head['mesh']['n_theta']} x "
        f"{head['mesh']['n_zeta']})"
    )
    t = Table(show_header=False)
    t.add_column("quantity")
    t.add_column("value", justify="right")
    rows = [
        ("eccentricity ratio e/C", _fmt(p["eccentricity"], ".4f")),
        ("position angle [deg]", _fmt(p["position_angle_deg"], ".2f")),
        ("attitude angle [deg]", _fmt(p["attitude_deg"], ".2f")),
        ("load W [N]", _fmt(p["load_N"], ".5g")),
        ("Sommerfeld number S", _fmt(p["sommerfeld"], ".5g")),
        ("h_min / C", _fmt(p["h_min"], ".4f")),
        ("h_min [um]", _fmt(p["h_min_m"] * 1e6, ".4g")),
        ("p_max above cavitation [MPa]", _fmt(p["p_max_Pa"] / 1e6, ".5g")),
        ("p_max gauge [MPa]", _fmt(p["p_max_gauge_Pa"] / 1e6, ".5g")),
        ("cavitated area fraction", _fmt(p["cavitated_fraction"], ".3f")),
        ("friction torque [N m]", _fmt(p["friction_torque_N_m"], ".5g")),
        ("friction coefficient", _fmt(p["friction_coefficient"], ".5g")),
        (
            "side flow [mm^3/s]",
            _fmt(None if p["side_flow_m3_s"] is None else p["side_flow_m3_s"] * 1e9, ".5g"),
        ),
    ]
    if "edge_eccentricities" in p:
        rows.insert(1, ("edge eccentricities", "{:.3g}, {:.3g}".format(*p["edge_eccentricities"])))
        rows.append(("moments M_sx, M_sy [N m]", "{:.4g}, {:.4g}".format(*p["moment_N_m"])))
    for what, value in rows:
        t.add_row(escape(what), value)
    console.print(t)
    c = Table(title="linear coefficients (K = -dF/du, D = -dF/du_dot)")
    for col in ("", "xx", "xy", "yx", "yy"):
        c.add_column(col, justify="right")
    k, d = np.asarray(p["stiffness_N_m"]).ravel(), p["damping_N_s_m"]
    c.add_row(escape("K [N/m]"), *(f"{v:.5g}" for v in k))
    dv = ("n/a",) * 4 if d is None else tuple(f"{v:.5g}" for v in np.ravel(d))
    c.add_row(escape("D [N s/m]"), *dv)
    co = p["coefficients_dimensionless"]
    c.add_row("K C/W", *(f"{co[n]:.5g}" for n in COEFFICIENTS[:4]))
    c.add_row("D C Omega/W", *(_fmt(co[n], ".5g") for n in COEFFICIENTS[4:]))
    console.print(c)
    _print_sources(p["sources"])
