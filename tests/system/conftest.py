"""Shared fixtures: the reference rotor on its films (built once per session)."""

from __future__ import annotations

import pytest

from texstab.config import load_config
from texstab.system.model import RotorBearingSystem


@pytest.fixture(scope="session")
def reference_system() -> RotorBearingSystem:
    return RotorBearingSystem.from_config(load_config())
