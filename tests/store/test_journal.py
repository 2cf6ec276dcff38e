"""The write-ahead journal: merged in batches, torn tails ignored, damage refused, readers
see every point, old (layout v1) files still read and resumed, the summary under a digest."""

from __future__ import annotations

import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest
from store_helpers import FINGERPRINT, make_record

from texstab.store import ResultStore, StoreError, describe, journal

# layout-v1 files: the regression stores results/reference/*.h5 as committed before they were
# regenerated in layout v2 (2026-12-18, threshold warm starts)
REFERENCE = Path(__file__).resolve().parent / "v1"


def die(store: ResultStore) -> None:
    """What a SIGKILL leaves: the lock dropped, the journal not merged."""
    store._finalizer()
    store._writable = False


def segments_of(path: Path) -> list[Path]:
    return [p for _, p in journal.segments(path)]


def test_frames_round_trip_bit_for_bit(tmp_path):
    records = [make_record(i, failed=i == 2) for i in range(4)]
    data = b"".join(journal.encode(r) for r in records)
    segment = tmp_path / ".s.h5.journal-000001"
    segment.write_bytes(data)
    back = [record for _, record, _ in journal.read_segment(segment, 1)]
    assert back == records  # bitwise: the digest covers every byte and float
    frames = journal.scan(segment, 1)
    assert [f.key for f in frames] == [r.key for r in records]
    assert journal.read_frame(segment, frames[3].offset) == records[3]


def test_points_wait_in_the_journal_then_merge_in_growing_batches(new_store):
    store = new_store(fsync=False, merge_min=4)
    for i in range(3):
        store.write(make_record(i))
    with h5py.File(store.path, "r") as f:  # plain h5py: the last merged version
        assert len(f["points/header"]) == 0 and f.attrs["journal_merged"] == 0
    reader = ResultStore.open_read(store.path)  # texstab readers include the journal
    assert len(reader) == 3 and reader.n_pending == 3
    assert reader.records() == [make_record(i) for i in range(3)]
    assert list(reader.summary()["index"]) == [0, 1, 2]
    store.write(make_record(3))  # 4 pending >= max(4, 0 merged): a background merge
    store.wait_merged()
    with h5py.File(store.path, "r") as f:
        assert len(f["points/header"]) == 4
    for i in range(4, 7):  # 3 pending < 4 merged: no merge yet
        store.write(make_record(i))
    store.wait_merged()
    assert ResultStore.open_read(store.path).n_pending == 3
    store.close()  # merges the rest: one self-contained file
    assert not segments_of(store.path)
    final = ResultStore.open_read(store.path)
    assert final.n_pending == 0 and final.records() == [make_record(i) for i in range(7)]


def test_a_torn_journal_tail_is_ignored_and_resume_continues(new_store):
    store = new_store(fsync=False)
    for i in range(3):
        store.write(make_record(i))
    (segment,) = segments_of(store.path)
    data = segment.read_bytes()
    die(store)
    cut = len(data) - 100  # the third frame was being appended
    segment.write_bytes(data[:cut])
    assert len(ResultStore.open_read(store.path)) == 2
    with ResultStore.open_resume(store.path, FINGERPRINT, fsync=False) as resumed:
        assert resumed.finished_keys() == {make_record(i).key for i in range(2)}
        resumed.write(make_record(2))
    assert ResultStore.open_read(store.path).records() == [make_record(i) for i in range(3)]


def test_a_damaged_journal_frame_is_refused(new_store):
    store = new_store(fsync=False)
    for i in range(3):
        store.write(make_record(i))
    (segment,) = segments_of(store.path)
    die(store)
    data = bytearray(segment.read_bytes())
    data[200] ^= 0x01  # one bit, inside the first frame: not a torn tail
    segment.write_bytes(bytes(data))
    for opener in (
        lambda: ResultStore.open_read(store.path),
        lambda: ResultStore.open_resume(store.path, FINGERPRINT),
        lambda: describe(store.path),
    ):
        with pytest.raises(StoreError, match="journal"):
            opener()


def test_info_says_what_is_pending_and_whether_the_study_runs(new_store):
    store = new_store(fsync=False)
    store.write(make_record(0))
    running = describe(store.path)
    assert running.running and running.pending == 1 and running.n_points == 1
    assert "running" in running.state and "1 points in the journal" in running.state
    die(store)
    killed = describe(store.path)
    assert not killed.running and "interrupted" in killed.state and "--resume" in killed.state


def test_one_flipped_bit_in_the_summary_table_is_refused(new_store):
    """Review item 2: the summary table was not covered by any digest."""
    store = new_store(fsync=False)
    for i in range(4):
        store.write(make_record(i))
    store.mark_finished()
    store.close()
    with h5py.File(store.path, "r") as f:
        offset = f["summary/scalars/threshold"].id.get_chunk_info(0).byte_offset
    data = bytearray(store.path.read_bytes())
    data[offset] ^= 0x01
    store.path.write_bytes(bytes(data))
    for opener in (
        lambda: ResultStore.open_read(store.path),
        lambda: ResultStore.open_read(store.path, verify=False),
        lambda: ResultStore.open_resume(store.path, FINGERPRINT),
        lambda: describe(store.path),
    ):
        with pytest.raises(StoreError, match="do not match the file digest"):
            opener()


def test_a_version_1_file_summary_is_checked_against_its_points(tmp_path):
    """Layout-v1 files have no file digest: the table is rebuilt from the verified points."""
    path = tmp_path / "fig5.h5"
    shutil.copyfile(REFERENCE / "quick-fig5.h5", path)
    assert ResultStore.open_read(path).format_version == 1
    with h5py.File(path, "r+") as f:
        column = f["summary/scalars/threshold_kg_m"]
        column[1] = np.nextafter(column[1], 1.0)
    with pytest.raises(StoreError, match="summary column scalars/threshold_kg_m"):
        ResultStore.open_read(path)


@pytest.mark.parametrize("name", ["quick-fig4", "quick-fig5", "quick-fig6", "quick-grid"])
def test_committed_version_1_files_are_read_and_resumed(tmp_path, name):
    path = tmp_path / f"{name}.h5"
    shutil.copyfile(REFERENCE / f"{name}.h5", path)
    old = ResultStore.open_read(path)
    records, table, results = old.records(), old.summary(), old.result_names()
    with ResultStore.open_resume(path, old.fingerprint, verify=True, fsync=False) as store:
        store.write_result("extra", scalars={"x": 1.0})  # any write upgrades to layout v2
    new = ResultStore.open_read(path)
    assert new.format_version == 2 and new.records() == records
    for column, values in table.items():
        np.testing.assert_array_equal(new.summary()[column], values, column)
    assert new.finished == old.finished and new.result_names() == sorted([*results, "extra"])


def test_writing_through_a_symbolic_link_updates_its_target(tmp_path, new_store):
    """Review item 8: the link used to be replaced by a regular file, the target left stale."""
    target = tmp_path / "data" / "study.h5"
    target.parent.mkdir()
    link = tmp_path / "link.h5"
    link.symlink_to(target)
    store = ResultStore.create(
        link, kind="grid", study_text="", fingerprint=FINGERPRINT, settings={}, fsync=False
    )
    assert store.path == target.resolve()
    with pytest.raises(StoreError, match="being written by another process"):
        ResultStore.open_resume(target, FINGERPRINT)  # one lock for both names
    store.write(make_record(0))
    store.close()
    assert link.is_symlink() and len(ResultStore.open_read(target)) == 1
    assert ResultStore.open_read(link).records() == [make_record(0)]
