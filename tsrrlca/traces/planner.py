"""Path planning on a map's free space: an inflated occupancy grid, a clearance cost, A*/Dijkstra
and path smoothing.

The demonstrator (:mod:`tsrrlca.traces.demonstrator`) plans where a person would drive: through
the middle of doors and corridors, away from walls in rooms, without touching anything. This
module does the geometric part:

1. :class:`OccupancyGrid` samples the map at ``resolution`` metres. A cell is *free* when its
   centre lies in a labelled region, outside every obstacle, and at least ``inflation`` metres
   from every wall and obstacle edge (the robot's radius plus a margin).
2. Each free cell costs ``1 + clearance_weight * ((preferred - c) / (preferred - inflation))^2``
   per metre travelled, where ``c`` is its clearance (0 beyond ``preferred``): a path pays to pass
   close to walls, so through a door or a corridor the cheapest line is the middle.
3. :meth:`Planner.plan` runs A* (Euclidean heuristic, admissible because every cost factor is
   at least 1) on the 8-connected grid; :meth:`Planner.cost_to_go` runs Dijkstra from a goal and
   keeps the predecessor field, so a path from *any* start to that goal is a pointer walk.
4. :func:`smooth_path` turns the grid staircase into a smooth curve (an elastic smoothing that
   keeps every point at least ``min_clearance`` from the walls), resampled at even spacing.

All coordinates are metres in the map frame.
"""

from __future__ import annotations

import hashlib
import heapq
import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import lru_cache

import numpy as np

from tsrrlca.errors import TsrrlcaError
from tsrrlca.sim.maps import ROBOT_RADIUS, Map


class PlanningError(TsrrlcaError):
    """No collision-free path exists between the requested points."""


@dataclass(frozen=True)
class PlannerConfig:
    """How the grid is built and what a path pays for.

    Attributes:
        resolution: grid cell size (m).
        inflation: minimum clearance (m) of a free cell's centre: robot radius plus a margin.
        preferred_clearance: clearance (m) beyond which a cell costs nothing extra.
        clearance_weight: how much the cost per metre grows next to walls (dimensionless).
        smooth_clearance: minimum clearance (m) smoothing may not go below.
        spacing: distance (m) between consecutive points of a returned path.
    """

    resolution: float = 0.05
    inflation: float = ROBOT_RADIUS + 0.10
    preferred_clearance: float = 1.0
    clearance_weight: float = 4.0
    smooth_clearance: float = ROBOT_RADIUS + 0.08
    spacing: float = 0.05

    def __post_init__(self) -> None:
        if not 0.0 < self.resolution <= 0.5:
            raise ValueError(
                f"PlannerConfig.resolution: expected 0 < r <= 0.5 m, got {self.resolution}"
            )
        if not 0.0 <= self.inflation < self.preferred_clearance:
            raise ValueError(
                "PlannerConfig: expected 0 <= inflation < preferred_clearance, got "
                f"{self.inflation} and {self.preferred_clearance}"
            )
        if self.clearance_weight < 0.0 or self.spacing <= 0.0:
            raise ValueError(
                "PlannerConfig: expected clearance_weight >= 0 and spacing > 0, got "
                f"{self.clearance_weight} and {self.spacing}"
            )


def map_clearance(map_: Map, points: np.ndarray, chunk: int = 2048) -> np.ndarray:
    """:meth:`Map.clearance` for many points, in chunks that keep memory small; ``(P,)`` m."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    out = np.empty(len(points))
    for lo in range(0, len(points), chunk):
        out[lo : lo + chunk] = map_.clearance(points[lo : lo + chunk])
    return out


def free_space_mask(map_: Map, points: np.ndarray) -> np.ndarray:
    """True for points ``(P, 2)`` inside some labelled region and outside every obstacle."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    inside = np.zeros(len(points), dtype=bool)
    for region in map_.regions:
        inside |= region.contains(points)
    for obstacle in map_.obstacles:
        inside &= ~obstacle.contains(points)
    return inside


