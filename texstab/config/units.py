"""One small unit parser for every dimensional value of a configuration.

A dimensional value is written as a number followed by a unit expression,
``"10 um"``, ``"0.014 N*m/deg"``, ``"7800 kg/m^3"``, ``"2500 rad/s"``.  The
expression is a product of unit symbols joined by ``*`` (or ``.``) and ``/``,
each optionally raised to an integer power with ``^``.  Everything after the
first ``/`` is in the denominator (``N*m/rad/s`` is not accepted; write
``N*m*s/rad``).  The parser returns the value in SI, after checking that the
expression has the dimension the key expects.

Dimensions are exponent vectors over (metre, kilogram, second, radian): the
radian is kept as a base so that ``N*m/rad`` and ``N*m/deg`` are told apart
from ``N*m`` and a speed in ``rpm`` converts to rad/s.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from decimal import Decimal

Dim = tuple[int, int, int, int]  # exponents of (m, kg, s, rad)


@dataclass(frozen=True)
class Unit:
    """A unit symbol: its factor to SI and its dimension."""

    factor: float
    dim: Dim


_M: Dim = (1, 0, 0, 0)
_KG: Dim = (0, 1, 0, 0)
_S: Dim = (0, 0, 1, 0)
_RAD: Dim = (0, 0, 0, 1)
_N: Dim = (1, 1, -2, 0)
_PA: Dim = (-1, 1, -2, 0)
_ONE: Dim = (0, 0, 0, 0)

UNITS: dict[str, Unit] = {
    # length
    "m": Unit(1.0, _M),
    "cm": Unit(1e-2, _M),
    "mm": Unit(1e-3, _M),
    "um": Unit(1e-6, _M),
    "µm": Unit(1e-6, _M),
    "nm": Unit(1e-9, _M),
    # mass
    "kg": Unit(1.0, _KG),
    "g": Unit(1e-3, _KG),
    "mg": Unit(1e-6, _KG),
    # time
    "s": Unit(1.0, _S),
    "ms": Unit(1e-3, _S),
    "us": Unit(1e-6, _S),
    "min": Unit(60.0, _S),
    # angle
    "rad": Unit(1.0, _RAD),
    "deg": Unit(math.pi / 180.0, _RAD),
    "rev": Unit(2.0 * math.pi, _RAD),
    "rpm": Unit(2.0 * math.pi / 60.0, (0, 0, -1, 1)),
    # force
    "N": Unit(1.0, _N),
    "mN": Unit(1e-3, _N),
    "kN": Unit(1e3, _N),
    "MN": Unit(1e6, _N),
    # pressure / modulus
    "Pa": Unit(1.0, _PA),
    "kPa": Unit(1e3, _PA),
    "MPa": Unit(1e6, _PA),
    "GPa": Unit(1e9, _PA),
    "bar": Unit(1e5, _PA),
    "mbar": Unit(1e2, _PA),
    # viscosity
    "cP": Unit(1e-3, (-1, 1, -1, 0)),
    "mPa": Unit(1e-3, _PA),
}

#: The dimensions a configuration key can ask for, with a unit to suggest in
#: error messages.
DIMENSIONS: dict[str, tuple[Dim, str]] = {
    "length": (_M, "mm"),
    "mass": (_KG, "g"),
    "time": (_S, "s"),
    "angle": (_RAD, "deg"),
    "angular_speed": ((0, 0, -1, 1), "rad/s"),
    "acceleration": ((1, 0, -2, 0), "m/s^2"),
    "pressure": (_PA, "bar"),
    "modulus": (_PA, "GPa"),
    "density": ((-3, 1, 0, 0), "kg/m^3"),
    "viscosity": ((-1, 1, -1, 0), "Pa*s"),
    "force": (_N, "N"),
    "stiffness": ((0, 1, -2, 0), "N/m"),
    "angular_stiffness": ((2, 1, -2, -1), "N*m/rad"),
    "damping": ((0, 1, -1, 0), "N*s/m"),
    "angular_damping": ((2, 1, -1, -1), "N*m*s/rad"),
    "unbalance": ((1, 1, 0, 0), "g*mm"),
    "inertia": ((2, 1, 0, 0), "kg*m^2"),
}

#: The SI unit written for each dimension when a configuration is dumped.
SI_UNITS: dict[str, str] = {
    "length": "m",
    "mass": "kg",
    "time": "s",
    "angle": "rad",
    "angular_speed": "rad/s",
    "acceleration": "m/s^2",
    "pressure": "Pa",
    "modulus": "Pa",
    "density": "kg/m^3",
    "viscosity": "Pa*s",
    "force": "N",
    "stiffness": "N/m",
    "angular_stiffness": "N*m/rad",
    "damping": "N*s/m",
    "angular_damping": "N*m*s/rad",
    "unbalance": "kg*m",
    "inertia": "kg*m^2",
}

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_QUANTITY = re.compile(rf"^\s*({_NUMBER})\s*(.*?)\s*$")
_TOKEN = re.compile(r"^([A-Za-zµ]+)(?:\^([-+]?\d+))?$")


class UnitError(ValueError):
    """A value whose unit is missing, unknown or of the wrong dimension."""


def _dim_name(dim: Dim) -> str:
    names = ("m", "kg", "s", "rad")
    parts = [f"{n}^{e}" if e != 1 else n for n, e in zip(names, dim, strict=True) if e]
    return "*".join(parts) or "dimensionless"


def parse_unit(expr: str) -> Unit:
    """Factor to SI and dimension of a unit expression such as ``"N*m/deg"``."""
    text = expr.strip().replace(" ", "*").replace("·", "*")
    if not text:
        raise UnitError("empty unit")
    num, _, den = text.partition("/")
    factor = 1.0
    dim = [0, 0, 0, 0]
    for part, sign in ((num, 1), (den, -1)):
        if sign < 0 and not den:
            break
        for token in re.split(r"[*.]", part):
            if not token:
                raise UnitError(f"malformed unit {expr!r}")
            m = _TOKEN.match(token)
            if m is None or m.group(1) not in UNITS:
                known = ", ".join(sorted(UNITS))
                raise UnitError(f"unknown unit {token!r} in {expr!r} (known: {known})")
            unit = UNITS[m.group(1)]
            power = int(m.group(2) or 1) * sign
            factor *= unit.factor**power
            for i in range(4):
                dim[i] += unit.dim[i] * power
    if "/" in den:
        raise UnitError(f"only one '/' allowed in {expr!r}")
    return Unit(factor, (dim[0], dim[1], dim[2], dim[3]))


def parse_quantity(value: object, dimension: str) -> float:
    """Parse ``value`` (e.g. ``"10 um"``) into SI for the given dimension name.

    Raises :class:`UnitError` with a message saying what is wrong and what a
    valid value looks like.  A bare number is refused for a dimensional key.
    """
    want, example = DIMENSIONS[dimension]
    label = dimension.replace("_", " ")
    article = "an" if label[0] in "aeiou" else "a"
    if isinstance(value, bool) or not isinstance(value, (str, int, float)):
        raise UnitError(f"expected {article} {label} with a unit, e.g. '1 {example}'")
    if isinstance(value, (int, float)):
        raise UnitError(f"unit missing: write the {label} with its unit, e.g. '{value} {example}'")
    m = _QUANTITY.match(value)
    if m is None:
        raise UnitError(f"cannot read {value!r} as {article} {label}; write e.g. '1 {example}'")
    number, unit_text = float(m.group(1)), m.group(2)
    if not unit_text:
        raise UnitError(f"unit missing in {value!r}: write e.g. '{m.group(1)} {example}'")
    unit = parse_unit(unit_text)
    if unit.dim != want:
        raise UnitError(
            f"{value!r} is not {article} {label}: its unit has dimension {_dim_name(unit.dim)}, "
            f"expected {_dim_name(want)} (e.g. {example})"
        )
    inverse = 1.0 / unit.factor
    if unit.factor < 1.0 and abs(inverse - round(inverse)) < 1e-9 * inverse:
        # decimal arithmetic, one rounding: "10 um" -> 1e-05, not 9.999999999999999e-06
        result = float(Decimal(m.group(1)) / Decimal(round(inverse)))
    else:
        result = number * unit.factor
    if not math.isfinite(result):
        raise UnitError(f"{value!r} is not a finite number")
    return result


def format_quantity(value_si: float, unit: str) -> str:
    """Write an SI value in the given unit, e.g. ``format_quantity(1e-5, "um") == "10 um"``."""
    return f"{value_si / parse_unit(unit).factor:.12g} {unit}"
