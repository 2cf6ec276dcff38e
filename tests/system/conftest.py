"""Shared fixtures: the reference rotor on its films (built once per session)."""

from __future__ import annotations

import pytest

from texstab.config import load_config
from texstab.system.model import RotorBearingSystem


@pytest.fixture(scope="session")
def reference_system() -> RotorBearingSystem:
    # 48 x 12 film cells (the default until 2026-12-18): the tests' numbers were set on it
    return RotorBearingSystem.from_config(
        load_config(None, ["bearings[*].mesh={n_theta: 48, n_zeta: 12}"])
    )
