"""Shared small models for the harmonic-balance tests."""

from collections.abc import Callable

import numpy as np
import pytest

from texstab.hbm import LinearSystem, PolynomialForce


def make_chain(
    n: int, mass: float = 1.0, stiffness: float = 1.0, alpha: float = 0.02, beta: float = 0.01
) -> LinearSystem:
    """Fixed-fixed spring-mass chain of ``n`` DOFs with Rayleigh damping ``alpha M + beta K``."""
    k = stiffness * (2.0 * np.eye(n) - np.eye(n, k=1) - np.eye(n, k=-1))
    m = mass * np.eye(n)
    return LinearSystem(m, alpha * m + beta * k, k)


@pytest.fixture(scope="session")
def chain() -> Callable[..., LinearSystem]:
    """Factory of fixed-fixed chains, see :func:`make_chain`."""
    return make_chain


@pytest.fixture(scope="session")
def jeffcott() -> tuple[LinearSystem, PolynomialForce]:
    """2-DOF Jeffcott rotor: anisotropic supports, damping, cubic radial stiffness.

    ``f = -a r^2 (x, y)`` with ``a = 0.6``; unit mass, ``c = 0.08``, ``k = (1, 1.4)``.
    """
    a = 0.6
    system = LinearSystem(np.eye(2), 0.08 * np.eye(2), np.diag([1.0, 1.4]))
    force = PolynomialForce(
        [[-a, 0.0], [-a, 0.0], [0.0, -a], [0.0, -a]],
        [[3, 0], [1, 2], [2, 1], [0, 3]],
        [[0, 0], [0, 0], [0, 0], [0, 0]],
    )
    return system, force
