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

from importlib.metadata import PackageNotFoundError, version  # noqa: E402

try:
    __version__ = version("texstab")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"
