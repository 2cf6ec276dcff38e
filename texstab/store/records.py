"""One computed point of a study, and its HDF5 form.

A :class:`PointRecord` is what a study task returns and what the result store
keeps: the point's parameters, its numeric and text results and how long it
took. It is validated on construction (no NaN scalars, HDF5-safe names,
supported array dtypes), so whatever reaches the store can be written and
read back bit for bit.

HDF5 form of one record (a group, see ``docs/results-format.md``)::

    attrs: key, index, status, reason, wall_s, digest
    params/   attrs, one per parameter (float64, int64 or str)
    scalars/  attrs, one per scalar (float64)
    strings/  attrs, one per string (str)
    arrays/   datasets, one per array (dtype and shape kept)
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

import h5py
import numpy as np

Status = Literal["ok", "failed"]
ParamValue = float | int | str

#: Array kinds the store keeps: bool, signed/unsigned integer, float, complex.
ARRAY_KINDS = frozenset("biufc")

_KEY_SEPARATOR = "|"
_KEY_ASSIGN = "="


def check_name(name: object, what: str) -> str:
    """Return ``name`` if it is usable as an HDF5 member name, else raise ``ValueError``.

    Names are non-empty strings without ``/`` or NUL and other than ``.``;
    they are parameter, scalar, string, array and result names.
    """
    if not isinstance(name, str) or not name:
        raise ValueError(f"{what} name must be a non-empty string, got {name!r}")
    if "/" in name or name == ".":
        raise ValueError(f"{what} name {name!r} must not contain '/' or be '.'")
    return check_text(name, f"{what} name")


def check_text(text: object, what: str) -> str:
    """Return ``text`` if it is a ``str`` HDF5 can store (UTF-8 encodable, no NUL), else raise."""
    if not isinstance(text, str):
        raise ValueError(f"{what} must be a str, got {type(text).__name__}")
    if "\x00" in text:
        raise ValueError(f"{what} {text!r} contains a NUL character, which HDF5 cannot store")
    try:
        text.encode("utf-8")
    except UnicodeEncodeError as exc:
        raise ValueError(f"{what} {text!r} is not valid Unicode text ({exc.reason})") from None
    return text


def canonical_param(name: str, value: object) -> ParamValue:
    """Plain Python value of parameter ``name``: ``float``, ``int`` or ``str``.

    numpy scalars are converted to their Python type. ``bool`` (ambiguous with
    ``int``), NaN and other types raise ``ValueError`` naming the parameter.
    """
    if isinstance(value, bool | np.bool_):
        raise ValueError(f"parameter {name!r}: booleans are not allowed, use 0/1 or a string")
    if isinstance(value, str):
        return check_text(str(value), f"parameter {name!r}")
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        number = float(value)
        if math.isnan(number):
            raise ValueError(f"parameter {name!r} is NaN")
        return number
    raise ValueError(f"parameter {name!r} must be a float, int or str, got {type(value).__name__}")


def format_param(value: ParamValue) -> str:
    """Canonical text of a parameter value: ``repr`` for floats, ``str`` otherwise."""
    return repr(value) if isinstance(value, float) else str(value)


def point_key(params: Mapping[str, ParamValue]) -> str:
    """Deterministic key of a point from its parameters.

    Parameters are sorted by name and joined as ``name=value`` with ``|``;
    floats are written with ``repr`` (shortest exact round trip), so equal
    floats always give the same key and different floats different keys:
    ``point_key({"texture": "transverse", "speed": 2500.0})`` is
    ``"speed=2500.0|texture=transverse"``. Note that ``2500`` (int) and
    ``2500.0`` (float) are different keys. Names and string values must not
    contain ``|`` or ``=``.
    """
    if not params:
        raise ValueError("a point key needs at least one parameter")
    parts = []
    for name in sorted(params):
        check_name(name, "parameter")
        value = canonical_param(name, params[name])
        text = format_param(value)
        for piece in (name, text):
            if _KEY_SEPARATOR in piece or _KEY_ASSIGN in piece:
                raise ValueError(
                    f"parameter {name!r}: names and values in a point key must not "
                    f"contain {_KEY_SEPARATOR!r} or {_KEY_ASSIGN!r} (got {piece!r})"
                )
        parts.append(f"{name}{_KEY_ASSIGN}{text}")
    return _KEY_SEPARATOR.join(parts)


def _checked_array(name: str, value: object) -> np.ndarray:
    array = np.array(value, copy=True)  # own, contiguous copy: records never alias caller data
    if array.dtype.kind not in ARRAY_KINDS:
        raise ValueError(
            f"array {name!r} has dtype {array.dtype}; only bool, integer, float and complex "
            "arrays are stored (put text in `strings`)"
        )
    array = array.astype(array.dtype.newbyteorder("="), order="C", copy=False)
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class PointRecord:
    """Result of one study point.

    Attributes
    ----------
    key
        Unique, deterministic id of the point within its study (usually
        :func:`point_key` of ``params``).
    index
        Task order (>= 0), unique within the study; records sort by it.
    params
        The point's parameters (``float``, ``int`` or ``str``).
    status
        ``"ok"`` or ``"failed"``.
    reason
        Why the point failed; ``""`` when ``status == "ok"``, non-empty otherwise.
    scalars
        Named finite-or-infinite floats (amplitudes, spectral radius, ...).
        NaN is refused: a quantity that could not be computed is left out.
    strings
        Named texts (stability verdict, bifurcation type, ...).
    arrays
        Named bool/int/float/complex arrays of any shape (harmonics,
        multipliers, convergence history, ...). Stored read-only copies.
    wall_s
        Wall-clock time spent computing the point, in seconds (>= 0).

    Equality (``==``) compares every field bit for bit (arrays by dtype,
    shape and bytes); :meth:`digest` is the same comparison as a hash.
    """

    key: str
    index: int
    params: dict[str, ParamValue]
    status: Status = "ok"
    reason: str = ""
    scalars: dict[str, float] = field(default_factory=dict)
    strings: dict[str, str] = field(default_factory=dict)
    arrays: dict[str, np.ndarray] = field(default_factory=dict)
    wall_s: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.key, str) or not self.key:
            raise ValueError(f"record key must be a non-empty string, got {self.key!r}")
        check_text(self.key, "record key")
        if isinstance(self.index, bool) or not isinstance(self.index, int | np.integer):
            raise ValueError(f"record {self.key!r}: index must be an int, got {self.index!r}")
        if self.index < 0:
            raise ValueError(f"record {self.key!r}: index must be >= 0, got {self.index}")
        if self.status not in ("ok", "failed"):
            raise ValueError(f"record {self.key!r}: status must be 'ok' or 'failed'")
        check_text(self.reason, f"record {self.key!r}: reason")
        if self.status == "ok" and self.reason:
            raise ValueError(f"record {self.key!r}: an 'ok' record has no reason")
        if self.status == "failed" and not self.reason:
            raise ValueError(f"record {self.key!r}: a failed record needs a reason")
        wall = float(self.wall_s)
        if not math.isfinite(wall) or wall < 0.0:
            raise ValueError(f"record {self.key!r}: wall_s must be finite and >= 0")

        params = {check_name(k, "parameter"): canonical_param(k, v) for k, v in self.params.items()}
        scalars: dict[str, float] = {}
        for name, value in self.scalars.items():
            check_name(name, "scalar")
            if isinstance(value, bool | np.bool_) or not isinstance(
                value, int | float | np.integer | np.floating
            ):
                raise ValueError(f"scalar {name!r} must be a real number, got {value!r}")
            number = float(value)
            if math.isnan(number):
                raise ValueError(
                    f"scalar {name!r} is NaN; leave a quantity that was not computed out "
                    "of `scalars` instead"
                )
            scalars[name] = number
        strings: dict[str, str] = {}
        for name, value in self.strings.items():
            check_name(name, "string")
            strings[name] = check_text(value, f"string {name!r}")
        arrays = {check_name(k, "array"): _checked_array(k, v) for k, v in self.arrays.items()}

        setter = object.__setattr__
        setter(self, "index", int(self.index))
        setter(self, "wall_s", wall)
        setter(self, "params", params)
        setter(self, "scalars", scalars)
        setter(self, "strings", strings)
        setter(self, "arrays", arrays)

    @classmethod
    def failed(
        cls,
        key: str,
        index: int,
        params: Mapping[str, ParamValue],
        reason: str,
        wall_s: float = 0.0,
    ) -> PointRecord:
        """A failed record with no results (``reason`` must be non-empty)."""
        return cls(
            key=key, index=index, params=dict(params), status="failed", reason=reason, wall_s=wall_s
        )

    @property
    def ok(self) -> bool:
        """True when the point was computed."""
        return self.status == "ok"

    def digest(self, *, timing: bool = True) -> str:
        """SHA-256 (hex) of the record's canonical content.

        Covers every field, arrays by dtype, shape and raw bytes, so two
        records have equal digests exactly when they are bitwise equal.
        ``timing=False`` leaves ``wall_s`` out, to compare the results of two
        runs of the same study.
        """
        h = hashlib.sha256()

        def put(*items: object) -> None:
            for item in items:
                data = item if isinstance(item, bytes) else str(item).encode("utf-8")
                h.update(len(data).to_bytes(8, "little"))
                h.update(data)

        put("texstab-point-v1", self.key, self.index, self.status, self.reason)
        if timing:
            put(float(self.wall_s).hex())
        put("params", len(self.params))
        for name in sorted(self.params):
            value = self.params[name]
            text = value.hex() if isinstance(value, float) else str(value)
            put(name, type(value).__name__, text)
        put("scalars", len(self.scalars))
        for name in sorted(self.scalars):
            put(name, self.scalars[name].hex())
        put("strings", len(self.strings))
        for name in sorted(self.strings):
            put(name, self.strings[name])
        put("arrays", len(self.arrays))
        for name in sorted(self.arrays):
            array = self.arrays[name]
            little = array.astype(array.dtype.newbyteorder("<"), copy=False)
            put(name, little.dtype.str, array.shape, little.tobytes(order="C"))
        return h.hexdigest()

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, PointRecord):
            return NotImplemented
        return self.digest() == other.digest()

    __hash__ = None  # type: ignore[assignment]  # mutable-looking contents: not hashable


def _attr(value: Any) -> Any:
    """Python value of an HDF5 attribute as h5py returns it."""
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.generic):
        return value.item()
    return value


def write_record(group: h5py.Group, record: PointRecord) -> None:
    """Write ``record`` into the empty HDF5 ``group`` (see the module docstring)."""
    group.attrs["key"] = record.key
    group.attrs["index"] = np.int64(record.index)
    group.attrs["status"] = record.status
    group.attrs["reason"] = record.reason
    group.attrs["wall_s"] = np.float64(record.wall_s)
    params = group.create_group("params")
    for name, value in record.params.items():
        if isinstance(value, float):
            params.attrs[name] = np.float64(value)
        elif isinstance(value, int):
            params.attrs[name] = np.int64(value)
        else:
            params.attrs[name] = value
    scalars = group.create_group("scalars")
    for name, number in record.scalars.items():
        scalars.attrs[name] = np.float64(number)
    strings = group.create_group("strings")
    for name, text in record.strings.items():
        strings.attrs[name] = text
    arrays = group.create_group("arrays")
    for name, array in record.arrays.items():
        arrays.create_dataset(name, data=array)
    group.attrs["digest"] = record.digest()


def read_record(group: h5py.Group, *, verify: bool = True) -> PointRecord:
    """Read a record written by :func:`write_record`.

    With ``verify`` the stored digest is recomputed; a mismatch (damaged data)
    raises ``ValueError``. Missing members raise ``KeyError``.
    """
    attrs = group.attrs
    params: dict[str, ParamValue] = {}
    for name, value in group["params"].attrs.items():
        plain = _attr(value)
        params[name] = (
            plain
            if isinstance(plain, str)
            else (float(plain) if isinstance(plain, float) else int(plain))
        )
    record = PointRecord(
        key=_attr(attrs["key"]),
        index=int(attrs["index"]),
        params=params,
        status=_attr(attrs["status"]),
        reason=_attr(attrs["reason"]),
        scalars={k: float(v) for k, v in group["scalars"].attrs.items()},
        strings={k: _attr(v) for k, v in group["strings"].attrs.items()},
        arrays={k: ds[()] for k, ds in group["arrays"].items()},
        wall_s=float(attrs["wall_s"]),
    )
    if verify and record.digest() != _attr(attrs["digest"]):
        raise ValueError(f"point {record.key!r}: stored data does not match its digest")
    return record


@dataclass(frozen=True, eq=False)
class StudyResult:
    """A study-level result (threshold curve, continuation branch, ...).

    ``arrays``, ``scalars`` and ``strings`` follow the same rules as in
    :class:`PointRecord` (HDF5-safe names, no NaN scalars, numeric arrays).
    Equality is bitwise, as for records.
    """

    name: str
    arrays: dict[str, np.ndarray] = field(default_factory=dict)
    scalars: dict[str, float] = field(default_factory=dict)
    strings: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        check_name(self.name, "result")
        probe = PointRecord(
            key=self.name,
            index=0,
            params={},
            scalars=dict(self.scalars),
            strings=dict(self.strings),
            arrays=dict(self.arrays),
        )
        object.__setattr__(self, "arrays", probe.arrays)
        object.__setattr__(self, "scalars", probe.scalars)
        object.__setattr__(self, "strings", probe.strings)

    def digest(self) -> str:
        """SHA-256 (hex) of the result's canonical content (bitwise, like records)."""
        probe = PointRecord(
            key=self.name,
            index=0,
            params={},
            scalars=self.scalars,
            strings=self.strings,
            arrays=self.arrays,
        )
        return probe.digest()

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, StudyResult):
            return NotImplemented
        return self.digest() == other.digest()

    __hash__ = None  # type: ignore[assignment]


