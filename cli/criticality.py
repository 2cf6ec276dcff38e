"""``texstab criticality``: sub- or supercritical, for every located boundary of a study."""

from __future__ import annotations

import click
from rich.table import Table

from texstab.store import StoreError, StudyResult
from texstab.studies.criticality import RESULT_PREFIX, run_criticality
from texstab.studies.dispatch import max_workers
from texstab.system.criticality import IntegrationSettings

from .common import console


def verdict_row(result: StudyResult) -> tuple[str, str, str, str, str]:
    """(boundary, kind, verdict, method, hysteresis) of a stored criticality result."""
    s, sc = result.strings, result.scalars
    verdict = s.get("criticality", "")
    if s.get("status") == "failed":
        verdict = f"failed: {s.get('reason', '')}"
    width = sc.get("hysteresis", sc.get("integration_hysteresis"))
    if width is None:
        hyst = "-"
    else:
        unit, factor = ("g mm", 1e6) if s.get("parameter") == "unbalance" else ("rad/s", 1.0)
        bounded = s.get("hysteresis_bounded", s.get("integration_hysteresis_bounded", ""))
        hyst = f"{'' if bounded == 'True' else '>= '}{width * factor:.3g} {unit}"
    return (result.name[len(RESULT_PREFIX):], s.get("kind", ""), verdict,
            s.get("method", ""), hyst)


def verdict_table(results: list[StudyResult]) -> Table:
    table = Table(title="criticality of the located boundaries")
    for name in ("boundary", "bifurcation", "criticality", "evidence", "hysteresis"):
        table.add_column(name)
    for r in results:
        table.add_row(*verdict_row(r))
    return table


@click.command()
@click.argument("results", type=click.Path(dir_okay=False, exists=True))
@click.option("--workers", type=click.IntRange(1, max_workers()), default=2, show_default=True,
              help="Parallel local worker processes.")
@click.option("--backend", type=click.Choice(["loky", "serial"]), default="loky",
              show_default=True, help="Task backend.")
@click.option("--steps", type=click.IntRange(8, 1024), default=32, show_default=True,
              help="Time steps per revolution of the probing integrations.")
@click.option("--growth", type=click.FloatRange(1e-3, 0.5), default=0.03, show_default=True,
              help="|mu| - 1 aimed at on the unstable side.")
@click.option("--settled", is_flag=True,
              help="Decide every boundary by settled runs at delta and 4 delta (no fitted "
              "normal form of a transient first).")
@click.option("--no-hysteresis", is_flag=True,
              help="Do not sweep back into the stable side at a subcritical boundary.")
@click.option("--retry-failed", is_flag=True,
              help="Classify again the boundaries stored as failed.")
def criticality(results: str, workers: int, backend: str, steps: int, growth: float,
                settled: bool, no_hysteresis: bool, retry_failed: bool) -> None:
    """Classify every flip and Neimark-Sacker boundary of RESULTS as sub- or supercritical.

    RESULTS is a bisect-unbalance, texture-sweep or continuation study; the verdicts and
    their evidence are written into it (results `criticality <point>`); boundaries
    already classified are skipped, so an interrupted run continues where it stopped.
    """
    settings = IntegrationSettings(steps_per_revolution=steps, growth=growth, fit=not settled)

    def show(result: StudyResult) -> None:
        row = verdict_row(result)
        console.print(f"{row[0]}: {row[1]} {row[2]}")

    try:
        stored = run_criticality(results, workers=workers, backend=backend,
                                 settings=settings, hysteresis=not no_hysteresis,
                                 on_result=show, retry_failed=retry_failed)
    except (StoreError, ValueError) as err:
        raise click.ClickException(str(err)) from None
    console.print(verdict_table(list(stored.values())))
