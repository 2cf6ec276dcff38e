"""``texstab sweep``, ``texstab bisect-unbalance``, ``texstab info``, ``texstab plot``."""

from __future__ import annotations

import math
import re
from pathlib import Path

import click
from rich.console import Console
from rich.table import Table

from texstab.config import load_config
from texstab.store import ResultStore, StoreError, describe
from texstab.studies.outcome import StudyOutcome, study_outcome
from texstab.studies.runner import planned_count
from texstab.studies.study_file import StudyInterrupted, run_study_file, study_target

from .common import console, emit_json, file_system_error, set_option
from .modes import parse_speeds


def execution_options(func):
    """Options shared by the commands that run studies."""
    for option in reversed(
        [
            click.option(
                "-o",
                "--output",
                type=click.Path(dir_okay=False),
                default=None,
                help="HDF5 results file [default: results/<name>.h5].",
            ),
            click.option(
                "--workers",
                type=int,
                default=2,
                show_default=True,
                help="Parallel worker processes.",
            ),
            click.option(
                "--backend",
                type=click.Choice(["loky", "dask", "serial"]),
                default="loky",
                show_default=True,
                help="Task backend (dask needs the 'dask' extra).",
            ),
            click.option(
                "--scheduler",
                default=None,
                metavar="ADDRESS",
                help="Dask scheduler address (default: a local cluster on loopback).",
            ),
            click.option("--resume", is_flag=True, help="Continue an interrupted study in OUTPUT."),
            click.option("--overwrite", is_flag=True, help="Replace an existing OUTPUT."),
            click.option("--quiet", is_flag=True, help="No progress output."),
            set_option,
        ]
    ):
        func = option(func)
    return func


#: ``--json`` of the commands that run a study (the document: docs/commands.md).
json_option = click.option(
    "--json",
    "as_json",
    is_flag=True,
    help="Print the study's counts, failures, curves and points as JSON on stdout "
    "(implies --quiet).",
)


def _run(
    config: str | None,
    overrides: tuple[str, ...],
    output: str | None,
    workers: int,
    backend: str,
    scheduler: str | None,
    resume: bool,
    overwrite: bool,
    quiet: bool,
    as_json: bool = False,
) -> None:
    try:
        target = run_study_file(
            config,
            output,
            overrides=overrides,
            workers=workers,
            backend=backend,
            scheduler=scheduler,
            resume=resume,
            overwrite=overwrite,
            quiet=quiet or as_json,
        )
    except FileExistsError as err:
        raise click.UsageError(str(err)) from None
    except StoreError as err:
        raise click.ClickException(str(err)) from None
    except StudyInterrupted as exc:
        click.echo(
            f"interrupted: the finished points are in {exc.output}; continue with --resume",
            err=True,
        )
        raise SystemExit(130) from None
    except (OSError, RuntimeError) as err:
        why = file_system_error(err)
        if why is None:
            raise
        target = study_target(config, output, overrides)
        kept = f"the points stored in {target} are intact: " if target.exists() else ""
        raise click.ClickException(
            f"cannot write the results: {why}; {kept}fix the cause and run again"
            + (" with --resume" if target.exists() else "")
        ) from None
    outcome = study_outcome(target)
    if as_json:
        emit_json(outcome_document(outcome, planned_count(load_config(config, overrides))))
    else:
        _print_failures(outcome, quiet)
        if not quiet:
            console.print(f"results written to {target}")
    if outcome.all_failed:
        if not as_json:
            click.echo(f"error: every point of the study failed ({target})", err=True)
        raise SystemExit(1)


def outcome_document(outcome: StudyOutcome, planned: int) -> dict:
    """The ``--json`` document of a study run (see docs/commands.md)."""
    return {
        "file": outcome.path,
        "kind": outcome.kind,
        "finished": bool(outcome.finished),
        "counts": {
            "planned": planned,
            "stored": outcome.n_points,
            "ok": outcome.n_ok,
            "failed": outcome.n_failed,
        },
        "failure_reasons": [
            {"reason": reason, "points": n} for reason, n in outcome.failure_reasons()
        ],
        "results": {
            r.name: {"arrays": r.arrays, "scalars": r.scalars, "strings": r.strings}
            for r in outcome.results
        },
        "points": list(outcome.points),
    }


def _print_failures(outcome: StudyOutcome, quiet: bool, shown: int = 5) -> None:
    """The failed points' reasons, grouped (always printed when every point failed)."""
    if not outcome.n_failed or (quiet and not outcome.all_failed):
        return
    reasons = outcome.failure_reasons()
    out = Console(stderr=True, highlight=False) if outcome.all_failed else console
    out.print(f"{outcome.n_failed} of {outcome.n_points} points failed:")
    for reason, n in reasons[:shown]:
        out.print(f"  {n} x {reason}")
    if len(reasons) > shown:
        out.print(f"  ... and {len(reasons) - shown} other reasons (texstab info {outcome.path})")


@click.command()
@click.argument("study", type=click.Path(dir_okay=False, exists=True))
@execution_options
@json_option
def sweep(study: str, **options) -> None:
    """Run the parametric study defined in STUDY (a configuration with a `study:` section)."""
    _run(study, **options)


