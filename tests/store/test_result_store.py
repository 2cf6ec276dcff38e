"""ResultStore: creating, refusing, resuming, reading, the summary table, study results."""

from __future__ import annotations

import json
import os

import h5py
import numpy as np
import pytest
from store_helpers import FINGERPRINT, SETTINGS, STUDY_TEXT, make_record

import texstab
from texstab.store import PointRecord, ResultStore, StoreError, describe, fingerprint


def test_attributes_are_stored(new_store, tmp_path):
    store = new_store()
    assert store.writable and len(store) == 0
    with h5py.File(tmp_path / "study.h5", "r") as f:
        attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
    assert attrs["format"] == "texstab-results"
    assert attrs["kind"] == "grid"
    assert attrs["texstab_version"] == texstab.__version__
    assert attrs["study_text"] == STUDY_TEXT
    assert attrs["fingerprint"] == FINGERPRINT
    assert json.loads(attrs["settings"]) == SETTINGS
    assert attrs["finished"] == ""
    assert attrs["created"].endswith("+00:00")
    assert store.settings == SETTINGS and store.study_text == STUDY_TEXT


def test_records_come_back_sorted_by_index_and_bitwise_equal(new_store):
    store = new_store()
    written = [make_record(i, failed=i == 3) for i in (4, 0, 3, 2, 1)]
    for record in written:
        store.write(record)
    back = store.records()
    assert [r.index for r in back] == [0, 1, 2, 3, 4]
    assert back == sorted(written, key=lambda r: r.index)
    assert store.record(make_record(2).key) == make_record(2)
    assert (store.n_ok, store.n_failed) == (4, 1)
    assert store.finished_keys() == {r.key for r in written}
    reread = ResultStore.open_read(store.path)
    assert reread.records() == back and not reread.writable


def test_summary_table_is_readable_with_plain_h5py(new_store):
    store = new_store()
    for i in (2, 0, 1):
        store.write(make_record(i, failed=i == 1))
    store.merge()  # the journal into the HDF5 file (done in batches while a study runs)
    with h5py.File(store.path, "r") as f:
        keys = f["summary/key"].asstr()[()]
        index = f["summary/index"][()]
        status = f["summary/status"].asstr()[()]
        speed = f["summary/params/speed"][()]
        texture = f["summary/params/texture"].asstr()[()]
        threshold = f["summary/scalars/threshold"][()]
        verdict = f["summary/strings/verdict"].asstr()[()]
    assert list(index) == [2, 0, 1]  # completion order while running
    assert list(keys) == [make_record(i).key for i in (2, 0, 1)]
    assert list(status) == ["ok", "ok", "failed"]
    np.testing.assert_array_equal(speed, [2500.0, 2000.0, 2250.0])
    assert list(texture) == ["transverse", "transverse", "plain"]
    np.testing.assert_array_equal(threshold, [0.32, 0.3, np.nan])  # missing -> NaN
    assert list(verdict) == ["stable", "stable", ""]  # missing -> ""

    store.mark_finished()
    with h5py.File(store.path, "r") as f:
        assert list(f["summary/index"][()]) == [0, 1, 2]  # sorted once finished
        assert list(f["summary/key"].asstr()[()]) == [make_record(i).key for i in range(3)]
        assert f.attrs["finished"]
    table = store.summary()
    assert list(table["index"]) == [0, 1, 2]
    assert list(table["reason"]) == ["", "RuntimeError: diverged", ""]
    np.testing.assert_array_equal(table["scalars/spectral_radius"], [0.9, np.nan, 0.92])
    assert set(table) == set(store.column_names())


def test_summary_sorted_by_index_before_finishing(new_store):
    store = new_store()
    for i in (3, 1, 2, 0):
        store.write(make_record(i))
    assert list(store.summary()["index"]) == [0, 1, 2, 3]
    assert list(store.summary()["key"]) == [make_record(i).key for i in range(4)]


def test_creating_over_an_existing_file_is_refused(new_store, tmp_path):
    store = new_store()
    store.write(make_record(0))
    store.close()
    with pytest.raises(StoreError, match=r"study\.h5: a study file already exists"):
        new_store()
    assert len(ResultStore.open_read(tmp_path / "study.h5")) == 1  # untouched


