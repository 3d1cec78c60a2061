"""A linear solve for the compiled kernels: LAPACK's dgesv, called directly.

``np.linalg.solve`` inside a numba kernel calls scipy's ``dgesv``
(``scipy.linalg.cython_lapack``) through numba's own wrapper, whose shape
checks and formatted error messages took 5-14 s to compile: most of a fresh
install's first-run JIT cost (benchmarks/README.md). This module calls the same
routine on the same data, so the result is bit for bit that of
``scipy.linalg.lapack.dgesv`` (tests/test_fast_paths.py), and compiles in
~1 s. ``np.linalg.solve`` outside numba uses numpy's own LAPACK build, which
can differ from scipy's in the last bits (on CPUs with AVX-512).

The symbol is registered with LLVM by name at import, so a kernel that calls
it can be cached (``cache=True``): numba cannot cache a kernel holding a raw
ctypes function address.
"""

import numpy as np
from llvmlite import binding
from numba import njit, types
from numba.extending import get_cython_function_address

_SYMBOL = "shipcrane_drake_dgesv"
binding.add_symbol(_SYMBOL, get_cython_function_address("scipy.linalg.cython_lapack", "dgesv"))
_INT_P, _DOUBLE_P = types.CPointer(types.intc), types.CPointer(types.float64)
# dgesv(n, nrhs, a, lda, ipiv, b, ldb, info): A X = B for a general n x n A, in place (Fortran order).
_dgesv = types.ExternalFunction(_SYMBOL, types.void(_INT_P, _INT_P, _DOUBLE_P, _INT_P, _INT_P, _DOUBLE_P, _INT_P,
                                                    _INT_P))


@njit(cache=True, error_model="numpy")
def solve_into(A, b, x):  # pragma: no cover - compiled
    """x = A^-1 b for a square ``A`` (n x n) and ``b`` (n); returns LAPACK's info.

    0: solved; > 0: A is exactly singular (U[info-1, info-1] = 0), x is then
    meaningless; ``np.linalg.solve`` raises ``LinAlgError`` there.
    """
    n = A.shape[0]
    a = np.empty(n * n)  # column-major copy: LAPACK factorizes it in place
    for c in range(n):
        for r in range(n):
            a[c * n + r] = A[r, c]
    for r in range(n):
        x[r] = b[r]
    ints = np.empty(4, dtype=np.intc)  # n, nrhs, lda = ldb, info
    ints[0], ints[1], ints[2], ints[3] = n, 1, n, 0
    pivots = np.empty(n, dtype=np.intc)
    _dgesv(ints.ctypes, ints[1:].ctypes, a.ctypes, ints[2:].ctypes, pivots.ctypes, x.ctypes, ints[2:].ctypes,
           ints[3:].ctypes)
    return ints[3]
