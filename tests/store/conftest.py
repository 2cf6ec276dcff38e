"""Fixtures of the store tests."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from store_helpers import FINGERPRINT, SETTINGS, STUDY_TEXT

from texstab.store import ResultStore


@pytest.fixture
def new_store(tmp_path: Path) -> Iterator[Callable[..., ResultStore]]:
    """Factory of fresh writable stores in ``tmp_path`` (closed at teardown)."""
    opened: list[ResultStore] = []

    def factory(name: str = "study.h5", **kwargs: object) -> ResultStore:
        store = ResultStore.create(
            tmp_path / name,
            kind="grid",
            study_text=STUDY_TEXT,
            fingerprint=FINGERPRINT,
            settings=SETTINGS,
            **kwargs,
        )
        opened.append(store)
        return store

    yield factory
    for store in opened:
        store.close()