@click.command("bisect-unbalance")
@click.argument("config", required=False, type=click.Path(dir_okay=False))
@click.option("--speeds", required=True, help="Speeds in rad/s: START:STOP:COUNT.")
@click.option(
    "--textures",
    default=None,
    help="Comma list of KIND[:AMPLITUDE] applied to every bearing, e.g. "
    "transverse:0.5,longitudinal:0.5,smooth [default: as configured].",
)
@click.option(
    "--method",
    type=click.Choice(["illinois", "dichotomy"]),
    default="illinois",
    show_default=True,
    help="Refinement of the bracket.",
)
@click.option(
    "--tolerance",
    type=float,
    default=0.01,
    show_default=True,
    help="Relative tolerance on the threshold unbalance.",
)
@execution_options
@json_option
def bisect_unbalance(
    config: str | None,
    speeds: str,
    textures: str | None,
    method: str,
    tolerance: float,
    overrides: tuple[str, ...],
    **options,
) -> None:
    """Minimum unbalance for a stable orbit at each speed (paper Fig. 5), per texture."""
    values = parse_speeds(speeds)
    items = []
    for item in textures.split(",") if textures is not None else []:
        kind, _, amp = item.strip().partition(":")
        try:
            value = float(amp or 0)
        except ValueError:
            value = math.nan
        if not (re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", kind) and math.isfinite(value)):
            raise click.BadParameter(
                f"{item.strip()!r}: write KIND[:AMPLITUDE], e.g. transverse:0.5 or smooth",
                param_hint="--textures",
            )
        items.append(f"{{kind: {kind}, amplitude: {value!r}}}")
    study = (
        f"study={{kind: bisect-unbalance, speeds: {{start: {values[0]} rad/s, "
        f"stop: {values[-1]} rad/s, count: {len(values)}}}, method: {method}, "
        f"tolerance: {tolerance}" + (f", textures: [{', '.join(items)}]" if items else "") + "}"
    )
    _run(config, (*overrides, study), **options)


@click.command()
@click.argument("results", type=click.Path(dir_okay=False, exists=True))
def info(results: str) -> None:
    """What a results file holds."""
    try:
        d = describe(results)
    except StoreError as err:
        raise click.ClickException(str(err)) from None
    t = Table(title=str(results), show_header=False)
    t.add_column("field")
    t.add_column("value")
    for line in d.lines():
        key, _, value = line.partition(":")
        t.add_row(key, value.strip())
    console.print(t)
    with ResultStore.open_read(results, verify=False) as store:
        rows = Table(title="points")
        rows.add_column("key")
        rows.add_column("status")
        rows.add_column("headline")
        for r in store.records(verify=False):
            if r.ok:
                head = ", ".join(
                    f"{k} = {r.scalars[k]:.4g}"
                    for k in (
                        "threshold_kg_m",
                        "boundary_orbit_max",
                        "orbit_max",
                        "spectral_radius",
                        "n_points",
                    )
                    if k in r.scalars
                )
                if "bifurcation" in r.strings:
                    head += f", bifurcation {r.strings['bifurcation'] or '-'}"
                if r.strings.get("bifurcation_kinds"):
                    head += f", bifurcations {r.strings['bifurcation_kinds']}"
            else:
                head = r.reason
            rows.add_row(r.key, r.status, head)
        console.print(rows)


@click.command()
@click.argument("results", type=click.Path(dir_okay=False, exists=True))
@click.option(
    "-o",
    "--output-dir",
    type=click.Path(file_okay=False),
    default=None,
    help="Directory for the figures [default: next to RESULTS].",
)
@click.option(
    "--format", "fmt", type=click.Choice(["png", "pdf", "svg"]), default="png", show_default=True
)
def plot(results: str, output_dir: str | None, fmt: str) -> None:
    """Draw the figures of a results file (chosen from its study kind)."""
    from texstab.plots.studies import plot_store

    try:
        files = plot_store(results, output_dir or Path(results).parent, fmt)
    except (StoreError, ValueError) as err:
        raise click.ClickException(str(err)) from None
    for f in files:
        console.print(f"wrote {f}")


__all__ = ["bisect_unbalance", "compare", "info", "plot", "sweep"]


@click.command()
@click.argument("a", type=click.Path(dir_okay=False, exists=True))
@click.argument("b", type=click.Path(dir_okay=False, exists=True))
@click.option(
    "--rtol",
    type=float,
    default=1e-6,
    show_default=True,
    help="Relative tolerance on every stored number.",
)
@click.option(
    "--atol",
    type=float,
    default=0.0,
    show_default=True,
    help="Absolute differences below this are ignored.",
)
def compare(a: str, b: str, rtol: float, atol: float) -> None:
    """Compare two results files point by point; exit 1 and list what moved if they differ."""
    from texstab.store.compare import compare_stores

    try:
        diffs = compare_stores(a, b, rtol, atol)
    except StoreError as err:
        raise click.ClickException(str(err)) from None
    if not diffs:
        console.print(f"{a} and {b} agree (rtol {rtol:g}, atol {atol:g})")
        return
    t = Table(title=f"{len(diffs)} differences (rtol {rtol:g})")
    for col in ("point", "quantity", a, b, "relative"):
        t.add_column(col)
    for d in diffs:
        t.add_row(d.key, d.quantity, d.a, d.b, "" if d.relative is None else f"{d.relative:.2e}")
    console.print(t)
    raise SystemExit(1)
