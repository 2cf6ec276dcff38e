"""Root pytest configuration: single-threaded BLAS before numpy loads (see texstab/__init__)."""

import texstab  # noqa: F401  (sets the BLAS thread defaults)
