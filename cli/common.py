"""Shared pieces of the command layer: the CONFIG argument, --set, JSON and errors."""

from __future__ import annotations

import functools
import json
import math
import re
from collections.abc import Callable
from typing import Any

import click
import numpy as np
from rich.console import Console

from texstab.config import Config, ConfigError, UnitError, load_config, parse_quantity
from texstab.film.errors import FilmContactError, FilmConvergenceError
from texstab.hbm.condensation import SingularDynamicStiffnessError
from texstab.hbm.nonlinear import ForceEvaluationError
from texstab.store import StoreError
from texstab.system.equilibrium import EquilibriumError

console = Console(highlight=False)


#: The repeatable ``--set PATH=VALUE`` override option, passed as ``overrides``.
set_option = click.option(
    "--set",
    "overrides",
    multiple=True,
    metavar="PATH=VALUE",
    help="Override one configuration value, e.g. --set bearings[0].clearance=12um "
    "(repeatable, [*] for every list item; validated like the file).",
)


def range_option(name: str, help: str, dest: str | None = None) -> Callable[..., Any]:
    """An ``A:B:N`` option (N values from A to B), passed as text: the command parses it,
    since the range it may take depends on the option."""
    return click.option(name, *((dest,) if dest else ()), metavar="A:B:N", help=help)


def parse_range(text: str, option: str, min_count: int = 1) -> np.ndarray:
    """``"A:B:N"`` -> ``N`` finite values from ``A`` to ``B`` (``N >= min_count``; with
    ``min_count >= 2`` also ``A < B``); anything else is refused naming ``option``.
    The command checks the interval its option may take."""
    try:
        a, b, n = text.split(":")
        values = np.linspace(float(a), float(b), int(n))
        if int(n) < min_count or not np.isfinite(values).all():
            raise ValueError
        if min_count >= 2 and not float(a) < float(b):
            raise ValueError
    except ValueError:
        rule = f"COUNT >= {min_count}" + (" and START < STOP" if min_count >= 2 else "")
        raise click.BadParameter(
            f"{text!r}: write START:STOP:COUNT ({rule})", param_hint=option
        ) from None
    return values


def config_options(func: Callable[..., Any]) -> Callable[..., Any]:
    """Add ``[CONFIG]`` and repeatable ``--set PATH=VALUE``; pass a loaded ``cfg``."""

    @click.argument("config", required=False, type=click.Path(dir_okay=False))
    @set_option
    @functools.wraps(func)
    def wrapper(config: str | None, overrides: tuple[str, ...], **kwargs: Any) -> Any:
        cfg = load_config(config, overrides)
        return func(cfg=cfg, **kwargs)

    return wrapper


def cavitation_config_options(func: Callable[..., Any]) -> Callable[..., Any]:
    """:func:`config_options` plus ``--cavitation reynolds|jfo`` for every bearing.

    ``--cavitation M`` is the override ``bearings[*].cavitation=M``, applied after
    the ``--set`` overrides.
    """

    @click.argument("config", required=False, type=click.Path(dir_okay=False))
    @set_option
    @click.option(
        "--cavitation",
        type=click.Choice(["reynolds", "jfo"]),
        default=None,
        help="Cavitation model of every bearing (default: each bearing's `cavitation`): "
        "reynolds (Swift-Stieber) or jfo (mass-conserving, periodic film with memory).",
    )
    @functools.wraps(func)
    def wrapper(
        config: str | None, overrides: tuple[str, ...], cavitation: str | None, **kwargs: Any
    ) -> Any:
        if cavitation is not None:
            overrides = (*overrides, f"bearings[*].cavitation={cavitation}")
        return func(cfg=load_config(config, overrides), **kwargs)

    return wrapper


def config_label(cfg: Config) -> str:
    return cfg.name or "configuration"


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return _jsonable(obj.item())
    if isinstance(obj, complex):
        return [_jsonable(obj.real), _jsonable(obj.imag)]
    if isinstance(obj, float) and not math.isfinite(obj):
        raise ValueError(f"refusing to write a non-finite number to JSON: {obj}")
    return obj


def emit_json(data: dict[str, Any]) -> None:
    """Print a JSON document (non-finite numbers are an error, never written)."""
    click.echo(json.dumps(_jsonable(data), indent=2))


