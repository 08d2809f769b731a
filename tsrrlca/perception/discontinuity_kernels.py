"""The compiled test of the discontinuities (:mod:`tsrrlca.perception.discontinuities`), numba.

:func:`discontinuity_pairs` walks the consecutive beams once, as ``discontinuities._found``
does in Python: the fixed least depth, the adaptive breakpoint distance, the continuation of
the near surface. It decides only which pairs of beams are discontinuities; the landmarks'
numbers are read from the readings by the caller, so they are the same numbers. The
arithmetic is the Python code's (``sin`` of the C library in both); the point-to-line
distances use the C library's ``hypot``, which may differ from Python's ``math.hypot`` in the
last bit, and are only compared with the tolerances.

Compiled on the first call and cached as :mod:`tsrrlca.perception.wall_kernels` says.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, nogil=True, inline="always")
def _offset(ax: float, ay: float, bx: float, by: float, cx: float, cy: float) -> float:
    """Distance (m) of point ``c`` from the line through ``a`` and ``b``."""
    abx, aby = bx - ax, by - ay
    length = max(math.hypot(abx, aby), 1e-9)
    return abs(abx * (cy - ay) - aby * (cx - ax)) / length


@njit(cache=True, nogil=True)
def _continues_surface(
    ranges: np.ndarray, points: np.ndarray, top: float, near: int, far: int, tolerance: float
) -> bool:
    """``discontinuities._continues_surface``."""
    step = near - far
    behind, middle = near + 2 * step, near + step
    if not 0 <= behind < ranges.shape[0]:
        return False
    if not (ranges[far] < top and ranges[behind] < top and ranges[middle] < top):
        return False
    ax, ay = points[behind, 0], points[behind, 1]
    mx, my = points[middle, 0], points[middle, 1]
    bx, by = points[near, 0], points[near, 1]
    cx, cy = points[far, 0], points[far, 1]
    if _offset(ax, ay, bx, by, mx, my) > tolerance:
        return False
    abx, aby = bx - ax, by - ay
    acx, acy = cx - ax, cy - ay
    if acx * abx + acy * aby <= abx * abx + aby * aby:
        return False
    allowed = tolerance + 0.05 * abs(ranges[far] - ranges[near])
    return _offset(ax, ay, bx, by, cx, cy) <= allowed


@njit(cache=True, nogil=True)
def discontinuity_pairs(
    angles: np.ndarray,
    ranges: np.ndarray,
    points: np.ndarray,
    top: float,
    least: float,
    max_step: float,
    incidence: float,
    noise: float,
    tolerance: float,
) -> np.ndarray:
    """``(K, 2)`` ``near, far`` beam indices of each discontinuity, in scan order.

    Args:
        angles, ranges: ``(B,)`` the readings (rad, m), by angle.
        points: ``(B, 2)`` their end points (m).
        top: the max range (m).
        least: ``discontinuity_min_depth`` (m); max_step: ``max_beam_gap_deg`` (rad);
            incidence: ``discontinuity_incidence_deg`` (rad); noise: three range noise
            standard deviations (m); tolerance: ``continuation_tolerance`` (m).
    """
    found = np.empty((max(ranges.shape[0] - 1, 0), 2), dtype=np.int64)
    count = 0
    for p in range(ranges.shape[0] - 1):
        if not abs(ranges[p + 1] - ranges[p]) > least:
            continue
        step = angles[p + 1] - angles[p]
        if not (0.0 < step <= max_step and step < incidence):
            continue
        if ranges[p + 1] > ranges[p]:
            near, far = p, p + 1
        else:
            near, far = p + 1, p
        adaptive = ranges[near] * math.sin(step) / math.sin(incidence - step) + noise
        jump = abs(ranges[far] - ranges[near])
        if jump <= max(least, adaptive):
            continue
        if not _continues_surface(ranges, points, top, near, far, tolerance):
            found[count, 0], found[count, 1] = near, far
            count += 1
    return found[:count]
