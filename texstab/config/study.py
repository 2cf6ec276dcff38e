"""The ``study:`` section: what a parametric study varies and how it searches.

Four kinds (DESIGN §6, paper Figs. 4-6):

* ``continuation``: the synchronous orbit followed in ``parameter`` (speed,
  unbalance or texture_amplitude) from ``start`` to ``stop``, for each texture of
  ``textures``, with stability changes located and classified (Fig. 4);
* ``bisect-unbalance``: the minimum unbalance for a stable orbit at each speed of
  ``speeds``, for each texture (Fig. 5);
* ``texture-sweep``: the same threshold at one ``speed`` versus the texture
  amplitude ``amplitudes`` for each texture kind of ``textures`` (Fig. 6);
* ``grid``: the operating point at every combination (``product``) or every row
  (``zip``) of ``parameters``, a mapping from configuration paths (as in
  ``--set``) to lists of values.

A texture in ``textures`` is applied to every bearing.  Keys that a kind does
not use are errors, so a study says only what it means.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from .schema import TextureConfig, at_least, positive, spec

STUDY_KINDS = ("continuation", "bisect-unbalance", "texture-sweep", "grid")
CONTINUATION_PARAMETERS = ("speed", "unbalance", "texture_amplitude")
SEARCH_METHODS = ("dichotomy", "illinois")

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
}


@dataclass(frozen=True, kw_only=True)
class SpeedRangeConfig:
    """Evenly spaced speeds from ``start`` to ``stop`` (both included)."""

    start: float = spec("angular_speed", check=positive, doc="first speed")
    stop: float = spec("angular_speed", check=positive, doc="last speed")
    count: int = spec(default=1, check=at_least(1), doc="number of speeds")


@dataclass(frozen=True, kw_only=True)
class StudyConfig:
    """A parametric study (see the module docstring for the kinds)."""

    kind: str = spec(
        choices=STUDY_KINDS, doc="continuation, bisect-unbalance, texture-sweep or grid"
    )
    textures: tuple[TextureConfig, ...] = spec(
        default=[],
        doc="textures to compare, each applied to every bearing (default: as configured)",
    )
    speeds: SpeedRangeConfig | None = spec(default=None, doc="bisect-unbalance: the speeds")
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
        default=0.01, check=positive, doc="threshold searches: relative tolerance on the unbalance"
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
    max_points: int = spec(default=400, check=at_least(2), doc="continuation: point budget")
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
