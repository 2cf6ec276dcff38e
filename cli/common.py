"""Shared pieces of the command layer: the CONFIG argument, --set, JSON and errors."""

from __future__ import annotations

import functools
import json
import math
from collections.abc import Callable
from typing import Any

import click
import numpy as np
from rich.console import Console

from texstab.config import Config, ConfigError, UnitError, load_config, parse_quantity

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
    if isinstance(obj, float) and not math.isfinite(obj):
        raise ValueError(f"refusing to write a non-finite number to JSON: {obj}")
    return obj


def emit_json(data: dict[str, Any]) -> None:
    """Print a JSON document (non-finite numbers are an error, never written)."""
    click.echo(json.dumps(_jsonable(data), indent=2))


class TexstabGroup(click.Group):
    """A click group that turns configuration and input errors into clean messages."""

    def invoke(self, ctx: click.Context) -> Any:
        try:
            return super().invoke(ctx)
        except ConfigError as err:
            click.echo(f"configuration error: {err}", err=True)
            ctx.exit(2)


class Quantity(click.ParamType):
    """A command-line value with a unit (``0.5g*mm``, ``2500rad/s``), converted to SI.

    A bare number is taken in ``default_unit`` when one is given (e.g. ``--speed
    2500`` is rad/s, as the option's help says); otherwise the unit is required.
    """

    name = "quantity"

    def __init__(self, dimension: str, default_unit: str | None = None) -> None:
        self.dimension = dimension
        self.default_unit = default_unit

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
            return parse_quantity(text, self.dimension)
        except UnitError as err:
            self.fail(str(err), param, ctx)


def operating_point_options(func: Callable[..., Any]) -> Callable[..., Any]:
    """``--speed`` (rad/s or with a unit) and ``--unbalance`` (with its unit), both optional."""
    func = click.option(
        "--unbalance",
        type=Quantity("unbalance"),
        default=None,
        help="Magnitude of the first unbalance, with its unit (e.g. 0.8g*mm); "
        "default: as configured.",
    )(func)
    return click.option(
        "--speed",
        type=Quantity("angular_speed", "rad/s"),
        default=None,
        help="Shaft speed in rad/s (or with a unit, e.g. 24000rpm); default: config speed.",
    )(func)
