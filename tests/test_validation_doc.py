"""docs/validation.md names real tests, their tolerances, and the errors they measure.

Row format (documented at the top of the page)::

    | validation | independent reference | `tolerance` | measured | `tests/path.py::test_name` |

The checks:

* every row names an existing test function whose *code* (comments and strings
  blanked out) contains the tolerance text;
* a row whose measured entry is a number must have been measured in this run if its
  test was selected and ran before this check: ``texstab.testing.record_validation``
  stored a value, which must agree with the page within a factor of 10;
* in a full run (the whole ``tests`` tree, no ``-k``, ``-m`` only choosing slow or not
  slow) every numeric row of that kind (slow or not) is required, and at least one
  row must have been checked;
* a tolerance looser than 10 x the measured error needs a reason on the page:
  ``[tolerance: why]`` in the validation column.

Subset runs (``pytest tests/film``) check the rows whose tests ran, so they never fail
for rows they did not select.  The default run checks the default rows
(``test_measured_errors_agree_with_the_page``), ``pytest -m slow`` the slow rows
(``test_slow_measured_errors_agree_with_the_page``).  Both are collected last (this
file sorts after the test directories); tests that run after a check are not required.
"""

from __future__ import annotations

import ast
import io
import math
import re
import tokenize
from pathlib import Path

import pytest

from texstab.testing import RECORDED

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "validation.md"
ROW = re.compile(
    r"^\| (?P<what>[^|]+) \| [^|]+ \| `(?P<tol>[^`]+)` \| (?P<measured>[^|]+) \| "
    r"`(?P<test>[^`]+)` \|$"
)
NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
#: A tolerance may be at most this many times the measured error without a reason.
LOOSENESS = 10.0
REASON = "[tolerance:"


def rows() -> list[re.Match]:
    text = PAGE.read_text(encoding="utf-8")
    return [m for line in text.splitlines() if (m := ROW.match(line))]


def measured(m: re.Match) -> float | None:
    """The row's measured error, or None for a descriptive entry."""
    try:
        return float(m["measured"].strip())
    except ValueError:
        return None


def code_only(source: str) -> str:
    """``source`` with its comments and string literals (docstrings too) blanked out."""
    lines = source.splitlines(keepends=True)
    offsets = [0]
    for line in lines:
        offsets.append(offsets[-1] + len(line))
    chars = list(source)
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type in (tokenize.COMMENT, tokenize.STRING):
            a = offsets[tok.start[0] - 1] + tok.start[1]
            b = offsets[tok.end[0] - 1] + tok.end[1]
            for i in range(a, b):
                if chars[i] != "\n":
                    chars[i] = " "
    return "".join(chars)


def find_function(path: str, name: str) -> ast.FunctionDef | None:
    source = (ROOT / path).read_text(encoding="utf-8")
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.FunctionDef) and node.name == name:
            return node
    return None


def is_slow(path: str, name: str) -> bool:
    """The test carries ``pytest.mark.slow`` (on the function or the module)."""
    source = (ROOT / path).read_text(encoding="utf-8")
    tree = ast.parse(source)
    func = find_function(path, name)
    marks = [ast.unparse(d) for d in func.decorator_list] if func else []
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == "pytestmark" for t in node.targets
        ):
            marks.append(ast.unparse(node.value))
    return any("mark.slow" in m for m in marks)


def test_every_row_names_an_existing_test_with_its_tolerance_in_code():
    found = rows()
    assert len(found) >= 25
    for m in found:
        path, _, name = m["test"].partition("::")
        assert (ROOT / path).is_file(), f"{m['test']}: no file {path}"
        source = (ROOT / path).read_text(encoding="utf-8")
        func = find_function(path, name)
        assert func is not None, f"{m['test']} listed in docs/validation.md does not exist"
        body = code_only(ast.get_source_segment(source, func, padded=True))
        assert m["tol"] in body, (
            f"docs/validation.md says {m['test']} asserts {m['tol']!r}; the test's code "
            f"does not (comments and strings do not count; row: {m['what'].strip()})"
        )