#: Clearance grids already computed in this process, by :func:`_geometry_key`; a few maps'.
_CLEARANCES: dict[str, np.ndarray] = {}
_CLEARANCES_KEPT = 8


def _geometry_key(map_: Map, resolution: float) -> str:
    """A digest of everything :func:`cell_clearance` reads: the map's size, the segments that
    stop the robot, the regions' and obstacles' polygons, and the resolution."""
    digest = hashlib.sha256()
    digest.update(np.array([map_.width, map_.height, resolution], dtype=float).tobytes())
    for array in (map_.segments, *(r.polygon for r in map_.regions)):
        digest.update(np.ascontiguousarray(array, dtype=float).tobytes() + b"|")
    digest.update(b"obstacles")
    for obstacle in map_.obstacles:
        digest.update(np.ascontiguousarray(obstacle.polygon, dtype=float).tobytes() + b"|")
    return digest.hexdigest()


def cell_clearance(map_: Map, resolution: float) -> np.ndarray:
    """``(rows, cols)`` clearance (m) of the centre of every grid cell of ``resolution`` metres;
    0 for centres outside every region or inside an obstacle.

    Computed once per map geometry and process (a learning run, its evaluations and the next
    run on the same map share it); the array returned is read-only."""
    key = _geometry_key(map_, resolution)
    grid = _CLEARANCES.get(key)
    if grid is None:
        grid = _cell_clearance(map_, resolution)
        grid.flags.writeable = False
        if len(_CLEARANCES) >= _CLEARANCES_KEPT:
            _CLEARANCES.pop(next(iter(_CLEARANCES)))
        _CLEARANCES[key] = grid
    return grid


def _cell_clearance(map_: Map, resolution: float) -> np.ndarray:
    rows = math.ceil(map_.height / resolution)
    cols = math.ceil(map_.width / resolution)
    xx, yy = np.meshgrid((np.arange(cols) + 0.5) * resolution, (np.arange(rows) + 0.5) * resolution)
    centres = np.stack([xx.ravel(), yy.ravel()], axis=1)
    inside = free_space_mask(map_, centres)
    clearance = np.zeros(len(centres))
    clearance[inside] = map_clearance(map_, centres[inside])
    return clearance.reshape(rows, cols)


def _components(free: np.ndarray) -> np.ndarray:
    """8-connected components of ``free`` cells, labelled 1..K (0 for blocked cells)."""
    import cv2

    _, labels = cv2.connectedComponents(free.astype(np.uint8), connectivity=8)
    return labels


