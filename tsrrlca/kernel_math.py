"""Scalar numpy rules for numba kernels, so that a compiled loop computes what numpy computes.

A kernel that replaces numpy code must apply the same operations in the same order to give
the same numbers to the last bit; these are numpy's elementwise rules written for two floats,
inlined into every kernel that calls them (``inline="always"``). The kernels of
:mod:`tsrrlca.control.triangulation_kernels` and :mod:`tsrrlca.traces.planner_kernels` use
them.
"""

from __future__ import annotations

from numba import njit


@njit(cache=True, nogil=True, inline="always")
def maximum(x: float, y: float) -> float:
    """``np.maximum`` of two numbers: NaN if either is NaN."""
    return x if (x >= y or x != x) else y


@njit(cache=True, nogil=True, inline="always")
def minimum(x: float, y: float) -> float:
    """``np.minimum`` of two numbers: NaN if either is NaN."""
    return x if (x <= y or x != x) else y