#: texstab's own exception types that mean "this input cannot be computed", each with
#: the prefix of its one-line message.  Anything else (a plain ValueError, TypeError,
#: ...) is a bug and keeps its traceback.
LIBRARY_ERRORS: tuple[tuple[type[BaseException], str], ...] = (
    (StoreError, "results file error"),
    (EquilibriumError, "error"),
    (FilmContactError, "error"),
    (FilmConvergenceError, "error"),
    (ForceEvaluationError, "error"),
    (SingularDynamicStiffnessError, "error"),
)

_HDF5_IO = re.compile(
    r"filename = '(?P<file>[^']*)'.*?errno = (?P<errno>\d+), error message = '(?P<why>[^']*)'",
    re.S,
)


def file_system_error(err: BaseException) -> str | None:
    """One line for a failed file operation, or None if ``err`` is not one.

    An :class:`OSError` (permission denied, read-only file system, disk full, ...)
    or the ``RuntimeError`` by which h5py reports a failed write of the HDF5 library
    (it carries the file, ``errno`` and the system's message in its text).
    """
    if isinstance(err, OSError):
        name = err.filename if err.filename is not None else ""
        if err.filename2 is not None:
            name = f"{name} -> {err.filename2}"
        why = err.strerror or str(err)
        code = f" (errno {err.errno})" if err.errno else ""
        return f"{name}: {why}{code}" if name else f"{why}{code}"
    if isinstance(err, RuntimeError):
        m = _HDF5_IO.search(str(err))
        if m:
            return f"{m['file']}: {m['why']} (errno {m['errno']})"
    return None


class TexstabGroup(click.Group):
    """A click group that turns configuration, library and file errors into one line.

    Configuration errors exit with 2 (as click's usage errors), the others with 1;
    exceptions that are not texstab's input errors (bugs) are not caught.
    """

    def invoke(self, ctx: click.Context) -> Any:
        try:
            return super().invoke(ctx)
        except ConfigError as err:
            click.echo(f"configuration error: {err}", err=True)
            ctx.exit(2)
        except tuple(cls for cls, _ in LIBRARY_ERRORS) as err:
            prefix = next(p for cls, p in LIBRARY_ERRORS if isinstance(err, cls))
            click.echo(f"{prefix}: {err}", err=True)
            ctx.exit(1)
        except (OSError, RuntimeError) as err:
            why = file_system_error(err)
            if why is None:
                raise
            click.echo(f"file system error: {why}", err=True)
            ctx.exit(1)


class Quantity(click.ParamType):
    """A command-line value with a unit (``0.5g*mm``, ``2500rad/s``), converted to SI.

    A bare number is taken in ``default_unit`` when one is given (e.g. ``--speed
    2500`` is rad/s, as the option's help says); otherwise the unit is required.
    ``sign`` restricts the value: ``"positive"`` (> 0, so ``-0`` too is refused),
    ``"non-negative"`` (>= 0) or ``None``.
    """

    name = "quantity"

    def __init__(
        self, dimension: str, default_unit: str | None = None, sign: str | None = None
    ) -> None:
        if sign not in (None, "positive", "non-negative"):
            raise ValueError(f"sign must be None, 'positive' or 'non-negative', got {sign!r}")
        self.dimension = dimension
        self.default_unit = default_unit
        self.sign = sign

    def convert(
        self, value: Any, param: click.Parameter | None, ctx: click.Context | None
    ) -> float:
        if isinstance(value, float):
            return value
        text = str(value).strip()
        try:
            float(text)
        except ValueError:
            pass
        else:
            if self.default_unit is not None:
                text = f"{text} {self.default_unit}"
        try:
            out = parse_quantity(text, self.dimension)
        except UnitError as err:
            self.fail(str(err), param, ctx)
        if self.sign == "positive" and not out > 0.0:
            self.fail(f"{value!r} is not positive", param, ctx)
        if self.sign == "non-negative" and out < 0.0:
            self.fail(f"{value!r} is negative", param, ctx)
        return out + 0.0  # -0 is 0


def operating_point_options(func: Callable[..., Any]) -> Callable[..., Any]:
    """``--speed`` (rad/s or with a unit) and ``--unbalance`` (with its unit), both optional."""
    func = click.option(
        "--unbalance",
        type=Quantity("unbalance", sign="non-negative"),
        default=None,
        help="Magnitude of the first unbalance, with its unit (e.g. 0.8g*mm); "
        "default: as configured.",
    )(func)
    return click.option(
        "--speed",
        type=Quantity("angular_speed", "rad/s", sign="positive"),
        default=None,
        help="Shaft speed in rad/s (or with a unit, e.g. 24000rpm); default: config speed.",
    )(func)