class OccupancyGrid:
    """The map sampled on a regular grid: free cells, their clearance and their cost factor.

    Cell ``(row, col)`` has its centre at ``((col + 0.5) * res, (row + 0.5) * res)``. Internally
    the grid carries a one-cell blocked border so that searches need no bounds checks.
    """

    def __init__(
        self,
        map_: Map,
        config: PlannerConfig | None = None,
        *,
        clearance: np.ndarray | None = None,
    ) -> None:
        self.map = map_
        self.config = config = config or PlannerConfig()
        res = config.resolution
        self.rows = math.ceil(map_.height / res)
        self.cols = math.ceil(map_.width / res)
        if clearance is None:
            clearance = cell_clearance(map_, res)
        if clearance.shape != (self.rows, self.cols):
            raise ValueError(
                f"OccupancyGrid: clearance shape {clearance.shape} does not match the "
                f"{self.rows} x {self.cols} grid"
            )
        #: ``(rows, cols)`` clearance of each cell centre (m); 0 outside the free space.
        self.clearance = clearance
        #: ``(rows, cols)`` True where the robot's centre may be.
        self.free = self.clearance >= config.inflation
        span = config.preferred_clearance - config.inflation
        deficit = np.clip((config.preferred_clearance - self.clearance) / span, 0.0, None)
        #: ``(rows, cols)`` cost per metre (>= 1) of travelling through each free cell.
        self.cost = 1.0 + config.clearance_weight * deficit**2
        #: ``(rows, cols)`` connected component of each free cell (8-connected), 0 if blocked.
        self.component = _components(self.free)
        self._corners: np.ndarray | None = None  # made on the first clearance_at
        self._bounds: tuple[np.ndarray, np.ndarray] | None = None  # the last call's clip bounds

    def clearance_at(self, points: np.ndarray) -> np.ndarray:
        """Clearance (m) at points ``(P, 2)`` interpolated bilinearly between cell centres; it
        differs from the exact clearance by at most ``resolution / sqrt(2)`` (clearance changes
        by at most 1 m per m)."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        return self.clearance_of(np.ascontiguousarray(p.T))

    def clearance_of(self, xy: np.ndarray) -> np.ndarray:
        """:meth:`clearance_at` of points given as ``(2, P)`` rows of x and y (m): the same
        numbers, in fewer array operations (each on both rows at once)."""
        corners = self.corner_table()
        n = xy.shape[1]
        if self._bounds is None or self._bounds[0].shape[1] != n:
            top_right = np.empty((2, n))
            top_right[0], top_right[1] = self.cols - 1.0, self.rows - 1.0
            last = np.empty((2, n), dtype=np.intp)
            last[0], last[1] = self.cols - 2, self.rows - 2
            self._bounds = (top_right, last)
        top_right, last = self._bounds
        # fractional cell coordinates clipped to the grid (np.minimum of np.maximum is np.clip
        # value for value), the cell below and left of the point, the fractions
        f = np.minimum(np.maximum(xy / self.config.resolution - 0.5, 0.0), top_right)
        cell = np.minimum(np.floor(f).astype(np.intp), last)
        t = f - cell
        u = 1.0 - t
        g = corners.take(cell[1] * self.cols + cell[0], axis=1)  # (4, P)
        top = g[0] * u[0] + g[1] * t[0]
        bottom = g[2] * u[0] + g[3] * t[0]
        return top * u[1] + bottom * t[1]

    def corner_table(self) -> np.ndarray:
        """``(4, rows * cols)`` the clearance at the centres ``(r, c)``, ``(r, c + 1)``,
        ``(r + 1, c)``, ``(r + 1, c + 1)`` of each cell ``(r, c)`` (edge-padded), for
        :meth:`clearance_of` (made once, on the first call)."""
        if self._corners is None:
            g = np.pad(self.clearance, ((0, 1), (0, 1)), mode="edge")
            table = np.stack([g[:-1, :-1], g[:-1, 1:], g[1:, :-1], g[1:, 1:]])
            self._corners = np.ascontiguousarray(table.reshape(4, self.rows * self.cols))
        return self._corners

    def connected(self, a: np.ndarray, b: np.ndarray) -> bool:
        """True if the free cells nearest to ``a`` and ``b`` are in one connected component."""
        ca, cb = self.nearest_free_cell(a), self.nearest_free_cell(b)
        return bool(self.component[ca] == self.component[cb] != 0)

    # -- coordinates -------------------------------------------------------------------------

    def cell_of(self, xy: np.ndarray) -> tuple[int, int]:
        """The ``(row, col)`` of the cell holding point ``xy`` (clipped to the grid)."""
        res = self.config.resolution
        col = int(np.clip(math.floor(float(xy[0]) / res), 0, self.cols - 1))
        row = int(np.clip(math.floor(float(xy[1]) / res), 0, self.rows - 1))
        return row, col

    def centre_of(self, cells: np.ndarray) -> np.ndarray:
        """Centres ``(K, 2)`` (m) of cells given as ``(K, 2)`` ``(row, col)``."""
        cells = np.asarray(cells).reshape(-1, 2)
        res = self.config.resolution
        return np.stack([(cells[:, 1] + 0.5) * res, (cells[:, 0] + 0.5) * res], axis=1)

    def nearest_free_cell(self, xy: np.ndarray) -> tuple[int, int]:
        """The free cell whose centre is nearest to ``xy`` and reachable in a straight line of
        free space from it where possible; raises PlanningError if the grid has no free cell."""
        row, col = self.cell_of(xy)
        if self.free[row, col]:
            return row, col
        rows, cols = np.nonzero(self.free)
        if len(rows) == 0:
            raise PlanningError(f"map {self.map.name!r}: no free space for a robot of this size")
        centres = self.centre_of(np.stack([rows, cols], axis=1))
        d = np.hypot(centres[:, 0] - float(xy[0]), centres[:, 1] - float(xy[1]))
        k = int(np.argmin(d))
        return int(rows[k]), int(cols[k])


_NEIGHBOURS = (
    (0, 1, 1.0),
    (0, -1, 1.0),
    (1, 0, 1.0),
    (-1, 0, 1.0),
    (1, 1, math.sqrt(2.0)),
    (1, -1, math.sqrt(2.0)),
    (-1, 1, math.sqrt(2.0)),
    (-1, -1, math.sqrt(2.0)),
)


@dataclass
class CostToGo:
    """Dijkstra's result from one goal cell: cost (m-equivalent) and next cell towards the goal."""

    goal: np.ndarray  # (2,) the goal point (m)
    goal_cell: tuple[int, int]
    cost: np.ndarray  # (rows, cols), inf where unreachable
    next_cell: np.ndarray  # (rows, cols) flat index of the next cell (padded grid), -1 if none
    width: int = field(repr=False, default=0)  # padded grid width


