"""Shaft speed as a function of time: constant, or a linear ramp (run-up / run-down).

A profile gives the spin speed ``Omega(t)`` [rad/s], the angular acceleration
``Omega'(t)`` [rad/s^2] and the spin angle ``phi(t) = int_0^t Omega`` [rad]
(the angle of the unbalance relative to its phase at ``t = 0``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class ConstantSpeed:
    """``Omega(t) = speed``."""

    speed: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.speed) and self.speed > 0):
            raise ValueError(f"speed must be positive, got {self.speed!r}")

    @property
    def duration(self) -> float:
        return math.inf

    @property
    def max_speed(self) -> float:
        return self.speed

    def speed_at(self, t: float) -> float:
        return self.speed

    def acceleration_at(self, t: float) -> float:
        return 0.0

    def angle_at(self, t: float) -> float:
        return self.speed * t


@dataclass(frozen=True)
class SpeedRamp:
    """Linear ramp from ``start`` to ``stop`` [rad/s] over ``duration`` [s].

    ``stop > start``: run-up; ``stop < start``: run-down. Beyond ``duration`` the
    speed stays at ``stop``. Both speeds must be positive (the film carries no
    load at rest).
    """

    start: float
    stop: float
    duration: float

    def __post_init__(self) -> None:
        for name in ("start", "stop"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"ramp {name} speed must be positive, got {value!r} rad/s")
        if not (math.isfinite(self.duration) and self.duration > 0):
            raise ValueError(f"ramp duration must be positive, got {self.duration!r} s")

    @property
    def rate(self) -> float:
        """``Omega'`` [rad/s^2] during the ramp."""
        return (self.stop - self.start) / self.duration

    @property
    def max_speed(self) -> float:
        return max(self.start, self.stop)

    def speed_at(self, t: float) -> float:
        return self.start + self.rate * min(max(t, 0.0), self.duration)

    def acceleration_at(self, t: float) -> float:
        return self.rate if 0.0 <= t <= self.duration else 0.0

    def angle_at(self, t: float) -> float:
        tr = min(max(t, 0.0), self.duration)
        return self.start * t + 0.5 * self.rate * tr * tr + self.rate * tr * max(t - tr, 0.0)

    def time_at(self, speed: float) -> float:
        """Time [s] at which the ramp passes ``speed``."""
        return (speed - self.start) / self.rate

    @property
    def revolutions(self) -> float:
        """Shaft revolutions during the ramp."""
        return self.angle_at(self.duration) / (2.0 * math.pi)


def parse_ramp(text: str, duration: float) -> SpeedRamp:
    """``START:STOP`` [rad/s] and a duration [s] -> :class:`SpeedRamp` (errors name ``--ramp``)."""
    parts = text.split(":")
    try:
        start, stop = (float(p) for p in parts)
    except ValueError:
        raise ValueError(f"--ramp must be START:STOP in rad/s, got {text!r}") from None
    if start == stop:
        raise ValueError(f"--ramp START and STOP must differ, got {text!r}")
    return SpeedRamp(start, stop, duration)
