"""texstab: nonlinear stability of small rotors on textured hydrodynamic journal bearings."""

import os

# texstab's matrices are small (at most a few hundred rows) and its parallelism is
# process-level (one study point per worker).  Multi-threaded BLAS on such sizes
# only adds contention: on a loaded 2-core machine a 100x100 LU took 160 ms with
# OpenBLAS threads instead of 0.3 ms single-threaded.  Default to one BLAS
# thread per process unless the user has chosen otherwise; this must happen
# before numpy is first imported, which importing texstab first guarantees.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")


def _keep_freed_memory() -> None:
    """Keep freed multi-megabyte blocks in the heap instead of returning them to the OS.

    glibc serves blocks above its mmap threshold (128 KiB, adapting up to 32 MiB) with
    fresh zero pages and unmaps them when freed. The film batch of a harmonic-balance
    residual allocates and frees a few such arrays per call (the band factors of all
    samples, about 3 MB), and the page faults of touching them again cost a fifth of
    its time. Raise both thresholds unless the user has set glibc's own variables
    ``MALLOC_MMAP_THRESHOLD_`` / ``MALLOC_TRIM_THRESHOLD_`` (the way to opt out). A
    no-op off glibc.
    """
    import ctypes
    import sys

    if sys.platform != "linux" or any(
        v in os.environ for v in ("MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_")
    ):
        return
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):
        return
    m_trim_threshold, m_mmap_threshold = -1, -3  # glibc <malloc.h>
    mallopt(m_mmap_threshold, 64 << 20)
    mallopt(m_trim_threshold, 256 << 20)


_keep_freed_memory()

from importlib.metadata import PackageNotFoundError, version  # noqa: E402

try:
    __version__ = version("texstab")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"