def test_overwrite_replaces_an_existing_file(new_store, tmp_path):
    store = new_store()
    store.write(make_record(0))
    store.close()
    fresh = new_store(overwrite=True)
    assert len(fresh) == 0 and len(ResultStore.open_read(tmp_path / "study.h5")) == 0


def test_creating_over_a_foreign_file_is_refused(tmp_path):
    path = tmp_path / "notes.h5"
    path.write_text("my notes")
    with pytest.raises(StoreError, match="already exists"):
        ResultStore.create(path, kind="grid", study_text="", fingerprint="f", settings={})
    assert path.read_text() == "my notes"


def test_resume_with_another_fingerprint_is_refused(new_store, tmp_path):
    new_store().close()
    other = fingerprint(STUDY_TEXT + "# changed\n", SETTINGS)
    with pytest.raises(StoreError, match=r"study\.h5: the file was written for another config"):
        ResultStore.open_resume(tmp_path / "study.h5", other)
    with pytest.raises(StoreError, match="another configuration"):
        ResultStore.open_resume(tmp_path / "study.h5", fingerprint(STUDY_TEXT, {"x": 1}))


def test_resume_continues_where_the_study_stopped(new_store, tmp_path):
    store = new_store()
    for i in range(3):
        store.write(make_record(i))
    store.close()
    with ResultStore.open_resume(tmp_path / "study.h5", FINGERPRINT) as resumed:
        assert resumed.finished_keys() == {make_record(i).key for i in range(3)}
        resumed.write(make_record(3))
        assert len(resumed) == 4
    assert ResultStore.open_read(tmp_path / "study.h5").records() == [
        make_record(i) for i in range(4)
    ]


def test_resume_of_a_missing_file_says_so(tmp_path):
    with pytest.raises(StoreError, match="no study file to resume"):
        ResultStore.open_resume(tmp_path / "nothing.h5", FINGERPRINT)
    with pytest.raises(StoreError, match="no such study file"):
        ResultStore.open_read(tmp_path / "nothing.h5")


def test_a_second_writer_is_refused(new_store, tmp_path):
    new_store()
    with pytest.raises(StoreError, match="being written by another process"):
        ResultStore.open_resume(tmp_path / "study.h5", FINGERPRINT)


def test_duplicates_and_type_changes_are_refused_and_leave_the_file_unchanged(new_store):
    store = new_store()
    store.write(make_record(0))
    before = store.path.read_bytes()
    with pytest.raises(StoreError, match="already stored"):
        store.write(make_record(0))
    clash = PointRecord(key="other", index=0, params={"speed": 1.0})
    with pytest.raises(StoreError, match="index 0, already used"):
        store.write(clash)
    typed = PointRecord(key="typed", index=5, params={"speed": "fast"})
    with pytest.raises(StoreError, match="params/speed"):
        store.write(typed)
    assert store.path.read_bytes() == before
    assert len(store) == 1
    assert not list(store.path.parent.glob(".study.h5.tmp-*"))


def test_a_failed_point_can_be_replaced_in_place(new_store):
    store = new_store()
    for i in range(4):
        store.write(make_record(i, failed=i in (1, 2)))
    with pytest.raises(StoreError, match="already stored"):
        store.write(make_record(1))  # not without asking
    with pytest.raises(StoreError, match="already stored"):
        store.write(make_record(0), replace_failed=True)  # an ok point stays
    moved = PointRecord(key=make_record(1).key, index=9, params={"speed": 1.0})
    with pytest.raises(StoreError, match="stored with index 1, not 9"):
        store.write(moved, replace_failed=True)
    store.write(make_record(1), replace_failed=True)
    assert store.failed_keys() == {make_record(2).key}
    assert (store.n_ok, store.n_failed, len(store)) == (3, 1, 4)
    assert ResultStore.open_read(store.path).records() == [
        make_record(i, failed=i == 2) for i in range(4)
    ]
    store.merge()
    with h5py.File(store.path, "r") as f:
        assert list(f["summary/index"][()]) == [0, 1, 2, 3]  # row rewritten in place
        assert list(f["summary/status"].asstr()[()]) == ["ok", "ok", "failed", "ok"]
        assert f["summary/scalars/amplitude"][1] == make_record(1).scalars["amplitude"]
        assert list(f["summary/reason"].asstr()[()])[1] == ""


