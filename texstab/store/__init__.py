"""The study result store: one crash-safe HDF5 file per study (see docs/results-format.md)."""

from .hdf5 import FORMAT, FORMAT_VERSION, ResultStore, StoreError, fingerprint, settings_json
from .inspect import StoreDescription, describe
from .records import PointRecord, StudyResult, point_key

__all__ = [
    "FORMAT",
    "FORMAT_VERSION",
    "PointRecord",
    "ResultStore",
    "StoreDescription",
    "StoreError",
    "StudyResult",
    "describe",
    "fingerprint",
    "point_key",
    "settings_json",
]
