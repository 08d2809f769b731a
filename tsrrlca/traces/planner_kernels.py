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

from tsrrlca.kernel_math import maximum, minimum


@njit(cache=True, nogil=True)
def grid_clearance(
    x: float, y: float, corners: np.ndarray, rows: int, cols: int, resolution: float
) -> float:
    """``OccupancyGrid.clearance_of`` of one point (m), from its ``(4, rows * cols)`` corner
    table: the same operations in the same order. The point must be finite."""
    fx = minimum(maximum(x / resolution - 0.5, 0.0), cols - 1.0)
    fy = minimum(maximum(y / resolution - 0.5, 0.0), rows - 1.0)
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


@njit(cache=True, nogil=True, inline="always")
def _before(f1: float, d1: float, u1: int, f2: float, d2: float, u2: int) -> bool:
    """``(f1, d1, u1) < (f2, d2, u2)`` as Python compares tuples (the numbers are never NaN)."""
    if f1 != f2:
        return f1 < f2
    if d1 != d2:
        return d1 < d2
    return u1 < u2


@njit(cache=True, nogil=True)
def _sift_down(hf: np.ndarray, hd: np.ndarray, hu: np.ndarray, start: int, pos: int) -> None:
    """``heapq._siftdown``: the item at ``pos`` moved up towards ``start``."""
    f, d, u = hf[pos], hd[pos], hu[pos]
    while pos > start:
        up = (pos - 1) >> 1
        if _before(f, d, u, hf[up], hd[up], hu[up]):
            hf[pos], hd[pos], hu[pos] = hf[up], hd[up], hu[up]
            pos = up
            continue
        break
    hf[pos], hd[pos], hu[pos] = f, d, u


@njit(cache=True, nogil=True)
def _sift_up(hf: np.ndarray, hd: np.ndarray, hu: np.ndarray, size: int, pos: int) -> None:
    """``heapq._siftup``: the smaller child moved up until a leaf, then the item sifted down."""
    start = pos
    f, d, u = hf[pos], hd[pos], hu[pos]
    child = 2 * pos + 1
    while child < size:
        right = child + 1
        if right < size and not _before(
            hf[child], hd[child], hu[child], hf[right], hd[right], hu[right]
        ):
            child = right
        hf[pos], hd[pos], hu[pos] = hf[child], hd[child], hu[child]
        pos = child
        child = 2 * pos + 1
    hf[pos], hd[pos], hu[pos] = f, d, u
    _sift_down(hf, hd, hu, start, pos)


@njit(cache=True, nogil=True)
def grid_search(
    free: np.ndarray,
    cost: np.ndarray,
    offsets: np.ndarray,
    lengths: np.ndarray,
    corners: np.ndarray,
    source: int,
    target: int,
    width: int,
    hypot: np.ndarray,
    resolution: float,
) -> tuple[np.ndarray, np.ndarray]:
    """``Planner._search``: Dijkstra from padded cell ``source`` over the 8-connected grid, A*
    towards ``target`` when it is >= 0 (heuristic ``resolution * hypot[|dr|, |dc|]``, the
    table of Python's ``math.hypot`` of the cell offsets), its heap kept as ``heapq`` keeps
    it (the same pushes, pops and ties), so the same costs and predecessors. ``free`` and
    ``cost`` are the padded flat cells, ``offsets``, ``lengths`` (m) and ``corners`` (the two
    offsets a diagonal must not cut through, 0 for a straight move) the moves. Returns the
    cost of every padded cell (inf where unreached) and its predecessor (-1 for none)."""
    n = free.shape[0]
    dist = np.full(n, np.inf)
    parent = np.full(n, -1, dtype=np.int64)
    done = np.zeros(n, dtype=np.bool_)
    dist[source] = 0.0
    tr = target // width if target >= 0 else 0
    tc = target % width if target >= 0 else 0
    capacity = 1024
    hf = np.empty(capacity)
    hd = np.empty(capacity)
    hu = np.empty(capacity, dtype=np.int64)
    h0 = 0.0
    if target >= 0:
        h0 = resolution * hypot[abs(source // width - tr), abs(source % width - tc)]
    hf[0], hd[0], hu[0] = h0, 0.0, source
    size = 1
    while size > 0:
        # heapq.heappop
        size -= 1
        f, d, u = hf[size], hd[size], hu[size]
        if size > 0:
            f, hf[0] = hf[0], f
            d, hd[0] = hd[0], d
            u, hu[0] = hu[0], u
            _sift_up(hf, hd, hu, size, 0)
        if done[u]:
            continue
        done[u] = True
        if u == target:
            break
        cu = cost[u]
        for k in range(offsets.shape[0]):
            v = u + offsets[k]
            if not free[v] or done[v]:
                continue
            if corners[k, 0] != 0 and not (free[u + corners[k, 0]] and free[u + corners[k, 1]]):
                continue
            nd = d + lengths[k] * 0.5 * (cu + cost[v])
            if nd < dist[v]:
                dist[v] = nd
                parent[v] = u
                h = 0.0
                if target >= 0:
                    h = resolution * hypot[abs(v // width - tr), abs(v % width - tc)]
                # heapq.heappush
                if size == capacity:
                    capacity *= 2
                    hf2 = np.empty(capacity)
                    hd2 = np.empty(capacity)
                    hu2 = np.empty(capacity, dtype=np.int64)
                    hf2[:size], hd2[:size], hu2[:size] = hf[:size], hd[:size], hu[:size]
                    hf, hd, hu = hf2, hd2, hu2
                hf[size], hd[size], hu[size] = nd + h, nd, v
                size += 1
                _sift_down(hf, hd, hu, 0, size - 1)
    return dist, parent
