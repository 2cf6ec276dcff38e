"""The ``study:`` section: what a parametric study varies and how it searches.

Five kinds (DESIGN §6, paper Figs. 4-6):

* ``continuation``: the synchronous orbit followed in ``parameter`` (speed,
  unbalance or texture_amplitude) from ``start`` to ``stop``, for each texture of
  ``textures``, with stability changes located and classified (Fig. 4);
* ``bisect-unbalance``: the minimum unbalance for a stable orbit at each speed of
  ``speeds``, for each texture (Fig. 5);
* ``texture-sweep``: the same threshold at one ``speed`` versus the texture
  amplitude ``amplitudes`` for each texture kind of ``textures`` (Fig. 6);
* ``grid``: the operating point at every combination (``product``) or every row
  (``zip``) of ``parameters``, a mapping from configuration paths (as in
  ``--set``) to lists of values;
* ``motion-map``: the settled motion from time integration at every (speed,
  unbalance) of ``speeds`` x ``unbalances`` for each texture: its kind (periodic,
  period-k, quasi-periodic, ...), eccentricity, film thickness, wall contact.

A texture in ``textures`` is applied to every bearing.  Keys that a kind does
not use are errors, so a study says only what it means.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from typing import Any

from .limits import MAGNITUDES, MAX_STUDY_POINTS
from .schema import Section, TextureConfig, at_least, field_problem, positive, spec
from .source import ConfigError, join
from .units import SI_UNITS, UnitError, parse_quantity

STUDY_KINDS = ("continuation", "bisect-unbalance", "texture-sweep", "grid", "motion-map")
CONTINUATION_PARAMETERS = ("speed", "unbalance", "texture_amplitude")
SEARCH_METHODS = ("dichotomy", "illinois")
#: The dimension of each continuation parameter (None: a plain number hr/C).
DIMENSIONAL_PARAMETERS: dict[str | None, str | None] = {
    "speed": "angular_speed",
    "unbalance": "unbalance",
    "texture_amplitude": None,
}

#: Keys each kind needs (beyond ``kind``) and may use.
KIND_KEYS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "continuation": (
        ("parameter", "start", "stop"),
        ("textures", "step", "max_step", "max_points", "unbalance", "speed", "period_doubling"),
    ),
    "bisect-unbalance": (
        ("speeds",),
        ("textures", "unbalance_low", "unbalance_high", "tolerance", "method"),
    ),
    "texture-sweep": (
        ("speed", "amplitudes"),
        ("textures", "unbalance_low", "unbalance_high", "tolerance", "method"),
    ),
    "grid": (("parameters",), ("mode",)),
    "motion-map": (
        ("speeds", "unbalances"),
        ("textures", "revolutions", "keep", "steps_per_revolution", "perturbation"),
    ),
}


@dataclass(frozen=True, kw_only=True)
class SpeedRangeConfig(Section):
    """Evenly spaced speeds from ``start`` to ``stop`` (both included)."""

    start: float = spec("angular_speed", check=positive, doc="first speed")
    stop: float = spec("angular_speed", check=positive, doc="last speed")
    count: int = spec(
        default=1, check=at_least(1), bounds=(0, MAX_STUDY_POINTS), doc="number of speeds"
    )

    def _check(self) -> None:
        if self.count > 1 and self.start == self.stop:
            raise ConfigError(
                "stop", f"start and stop are equal: {self.count} speeds would be the same point"
            )


@dataclass(frozen=True, kw_only=True)
class UnbalanceRangeConfig(Section):
    """Evenly spaced unbalances from ``start`` to ``stop`` (both included)."""

    start: float = spec("unbalance", check=positive, doc="first unbalance")
    stop: float = spec("unbalance", check=positive, doc="last unbalance")
    count: int = spec(
        default=1, check=at_least(1), bounds=(0, MAX_STUDY_POINTS), doc="number of unbalances"
    )

    def _check(self) -> None:
        if self.count > 1 and self.start == self.stop:
            raise ConfigError(
                "stop", f"start and stop are equal: {self.count} unbalances would be the same"
            )


@dataclass(frozen=True, kw_only=True)
class StudyConfig(Section):
    """A parametric study (see the module docstring for the kinds)."""

    kind: str = spec(
        choices=STUDY_KINDS, doc="continuation, bisect-unbalance, texture-sweep or grid"
    )
    textures: tuple[TextureConfig, ...] = spec(
        default=[],
        doc="textures to compare, each applied to every bearing (default: as configured)",
    )
    speeds: SpeedRangeConfig | None = spec(
        default=None, doc="bisect-unbalance, motion-map: the speeds"
    )
    unbalances: UnbalanceRangeConfig | None = spec(
        default=None, doc="motion-map: the unbalances (first configured unbalance)"
    )
    revolutions: int = spec(
        default=200, check=at_least(2), bounds=(0, 100_000),
        doc="motion-map: revolutions integrated at each point",
    )
    keep: int = spec(
        default=64, check=at_least(1), bounds=(0, 100_000),
        doc="motion-map: last revolutions analysed (the settled motion)",
    )
    steps_per_revolution: int = spec(
        default=32, check=at_least(8), bounds=(0, 4096),
        doc="motion-map: fixed time steps per revolution",
    )
    perturbation: float = spec(
        default=0.02, bounds=(0.0, 0.5),
        doc="motion-map: initial offset from the harmonic-balance orbit, fraction of C",
    )
    speed: float | None = spec(
        "angular_speed",
        default=None,
        check=positive,
        doc="texture-sweep: the speed; continuation: the fixed speed when another parameter varies",
    )
    amplitudes: tuple[float, ...] | None = spec(
        default=None, doc="texture-sweep: texture amplitudes hr/C, each in [0, 1)"
    )
    unbalance_low: float | None = spec(
        "unbalance",
        default=None,
        check=positive,
        doc="threshold searches: lower end of the first bracket (default: 0.1 g*mm)",
    )
    unbalance_high: float | None = spec(
        "unbalance",
        default=None,
        check=positive,
        doc="threshold searches: upper end of the first bracket (default: 2 g*mm); "
        "the bracket expands if it does not contain the threshold",
    )
    tolerance: float = spec(
        default=0.01,
        check=positive,
        bounds=(1e-12, 0.5),
        doc="threshold searches: relative tolerance on the unbalance",
    )
    method: str = spec(
        default="illinois",
        choices=SEARCH_METHODS,
        doc="threshold searches: dichotomy (the paper's bisection) or illinois "
        "(safeguarded regula falsi on spectral radius - 1, fewer solves)",
    )
    parameter: str | None = spec(
        default=None, choices=CONTINUATION_PARAMETERS, doc="continuation: the parameter followed"
    )
    start: Any = spec(
        default=None,
        doc="continuation: first parameter value, in the "
        "parameter's unit (e.g. '2500 rad/s', '0.5 g*mm', 0.2)",
    )
    stop: Any = spec(default=None, doc="continuation: last parameter value")
    step: Any = spec(
        default=None,
        doc="continuation: first step, in the parameter's unit (default: 1/50 of the range)",
    )
    max_step: Any = spec(
        default=None, doc="continuation: largest step (default: 1/10 of the range)"
    )
    max_points: int = spec(
        default=400,
        check=at_least(2),
        bounds=(0, 100_000),
        doc="continuation: point budget",
    )
    unbalance: float | None = spec(
        "unbalance",
        default=None,
        check=positive,
        doc="continuation: the fixed unbalance when another parameter varies (default: configured)",
    )
    period_doubling: bool = spec(
        default=True,
        doc="continuation: at each located flip, switch to the period-doubled branch "
        "(base frequency Omega/2) and follow it too",
    )
    parameters: dict[str, Any] | None = spec(
        default=None, doc="grid: configuration path -> list of values (as for --set)"
    )
    mode: str = spec(
        default="product",
        choices=("product", "zip"),
        doc="grid: every combination, or the lists read row by row",
    )

    def _check(self) -> None:
        required, optional = KIND_KEYS[self.kind]
        for key in required:
            if getattr(self, key) is None:
                raise ConfigError(key, f"a {self.kind} study needs {key!r}")
        for f in dataclasses.fields(self):
            unused = f.name not in required + optional + ("kind",)
            if unused and getattr(self, f.name) != f.default:
                raise ConfigError(
                    f.name,
                    f"{f.name!r} is not used by a {self.kind} study "
                    f"(it uses {', '.join(required + optional)})",
                )
        if self.amplitudes is not None:
            for i, a in enumerate(self.amplitudes):
                if not 0.0 <= a < 1.0:
                    raise ConfigError(join("amplitudes", i), f"hr/C must be in [0, 1), got {a}")
            for i in range(1, len(self.amplitudes)):
                if not self.amplitudes[i] > self.amplitudes[i - 1]:
                    raise ConfigError(
                        join("amplitudes", i),
                        "list the amplitudes in increasing order, each once "
                        f"(got {self.amplitudes[i]} after {self.amplitudes[i - 1]})",
                    )
        low, high = self.unbalance_low, self.unbalance_high
        if low and high and low >= high:
            raise ConfigError("unbalance_high", "must be above unbalance_low")
        self._check_textures()
        if self.kind == "continuation":
            self._check_continuation()
        if self.kind == "grid":
            self._check_grid()
        if self.kind == "motion-map" and not self.keep < self.revolutions:
            raise ConfigError("keep", f"must be below revolutions ({self.revolutions})")
        points = self.point_count()
        if points > MAX_STUDY_POINTS:
            raise ConfigError(
                "", f"the study has {points} points, beyond the limit of {MAX_STUDY_POINTS}"
            )

    def _check_textures(self) -> None:
        """No two textures give the same study points (they are named by ``label``)."""
        names = [t.kind if self.kind == "texture-sweep" else t.label for t in self.textures]
        for i, name in enumerate(names):
            if names.index(name) != i:
                raise ConfigError(
                    join("textures", i),
                    f"the same points as textures[{names.index(name)}] ({name!r}): "
                    "list each texture once",
                )
            if self.kind == "texture-sweep" and name == "smooth":
                raise ConfigError(
                    join(join("textures", i), "kind"),
                    "a texture-sweep varies the amplitude; a smooth bearing has none "
                    "(amplitude 0 is the plain bearing)",
                )

    def _check_continuation(self) -> None:
        """Read start, stop, step, max_step in the parameter's unit (SI from Python)."""
        dimension = DIMENSIONAL_PARAMETERS[self.parameter]
        values: dict[str, float | None] = {}
        for key in ("start", "stop", "step", "max_step"):
            raw = getattr(self, key)
            if raw is None:
                values[key] = None
            elif dimension is None:
                if isinstance(raw, bool) or not isinstance(raw, int | float):
                    raise ConfigError(key, "a texture amplitude is a plain number hr/C")
                values[key] = float(raw)
            elif isinstance(raw, str):
                try:
                    values[key] = parse_quantity(raw, dimension)
                except UnitError as exc:
                    raise ConfigError(key, str(exc)) from None
            elif isinstance(raw, int | float) and not isinstance(raw, bool):
                values[key] = float(raw)
            else:
                raise ConfigError(key, f"expected a {dimension.replace('_', ' ')} with a unit")
            value = values[key]
            if value is not None:
                if not math.isfinite(value):
                    raise ConfigError(key, "must be a finite number")
                meta = {"bounds": MAGNITUDES[dimension] if dimension else None,
                        "dimension": dimension}
                problem = field_problem(meta, value)
                if problem:
                    unit = f" {SI_UNITS[dimension]}" if dimension else ""
                    raise ConfigError(key, f"{problem}, got {value:g}{unit}")
        if values["start"] == values["stop"]:
            raise ConfigError("stop", "start and stop must differ")
        for key in ("step", "max_step"):
            if values[key] is not None and not values[key] > 0:
                raise ConfigError(key, "must be positive")
        if dimension is None and not all(0 <= values[k] < 1 for k in ("start", "stop")):
            raise ConfigError("stop", "texture amplitudes hr/C must lie in [0, 1)")
        if dimension is not None and not all(values[k] > 0 for k in ("start", "stop")):
            raise ConfigError("start" if values["start"] <= 0 else "stop", "must be positive")
        for key, value in values.items():
            object.__setattr__(self, key, value)

    def _check_grid(self) -> None:
        """Non-empty value lists, equal lengths in zip mode, no point twice."""
        if not self.parameters:
            raise ConfigError("parameters", "a grid needs at least one parameter")
        lengths = set()
        for path, values in self.parameters.items():
            if not isinstance(values, list | tuple) or not values:
                raise ConfigError(join("parameters", path), "give a non-empty list of values")
            lengths.add(len(values))
            if self.mode == "product":
                _no_repeats([[v] for v in values], join("parameters", path))
        if self.mode == "zip":
            if len(lengths) > 1:
                raise ConfigError("parameters", "mode zip needs lists of equal length")
            rows = zip(*self.parameters.values(), strict=True)
            _no_repeats([list(row) for row in rows], "parameters")

    def point_count(self) -> int:
        """Number of points (searches, grid points, or continuation budget) of the study."""
        variants = max(1, len(self.textures))
        if self.kind == "grid":
            lengths = [len(v) for v in (self.parameters or {}).values()]
            return lengths[0] if self.mode == "zip" and lengths else math.prod(lengths)
        if self.kind == "continuation":
            return variants * self.max_points
        if self.kind == "bisect-unbalance":
            return variants * (self.speeds.count if self.speeds else 0)
        if self.kind == "motion-map":
            counts = (self.speeds.count if self.speeds else 0) * (
                self.unbalances.count if self.unbalances else 0
            )
            return variants * counts
        return variants * len(self.amplitudes or ())


def _point_value(value: Any) -> str:
    """A grid value as the study names its point (numbers as such, the rest as text)."""
    if isinstance(value, int | float) and not isinstance(value, bool):
        return repr(value)
    return json.dumps(str(value))


def _no_repeats(rows: list[list[Any]], path: str) -> None:
    seen: dict[tuple[str, ...], int] = {}
    for i, row in enumerate(rows):
        key = tuple(_point_value(v) for v in row)
        if key in seen:
            what = "value" if len(row) == 1 else "row"
            raise ConfigError(
                path,
                f"{what} {i} repeats {what} {seen[key]} ({', '.join(map(str, row))}): "
                "each grid point must be listed once",
            )
        seen[key] = i
