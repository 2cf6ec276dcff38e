"""Damaged and foreign files are detected and refused, never silently used or overwritten."""

from __future__ import annotations

import json
import random
import shutil

import h5py
import numpy as np
import pytest
from store_helpers import FINGERPRINT, make_record

from texstab.store import ResultStore, StoreError, describe


@pytest.fixture
def study_file(new_store):
    """A closed study file of 12 points and one result; returns (path, its records)."""
    store = new_store(fsync=False)
    for i in range(12):
        store.write(make_record(i, failed=i == 5))
    store.write_result("curve", arrays={"speed": np.linspace(2000, 3000, 50)})
    store.mark_finished()
    store.close()
    return store.path, ResultStore.open_read(store.path).records()


def assert_refused(path, original: bytes | None = None):
    for opener in (
        lambda: ResultStore.open_read(path),
        lambda: ResultStore.open_resume(path, FINGERPRINT, verify=True),
        lambda: describe(path),
    ):
        with pytest.raises(StoreError, match=rf"{path.name}: the study file is damaged"):
            opener()
    if original is not None:
        assert path.read_bytes() == original  # refusing never rewrites the file


@pytest.mark.parametrize("fraction", [0.0, 0.1, 0.5, 0.9, 0.999])
def test_truncated_file_is_detected(study_file, fraction):
    path, _ = study_file
    data = path.read_bytes()
    damaged = data[: int(len(data) * fraction)]
    path.write_bytes(damaged)
    assert_refused(path, damaged)


def test_garbage_over_the_header_is_detected(study_file):
    path, _ = study_file
    data = bytearray(path.read_bytes())
    data[:512] = random.Random(1).randbytes(512)
    path.write_bytes(bytes(data))
    assert_refused(path, bytes(data))


def _overwrite(path, offset: int, garbage: bytes) -> bytes:
    data = bytearray(path.read_bytes())
    data[offset : offset + len(garbage)] = garbage
    path.write_bytes(bytes(data))
    return bytes(data)


def test_garbage_in_array_data_is_detected_by_the_digest(study_file):
    path, _ = study_file
    with h5py.File(path, "r") as f:  # layout v2: every point's harmonics in one dataset
        offset = f["points/arrays/harmonics"].id.get_chunk_info(0).byte_offset
    damaged = _overwrite(path, offset + 24, b"\xff" * 8)
    with pytest.raises(StoreError, match="does not match its digest"):
        ResultStore.open_read(path)
    assert_refused(path, damaged)


def test_without_verification_damaged_data_is_still_refused_when_read(study_file):
    path, records = study_file
    with h5py.File(path, "r") as f:  # the multipliers of point 2, found from its header
        row = list(f["summary/index"][()]).index(2)
        start = json.loads(f["points/header"].asstr()[row])["arrays"][1][3]
        offset = f["points/arrays/multipliers"].id.get_chunk_info(0).byte_offset + 16 * start
    _overwrite(path, offset, b"\x7f" * 16)
    store = ResultStore.open_read(path, verify=False)  # structure intact: opens
    assert describe(path, verify=False).n_points == 12
    with pytest.raises(StoreError, match="does not match its digest"):
        store.records()
    with pytest.raises(StoreError, match="does not match its digest"):
        store.record(records[2].key)
    assert store.record(records[1].key) == records[1]


def test_garbage_in_the_point_headers_is_detected(study_file):
    path, _ = study_file
    with h5py.File(path, "r") as f:
        address = h5py.h5o.get_info(f["points/header"].id).addr
    assert_refused(path, _overwrite(path, address, b"\x00garbage" * 8))


def test_garbage_in_the_summary_table_is_detected(study_file):
    path, _ = study_file
    with h5py.File(path, "r") as f:
        offset = f["summary/index"].id.get_chunk_info(0).byte_offset
    assert_refused(path, _overwrite(path, offset + 8, np.int64(777).tobytes()))


def test_random_garbage_is_detected_or_harmless(study_file, tmp_path):
    """Wherever garbage lands, reading either refuses the file or gives the exact data."""
    path, expected = study_file
    pristine = path.read_bytes()
    rng = random.Random(20261212)
    detected = 0
    for trial in range(25):
        copy = tmp_path / f"trial{trial}.h5"
        shutil.copyfile(path, copy)
        offset = rng.randrange(len(pristine) - 64)
        _overwrite(copy, offset, rng.randbytes(rng.choice([1, 8, 64])))
        try:
            store = ResultStore.open_read(copy)
            records = store.records()
        except StoreError as exc:
            assert "damaged" in str(exc)
            detected += 1
            continue
        assert records == expected, f"garbage at {offset} changed the data silently"
    assert detected >= 5  # most of the file is data or metadata


def test_a_file_that_is_not_hdf5_is_refused(tmp_path):
    path = tmp_path / "study.h5"
    path.write_text("this is a text file\n")
    assert_refused(path, path.read_bytes())


def test_a_foreign_hdf5_file_is_refused(tmp_path):
    path = tmp_path / "other.h5"
    with h5py.File(path, "w") as f:
        f.attrs["format"] = "somebody-else"
        f["x"] = np.arange(3)
    for opener in (ResultStore.open_read, lambda p: ResultStore.open_resume(p, FINGERPRINT)):
        with pytest.raises(StoreError, match="not a texstab result file"):
            opener(path)


def test_a_newer_layout_is_refused(study_file):
    path, _ = study_file
    with h5py.File(path, "r+") as f:
        f.attrs["format_version"] = 99
    with pytest.raises(StoreError, match="layout version 99 is newer"):
        ResultStore.open_read(path)


def test_a_point_missing_from_the_summary_is_detected(study_file):
    path, _ = study_file
    with h5py.File(path, "r+") as f:
        f["points/header"].resize((11,))
    with pytest.raises(StoreError, match="columns of different lengths"):
        ResultStore.open_read(path)


def test_damaged_file_is_not_overwritten_by_create(study_file):
    path, _ = study_file
    path.write_bytes(path.read_bytes()[:100])
    with pytest.raises(StoreError, match="already exists"):
        ResultStore.create(path, kind="grid", study_text="", fingerprint="f", settings={})
    assert len(path.read_bytes()) == 100