class Planner:
    """A* and Dijkstra on an :class:`OccupancyGrid`, returning smoothed paths."""

    def __init__(self, where: Map | OccupancyGrid, config: PlannerConfig | None = None) -> None:
        """Plans on ``where``: a map, sampled on a grid with ``config`` (default
        :class:`PlannerConfig`), or a grid already made (with its own config)."""
        if isinstance(where, OccupancyGrid):
            self.grid = where
        else:
            self.grid = OccupancyGrid(where, config)
        self.config = config = self.grid.config
        g = self.grid
        # Padded flat arrays: a blocked border lets the search skip bounds checks.
        self._width = g.cols + 2
        free = np.zeros((g.rows + 2, g.cols + 2), dtype=bool)
        free[1:-1, 1:-1] = g.free
        cost = np.ones((g.rows + 2, g.cols + 2))
        cost[1:-1, 1:-1] = g.cost
        self._free = free.ravel().tolist()
        self._cost = cost.ravel().tolist()
        w = self._width
        res = config.resolution
        # (offset, step length m, the two orthogonal offsets a diagonal must not cut through)
        self._moves = []
        for dr, dc, length in _NEIGHBOURS:
            corner = (dr * w, dc) if dr and dc else None
            self._moves.append((dr * w + dc, length * res, corner))
        self._fields: dict[tuple[float, float], CostToGo] = {}
        self._graph = None  # the grid as a sparse graph, made on the first cost_to_go
        self._arrays: tuple[np.ndarray, ...] | None = None  # for search, made on its first call

    @property
    def map(self) -> Map:
        return self.grid.map

    def reweighted(self, clearance_weight: float) -> Planner:
        """The same grid with another clearance weight (the clearances are not recomputed)."""
        config = replace(self.config, clearance_weight=clearance_weight)
        return Planner(OccupancyGrid(self.map, config, clearance=self.grid.clearance))

    def _flat(self, cell: tuple[int, int]) -> int:
        return (cell[0] + 1) * self._width + (cell[1] + 1)

    def _unflat(self, index: int) -> tuple[int, int]:
        return index // self._width - 1, index % self._width - 1

    def search(self, source: int, target: int | None) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`_search` compiled (:func:`tsrrlca.traces.planner_kernels.grid_search`): the
        same costs and predecessors, as arrays, in a few milliseconds instead of some 100."""
        from tsrrlca.traces import planner_kernels  # here: importing the planner loads no numba

        if self._arrays is None:
            self._arrays = self._search_arrays()
        free, cost, offsets, lengths, corners = self._arrays
        hypot = _offset_hypot(len(self._free) // self._width, self._width)
        return planner_kernels.grid_search(
            free,
            cost,
            offsets,
            lengths,
            corners,
            int(source),
            -1 if target is None else int(target),
            self._width,
            hypot,
            float(self.config.resolution),
        )

    def _search_arrays(self) -> tuple[np.ndarray, ...]:
        """The padded cells and the moves of :meth:`_search` as arrays for the compiled search."""
        offsets = np.array([off for off, _, _ in self._moves], dtype=np.int64)
        lengths = np.array([length for _, length, _ in self._moves], dtype=float)
        corners = np.array(
            [corner if corner is not None else (0, 0) for _, _, corner in self._moves],
            dtype=np.int64,
        )
        free = np.array(self._free, dtype=np.bool_)
        return free, np.array(self._cost, dtype=float), offsets, lengths, corners

    def _search(self, source: int, target: int | None) -> tuple[list[float], list[int]]:
        """Dijkstra from ``source`` (A* towards ``target`` when given). Returns the cost and the
        predecessor of every padded cell (predecessor -1 for unreached cells). The reference
        of :meth:`search`, which the planner uses."""
        free, cost, moves, w = self._free, self._cost, self._moves, self._width
        n = len(free)
        dist = [math.inf] * n
        parent = [-1] * n
        dist[source] = 0.0
        res = self.config.resolution
        if target is not None:
            tr, tc = divmod(target, w)

            def h(i: int) -> float:
                r, c = divmod(i, w)
                return res * math.hypot(r - tr, c - tc)
        else:

            def h(i: int) -> float:
                return 0.0

        heap = [(h(source), 0.0, source)]
        done = [False] * n
        while heap:
            _, d, u = heapq.heappop(heap)
            if done[u]:
                continue
            done[u] = True
            if u == target:
                break
            cu = cost[u]
            for off, length, corner in moves:
                v = u + off
                if not free[v] or done[v]:
                    continue
                if corner is not None and not (free[u + corner[0]] and free[u + corner[1]]):
                    continue
                nd = d + length * 0.5 * (cu + cost[v])
                if nd < dist[v]:
                    dist[v] = nd
                    parent[v] = u
                    heapq.heappush(heap, (nd + h(v), nd, v))
        return dist, parent

    def _dijkstra_from(self, source: int) -> tuple[np.ndarray, np.ndarray]:
        """Dijkstra from padded cell ``source`` over the whole grid, the same moves and costs
        as :meth:`_search`, in compiled code (scipy's csgraph): the cost of every padded cell
        (inf where unreached) and its predecessor towards ``source`` (-1 for none)."""
        from scipy.sparse.csgraph import dijkstra

        if self._graph is None:
            self._graph = self._sparse_graph()
        dist, parent = dijkstra(
            self._graph, directed=True, indices=source, return_predecessors=True
        )
        parent = parent.astype(np.int64)
        parent[parent < 0] = -1
        return dist, parent

    def _sparse_graph(self):  # -> scipy.sparse.csr_array
        """The 8-connected moves between free cells as a sparse matrix of step costs."""
        from scipy.sparse import csr_array

        free = np.asarray(self._free, dtype=bool)
        cost = np.asarray(self._cost, dtype=float)
        n = len(free)
        u_all = np.flatnonzero(free)
        rows, cols, weights = [], [], []
        for off, length, corner in self._moves:
            v = u_all + off
            ok = free[v]
            if corner is not None:
                ok &= free[u_all + corner[0]] & free[u_all + corner[1]]
            u, v = u_all[ok], v[ok]
            rows.append(u)
            cols.append(v)
            weights.append(length * 0.5 * (cost[u] + cost[v]))
        return csr_array(
            (np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
        )

    def _endpoint_cell(self, xy: np.ndarray, what: str) -> tuple[int, int]:
        try:
            return self.grid.nearest_free_cell(xy)
        except PlanningError as exc:
            raise PlanningError(f"{what} ({xy[0]:.2f}, {xy[1]:.2f}): {exc}") from None

    def grid_path(self, start: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """The cheapest 8-connected cell path from ``start`` to ``goal`` as ``(K, 2)`` cell
        centres (m), without smoothing. Raises PlanningError when the goal is unreachable."""
        start = np.asarray(start, dtype=float)
        goal = np.asarray(goal, dtype=float)
        s = self._flat(self._endpoint_cell(start, "start"))
        t = self._flat(self._endpoint_cell(goal, "goal"))
        _, parent = self.search(s, t)
        if s != t and parent[t] < 0:
            raise PlanningError(
                f"map {self.map.name!r}: no collision-free path from ({start[0]:.2f}, "
                f"{start[1]:.2f}) to ({goal[0]:.2f}, {goal[1]:.2f})"
            )
        chain = [t]
        while chain[-1] != s:
            chain.append(parent[chain[-1]])
        chain.reverse()
        return self.grid.centre_of(np.array([self._unflat(i) for i in chain]))

    def plan(self, start: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """A smoothed collision-free path ``(K, 2)`` from ``start`` to ``goal`` (m), evenly
        spaced by ``config.spacing``, beginning exactly at ``start`` and ending at ``goal``."""
        cells = self.grid_path(start, goal)
        return self._finish(np.asarray(start, dtype=float), cells, np.asarray(goal, dtype=float))

    def cost_to_go(self, goal: np.ndarray) -> CostToGo:
        """Dijkstra from ``goal`` over the whole grid (cached per goal point)."""
        key = (round(float(goal[0]), 4), round(float(goal[1]), 4))
        cached = self._fields.get(key)
        if cached is not None:
            return cached
        g = self.grid
        goal = np.asarray(goal, dtype=float)
        t_cell = self._endpoint_cell(goal, "goal")
        dist, parent = self._dijkstra_from(self._flat(t_cell))
        cost = dist.reshape(g.rows + 2, g.cols + 2)[1:-1, 1:-1].copy()
        nxt = parent.reshape(g.rows + 2, g.cols + 2)[1:-1, 1:-1].copy()
        field_ = CostToGo(goal=goal, goal_cell=t_cell, cost=cost, next_cell=nxt, width=self._width)
        if len(self._fields) >= 32:
            self._fields.pop(next(iter(self._fields)))
        self._fields[key] = field_
        return field_

    def path_to(self, start: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """Like :meth:`plan` but read from the cached :meth:`cost_to_go` field of ``goal``: fast
        when many starts share a goal (the automatic teacher)."""
        start = np.asarray(start, dtype=float)
        field_ = self.cost_to_go(goal)
        cell = self._endpoint_cell(start, "start")
        if not math.isfinite(field_.cost[cell]):
            raise PlanningError(
                f"map {self.map.name!r}: goal ({field_.goal[0]:.2f}, {field_.goal[1]:.2f}) is not "
                f"reachable from ({start[0]:.2f}, {start[1]:.2f})"
            )
        chain = [cell]
        while chain[-1] != field_.goal_cell:
            nxt = int(field_.next_cell[chain[-1]])
            chain.append(self._unflat(nxt))
        return self._finish(start, self.grid.centre_of(np.array(chain)), field_.goal)

    def _finish(self, start: np.ndarray, cells: np.ndarray, goal: np.ndarray) -> np.ndarray:
        raw = np.vstack([start, cells, goal])
        return smooth_path(raw, self.map, self.config, grid=self.grid)


@lru_cache(maxsize=8)
def _offset_hypot(rows: int, cols: int) -> np.ndarray:
    """``(rows, cols)`` Python's ``math.hypot(r, c)`` of every cell offset: the A* heuristic's
    distances as :meth:`Planner._search` computes them (``math.hypot`` may differ from the C
    library's in the last bit, and a tie in the heap then breaks otherwise)."""
    return np.array(
        [[math.hypot(r, c) for c in range(cols)] for r in range(rows)], dtype=float
    ).reshape(rows, cols)


def resample_path(path: np.ndarray, spacing: float) -> np.ndarray:
    """Points ``(K, 2)`` at even arc-length ``spacing`` (m) along a polyline, ends included."""
    path = np.asarray(path, dtype=float).reshape(-1, 2)
    keep = np.ones(len(path), dtype=bool)
    keep[1:] = np.hypot(*np.diff(path, axis=0).T) > 1e-9
    path = path[keep]
    if len(path) < 2:
        return path.copy()
    s = arc_length(path)
    count = max(2, math.ceil(s[-1] / spacing) + 1)
    t = np.linspace(0.0, s[-1], count)
    return np.stack([np.interp(t, s, path[:, 0]), np.interp(t, s, path[:, 1])], axis=1)


def arc_length(path: np.ndarray) -> np.ndarray:
    """Cumulative arc length ``(K,)`` (m) of a polyline ``(K, 2)``, starting at 0."""
    path = np.asarray(path, dtype=float).reshape(-1, 2)
    return np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path, axis=0).T))])


