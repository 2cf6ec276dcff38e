"""The examples of docs/theory/hbm.md run."""

import contextlib
import io
import re
from pathlib import Path

DOC = Path(__file__).resolve().parents[2] / "docs" / "theory" / "hbm.md"


def test_duffing_example_in_the_theory_page_runs():
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(), flags=re.S)
    assert blocks
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(blocks[0], str(DOC), "exec"), {})
    first, second = out.getvalue().splitlines()
    assert abs(float(first) - 1.6138) < 1e-4
    assert second.startswith("True 0.8646")