def test_tolerances_are_at_most_ten_times_the_measured_error_or_say_why():
    loose = []
    for m in rows():
        value = measured(m)
        numbers = [float(x) for x in NUMBER.findall(m["tol"])]
        if value is None or not numbers or REASON in m["what"]:
            continue
        tol = max(abs(x) for x in numbers)
        if tol > LOOSENESS * value:
            loose.append(
                f"{m['test']}: tolerance {m['tol']} is {tol / max(value, 1e-300):.3g} x the "
                f"measured {value:.3g}"
            )
    assert not loose, (
        "tighten these tolerances or give the reason as `[tolerance: ...]` in the "
        "validation column of docs/validation.md:\n" + "\n".join(loose)
    )


def full_run(config: pytest.Config) -> bool:
    """The whole suite: the tests tree as a whole, -m only choosing slow, not slow or all (""),
    nothing narrowing the selection (-k, --deselect, --ignore, --lf, --sw)."""
    opt = config.option
    narrowed = (
        opt.keyword,
        getattr(opt, "deselect", None),
        getattr(opt, "lf", False),
        getattr(opt, "stepwise", False),
        getattr(opt, "ignore", None),
    )
    if any(narrowed) or opt.markexpr.strip() not in ("", "slow", "not slow"):
        return False
    roots = {ROOT.resolve(), (ROOT / "tests").resolve()}
    here = Path(config.invocation_params.dir)
    args = [(here / a.split("::")[0]).resolve() for a in config.args] or [ROOT]
    return all(a in roots for a in args) and "::" not in " ".join(config.args)


def check_measured(request: pytest.FixtureRequest, slow: bool) -> None:
    items = request.session.items
    here = items.index(request.node)
    ran_before = {item.nodeid.split("[")[0] for item in items[:here]}
    full = full_run(request.config)
    checked = 0
    problems = []
    for m in rows():
        documented = measured(m)
        test = m["test"]
        if documented is None:
            continue
        path, _, name = test.partition("::")
        if is_slow(path, name) != slow:
            continue
        if test not in ran_before:
            if full:
                problems.append(f"{test}: a numeric row, but its test did not run before this")
            continue
        value = RECORDED.get(test)
        if value is None:
            problems.append(
                f"{test} ran but recorded no error (texstab.testing.record_validation), "
                f"yet docs/validation.md gives {documented:.3g}"
            )
            continue
        checked += 1
        print(f"{test}: measured {value:.3g}, docs/validation.md {documented:.3g}")
        if documented < 1e-9 and value < 1e-9:
            continue
        if not (documented / 10 <= value <= documented * 10):
            problems.append(
                f"{test} measured {value:.3g}, docs/validation.md says {documented:.3g}: "
                "update the page"
            )
    assert not problems, "\n".join(problems)
    if checked == 0:
        assert not full, "a full run checked no measured error against docs/validation.md"
        pytest.skip("no validation test of docs/validation.md ran before this check")
    print(f"{checked} measured errors checked against docs/validation.md")


def test_measured_errors_agree_with_the_page(request):
    check_measured(request, slow=False)


@pytest.mark.slow
def test_slow_measured_errors_agree_with_the_page(request):
    check_measured(request, slow=True)


def test_code_only_blanks_comments_and_strings():
    src = 'def f():\n    """tol 1e-3"""\n    x = 2  # 1e-3\n    assert x < 5e-3, "1e-3"\n'
    code = code_only(src)
    assert "1e-3" not in code and "5e-3" in code and code.count("\n") == src.count("\n")


def test_full_run_is_detected(pytestconfig):
    opts = pytestconfig.option
    saved = (opts.keyword, opts.markexpr, pytestconfig.args)
    try:
        opts.keyword, opts.markexpr = "", "not slow"
        pytestconfig.args = ["tests"]
        assert full_run(pytestconfig)
        pytestconfig.args = [str(ROOT / "tests" / "film")]
        assert not full_run(pytestconfig)
        pytestconfig.args = ["tests"]
        opts.keyword = "lund"
        assert not full_run(pytestconfig)
    finally:
        opts.keyword, opts.markexpr, pytestconfig.args = saved
    assert math.isfinite(LOOSENESS)
