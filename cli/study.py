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
from texstab.studies.criticality import stored_verdicts
from texstab.studies.dispatch import max_workers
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
                type=click.IntRange(1, max_workers()),
                default=2,
                show_default=True,
                help=f"Parallel local worker processes (1 to {max_workers()}, 4 per core).",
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
            click.option(
                "--retry-failed",
                is_flag=True,
                help="With --resume: compute the points stored as failed again.",
            ),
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
    retry_failed: bool,
    overwrite: bool,
    quiet: bool,
    as_json: bool = False,
) -> None:
    if retry_failed and not resume:
        raise click.UsageError("--retry-failed continues a study: use it with --resume")
    if not output:
        check_file_name(study_target(config, None, overrides).stem)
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
            retry_failed=retry_failed,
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
        target = study_target(config, output, overrides)
        why = file_system_error(err)
        if why is None:
            if isinstance(err, OSError):
                raise click.ClickException(f"{target}: {err.strerror or err}") from None
            raise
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


def check_file_name(name: str) -> None:
    """Refuse a study ``name`` that is not a plain file name (it names results/<name>.h5)."""
    if (
        not name
        or name in (".", "..")
        or name.startswith(".")
        or any(c in name for c in "/\\\0")
    ):
        raise click.UsageError(
            f"name {name!r} cannot be used as the file name results/<name>.h5 (no path "
            "separators, NUL or leading '.'); choose another name or give -o"
        )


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


HEADLINE_SCALARS = (
    "threshold_kg_m", "boundary_orbit_max", "orbit_max", "spectral_radius", "n_points"
)


def _headline(r) -> str:
    """The few numbers of a point that ``texstab info`` shows."""
    if not r.ok:
        return r.reason
    head = ", ".join(
        f"{k} = {r.scalars[k]:.4g}"
        for k in HEADLINE_SCALARS
        if k in r.scalars
    )
    if "bifurcation" in r.strings:
        head += f", bifurcation {r.strings['bifurcation'] or '-'}"
    if r.strings.get("bifurcation_kinds"):
        head += f", bifurcations {r.strings['bifurcation_kinds']}"
    if "motion" in r.strings:
        head += f", motion {r.strings['motion']}"
    return head


@click.command()
@click.argument("results", type=click.Path(dir_okay=False, exists=True))
@click.option("--json", "as_json", is_flag=True, help="Print a JSON document instead of tables.")
def info(results: str, as_json: bool) -> None:
    """What a results file holds (points still in the journal of a running study included)."""
    try:
        d = describe(results)
        with ResultStore.open_read(results, verify=False) as store:
            records = store.records(verify=False)
            verdicts = stored_verdicts(store)
    except StoreError as err:
        raise click.ClickException(str(err)) from None
    if as_json:
        doc = d.as_dict()
        doc["points_table"] = [
            {"key": r.key, "index": r.index, "status": r.status, "reason": r.reason,
             "scalars": r.scalars, "strings": r.strings}
            for r in records
        ]
        emit_json(json_safe(doc))
        return
    t = Table(title=str(results), show_header=False)
    t.add_column("field", no_wrap=True)
    t.add_column("value")
    for label, value in d.rows():
        t.add_row(label, value)
    console.print(t)
    rows = Table(title="points")
    rows.add_column("key")
    rows.add_column("status")
    rows.add_column("headline")
    for r in records:
        rows.add_row(r.key, r.status, _headline(r))
    console.print(rows)
    if verdicts:
        from .criticality import verdict_table

        console.print(verdict_table(list(verdicts.values())))


def json_safe(value):
    """``value`` with non-finite floats (an infinite scalar is legal) as the strings
    ``"inf"``/``"-inf"``: JSON has no infinity, and nothing is dropped."""
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return "inf" if value > 0 else "-inf" if value < 0 else "nan"
    return value


@click.command()
@click.argument("results", type=click.Path(dir_okay=False, exists=True))
@click.option("--csv", "as_csv", is_flag=True, required=True,
              help="Write CSV files (the only format so far; required).")
@click.option(
    "-o",
    "--output-dir",
    type=click.Path(file_okay=False),
    default=None,
    help="Directory for the files [default: next to RESULTS].",
)
def export(results: str, as_csv: bool, output_dir: str | None) -> None:
    """Write the summary table and the study curves of RESULTS as CSV files."""
    from texstab.store.export import export_csv

    try:
        files = export_csv(results, output_dir or Path(results).parent)
    except (StoreError, OSError) as err:
        raise click.ClickException(str(err)) from None
    for f in files:
        console.print(f"wrote {f}")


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
@click.option(
    "--boundary",
    type=click.Path(dir_okay=False, exists=True),
    default=None,
    help="motion-map: a bisect-unbalance results file whose stability boundary is drawn.",
)
def plot(results: str, output_dir: str | None, fmt: str, boundary: str | None) -> None:
    """Draw the figures of a results file (chosen from its study kind)."""
    from texstab.plots.studies import plot_store

    try:
        files = plot_store(results, output_dir or Path(results).parent, fmt, boundary)
    except (StoreError, ValueError) as err:
        raise click.ClickException(str(err)) from None
    for f in files:
        console.print(f"wrote {f}")


__all__ = ["bisect_unbalance", "compare", "export", "info", "plot", "sweep"]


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
@click.option("--json", "as_json", is_flag=True, help="Print a JSON document instead of a table.")
def compare(a: str, b: str, rtol: float, atol: float, as_json: bool) -> None:
    """Compare two results files point by point; exit 1 and list what moved if they differ."""
    from texstab.store.compare import compare_stores

    for name, value in (("--rtol", rtol), ("--atol", atol)):
        if not math.isfinite(value) or value < 0:
            raise click.BadParameter(f"must be a finite number >= 0, got {value}",
                                     param_hint=name)
    try:
        diffs = compare_stores(a, b, rtol, atol)
        states = {p: describe(p, verify=False).state for p in (a, b)}
    except StoreError as err:
        raise click.ClickException(str(err)) from None
    for p, state in states.items():
        if not state.startswith("finished"):
            click.echo(f"note: {p} is not finished ({state}); compared as it is now", err=True)
    if as_json:
        emit_json({"a": a, "b": b, "rtol": rtol, "atol": atol, "agree": not diffs,
                   "states": states, "differences": [d.as_dict() for d in diffs]})
        if diffs:
            raise SystemExit(1)
        return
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
