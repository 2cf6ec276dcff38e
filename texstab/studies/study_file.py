"""A study described by a configuration file (or the reference rotor), run into its HDF5 store.

What ``texstab sweep`` and ``texstab bisect-unbalance`` do, callable from Python::

    import texstab
    path = texstab.run_study_file("studies/quick-fig5.yaml", "quick-fig5.h5", quiet=True)
    with texstab.ResultStore.open_read(path) as store:
        curve = store.result("curve longitudinal 0.5")
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from texstab.config.build import build_config, load_source, reference_rotor_text
from texstab.config.source import ConfigError
from texstab.studies.runner import run_study


class StudyInterrupted(KeyboardInterrupt):
    """Ctrl-C during :func:`run_study_file`; ``output`` holds every finished point."""

    def __init__(self, output: Path) -> None:
        super().__init__(f"study interrupted: the finished points are in {output}")
        self.output = output


def study_text(config: str | Path | None, overrides: Sequence[str] = ()) -> str:
    """The text stored with the results: the file (or the reference rotor) and the overrides."""
    text = Path(config).read_text(encoding="utf-8") if config else reference_rotor_text()
    if overrides:
        text += "\n# command-line overrides:\n" + "".join(f"#   --set {o}\n" for o in overrides)
    return text


def _target(name: str | None, config: str | Path | None, output: str | Path | None) -> Path:
    stem = name or (Path(config).stem if config else "study")
    return Path(output) if output else Path("results") / f"{stem}.h5"


def study_target(
    config: str | Path | None, output: str | Path | None = None, overrides: Sequence[str] = ()
) -> Path:
    """The results file :func:`run_study_file` writes for these arguments."""
    if output:
        return Path(output)
    return _target(build_config(load_source(config, overrides)).name, config, output)


def run_study_file(
    config: str | Path | None,
    output: str | Path | None = None,
    *,
    overrides: Sequence[str] = (),
    resume: bool = False,
    overwrite: bool = False,
    **options: Any,
) -> Path:
    """Run (or resume) the ``study:`` section of ``config`` into an HDF5 file; return its path.

    Args:
        config: YAML file with a ``study:`` section, or ``None`` for the built-in
            reference rotor (then ``overrides`` must set ``study=...``).
        output: the results file; default ``results/<name>.h5`` (the configuration's
            ``name``, else the file's stem, else ``study``). Its directory is created.
        overrides: ``PATH=VALUE`` assignments as the command's ``--set``.
        resume: continue the study in an existing ``output`` (a missing file starts it).
        overwrite: replace an existing ``output``.
        options: how to run, as in :func:`~texstab.studies.runner.run_study`:
            ``workers=2``, ``backend="loky"`` (or ``"dask"``, ``"serial"``),
            ``scheduler`` (a Dask scheduler address), ``quiet=False`` (no progress
            display), ``on_record`` (called with every point once it is stored).

    Raises :class:`~texstab.config.ConfigError` when the configuration is invalid or
    has no study, :class:`FileExistsError` when ``output`` exists and neither
    ``resume`` nor ``overwrite`` is given (``--resume`` / ``--overwrite`` of the
    command), and :class:`~texstab.store.StoreError` when it cannot be resumed
    (another configuration, a damaged file). An interrupt (Ctrl-C) leaves every
    finished point in ``output`` and is raised as :class:`StudyInterrupted`, a
    ``KeyboardInterrupt`` naming the file.
    """
    src = load_source(config, overrides)
    cfg = build_config(src)
    if cfg.study is None:
        raise ConfigError("study", "the configuration has no `study:` section", origin=src.origin)
    target = _target(cfg.name, config, output)
    target.parent.mkdir(parents=True, exist_ok=True)
    if target.exists() and not (resume or overwrite):
        raise FileExistsError(
            f"{target} exists: use --resume to continue it or --overwrite to replace it"
        )
    try:
        return run_study(
            cfg,
            study_text(config, overrides),
            target,
            resume=resume and target.exists(),
            overwrite=overwrite,
            src=src,
            **options,
        )
    except KeyboardInterrupt:
        raise StudyInterrupted(target) from None