def smooth_path(
    path: np.ndarray,
    map_: Map,
    config: PlannerConfig | None = None,
    iterations: int = 120,
    data_weight: float = 0.08,
    smooth_weight: float = 0.4,
    *,
    grid: OccupancyGrid | None = None,
) -> np.ndarray:
    """An elastic smoothing of a polyline that never moves a point closer to the walls than
    ``config.smooth_clearance`` (points already closer, such as a start by a wall, stay put).

    Each iteration moves every interior point by ``data_weight * (original - p) +
    smooth_weight * (previous + next - 2 p)``; a move that would bring the point below the
    clearance floor is undone. The ends are fixed. The result is resampled at
    ``config.spacing``. With ``grid``, clearance is interpolated from it and the floor raised by
    the interpolation's error bound; otherwise it is computed exactly from the map.
    """
    config = config or PlannerConfig()
    original = resample_path(path, 0.1)
    if len(original) <= 2:
        return resample_path(original, config.spacing)
    if grid is None:
        smoothed = elastic_smoothing(
            original,
            lambda xy: map_clearance(map_, xy.T),
            config.smooth_clearance,
            iterations,
            data_weight,
            smooth_weight,
        )
    else:
        from tsrrlca.traces import planner_kernels  # here: importing the planner loads no numba

        smoothed = planner_kernels.smooth_on_grid(
            np.ascontiguousarray(original.T),
            grid.corner_table(),
            grid.rows,
            grid.cols,
            float(grid.config.resolution),
            grid_smoothing_floor(config, grid),
            int(iterations),
            float(data_weight),
            float(smooth_weight),
        ).T
    return resample_path(smoothed, config.spacing)


