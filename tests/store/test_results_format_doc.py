"""The reading examples of docs/results-format.md run against a real study file."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from store_helpers import make_record

from texstab.store import ResultStore, StoreError

DOC = Path(__file__).resolve().parents[2] / "docs" / "results-format.md"
EXAMPLES = re.findall(r"```python\n(.*?)```", DOC.read_text(encoding="utf-8"), re.DOTALL)


WRITING, *READING = EXAMPLES


def test_the_document_has_examples():
    assert len(READING) == 2


def test_writing_example_runs_and_resumes(tmp_path, capsys):
    path = tmp_path / "grid.h5"
    exec(compile(WRITING, str(DOC), "exec"), {"path": path, "resume": False})
    store = ResultStore.open_read(path)
    assert (len(store), store.finished != "") == (4, True)
    assert store.result("stable_speeds").arrays["speed"].tolist() == [1000.0, 1500.0]
    exec(compile(WRITING, str(DOC), "exec"), {"path": path, "resume": True})
    assert "4/4 done, 0 failed, 0 computed" in capsys.readouterr().out
    with pytest.raises(StoreError, match="already exists"):
        exec(compile(WRITING, str(DOC), "exec"), {"path": path, "resume": False})


@pytest.mark.parametrize("code", READING, ids=["texstab", "h5py"])
def test_reading_example_runs(new_store, code, capsys):
    store = new_store()
    for i in range(4):
        store.write(make_record(i, failed=i == 2))
    store.mark_finished()
    namespace = {"path": store.path}
    exec(compile(code, str(DOC), "exec"), namespace)
    if "radii" in namespace:
        assert len(namespace["radii"]) == 3
        assert namespace["harmonics"].shape == (5, 8)
    else:
        assert namespace["keys"][0] == make_record(0).key
        assert namespace["reason"] == ""
    assert capsys.readouterr().out
