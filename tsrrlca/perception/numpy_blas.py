"""numpy's own BLAS routines, callable from compiled code, so that a product computed there has
numpy's numbers to the last bit.

numpy's ``a.T @ a`` of a ``(K, 2)`` float64 array (K >= 2) is one call of ``cblas_dsyrk``, and
``a @ u`` of a C-contiguous ``(K, 2)`` array by a ``(2,)`` vector (K >= 2) one call of
``cblas_dgemv`` (numpy's ``matmul`` loop), whose rounding depends on the kernel OpenBLAS picks
for the machine's processor. This module finds those two routines in the OpenBLAS that numpy's
wheel carries (``numpy.libs/libscipy_openblas64_*.so``, 64-bit integers, names prefixed
``scipy_``), registers their addresses with numba's linker under their names (so a kernel that
calls them can be cached: the machine code refers to the names), and checks both against numpy's
``@`` on random products before saying they can be used. :data:`FOUND` is True when all of that
worked; with a numpy built on another BLAS it is False and the callers keep numpy's products.

:func:`scatter` and :func:`coordinates` are the two calls with numpy's arguments, for the
compiled code (:mod:`tsrrlca.perception.wall_kernels`).

Importing this module imports numba and llvmlite.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np
from numba import njit, types

#: The routines, as ``numpy.libs``' OpenBLAS names them.
SYRK_NAME = "scipy_cblas_dsyrk64_"
GEMV_NAME = "scipy_cblas_dgemv64_"

# CBLAS's enumerations (cblas.h)
ROW_MAJOR, COL_MAJOR = 101, 102
NO_TRANS, TRANS = 111, 112
UPPER = 121

_int, _blasint, _double, _pointer = types.int32, types.int64, types.float64, types.intp
#: ``cblas_dsyrk(order, uplo, trans, n, k, alpha, a, lda, beta, c, ldc)``; pointers as addresses.
dsyrk = types.ExternalFunction(
    SYRK_NAME,
    types.void(
        _int, _int, _int, _blasint, _blasint, _double, _pointer, _blasint, _double, _pointer,
        _blasint,
    ),
)  # fmt: skip
#: ``cblas_dgemv(order, trans, m, n, alpha, a, lda, x, incx, beta, y, incy)``.
dgemv = types.ExternalFunction(
    GEMV_NAME,
    types.void(
        _int, _int, _blasint, _blasint, _double, _pointer, _blasint, _pointer, _blasint, _double,
        _pointer, _blasint,
    ),
)  # fmt: skip


@njit(cache=True, nogil=True)
def scatter(rows: np.ndarray, out: np.ndarray) -> None:
    """``out[0], out[1], out[3]`` = the upper triangle of ``rows.T @ rows`` for C-contiguous
    ``(K, 2)`` ``rows`` (K >= 2), as numpy computes it; ``out`` is ``(4,)``."""
    dsyrk(
        ROW_MAJOR, UPPER, TRANS, 2, rows.shape[0], 1.0, rows.ctypes.data, 2, 0.0,
        out.ctypes.data, 2,
    )  # fmt: skip


@njit(cache=True, nogil=True)
def coordinates(rows: np.ndarray, direction: np.ndarray, out: np.ndarray) -> None:
    """``out[:K]`` = ``rows @ direction`` for C-contiguous ``(K, 2)`` ``rows`` (K >= 2) and a
    ``(2,)`` ``direction``, as numpy computes it."""
    dgemv(
        COL_MAJOR, TRANS, 2, rows.shape[0], 1.0, rows.ctypes.data, 2, direction.ctypes.data, 1,
        0.0, out.ctypes.data, 1,
    )  # fmt: skip


def _library() -> ctypes.CDLL | None:
    """numpy's OpenBLAS, when numpy's wheel carries exactly one."""
    found = sorted((Path(np.__file__).parent.parent / "numpy.libs").glob("libscipy_openblas64_*"))
    if len(found) != 1:
        return None
    try:
        library = ctypes.CDLL(str(found[0]))
        getattr(library, SYRK_NAME), getattr(library, GEMV_NAME)
    except (OSError, AttributeError):
        return None
    return library


def _agrees(library: ctypes.CDLL, trials: int = 200) -> bool:
    """Whether the routines give numpy's ``@`` on random ``(K, 2)`` products, K 2 to 300."""
    syrk, gemv = getattr(library, SYRK_NAME), getattr(library, GEMV_NAME)
    syrk.restype = gemv.restype = None
    blasint, pointer, double, enum = ctypes.c_int64, ctypes.c_void_p, ctypes.c_double, ctypes.c_int
    syrk.argtypes = [enum, enum, enum, blasint, blasint, double, pointer, blasint, double,
                     pointer, blasint]  # fmt: skip
    gemv.argtypes = [enum, enum, blasint, blasint, double, pointer, blasint, pointer, blasint,
                     double, pointer, blasint]  # fmt: skip
    rng = np.random.default_rng(20100)
    for _ in range(trials):
        rows = rng.normal(size=(int(rng.integers(2, 301)), 2)) * rng.uniform(0.01, 5.0)
        direction = rng.normal(size=2)
        out, coords = np.empty(4), np.empty(len(rows))
        syrk(ROW_MAJOR, UPPER, TRANS, 2, len(rows), 1.0, rows.ctypes.data, 2, 0.0,
             out.ctypes.data, 2)  # fmt: skip
        gemv(COL_MAJOR, TRANS, 2, len(rows), 1.0, rows.ctypes.data, 2, direction.ctypes.data, 1,
             0.0, coords.ctypes.data, 1)  # fmt: skip
        product = rows.T @ rows
        if [out[0], out[1], out[3]] != [product[0, 0], product[0, 1], product[1, 1]]:
            return False
        if coords.tolist() != (rows @ direction).tolist():
            return False
    return True


def _register() -> bool:
    library = _library()
    if library is None or not _agrees(library):
        return False
    import llvmlite.binding as llvm

    for name in (SYRK_NAME, GEMV_NAME):
        llvm.add_symbol(name, ctypes.cast(getattr(library, name), ctypes.c_void_p).value)
    return True


#: True when :func:`scatter` and :func:`coordinates` can be called: numpy's routines found,
#: registered and checked.
FOUND: bool = _register()