def grid_smoothing_floor(config: PlannerConfig, grid: OccupancyGrid) -> float:
    """The clearance floor (m) of :func:`smooth_path` on ``grid``: ``config.smooth_clearance``
    raised by the bilinear interpolation's error bound."""
    return config.smooth_clearance + grid.config.resolution / math.sqrt(2.0)


def elastic_smoothing(
    original: np.ndarray,
    clearance: Callable[[np.ndarray], np.ndarray],
    floor: float,
    iterations: int,
    data_weight: float,
    smooth_weight: float,
) -> np.ndarray:
    """The loop of :func:`smooth_path` in numpy: ``original`` ``(K, 2)`` smoothed (the ends
    fixed), ``clearance`` of ``(2, P)`` rows of x and y. Returns ``(K, 2)``. On a grid
    :func:`smooth_path` runs the compiled copy (:mod:`tsrrlca.traces.planner_kernels`), which
    gives the same numbers."""
    # The points as rows of x and y; the ends never move, so only the interior is updated
    # (the same arithmetic, point for point, as updating all and keeping the ends).
    p = np.ascontiguousarray(original.T)
    inner, before, after = p[:, 1:-1], p[:, :-2], p[:, 2:]
    goal = original.T[:, 1:-1]
    clear = clearance(inner)
    for _ in range(iterations):
        candidate = inner + (
            data_weight * (goal - inner) + smooth_weight * (before + after - 2.0 * inner)
        )
        c = clearance(candidate)
        ok = (c >= floor) | (c >= clear)
        np.copyto(inner, candidate, where=ok)
        np.copyto(clear, c, where=ok)
    return p.T
