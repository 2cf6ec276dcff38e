"""Exceptions raised by the film solvers."""

from __future__ import annotations


class FilmContactError(ValueError):
    """The journal touches the (textured) bearing surface: the film is not lubricated.

    Raised when the minimum plain film ``min h0`` (dimensionless, units of the radial
    clearance C) is not larger than the texture amplitude ``hr/C`` (or not positive for a
    smooth bearing). The homogenized flow factors have no meaning there.
    """

    def __init__(self, min_h0: float, amplitude: float) -> None:
        self.min_h0 = float(min_h0)
        self.amplitude = float(amplitude)
        super().__init__(
            f"film contact: minimum plain film h0_min = {self.min_h0:.6g} (units of C) "
            f"is not above the texture amplitude hr/C = {self.amplitude:.6g} "
            "(the contact gap of the texture)"
        )


class FilmConvergenceError(RuntimeError):
    """The cavitation complementarity solver did not converge in its iteration budget."""
