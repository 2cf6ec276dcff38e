"""docs/validation.md names real tests, their tolerances, and the errors they measure.

This file is collected after the test directories (``test_validation_doc.py``
sorts after them), so in a full run the validation tests have recorded their
measured errors (``texstab.testing.RECORDED``) before the page is checked.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

from texstab.testing import RECORDED

ROOT = Path(__file__).resolve().parents[1]
ROW = re.compile(
    r"^\| (?P<what>[^|]+) \| [^|]+ \| `(?P<tol>[^`]+)` \| [^|]+ \| `(?P<test>[^`]+)` \|$"
)


def rows() -> list[re.Match]:
    text = (ROOT / "docs" / "validation.md").read_text(encoding="utf-8")
    return [m for line in text.splitlines() if (m := ROW.match(line))]


def test_every_row_names_an_existing_test_with_its_tolerance():
    found = rows()
    assert len(found) >= 25
    for m in found:
        path, _, name = m["test"].partition("::")
        source = (ROOT / path).read_text(encoding="utf-8")
        functions = {
            n.name: n for n in ast.walk(ast.parse(source)) if isinstance(n, ast.FunctionDef)
        }
        assert name in functions, f"{m['test']} listed in docs/validation.md does not exist"
        body = ast.get_source_segment(source, functions[name])
        assert m["tol"] in body, (
            f"docs/validation.md says {m['test']} asserts {m['tol']!r}; the test does not "
            f"(row: {m['what'].strip()})"
        )


def test_measured_errors_agree_with_the_page():
    checked = 0
    for m in rows():
        value = RECORDED.get(m["test"])
        text = m.group(0).split("|")[4].strip()
        try:
            documented = float(text)
        except ValueError:
            continue  # a descriptive entry
        if value is None:
            continue  # not run in this session (deselected, slow, or run alone)
        checked += 1
        if documented < 1e-9 and value < 1e-9:
            continue
        assert documented / 10 <= value <= documented * 10, (
            f"{m['test']} measured {value:.3g}, docs/validation.md says {documented:.3g}: "
            "update the page"
        )
    print(f"{checked} measured errors checked against docs/validation.md")
