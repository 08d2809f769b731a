"""The compiled elastic smoothing of a route on an occupancy grid (:mod:`tsrrlca.traces.planner`),
numba.

:func:`smooth_on_grid` is the loop of :func:`tsrrlca.traces.planner.smooth_path` with a grid:
each iteration computes every interior point's candidate move from the points as they were
at its start, the bilinear clearance of each candidate (``OccupancyGrid.clearance_of``: the
fractional cell coordinates clipped to the grid, the four corner clearances of the cell, two
interpolations along x and one along y), and keeps the moves whose clearance stays at or
above the floor or does not fall. Every number is computed by the same IEEE operations in
the same order as the numpy code it replaces (``np.maximum``/``np.minimum`` with their NaN
rule, ``floor``), so the smoothed route is the same to the last bit;
``tests/test_planner_kernels.py`` compares the two on random routes of the bundled maps.

It is the automatic teacher's main cost (a route planned from the robot's pose at each
r-state it is asked about: 120 passes over some 100-300 points, about 7 ms in numpy, a
tenth of that compiled). Numba compiles it on its first call and keeps the machine code in
its cache (see :mod:`tsrrlca.perception.wall_kernels`); :mod:`planner` imports this module
where a route is smoothed, not at the top.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, nogil=True, inline="always")
def _maximum(x: float, y: float) -> float:
    """``np.maximum`` of two numbers: NaN if either is NaN."""
    return x if (x >= y or x != x) else y


@njit(cache=True, nogil=True, inline="always")
def _minimum(x: float, y: float) -> float:
    """``np.minimum`` of two numbers: NaN if either is NaN."""
    return x if (x <= y or x != x) else y


@njit(cache=True, nogil=True)
def grid_clearance(
    x: float, y: float, corners: np.ndarray, rows: int, cols: int, resolution: float
) -> float:
    """``OccupancyGrid.clearance_of`` of one point (m), from its ``(4, rows * cols)`` corner
    table: the same operations in the same order. The point must be finite."""
    fx = _minimum(_maximum(x / resolution - 0.5, 0.0), cols - 1.0)
    fy = _minimum(_maximum(y / resolution - 0.5, 0.0), rows - 1.0)
    cx = min(math.floor(fx), cols - 2)
    cy = min(math.floor(fy), rows - 2)
    tx = fx - cx
    ty = fy - cy
    ux = 1.0 - tx
    uy = 1.0 - ty
    k = cy * cols + cx
    top = corners[0, k] * ux + corners[1, k] * tx
    bottom = corners[2, k] * ux + corners[3, k] * tx
    return top * uy + bottom * ty


@njit(cache=True, nogil=True)
def smooth_on_grid(
    points: np.ndarray,
    corners: np.ndarray,
    rows: int,
    cols: int,
    resolution: float,
    floor: float,
    iterations: int,
    data_weight: float,
    smooth_weight: float,
) -> np.ndarray:
    """The elastic smoothing of ``points`` ``(2, K)`` (rows of x and y, m; the ends fixed),
    ``iterations`` times, never moving a point to a clearance below ``floor`` unless it is no
    lower than the point's clearance before the move. Returns the smoothed ``(2, K)``."""
    p = points.copy()
    k = p.shape[1]
    n = k - 2
    goal = points[:, 1 : k - 1]
    clear = np.empty(n)
    for i in range(n):
        clear[i] = grid_clearance(p[0, i + 1], p[1, i + 1], corners, rows, cols, resolution)
    cand = np.empty((2, n))
    for _ in range(iterations):
        for r in range(2):
            for i in range(n):
                inner = p[r, i + 1]
                cand[r, i] = inner + (
                    data_weight * (goal[r, i] - inner)
                    + smooth_weight * (p[r, i] + p[r, i + 2] - 2.0 * inner)
                )
        for i in range(n):
            c = grid_clearance(cand[0, i], cand[1, i], corners, rows, cols, resolution)
            if c >= floor or c >= clear[i]:
                p[0, i + 1] = cand[0, i]
                p[1, i + 1] = cand[1, i]
                clear[i] = c
    return p
