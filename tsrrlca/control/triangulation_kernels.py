"""The compiled triangulation of many registers (:mod:`tsrrlca.control.triangulation`), numba.

:func:`exact_pair_distances` is ``triangulation._pair_distances`` for the exact method (both
baselines, both pairings) in one pass: this robot's pairs (:func:`~tsrrlca.control.
triangulation.candidate_pairs`), then for every register and pair the circle intersection of
both robots, the usable pairs and their median (or the first usable one). Each number is
computed by the same operations in the same order as the numpy code (``np.maximum`` and
``np.minimum`` with their NaN rule, ``np.sign``, ``sin`` and ``sqrt`` of the C library, which
numpy's float64 ``sin`` is on the machines measured), so the distances are the same to the
last bit; ``tests/test_triangulation_kernels.py`` compares them on random tables.

Numba compiles it on the first call and keeps the machine code in its cache (see
:mod:`tsrrlca.perception.wall_kernels`); :mod:`triangulation` imports this module where the
distances are computed, not at the top.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from tsrrlca.kernel_math import maximum, minimum


@njit(cache=True, nogil=True, inline="always")
def _sign(x: float) -> float:
    """``np.sign``: -1, 0 or 1, NaN for NaN."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    if x == 0.0:
        return 0.0
    return x  # NaN


@njit(cache=True, nogil=True, inline="always")
def _position(
    a: float, b: float, sign: float, ee: float, squared: float, doubled: float
) -> tuple[float, float]:
    """``triangulation._position`` for one robot."""
    aa = a * a
    x_meet = (aa - b * b + squared) / doubled
    on_a = minimum(maximum(x_meet, -a), a)
    on_b = minimum(maximum(x_meet, ee - b), ee + b)
    x = 0.5 * (on_a + on_b)
    y = sign * math.sqrt(maximum(aa - x * x, 0.0))
    if on_a != on_b:
        y = 0.0
    return x, y


@njit(cache=True, nogil=True)
def robot_pairs(
    robot: np.ndarray, min_baseline: float, max_elements: int
) -> tuple[np.ndarray, np.ndarray]:
    """``triangulation._robot_pairs``: ``(p, 2)`` pairs of this robot's elements and ``(p, 4)``
    their ``a, b`` (m), ``sign(sin(alpha))`` and baseline EE' (m)."""
    k = robot.shape[0]
    order = np.arange(k)
    for i in range(1, k):  # a stable insertion sort by distance (np.argsort, kind="stable")
        j = i
        while j > 0 and robot[order[j], 0] < robot[order[j - 1], 0]:
            order[j], order[j - 1] = order[j - 1], order[j]
            j -= 1
    m = min(k, max_elements)
    count = m * (m - 1) // 2
    pairs = np.empty((count, 2), dtype=np.int64)
    numbers = np.empty((count, 4))
    kept = 0
    to_rad = math.pi / 180.0
    for u in range(m):
        for v in range(u + 1, m):
            i, j = order[u], order[v]
            a, b = robot[i, 0], robot[j, 0]
            alpha = robot[j, 1] * to_rad - robot[i, 1] * to_rad
            half = math.sin(0.5 * alpha)
            ee = math.sqrt((a - b) * (a - b) + 4.0 * a * b * half * half)
            if math.isfinite(ee) and ee >= min_baseline:
                pairs[kept, 0], pairs[kept, 1] = i, j
                numbers[kept, 0], numbers[kept, 1] = a, b
                numbers[kept, 2] = _sign(math.sin(alpha))
                numbers[kept, 3] = ee
                kept += 1
    return pairs[:kept], numbers[:kept]


@njit(cache=True, nogil=True)
def exact_pair_distances(
    robot: np.ndarray,
    slots: np.ndarray,
    columns: np.ndarray,
    min_baseline: float,
    max_mismatch: float,
    max_elements: int,
    mean_baseline: bool,
    median: bool,
    eps: float,
) -> np.ndarray:
    """``(n,)`` ``d`` (m) of the ``n`` registers of a ``(slots, 3, n)`` layout (distance, x,
    y per slot), this robot's element ``e`` (``robot[e]``: distance m, bearing deg)
    corresponding to slot ``columns[e]``; ``inf`` where no pair is usable."""
    n = slots.shape[2]
    out = np.full(n, np.inf)
    pairs, numbers = robot_pairs(robot, min_baseline, max_elements)
    p = pairs.shape[0]
    if p == 0 or n == 0:
        return out
    # pair by pair over all registers (a loop the compiler vectorizes), then per register
    d = np.empty((p, n))
    valid = np.empty((p, n), dtype=np.bool_)
    for q in range(p):
        row_i, row_j = slots[columns[pairs[q, 0]]], slots[columns[pairs[q, 1]]]
        a, b, sign_r, ee_r = numbers[q, 0], numbers[q, 1], numbers[q, 2], numbers[q, 3]
        for c in range(n):
            a2, xi, yi = row_i[0, c], row_i[1, c], row_i[2, c]
            b2, xj, yj = row_j[0, c], row_j[1, c], row_j[2, c]
            dx, dy = xj - xi, yj - yi
            ee_r2 = math.sqrt(dx * dx + dy * dy)
            sign_r2 = _sign(xi * yj - yi * xj)
            if mean_baseline:
                ee = 0.5 * (ee_r + ee_r2)
                degenerate = ee <= eps
                ee = 1.0 if degenerate else ee
                squared, doubled = ee * ee, 2.0 * ee
                x1, y1 = _position(a, b, sign_r, ee, squared, doubled)
                x2, y2 = _position(a2, b2, sign_r2, ee, squared, doubled)
            else:
                degenerate = (ee_r <= eps) | (ee_r2 <= eps)
                ee_1 = 1.0 if degenerate else ee_r
                ee_2 = 1.0 if degenerate else ee_r2
                x1, y1 = _position(a, b, sign_r, ee_1, ee_1 * ee_1, 2.0 * ee_1)
                x2, y2 = _position(a2, b2, sign_r2, ee_2, ee_2 * ee_2, 2.0 * ee_2)
            ex, ey = x1 - x2, y1 - y2
            distance = abs(a - a2) if degenerate else math.sqrt(ex * ex + ey * ey)
            d[q, c] = distance
            valid[q, c] = (abs(ee_r2 - ee_r) <= max_mismatch) & (distance == distance)
    usable = np.empty(p)
    for c in range(n):
        k = 0
        for q in range(p):
            if not valid[q, c]:
                continue
            if not median:
                out[c] = d[q, c]
                break
            value = d[q, c]
            j = k  # insertion into the sorted usable distances
            while j > 0 and usable[j - 1] > value:
                usable[j] = usable[j - 1]
                j -= 1
            usable[j] = value
            k += 1
        if median and k > 0:
            out[c] = 0.5 * (usable[max((k - 1) // 2, 0)] + usable[min(k // 2, p - 1)])
    return out
