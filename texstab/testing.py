"""Support for the validation table (docs/validation.md): tests record their measured error.

``record_validation(value)`` called inside a test stores the value (the largest
one if called several times, e.g. by parametrized cases) under the test's
``file::function`` name; ``tests/test_validation_doc.py`` compares the
recorded values of the session with the "measured" column of the page.
"""

from __future__ import annotations

import math
import os

#: file::function -> largest value recorded in this process.
RECORDED: dict[str, float] = {}


def current_test() -> str:
    """``tests/x.py::test_y`` of the running pytest test (parameters stripped)."""
    node = os.environ.get("PYTEST_CURRENT_TEST", "")
    return node.split(" ")[0].split("[")[0]


def record_validation(value: float) -> None:
    """Record the measured error of the running validation test."""
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"a validation error must be finite, got {value}")
    name = current_test()
    if name:
        RECORDED[name] = max(RECORDED.get(name, 0.0), abs(value))
