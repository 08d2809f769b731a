"""The compiled parts of one continuous decision (:mod:`tsrrlca.control.lwr`), numba.

The Gaussian kernel with the prior combination (the defaults) in two small passes around the
two numpy calls whose rounding is numpy's own (``np.exp``, whose float64 loop differs from
the C library's in the last bit for a few percent of arguments, and the weighted sum of the
registers' values, a BLAS product):

* :func:`gaussian_exponents`: ``-(d / h)^2`` for each register (0 where ``d`` is not finite)
  and which registers take part (finite ``d``, selected);
* :func:`taking_part`: the weights, ``exp(...)`` where a register takes part, else 0, and how
  many are above 0.

Each number is what ``lwr.kernel_weights`` and ``lwr.combine`` compute (the same operations
in the same order); ``tests/test_lwr_reference.py`` and ``tests/test_lwr_kernels.py`` compare
them. Compiled on the first call and cached as :mod:`tsrrlca.perception.wall_kernels` says.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def gaussian_exponents(
    distances: np.ndarray, selected: np.ndarray, bandwidth: float
) -> tuple[np.ndarray, np.ndarray]:
    """``(n,)`` ``-(|d| / h)^2`` (0 where ``d`` is not finite) and ``(n,)`` whether each
    register takes part (selected, finite ``d``)."""
    n = distances.shape[0]
    exponents = np.empty(n)
    usable = np.empty(n, dtype=np.bool_)
    for i in range(n):
        d = abs(distances[i]) / bandwidth
        finite = math.isfinite(d)
        d = d if finite else 0.0
        exponents[i] = -(d * d)
        usable[i] = finite and selected[i]
    return exponents, usable


@njit(cache=True, nogil=True)
def taking_part(kernel: np.ndarray, usable: np.ndarray) -> tuple[np.ndarray, int]:
    """``(n,)`` the weights (``kernel`` where ``usable``, else 0) and how many are above 0."""
    n = kernel.shape[0]
    weights = np.empty(n)
    count = 0
    for i in range(n):
        w = kernel[i] if usable[i] else 0.0
        weights[i] = w
        count += w != 0.0
    return weights, count