def test_read_only_and_closed_stores_refuse_writes(new_store):
    store = new_store()
    store.close()
    with pytest.raises(StoreError, match="read-only"):
        store.write(make_record(0))
    with pytest.raises(StoreError, match="read-only"):
        ResultStore.open_read(store.path).write_result("x", scalars={"a": 1.0})


def test_study_results_are_stored_and_replaced(new_store):
    store = new_store()
    speeds = np.array([2000.0, 2500.0])
    store.write_result(
        "threshold_curve",
        arrays={"speed": speeds, "unbalance": speeds * 1e-7},
        strings={"unit": "kg m"},
    )
    store.write_result("threshold_curve", arrays={"speed": speeds[:1]}, scalars={"n": 1.0})
    store.write_result("branch", arrays={"amplitude": np.ones((3, 2), complex)})
    assert store.result_names() == ["branch", "threshold_curve"]
    curve = ResultStore.open_read(store.path).result("threshold_curve")
    np.testing.assert_array_equal(curve.arrays["speed"], [2000.0])
    assert curve.scalars == {"n": 1.0} and curve.strings == {}
    with pytest.raises(ValueError, match="NaN"):
        store.write_result("bad", scalars={"x": float("nan")})


def test_stale_temporary_copies_are_removed_on_resume(new_store, tmp_path):
    store = new_store()
    store.close()
    stale = tmp_path / ".study.h5.tmp-99999"
    stale.write_bytes(b"half-written copy")
    replaced = tmp_path / ".study.h5.old-99999-3"
    replaced.write_bytes(b"previous version")
    unrelated = tmp_path / ".study.h5.tmp-notes"
    unrelated.write_text("keep")
    ResultStore.open_resume(tmp_path / "study.h5", FINGERPRINT).close()
    assert not stale.exists() and not replaced.exists() and unrelated.exists()


def test_replaced_versions_are_deleted_by_close(new_store, tmp_path):
    store = new_store()
    for i in range(5):
        store.write(make_record(i))
    store.close()
    assert sorted(p.name for p in tmp_path.iterdir()) == [".study.h5.lock", "study.h5"]


def test_mark_finished_and_describe(new_store):
    store = new_store()
    store.write(make_record(1))
    store.write(make_record(0, failed=True))
    store.write_result("curve", scalars={"best": 0.31})
    unfinished = describe(store.path)
    assert unfinished.finished == ""
    store.mark_finished()
    info = describe(store.path)
    assert (info.kind, info.n_points, info.n_ok, info.n_failed) == ("grid", 2, 1, 1)
    assert info.texstab_version == texstab.__version__
    assert info.results == ("curve",) and info.finished == store.finished != ""
    assert info.columns[:5] == ("key", "index", "status", "reason", "wall_s")
    assert "scalars/amplitude" in info.columns
    assert info.size_bytes == os.path.getsize(store.path)
    text = "\n".join(info.lines())
    assert "1 ok, 1 failed" in text and "curve" in text


def test_fingerprint_normalises_line_endings_and_covers_settings():
    assert fingerprint("a: 1\r\nb: 2\r\n") == fingerprint("a: 1\nb: 2\n")
    assert fingerprint("a: 1\n") != fingerprint("a: 2\n")
    assert fingerprint("a: 1\n", {"tol": 1e-9}) != fingerprint("a: 1\n", {"tol": 1e-8})
    assert fingerprint("a: 1\n", {"x": 1, "y": 2}) == fingerprint("a: 1\n", {"y": 2, "x": 1})


def test_settings_are_canonical_json():
    from texstab.store import settings_json

    text = settings_json({"b": np.float64(0.5), "a": np.arange(3), "c": (1, 2), "d": {2, 1}})
    assert text == '{"a":[0,1,2],"b":0.5,"c":[1,2],"d":[1,2]}'
    with pytest.raises(TypeError, match="not JSON serialisable"):
        settings_json({"f": object()})
