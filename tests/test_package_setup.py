"""The heap setting texstab makes at import (``texstab._keep_freed_memory``)."""

from __future__ import annotations

import ctypes
import sys

import pytest

import texstab


class _FakeLibc:
    def __init__(self) -> None:
        self.calls: list[tuple[int, int]] = []

    def mallopt(self, param: int, value: int) -> int:
        self.calls.append((param, value))
        return 1


@pytest.mark.skipif(sys.platform != "linux", reason="glibc only")
def test_heap_thresholds_are_raised_unless_the_user_set_them(monkeypatch) -> None:
    fake = _FakeLibc()
    monkeypatch.setattr(ctypes, "CDLL", lambda name: fake)
    for var in ("MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_"):
        monkeypatch.delenv(var, raising=False)
    texstab._keep_freed_memory()
    assert fake.calls == [(-3, 64 << 20), (-1, 256 << 20)]  # M_MMAP_, M_TRIM_THRESHOLD

    fake.calls.clear()
    monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", "131072")
    texstab._keep_freed_memory()
    assert fake.calls == []  # the user's glibc setting wins


def test_heap_setting_is_a_no_op_without_mallopt(monkeypatch) -> None:
    def missing(name):
        raise OSError("no libc")

    monkeypatch.setattr(ctypes, "CDLL", missing)
    for var in ("MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_"):
        monkeypatch.delenv(var, raising=False)
    texstab._keep_freed_memory()  # no error

