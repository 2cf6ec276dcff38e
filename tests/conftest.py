"""Fixtures shared by the film and system tests."""

import pytest

import texstab.film.jfo as jfo_module
from texstab.film.jfo_kernels import factorisations


@pytest.fixture
def jfo_lus(monkeypatch) -> list[int]:
    """``[n]``: the LUs of the JFO active-set solves since the test started (the caller
    may reset it)."""
    count = [0]
    inner = jfo_module.mixed_active_set

    def counted(*a):
        out = inner(*a)
        count[0] += factorisations(a, out)
        return out

    monkeypatch.setattr(jfo_module, "mixed_active_set", counted)
    return count
