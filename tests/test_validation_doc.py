"""docs/validation.md names real tests, and their tolerances as the tests assert them."""

from __future__ import annotations

import ast
import re
from pathlib import Path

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
