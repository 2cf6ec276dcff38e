"""CSV export of a study file: the summary table and the study-level curves.

``export_csv(path, out_dir)`` writes ``<stem>-summary.csv`` (one row per point,
sorted by index; the columns of :meth:`ResultStore.summary`, empty cells where
a point has no such value) and, for each study result whose arrays are 1-D of
one length (a threshold curve, ...), ``<stem>-<result>.csv`` with one column
per array; its scalars and strings go into ``#`` comment lines at the top.
Numbers are written with ``repr`` (they read back bit for bit).
"""

from __future__ import annotations

import csv
import math
import os
import re
from pathlib import Path

import numpy as np

from .hdf5 import ResultStore, StoreError


def _cell(value: object) -> str:
    if isinstance(value, float | np.floating):
        number = float(value)
        return "" if math.isnan(number) else repr(number)
    if isinstance(value, np.integer):
        return str(int(value))
    return str(value)


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("_") or "result"


def export_csv(path: str | os.PathLike[str], out_dir: str | os.PathLike[str]) -> list[Path]:
    """Write the CSV files of the study file ``path`` into ``out_dir``; return their paths.

    Refuses (:class:`StoreError`) a damaged file, and a result whose arrays are
    not 1-D of one common length (it cannot be one table).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    stem = Path(path).stem
    written = []
    with ResultStore.open_read(path) as store:
        table = store.summary()
        target = out / f"{stem}-summary.csv"
        with target.open("w", newline="", encoding="utf-8") as f:
            writer = csv.writer(f)
            writer.writerow(list(table))
            for row in zip(*table.values(), strict=True):
                writer.writerow([_cell(v) for v in row])
        written.append(target)
        for name in store.result_names():
            result = store.result(name)
            lengths = {a.shape for a in result.arrays.values()}
            if any(len(shape) != 1 for shape in lengths) or len(lengths) > 1:
                raise StoreError(
                    f"{path}: result {name!r} has arrays of shapes {sorted(lengths)}, not one "
                    "table of 1-D columns; read it with h5py"
                )
            target = out / f"{stem}-{_safe(name)}.csv"
            with target.open("w", newline="", encoding="utf-8") as f:
                for key, number in result.scalars.items():
                    f.write(f"# {key} = {number!r}\n")
                for key, text in result.strings.items():
                    f.write(f"# {key} = {text}\n")
                writer = csv.writer(f)
                writer.writerow(list(result.arrays))
                for row in zip(*result.arrays.values(), strict=True):
                    writer.writerow([_cell(v) for v in row])
            written.append(target)
    return written
