"""Process settings texstab runs fastest with: one BLAS thread, a heap that keeps freed blocks.

Importing texstab changes nothing in the host process. The ``texstab`` command
calls :func:`configure_process` first thing (before numpy is imported), and
study worker processes call :func:`prepare_worker_process` before their first
task. A script or notebook that wants the same speed calls
:func:`configure_process` itself, ideally before importing numpy::

    import texstab
    texstab.configure_process()   # first, before numpy is imported
    import numpy as np

What it sets, and why (measured in ``docs/performance.md``):

* ``OPENBLAS_NUM_THREADS``, ``OMP_NUM_THREADS``, ``MKL_NUM_THREADS`` default to
  ``1`` (a variable the user has set is left alone). texstab's matrices have at
  most a few hundred rows and its parallelism is one study point per process; on a
  loaded 2-core machine a multi-threaded 100 x 100 LU took 160 ms instead of
  0.3 ms. BLAS libraries read these variables when they are loaded, so they act in
  this process only if numpy is imported afterwards; processes started later
  (study workers) inherit them in any case.
* glibc's mmap and trim thresholds are raised to 64 MB and 256 MB (``mallopt``),
  unless ``MALLOC_MMAP_THRESHOLD_`` or ``MALLOC_TRIM_THRESHOLD_`` is set (glibc's
  own variables, which are also the way to opt out). The film batch of a harmonic
  balance residual allocates and frees a few multi-megabyte arrays per call; with
  glibc's defaults each call pays the page faults of fresh pages, a fifth of its
  time. A no-op off glibc.
"""

from __future__ import annotations

import ctypes
import os
import sys
from dataclasses import dataclass

#: Thread-count variables of the BLAS / OpenMP runtimes, defaulted to ``"1"``.
BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
#: glibc's own heap variables; if either is set, texstab leaves the heap alone.
HEAP_VARIABLES = ("MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_")
#: glibc ``M_MMAP_THRESHOLD`` texstab sets [bytes]: larger blocks come from ``mmap``.
MMAP_THRESHOLD_BYTES = 64 << 20
#: glibc ``M_TRIM_THRESHOLD`` texstab sets [bytes]: free heap kept before returning it.
TRIM_THRESHOLD_BYTES = 256 << 20
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3  # glibc <malloc.h>


@dataclass(frozen=True)
class ProcessSettings:
    """What :func:`configure_process` did.

    ``blas_defaults``: the thread variables it set (those the user had not set);
    ``blas_in_this_process``: whether numpy was not yet imported, so that the
    thread settings also act in this process (otherwise only in processes started
    later); ``heap``: whether the glibc thresholds were raised.
    """

    blas_defaults: tuple[str, ...]
    blas_in_this_process: bool
    heap: bool


def single_threaded_blas() -> tuple[str, ...]:
    """Default the BLAS / OpenMP thread variables to 1; return the names it set."""
    unset = tuple(v for v in BLAS_THREAD_VARIABLES if v not in os.environ)
    for var in unset:
        os.environ[var] = "1"
    return unset


def keep_freed_memory() -> bool:
    """Raise glibc's mmap and trim thresholds; return whether it did.

    Nothing is done off Linux, without ``mallopt``, or if the user has set
    ``MALLOC_MMAP_THRESHOLD_`` or ``MALLOC_TRIM_THRESHOLD_``.
    """
    if sys.platform != "linux" or any(v in os.environ for v in HEAP_VARIABLES):
        return False
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):
        return False
    mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES)
    mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES)
    return True


def configure_process() -> ProcessSettings:
    """Apply texstab's process settings (single-threaded BLAS, heap thresholds).

    Idempotent; the user's own environment variables always win. Call it before
    numpy is imported for the thread settings to act in this process too.
    """
    before_numpy = "numpy" not in sys.modules
    return ProcessSettings(
        blas_defaults=single_threaded_blas(),
        blas_in_this_process=before_numpy,
        heap=keep_freed_memory(),
    )


_worker_configured = False


def prepare_worker_process() -> None:
    """In a study worker process (a child process), apply :func:`configure_process` once.

    Called by the study dispatcher before every task; a no-op in the main process
    (``backend="serial"``, or loky with one worker, run tasks in the caller's own
    process, which texstab does not change) and after the first call.
    """
    import multiprocessing  # loaded anyway in a worker process

    global _worker_configured
    if _worker_configured or multiprocessing.parent_process() is None:
        return
    configure_process()
    _worker_configured = True


__all__ = [
    "BLAS_THREAD_VARIABLES",
    "HEAP_VARIABLES",
    "MMAP_THRESHOLD_BYTES",
    "TRIM_THRESHOLD_BYTES",
    "ProcessSettings",
    "configure_process",
    "keep_freed_memory",
    "prepare_worker_process",
    "single_threaded_blas",
]
