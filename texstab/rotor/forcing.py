"""Synchronous unbalance forcing."""

from __future__ import annotations

import math

import numpy as np

from texstab.rotor.assembly import RotorModel

__all__ = ["unbalance_force"]


def unbalance_force(
    model: RotorModel, position: float, m_e: float, phase: float, speed: float
) -> tuple[np.ndarray, np.ndarray]:
    """Force of a point unbalance as coefficients of ``cos(Omega t)`` and ``sin(Omega t)``.

    The unbalance ``m_e`` sits at angle ``Omega t + phase`` measured from +x towards
    +y (the spin direction), i.e. at t = 0 it points at angle ``phase`` from +x.
    Its centrifugal force on the node at ``position`` is::

        F_x = m_e Omega^2 cos(Omega t + phase),  F_y = m_e Omega^2 sin(Omega t + phase)

    so ``f(t) = cos_part cos(Omega t) + sin_part sin(Omega t)`` with
    ``cos_part[ux, uy] = m_e Omega^2 (cos phase, sin phase)`` and
    ``sin_part[ux, uy] = m_e Omega^2 (-sin phase, cos phase)``; slope entries are 0.

    Args:
        model: the rotor.
        position: axial position of the unbalance [m], must be a node.
        m_e: unbalance, mass times eccentricity [kg m].
        phase: angular position at t = 0 [rad].
        speed: spin speed Omega [rad/s].

    Returns:
        ``(cos_part, sin_part)``, each (N,) [N].
    """
    i = model.node_at(position)
    F = m_e * speed**2
    c = np.zeros(model.n_dof)
    s = np.zeros(model.n_dof)
    c[4 * i] = F * math.cos(phase)
    c[4 * i + 1] = F * math.sin(phase)
    s[4 * i] = -F * math.sin(phase)
    s[4 * i + 1] = F * math.cos(phase)
    return c, s
