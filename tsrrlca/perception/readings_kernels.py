"""The compiled cleaning of one sensor's readings (:mod:`tsrrlca.perception.readings`), numba.

:func:`usable_readings` applies the rules of :mod:`tsrrlca.perception.readings` in one pass:
``+inf`` ranges read as the max range, readings with a NaN or infinite angle or range or a
negative range dropped, ranges clamped to the max range. Every step is a comparison or a copy,
so the numbers are the ones numpy's ``where``, masks and ``minimum`` give.

Compiled on the first call and cached as :mod:`tsrrlca.perception.wall_kernels` says.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def usable_readings(
    angles: np.ndarray, ranges: np.ndarray, infinite_as: float, top: float
) -> tuple[np.ndarray, np.ndarray, bool]:
    """The usable readings of equally long ``angles`` (rad) and ``ranges`` (m).

    Args:
        infinite_as: the range (m) an ``+inf`` reading reads as (the sensor's max range).
        top: the range (m) every reading is clamped to.

    Returns:
        ``angles, ranges`` (new arrays) and whether the angles are ascending.
    """
    n = ranges.shape[0]
    out_angles = np.empty(n)
    out_ranges = np.empty(n)
    kept = 0
    for i in range(n):
        a, r = angles[i], ranges[i]
        if r == math.inf:
            r = infinite_as
        if math.isfinite(a) and math.isfinite(r) and r >= 0.0:
            out_angles[kept] = a
            out_ranges[kept] = r if r <= top else top  # np.minimum (no NaN is left)
            kept += 1
    ascending = True
    for i in range(1, kept):
        if not out_angles[i] >= out_angles[i - 1]:
            ascending = False
            break
    return out_angles[:kept].copy(), out_ranges[:kept].copy(), ascending
