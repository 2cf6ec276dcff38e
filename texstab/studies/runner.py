"""Running a study: tasks from the ``study:`` section, dispatched, stored, resumable.

* ``grid``: one task per operating point, all independent.
* ``bisect-unbalance`` and ``texture-sweep``: one threshold search per (texture,
  speed) or (texture kind, amplitude).  Each texture is searched in two chains
  along the speeds (or amplitudes), one up from the first point and one down
  from the last, meeting in the middle: every search starts from its chain
  neighbour's answer (bracket and boundary orbit), as the paper's Fig. 5
  procedure does, and all chains run in parallel, each step submitted as soon
  as its predecessor is stored (:func:`~texstab.studies.dispatch.run_chains`).  Every finished
  search is written before the next is reported, so an interrupted study
  resumes at the first unfinished step of each chain.
* ``continuation``: one branch per texture (see :mod:`texstab.studies.branch`).
* ``motion-map``: one time integration per (texture, speed, unbalance), all
  independent (see :mod:`texstab.studies.motion_map`).

The store's fingerprint is that of the validated configuration (canonical SI
dump), so resuming with a different configuration is refused.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import functools
import itertools
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

import numpy as np

from texstab.config import Config, ConfigError, TextureConfig
from texstab.config.build import build_config, flow_yaml
from texstab.config.dump import dump_config
from texstab.config.source import Source, apply_override
from texstab.config.study import StudyConfig
from texstab.store import PointRecord, ResultStore, fingerprint, point_key
from texstab.studies.dispatch import (
    BACKENDS,
    RunStats,
    Task,
    check_workers,
    local_cluster,
    run_chains,
    run_tasks,
)
from texstab.studies.points import (
    DEFAULT_BRACKET,
    OperatingPointJob,
    ThresholdJob,
    operating_point_record,
    threshold_record,
)
from texstab.studies.progress import StudyProgress
from texstab.system.model import RotorBearingSystem, check_cavitation


def texture_label(t: TextureConfig) -> str:
    return t.label


def with_texture(cfg: Config, texture: TextureConfig) -> Config:
    """The configuration with ``texture`` on every bearing."""
    if texture.kind == "smooth":
        texture = dataclasses.replace(texture, amplitude=0.0)
    return dataclasses.replace(
        cfg, bearings=tuple(dataclasses.replace(b, texture=texture) for b in cfg.bearings)
    )


def texture_variants(cfg: Config) -> list[tuple[str, Config]]:
    """(label, config) per texture of the study (the configured bearings if none listed)."""
    study = cfg.study
    if study is None or not study.textures:
        return [(texture_label(cfg.bearings[0].texture), cfg)]
    return [(texture_label(t), with_texture(cfg, t)) for t in study.textures]


def study_settings(cfg: Config) -> dict:
    """Solver settings and study definition stored with the results (plain data)."""
    return {
        "solver": dataclasses.asdict(cfg.solver),
        "study": dataclasses.asdict(cfg.study),
        "cavitation": {b.name: b.cavitation for b in cfg.bearings},
    }


def grid_tasks(cfg: Config, src: Source) -> list[Task]:
    study = cfg.study
    assert study is not None and study.parameters
    paths = list(study.parameters)
    columns = [study.parameters[p] for p in paths]
    rows = zip(*columns, strict=True) if study.mode == "zip" else itertools.product(*columns)
    tasks = []
    for index, row in enumerate(rows):
        probe = _copy_source(src)
        for path, value in zip(paths, row, strict=True):
            apply_override(probe, f"{path}={flow_yaml(value)}")
        point_cfg = build_config(probe)
        if point_cfg.speed is None:
            raise ValueError("a grid point needs a speed: set `speed` or vary it in the grid")
        params = {
            p: (v if isinstance(v, int | float) and not isinstance(v, bool) else str(v))
            for p, v in zip(paths, row, strict=True)
        }
        job = OperatingPointJob(
            config=dataclasses.replace(point_cfg, study=None), speed=point_cfg.speed, unbalance=None
        )
        tasks.append(Task(key=point_key(params), index=index, params=params, payload=job))
    return tasks


def _copy_source(src: Source) -> Source:
    return copy.deepcopy(src)


def _search_points(cfg: Config) -> tuple[list[tuple[str, Config]], list[float], str]:
    """Variants, the swept values, and their name for the threshold studies."""
    study = cfg.study
    assert study is not None
    if study.kind == "bisect-unbalance":
        r = study.speeds
        return texture_variants(cfg), list(np.linspace(r.start, r.stop, r.count)), "speed"
    kinds = study.textures or (cfg.bearings[0].texture,)
    return [(k.kind, with_texture(cfg, k)) for k in kinds], list(study.amplitudes), "hr"


def search_chains(n_values: int) -> list[list[int]]:
    """Orders in which the sweep points of one texture are searched, each seeded by the last.

    Two chains meet in the middle: one up from the first point, one down from the
    last, so the texture's work splits into two similar halves that run in parallel
    (one chain per texture would leave a worker idle whenever the textures' costs
    differ).  A sweep of one point is one chain.
    """
    half = (n_values + 1) // 2
    chains = [list(range(half)), list(range(n_values - 1, half - 1, -1))]
    return [c for c in chains if c]


def threshold_task(
    cfg: Config, variant: int, order: list[int], step: int, store: ResultStore
) -> Task:
    """The threshold search of ``variant`` at sweep point ``order[step]``, seeded by the
    stored result of the previous point of the chain (its bracket and boundary orbit)."""
    study = cfg.study
    assert study is not None
    variants, values, name = _search_points(cfg)
    label, vcfg = variants[variant]
    bracket = (
        study.unbalance_low or DEFAULT_BRACKET[0],
        study.unbalance_high or DEFAULT_BRACKET[1],
    )
    warm = None
    index = order[step]
    value = float(values[index])
    params = {"texture": label, name: value}
    if step > 0:
        prev = _stored(store, {"texture": label, name: float(values[order[step - 1]])})
        if prev is not None and prev.ok:
            thr = prev.scalars["threshold_kg_m"]
            bracket, warm = (0.8 * thr, 1.25 * thr), prev.arrays.get("boundary_harmonics")
    if name == "speed":
        speed, point_cfg = value, vcfg
    else:
        texture = dataclasses.replace(vcfg.bearings[0].texture, amplitude=value)
        if value == 0.0:
            texture = TextureConfig(kind="smooth", amplitude=0.0)
        speed, point_cfg = float(study.speed), with_texture(vcfg, texture)
    job = ThresholdJob(
        config=dataclasses.replace(point_cfg, study=None),
        speed=speed,
        bracket=bracket,
        tolerance=study.tolerance,
        method=study.method,
        warm=warm,
    )
    return Task(
        key=point_key(params), index=index * len(variants) + variant, params=params, payload=job
    )


def _stored(store: ResultStore, params: dict) -> PointRecord | None:
    key = point_key(params)
    return store.record(key) if store.status(key) is not None else None


def planned_count(cfg: Config) -> int:
    study = cfg.study
    assert study is not None
    if study.kind == "grid":
        lengths = [len(v) for v in study.parameters.values()]
        return lengths[0] if study.mode == "zip" else int(np.prod(lengths))
    if study.kind == "continuation":
        return len(texture_variants(cfg))
    if study.kind == "motion-map":
        return study.point_count()
    variants, values, _ = _search_points(cfg)
    return len(variants) * len(values)


def check_study(cfg: Config) -> None:
    """Refuse, before any work, a study none of whose points could be computed.

    Raises:
        ConfigError: no bearing; or a threshold study (``bisect-unbalance``,
            ``texture-sweep``) without an unbalance, whose magnitude it searches.
    """
    study = cfg.study
    assert study is not None
    if not cfg.bearings:
        raise ConfigError(
            "bearings", f"a {study.kind} study needs at least one bearing: none is configured"
        )
    if study.kind in ("bisect-unbalance", "texture-sweep", "motion-map") and not cfg.unbalance:
        raise ConfigError(
            "unbalance",
            f"a {study.kind} study searches or varies the magnitude of the first unbalance, "
            "and none "
            "is configured: add an `unbalance` entry (position, magnitude, phase)",
        )


@contextlib.contextmanager
def _backend(backend: str, workers: int, scheduler: str | None) -> Iterator[str | None]:
    """One Dask cluster for the whole study (waves reuse it); loky reuses its pool anyway."""
    if backend != "dask" or scheduler is not None:
        yield scheduler
        return
    with local_cluster(workers) as cluster:
        yield cluster.scheduler_address


def run_study(
    cfg: Config,
    study_text: str,
    output: str | Path,
    *,
    workers: int = 2,
    backend: str = "loky",
    scheduler: str | None = None,
    resume: bool = False,
    overwrite: bool = False,
    quiet: bool = False,
    on_record: Callable[[PointRecord], None] | None = None,
    src: Source | None = None,
    retry_failed: bool = False,
) -> Path:
    """Run (or resume) the study of ``cfg`` into the HDF5 file ``output``.

    ``study_text`` is the study's full YAML text (stored verbatim); ``src`` the
    parsed source (needed by grids to apply their overrides). With
    ``retry_failed`` (and ``resume``) the points stored as failed are computed
    again and replaced.
    """
    study: StudyConfig | None = cfg.study
    if study is None:
        raise ValueError("the configuration has no `study:` section")
    # Everything that can be refused is checked before the store exists: a run that
    # does not start leaves no file behind (that would block the next run).
    check_study(cfg)
    check_cavitation(cfg, "harmonic balance")
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; choose one of {', '.join(BACKENDS)}")
    check_workers(workers)
    if scheduler is not None and backend != "dask":
        raise ValueError("--scheduler needs the dask backend")
    grid = None
    if study.kind == "grid":
        if src is None:
            raise ValueError("a grid study needs the configuration source")
        grid = grid_tasks(cfg, src)
    output = Path(output)
    fp = fingerprint(dump_config(cfg))
    if resume:
        store = ResultStore.open_resume(output, fp)
    else:
        store = ResultStore.create(
            output,
            kind=study.kind,
            study_text=study_text,
            fingerprint=fp,
            settings=study_settings(cfg),
            overwrite=overwrite,
        )
    if backend != "serial" and workers > 1 and scheduler is None:
        compile_for_workers(cfg)
    try:
        _run_into(store, cfg, study, grid, workers, backend, scheduler, quiet, on_record,
                  retry_failed)
    except BaseException:
        if not resume and len(store) == 0:  # nothing was computed: leave no empty file
            store.close()
            store.path.unlink(missing_ok=True)
        raise
    return output


def compile_for_workers(cfg: Config) -> None:
    """Compile the film kernels here, before the local workers start, when numba's cache
    does not hold them yet (a fresh install): the workers then load them instead of
    each compiling its own copy (:mod:`texstab.film.warm_up`)."""
    from texstab.film.warm_up import kernels_cached, warm_up

    if not kernels_cached():
        warm_up(RotorBearingSystem.from_config(texture_variants(cfg)[0][1]).films)


def _run_into(
    store: ResultStore,
    cfg: Config,
    study: StudyConfig,
    grid: list[Task] | None,
    workers: int,
    backend: str,
    scheduler: str | None,
    quiet: bool,
    on_record: Callable[[PointRecord], None] | None,
    retry_failed: bool,
) -> None:
    """Compute the study's missing points into ``store``, its results, the finish mark."""

    def done(key: str) -> bool:
        status = store.status(key)
        return status is not None and not (retry_failed and status == "failed")

    already = sum(done(key) for key in store.finished_keys())
    with (
        store,
        StudyProgress(
            planned_count(cfg),
            already_done=already,
            description=study.kind,
            quiet=quiet,
        ) as progress,
        _backend(backend, workers, scheduler) as address,
    ):

        def store_batch(records: list[PointRecord]) -> None:
            store.write_many(records, replace_failed=retry_failed)

        def write(record: PointRecord) -> None:
            if record.ok and "threshold_kg_m" in record.scalars:
                label = ", ".join(f"{k}={v}" for k, v in record.params.items())
                progress.set_status(
                    f"threshold at {label}: {record.scalars['threshold_kg_m'] * 1e6:.4g} g mm"
                )
            progress.update(record)
            if on_record is not None:
                on_record(record)

        def run(tasks: Sequence[Task], function: Callable[[Task], PointRecord]) -> None:
            todo = [t for t in tasks if not done(t.key)]
            if todo:
                stats = run_tasks(
                    todo,
                    function,
                    workers=workers,
                    backend=backend,  # type: ignore[arg-type]
                    scheduler=address,
                    on_record=write,
                    on_batch=store_batch,
                )
                report_retries(stats)

        def report_retries(stats: RunStats) -> None:
            if stats.retried and not quiet:
                progress.note(
                    f"{stats.retried} point(s) were computed again after their worker "
                    "process died"
                )

        if grid is not None:
            run(grid, operating_point_record)
        elif study.kind in ("bisect-unbalance", "texture-sweep"):
            variants, values, _ = _search_points(cfg)
            orders = [
                (v, order) for v in range(len(variants)) for order in search_chains(len(values))
            ]
            chains = [
                functools.partial(threshold_task, cfg, v, order, store=store) for v, order in orders
            ]
            stats = run_chains(
                chains,
                [len(order) for _, order in orders],
                threshold_record,
                workers=workers,
                backend=backend,  # type: ignore[arg-type]
                scheduler=address,
                on_record=write,
                on_batch=store_batch,
                done=lambda task: done(task.key),
            )
            report_retries(stats)
            _write_threshold_curves(cfg, store)
        elif study.kind == "motion-map":
            from texstab.studies.motion_map import motion_record, motion_tasks

            run(motion_tasks(cfg), motion_record)
        else:
            from texstab.studies.branch import branch_record, branch_tasks

            run(branch_tasks(cfg), branch_record)
        store.mark_finished()


def _write_threshold_curves(cfg: Config, store: ResultStore) -> None:
    """Study-level results: per texture, the threshold and boundary amplitude curves."""
    variants, values, name = _search_points(cfg)
    for label, _ in variants:
        rows = [_stored(store, {"texture": label, name: float(v)}) for v in values]
        ok = [r for r in rows if r is not None and r.ok]
        x = np.array([r.params[name] for r in ok], dtype=float)
        arrays = {
            name: x,
            "threshold_kg_m": np.array([r.scalars["threshold_kg_m"] for r in ok]),
            "boundary_orbit_max": np.array([r.scalars["boundary_orbit_max"] for r in ok]),
            "n_solves": np.array([r.scalars["n_solves"] for r in ok]),
        }
        store.write_result(
            f"curve {label}",
            arrays=arrays,
            scalars={},
            strings={
                "texture": label,
                "parameter": name,
                "bifurcations": ",".join(r.strings.get("bifurcation", "") for r in ok),
            },
        )
