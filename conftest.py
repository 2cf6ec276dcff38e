"""Root pytest configuration: the test process runs with the command's process settings.

Single-threaded BLAS must be chosen before numpy loads (see texstab.process), and
figures are drawn with matplotlib's non-interactive backend.
"""

import os

from texstab.process import configure_process

configure_process()
os.environ.setdefault("MPLBACKEND", "Agg")
