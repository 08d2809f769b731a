"""The compiled corner search (:mod:`tsrrlca.perception.corners`), numba.

:func:`corner_points` is ``corners.find_corner_points`` over every pair of walls in one call:
the lines' intersection by the same arithmetic (so the corner points are the same numbers),
the reach to both walls, the beam near the corner's bearing reading its distance, the merging
of near corners. The bearing and distance of a candidate (numpy's ``arctan2`` and ``hypot``
there) and the reach use the C library's ``atan2`` and ``hypot``, which can differ from numpy's
in the last bit; they are only compared with the thresholds.

Compiled on the first call and cached as :mod:`tsrrlca.perception.wall_kernels` says.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, nogil=True, inline="always")
def _reach(px: float, py: float, x1: float, y1: float, x2: float, y2: float) -> float:
    """Distance (m) from ``(px, py)`` to the segment from ``(x1, y1)`` to ``(x2, y2)``."""
    dx, dy = x2 - x1, y2 - y1
    t = ((px - x1) * dx + (py - y1) * dy) / max(dx * dx + dy * dy, 1e-12)
    t = min(max(t, 0.0), 1.0)
    return math.hypot(px - (x1 + t * dx), py - (y1 + t * dy))


@njit(cache=True, nogil=True)
def _seen(
    bearing: float, distance: float, angles: np.ndarray, ranges: np.ndarray, tolerance: float
) -> bool:
    """``corners._seen``: a beam within one step of ``bearing`` reads ``distance``."""
    n = angles.shape[0]
    if n == 0 or bearing < angles[0] or bearing > angles[n - 1]:
        return False
    i = np.searchsorted(angles, bearing)  # side "left", as bisect_left
    for j in range(max(i - 1, 0), min(i + 2, n)):  # noqa: SIM110 (numba: no generators)
        if abs(ranges[j] - distance) <= tolerance:
            return True
    return False


@njit(cache=True, nogil=True)
def corner_points(
    walls: np.ndarray,
    angles: np.ndarray,
    ranges: np.ndarray,
    steep: float,
    reach: float,
    seen_tolerance: float,
    merge_distance: float,
) -> np.ndarray:
    """``(C, 2)`` corner points (m) of the walls ``(W, 6)`` (``WallSegment.coords``: start,
    end, unit direction), by the rules of :mod:`tsrrlca.perception.corners`."""
    count = walls.shape[0]
    out = np.empty((max(count * (count - 1) // 2, 0), 2))
    kept = 0
    for i in range(count):
        ax, ay, ax2, ay2, aux, auy = walls[i]
        for j in range(i + 1, count):
            bx, by, bx2, by2, bux, buy = walls[j]
            cross = aux * buy - auy * bux  # sine of the angle between the lines
            if abs(cross) < steep:
                continue
            along = ((bx - ax) * buy - (by - ay) * bux) / cross
            px, py = ax + along * aux, ay + along * auy
            if max(_reach(px, py, ax, ay, ax2, ay2), _reach(px, py, bx, by, bx2, by2)) > reach:
                continue
            if not _seen(math.atan2(py, px), math.hypot(px, py), angles, ranges, seen_tolerance):
                continue
            merged = False
            for k in range(kept):
                if math.hypot(px - out[k, 0], py - out[k, 1]) < merge_distance:
                    merged = True
                    break
            if not merged:
                out[kept, 0], out[kept, 1] = px, py
                kept += 1
    return out[:kept]
