"""PointRecord: validation, point keys and an exact HDF5 round trip."""

from __future__ import annotations

import math

import h5py
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from texstab.store.records import (
    PointRecord,
    StudyResult,
    point_key,
    read_record,
    read_result_group,
    write_record,
    write_result_group,
)

# HDF5 strings are NUL-terminated UTF-8: no NUL, no lone surrogates
chars = st.characters(exclude_categories=("Cs",), exclude_characters="\x00")
names = st.text(chars, min_size=1, max_size=12).filter(lambda s: "/" not in s and s != ".")
texts = st.text(chars, max_size=30)
param_values = st.one_of(st.floats(allow_nan=False), st.integers(-(2**63), 2**63 - 1), texts)
dtypes = st.sampled_from(
    [np.float64, np.float32, np.complex128, np.complex64, np.int64, np.int8, np.uint16, np.bool_]
)
arrays = dtypes.flatmap(
    lambda dt: hnp.arrays(dt, hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=4))
)
records = st.builds(
    PointRecord,
    key=st.text(chars, min_size=1, max_size=40),
    index=st.integers(0, 2**40),
    params=st.dictionaries(names, param_values, max_size=4),
    status=st.just("ok"),
    reason=st.just(""),
    scalars=st.dictionaries(names, st.floats(allow_nan=False), max_size=4),
    strings=st.dictionaries(names, texts, max_size=3),
    arrays=st.dictionaries(names, arrays, max_size=4),
    wall_s=st.floats(0.0, 1e6),
)


def round_trip(tmp_path, record: PointRecord) -> PointRecord:
    path = tmp_path / "record.h5"
    with h5py.File(path, "w") as f:
        write_record(f.create_group("p"), record)
    with h5py.File(path, "r") as f:
        return read_record(f["p"])


def assert_bitwise_equal(a: PointRecord, b: PointRecord) -> None:
    assert (a.key, a.index, a.status, a.reason) == (b.key, b.index, b.status, b.reason)
    assert a.wall_s.hex() == b.wall_s.hex()
    assert a.params == b.params
    assert {k: type(v) for k, v in a.params.items()} == {k: type(v) for k, v in b.params.items()}
    assert {k: v.hex() for k, v in a.scalars.items()} == {k: v.hex() for k, v in b.scalars.items()}
    assert a.strings == b.strings
    assert a.arrays.keys() == b.arrays.keys()
    for name in a.arrays:
        x, y = a.arrays[name], b.arrays[name]
        assert (x.dtype, x.shape) == (y.dtype, y.shape), name
        assert x.tobytes() == y.tobytes(), name


@settings(max_examples=60, deadline=None)
@given(record=records)
def test_record_round_trips_bitwise_through_hdf5(tmp_path_factory, record):
    back = round_trip(tmp_path_factory.mktemp("rt"), record)
    assert_bitwise_equal(record, back)
    assert back == record
    assert back.digest() == record.digest()


@settings(max_examples=30, deadline=None)
@given(
    arrays=st.dictionaries(names, arrays, max_size=3),
    scalars=st.dictionaries(names, st.floats(allow_nan=False), max_size=3),
)
def test_study_result_round_trips(tmp_path_factory, arrays, scalars):
    result = StudyResult(name="curve", arrays=arrays, scalars=scalars, strings={"note": "x"})
    path = tmp_path_factory.mktemp("res") / "r.h5"
    with h5py.File(path, "w") as f:
        write_result_group(f.create_group("curve"), result)
    with h5py.File(path, "r") as f:
        assert read_result_group(f["curve"], "curve") == result


def test_failed_record_round_trips_with_reason(tmp_path):
    record = PointRecord.failed("speed=2500.0", 7, {"speed": 2500.0}, "LinAlgError: singular")
    back = round_trip(tmp_path, record)
    assert back == record
    assert (back.status, back.reason, back.ok) == ("failed", "LinAlgError: singular", False)


def test_nan_scalar_is_refused_naming_the_key():
    with pytest.raises(ValueError, match="'spectral_radius'"):
        PointRecord(
            key="k", index=0, params={}, scalars={"amplitude": 1.0, "spectral_radius": math.nan}
        )


def test_infinite_scalar_is_kept():
    assert PointRecord(key="k", index=0, params={}, scalars={"x": -math.inf}).scalars["x"] < 0


@pytest.mark.parametrize(
    ("fields", "match"),
    [
        ({"key": ""}, "key"),
        ({"index": -1}, "index"),
        ({"index": True}, "index"),
        ({"status": "done"}, "status"),
        ({"status": "failed"}, "needs a reason"),
        ({"reason": "why"}, "no reason"),
        ({"wall_s": -1.0}, "wall_s"),
        ({"wall_s": math.inf}, "wall_s"),
        ({"params": {"a": True}}, "booleans"),
        ({"params": {"a": math.nan}}, "NaN"),
        ({"params": {"a": [1]}}, "float, int or str"),
        ({"params": {"a/b": 1}}, "'/'"),
        ({"scalars": {"x": "1"}}, "real number"),
        ({"strings": {"x": 1}}, "str"),
        ({"arrays": {"x": np.array(["a"])}}, "dtype"),
        ({"arrays": {"": np.zeros(1)}}, "non-empty"),
        ({"strings": {"x": "a\x00b"}}, "NUL"),
        ({"key": "k\x00"}, "NUL"),
        ({"reason": "\ud800", "status": "failed"}, "not valid Unicode"),
        ({"params": {"a\x00": 1.0}}, "NUL"),
    ],
)
def test_invalid_records_are_refused(fields, match):
    base = {"key": "k", "index": 0, "params": {"a": 1.0}}
    with pytest.raises(ValueError, match=match):
        PointRecord(**{**base, **fields})


def test_record_copies_and_freezes_arrays():
    source = np.arange(4.0)
    record = PointRecord(key="k", index=0, params={}, arrays={"x": source})
    source[0] = 99.0
    assert record.arrays["x"][0] == 0.0
    with pytest.raises(ValueError):
        record.arrays["x"][0] = 1.0


def test_numpy_parameters_become_python_values():
    record = PointRecord(
        key="k", index=np.int64(3), params={"a": np.float32(0.5), "n": np.int16(4)}
    )
    assert record.params == {"a": 0.5, "n": 4}
    assert type(record.params["a"]) is float and type(record.params["n"]) is int
    assert type(record.index) is int


def test_point_key_is_sorted_and_uses_repr_for_floats():
    assert point_key({"texture": "transverse", "speed": 2500.0}) == (
        "speed=2500.0|texture=transverse"
    )
    assert point_key({"u": 0.1 + 0.2}) == "u=0.30000000000000004"
    assert point_key({"u": np.float64(1e-7)}) == "u=1e-07"
    assert point_key({"n": 3}) != point_key({"n": 3.0})


@given(
    st.dictionaries(
        names.filter(lambda s: "|" not in s and "=" not in s),
        st.floats(allow_nan=False),
        min_size=1,
        max_size=4,
    )
)
def test_point_key_distinguishes_different_floats(params):
    key = point_key(params)
    assert key == point_key(dict(reversed(list(params.items()))))
    for name, value in params.items():
        # the neighbouring float towards zero (the largest float has none above it but inf)
        bumped = np.nextafter(value, 0.0) if value != 0.0 else np.nextafter(value, 1.0)
        assert point_key({**params, name: float(bumped)}) != key


@pytest.mark.parametrize("params", [{}, {"a|b": 1.0}, {"a": "x=y"}, {"a": "p|q"}])
def test_point_key_refuses_ambiguous_parameters(params):
    with pytest.raises(ValueError):
        point_key(params)