def write_result_group(group: h5py.Group, result: StudyResult) -> None:
    """Write ``result`` into the empty HDF5 ``group``: arrays as datasets, scalars/strings as attrs.

    Layout: ``arrays/<name>`` datasets, ``scalars`` and ``strings`` subgroups
    holding attributes, and a ``digest`` attribute on ``group``.
    """
    arrays = group.create_group("arrays")
    for name, array in result.arrays.items():
        arrays.create_dataset(name, data=array)
    scalars = group.create_group("scalars")
    for name, number in result.scalars.items():
        scalars.attrs[name] = np.float64(number)
    strings = group.create_group("strings")
    for name, text in result.strings.items():
        strings.attrs[name] = text
    group.attrs["digest"] = result.digest()


def read_result_group(group: h5py.Group, name: str, *, verify: bool = True) -> StudyResult:
    """Read a result written by :func:`write_result_group` (digest checked with ``verify``)."""
    result = StudyResult(
        name=name,
        arrays={k: ds[()] for k, ds in group["arrays"].items()},
        scalars={k: float(v) for k, v in group["scalars"].attrs.items()},
        strings={k: _attr(v) for k, v in group["strings"].attrs.items()},
    )
    if verify and result.digest() != _attr(group.attrs["digest"]):
        raise ValueError(f"result {name!r}: stored data does not match its digest")
    return result
