"""LAPACK and BLAS routines of scipy's own libraries, callable from numba-compiled code.

``scipy.linalg.cython_lapack`` and ``cython_blas`` export the Fortran routines' addresses;
:func:`external` binds one to a named LLVM symbol, so cached machine code stays valid in
every process (the symbol is re-bound to the routine's address at import). Arguments are
pointers (Fortran convention): scalars are passed as elements of small arrays
(:func:`ints_scratch`).
"""

from __future__ import annotations

import llvmlite.binding as llvm
import numpy as np
from numba import njit, types
from numba.extending import get_cython_function_address


def external(name: str, n_args: int, library: str = "lapack") -> types.ExternalFunction:
    """LAPACK (or BLAS) routine ``name`` as an external function of ``n_args`` pointers."""
    symbol = f"texstab_{name}"
    llvm.add_symbol(symbol, get_cython_function_address(f"scipy.linalg.cython_{library}", name))
    return types.ExternalFunction(symbol, types.void(*([types.voidptr] * n_args)))


@njit(cache=True)
def ints_scratch():
    """int32 scratch for the scalar arguments: [0:7] sizes and info, then the characters
    [7] 'L', [8] 'N', [9] 'T', [10] the unit increment, [11] 'R'."""
    work = np.zeros(12, dtype=np.int32)
    work[7] = ord("L")
    work[8] = ord("N")
    work[9] = ord("T")
    work[10] = 1
    work[11] = ord("R")
    return work
