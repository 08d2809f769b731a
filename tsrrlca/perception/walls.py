"""Walls: straight runs of laser points found by a Hough transform and fitted by least squares.

The steps, on the laser points that met something (max-range readings carry no surface):

1. A Hough transform (``cv2.HoughLinesPointSet``'s, compiled in
   :mod:`tsrrlca.perception.wall_kernels`) votes the points into a ``(rho, theta)``
   accumulator (``hough_rho_step`` m by ``hough_theta_step_deg``) and returns candidate lines
   by votes.
2. Candidates are taken greedily: the points not yet claimed by a wall that lie within
   ``hough_band`` of the candidate seed an orthogonal (total) least-squares line fit; the points
   within ``inlier_tolerance`` of the fitted line are its inliers, and the line is fitted again
   on them.
3. The inliers are split where consecutive points along the line are more than
   ``wall_split_gap`` apart with a beam between them that saw something else (a door in the wall,
   an obstacle in front of it), or more than ``wall_split_gap_always`` apart in any case.
4. Each piece with at least ``wall_min_points`` points is fitted once more (an unsplit line
   keeps its fit); a piece at least ``wall_min_length`` long is a wall, and its points are
   claimed. Up to ``hough_rounds`` transforms run, each over the points still unclaimed.

The wall landmark ``(DL, thetaL, A, w)``: ``A`` is the visible length, the extent of its points
projected on the fitted line; ``DL`` and ``thetaL`` are the distance and bearing of the wall's
**nearest point** to the robot (the foot of the perpendicular from the robot when it falls on the
visible part, else the nearer end).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from tsrrlca.perception.config import DEFAULT_CONFIG, PerceptionConfig
from tsrrlca.perception.marks import landmark
from tsrrlca.perception.readings import LaserReadings, laser_readings
from tsrrlca.sim.sensors import Scan
from tsrrlca.vocabulary import Landmark, LandmarkKind


@dataclass(frozen=True)
class WallSegment:
    """A fitted wall in the robot frame (m).

    Attributes:
        start: ``(2,)`` the end seen first when scanning right to left.
        end: ``(2,)`` the other end.
        indices: ``(K,)`` indices of its points in the :class:`LaserReadings`, ascending.
    """

    start: np.ndarray
    end: np.ndarray
    indices: np.ndarray
    length: float = field(init=False)
    """Visible length (m)."""
    direction: np.ndarray = field(init=False)
    """``(2,)`` unit vector from ``start`` to ``end``."""
    coords: tuple[float, float, float, float, float, float] = field(
        init=False, repr=False, compare=False
    )
    """``(x1, y1, x2, y2, ux, uy)``: start, end and direction as Python numbers, for the
    per-wall arithmetic of the detectors (a handful of walls, where numpy costs more than it
    saves)."""

    def __post_init__(self) -> None:
        (x1, y1), (x2, y2) = self.start.tolist(), self.end.tolist()
        dx, dy = x2 - x1, y2 - y1
        length = math.hypot(dx, dy)
        scale = max(length, 1e-12)
        object.__setattr__(self, "length", length)
        object.__setattr__(self, "direction", np.array([dx / scale, dy / scale]))
        object.__setattr__(self, "coords", (x1, y1, x2, y2, dx / scale, dy / scale))

    @property
    def direction_deg(self) -> float:
        """Direction of the wall line (deg) in [0, 180): a line has no sense."""
        return math.degrees(math.atan2(self.direction[1], self.direction[0])) % 180.0

    def nearest_point(self, origin: np.ndarray | None = None) -> np.ndarray:
        """``(2,)`` the point of the segment nearest to ``origin`` (default: the robot)."""
        ox, oy = (0.0, 0.0) if origin is None else np.asarray(origin, dtype=float).tolist()
        return np.array(self._nearest(ox, oy))

    def _nearest(self, ox: float, oy: float) -> tuple[float, float]:
        x1, y1, x2, y2, _, _ = self.coords
        dx, dy = x2 - x1, y2 - y1
        t = ((ox - x1) * dx + (oy - y1) * dy) / max(dx * dx + dy * dy, 1e-12)
        t = min(max(t, 0.0), 1.0)
        return x1 + t * dx, y1 + t * dy

    def distance_to(self, point: np.ndarray) -> float:
        """Distance (m) from ``point`` to the segment."""
        px, py = np.asarray(point, dtype=float).tolist()
        nx, ny = self._nearest(px, py)
        return math.hypot(nx - px, ny - py)

    def landmark(self) -> Landmark:
        """The ``w`` landmark: nearest point's distance and bearing, visible length."""
        x, y = self._nearest(0.0, 0.0)
        return landmark(
            math.hypot(x, y), math.degrees(math.atan2(y, x)), self.length, LandmarkKind.WALL
        )


def fit_line(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Orthogonal least-squares line through ``(K, 2)`` points (K >= 2).

    Returns:
        ``centroid, direction``: a point of the line and its unit direction, each ``(2,)``.
        The direction minimises the sum of squared perpendicular distances.
    """
    centroid = points.sum(axis=0) / len(points)
    d = points - centroid
    (sxx, sxy), (_, syy) = (d.T @ d).tolist()
    angle = 0.5 * math.atan2(2.0 * sxy, sxx - syy)
    return centroid, np.array([math.cos(angle), math.sin(angle)])


def moments(points: np.ndarray) -> np.ndarray:
    """``(B, 6)`` per-point moments ``1, x, y, x^2, xy, y^2`` of ``(B, 2)`` points (m, m^2).

    The sum of the rows of a set of points is all :func:`fit_moments` needs, so the fit of any
    subset is one product of a 0/1 weight vector with this matrix.
    """
    x, y = points[:, 0], points[:, 1]
    return np.stack([np.ones_like(x), x, y, x * x, x * y, y * y], axis=1)


def fit_moments(sums: np.ndarray | list[float]) -> tuple[float, float, float, float]:
    """The line of :func:`fit_line` from the summed :func:`moments` of its points (count >= 2).

    Returns:
        ``cx, cy, ux, uy``: the centroid (m) and the unit direction.
    """
    n, sx, sy, sxx, sxy, syy = sums
    cx, cy = sx / n, sy / n
    angle = 0.5 * math.atan2(2.0 * (sxy - cx * sy), (sxx - cx * sx) - (syy - cy * sy))
    return cx, cy, math.cos(angle), math.sin(angle)


def split_at_gaps(
    points: np.ndarray, indices: np.ndarray, direction: np.ndarray, config: PerceptionConfig
) -> list[np.ndarray]:
    """``indices`` (ascending) cut where consecutive points along ``direction`` leave a gap."""
    if len(indices) < 2:
        return [indices]
    cut = _cuts(points[indices] @ direction, indices, config)
    if not cut.any():
        return [indices]
    return np.split(indices, np.flatnonzero(cut) + 1)


def _cuts(t: np.ndarray, indices: np.ndarray, config: PerceptionConfig) -> np.ndarray:
    """``(K - 1,)`` True between consecutive points (coordinates ``t`` along the wall, beam
    ``indices`` ascending) where the wall is cut: a gap over ``wall_split_gap`` with a beam
    skipped, or over ``wall_split_gap_always``."""
    gap = np.abs(t[1:] - t[:-1])
    wide = gap > config.wall_split_gap
    if not wide.any():
        return wide
    skipped = (indices[1:] - indices[:-1]) > 1
    return (wide & skipped) | (gap > config.wall_split_gap_always)


def _hough(points: np.ndarray, config: PerceptionConfig, max_rho: float) -> np.ndarray:
    """``(L, 3)`` candidate lines ``votes, rho, theta`` by decreasing votes (OpenCV 5 shape)."""
    import cv2  # here, not at the top: importing perception (tsrrlca --help) need not load it

    lines = cv2.HoughLinesPointSet(
        points.astype(np.float32).reshape(-1, 1, 2),
        config.hough_candidates,
        config.wall_min_points,
        -max_rho,
        max_rho,
        config.hough_rho_step,
        0.0,
        math.pi,
        config.hough_theta_step_rad,
    )
    return np.zeros((0, 3)) if lines is None else np.asarray(lines, dtype=float).reshape(-1, 3)


def _inliers(
    homogeneous: np.ndarray, live: np.ndarray, line: tuple[float, float, float, float], tol: float
) -> np.ndarray:
    """``(B,)`` 1.0 for the unclaimed points (``live`` 1.0) within ``tol`` (m) of ``line``
    (cx, cy, ux, uy), else 0.0; ``homogeneous`` is ``(B, 3)`` rows ``x, y, 1`` (m)."""
    cx, cy, ux, uy = line
    offset = homogeneous @ np.array([uy, -ux, cy * ux - cx * uy])
    return (np.abs(offset) <= tol) * live


def _fit(own: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`fit_line` of ``(K, 2)`` points, and the points less the centroid: the same numbers
    (``np.add.reduce`` is what ``sum`` calls; the rows are summed in order)."""
    centroid = np.add.reduce(own, 0) / len(own)
    centred = own - centroid
    (sxx, sxy), (_, syy) = (centred.T @ centred).tolist()
    angle = 0.5 * math.atan2(2.0 * sxy, sxx - syy)
    return centroid, np.array([math.cos(angle), math.sin(angle)]), centred


def _spanning(
    own: np.ndarray,
    indices: np.ndarray,
    centroid: np.ndarray,
    direction: np.ndarray,
    centred: np.ndarray,
) -> WallSegment:
    """The wall of the points ``own`` (``points[indices]``; ``centred`` is ``own - centroid``)
    on the line through ``centroid`` along ``direction``, from its first point's end to its
    last's.

    The ends are ``centroid + t * direction`` at the smallest and largest coordinate ``t`` of
    the points along the line, its sense turned so that the first point comes first (turning
    it changes the sign of both factors, so the ends are the same numbers either way).
    """
    t = (centred @ direction).tolist()
    low, high = min(t), max(t)
    if t[-1] < t[0]:
        low, high = high, low
    (cx, cy), (ux, uy) = centroid.tolist(), direction.tolist()
    return _wall(cx + low * ux, cy + low * uy, cx + high * ux, cy + high * uy, indices)


def _wall(x1: float, y1: float, x2: float, y2: float, indices: np.ndarray) -> WallSegment:
    """``WallSegment(start=(x1, y1), end=(x2, y2), indices)``, its derived fields computed from
    the numbers given (as ``__post_init__`` computes them from the arrays)."""
    wall = object.__new__(WallSegment)
    dx, dy = x2 - x1, y2 - y1
    length = math.hypot(dx, dy)
    scale = max(length, 1e-12)
    ux, uy = dx / scale, dy / scale
    start, end, direction = np.array([[x1, y1], [x2, y2], [ux, uy]])  # one array, three rows
    wall.__dict__.update(  # the frozen dataclass's fields, set once as __init__ would
        start=start,
        end=end,
        indices=indices,
        length=length,
        direction=direction,
        coords=(x1, y1, x2, y2, ux, uy),
    )
    return wall


def _pieces(
    points: np.ndarray,
    seeds: np.ndarray,
    inliers: np.ndarray,
    direction: tuple[float, float],
    config: PerceptionConfig,
) -> list[WallSegment]:
    """The walls among the ``inliers`` (``(B,)`` 0/1) of the line fitted to the ``seeds``
    (``(B,)`` 0/1), whose ``direction`` the moments gave: cut at the gaps, each piece of
    ``wall_min_points`` fitted again (an uncut line keeps the seeds' fit), short ones dropped.

    The walls kept are fitted by :func:`fit_line` on exactly their points, so a wall's numbers
    do not depend on the order in which the moments were summed.
    """
    indices = inliers.nonzero()[0]
    low = config.wall_min_points
    if len(indices) < low:
        return []
    own = points.take(indices, axis=0)
    bounds = _cut_bounds((own @ np.array(direction)).tolist(), indices, config)
    if bounds is None:
        centroid, axis, _ = _fit(points.take(seeds.nonzero()[0], axis=0))
        walls = [_spanning(own, indices, centroid, axis, own - centroid)]
    else:
        walls = [
            _spanning(own[a:b], indices[a:b], *_fit(own[a:b]))
            for a, b in itertools.pairwise(bounds)
            if b - a >= low
        ]
    return [wall for wall in walls if wall.length >= config.wall_min_length]


def _cut_bounds(t: list[float], indices: np.ndarray, config: PerceptionConfig) -> list[int] | None:
    """:func:`_cuts` as the bounds ``[0, ..., K]`` of the pieces; None when nothing is cut."""
    gap, always = config.wall_split_gap, config.wall_split_gap_always
    wide = [i for i in range(len(t) - 1) if abs(t[i + 1] - t[i]) > gap]
    if not wide:
        return None
    beams = indices.tolist()
    cut = [i + 1 for i in wide if beams[i + 1] - beams[i] > 1 or abs(t[i + 1] - t[i]) > always]
    return [0, *cut, len(t)] if cut else None


def find_wall_segments(
    readings: LaserReadings, config: PerceptionConfig = DEFAULT_CONFIG
) -> tuple[WallSegment, ...]:
    """The walls of ``readings``, by the steps of the module docstring, in no particular order.

    The search is one compiled call (:func:`tsrrlca.perception.wall_kernels.search`): every
    Hough round and the greedy walk over its candidates, which decides the walls and their
    points. Each wall kept is then computed here by :func:`fit_line`'s numpy arithmetic on
    exactly its points, so its numbers are those of :func:`search_walls`, the same search in
    numpy. That search is used for the frame should a piece's length computed here fall on
    the other side of ``wall_min_length`` than the walk's; a piece the walk dropped is looked
    at again only when its length (as the walk computed it, equal to about 1e-15 m) is within
    :data:`LENGTH_MARGIN` of the threshold.
    """
    from tsrrlca.perception import wall_kernels  # here: importing perception loads no numba

    points = readings.points()
    trig32, trig64 = _trig_tables(config)
    params = _search_params(config, float(readings.max_range))
    if wall_kernels.EXACT_ENDS:
        return _fitted_walls(readings, config, wall_kernels.search_fitted(
            points, readings.echo, trig32, trig64, params
        ))  # fmt: skip
    spans, lengths, bounds, centroids, centred_fit, centred_span = wall_kernels.search(
        points, readings.echo, trig32, trig64, params
    )
    found: list[WallSegment] = []
    shortest = config.wall_min_length
    for (first, last, fit_first, fit_last, keep), (cx, cy), length in zip(
        bounds.tolist(), centroids.tolist(), lengths.tolist(), strict=True
    ):
        if not keep and length < shortest - LENGTH_MARGIN:
            continue
        wall = _exact_wall(
            centred_fit[fit_first:fit_last], centred_span[first:last], cx, cy, spans[first:last]
        )
        if (wall.length >= shortest) != bool(keep):
            return search_walls(readings, config)
        if keep:
            found.append(wall)
    return tuple(found)


def _fitted_walls(
    readings: LaserReadings,
    config: PerceptionConfig,
    searched: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray],
) -> tuple[WallSegment, ...]:
    """The walls of :func:`wall_kernels.search_fitted`'s result, whose ends the kernel computed
    with numpy's own products (:func:`wall_kernels.wall_ends`); :func:`search_walls` when a
    piece's length falls on the other side of ``wall_min_length`` than the walk decided, or a
    piece was left to numpy."""
    spans, lengths, bounds, ends, done = searched
    found: list[WallSegment] = []
    shortest = config.wall_min_length
    for (first, last, _, _, keep), (x1, y1, x2, y2), length, exact in zip(
        bounds.tolist(), ends.tolist(), lengths.tolist(), done.tolist(), strict=True
    ):
        if not keep and length < shortest - LENGTH_MARGIN:
            continue
        if not exact:
            return search_walls(readings, config)
        wall = _wall(x1, y1, x2, y2, spans[first:last])
        if (wall.length >= shortest) != bool(keep):
            return search_walls(readings, config)
        if keep:
            found.append(wall)
    return tuple(found)


#: How near (m) to ``wall_min_length`` the walk's length of a dropped piece must be for the
#: piece to be measured again with numpy's numbers (the two differ by about 1e-15 m).
LENGTH_MARGIN = 1e-9


@lru_cache(maxsize=8)
def _trig_tables(config: PerceptionConfig) -> tuple[np.ndarray, np.ndarray]:
    """The Hough transform's ``float32`` table (sines, cosines) and, for the same angles, the
    cosines and sines numpy computes for the candidates' bands (``np.cos`` of a column of
    the transform's lines, as :func:`search_walls` takes them)."""
    from tsrrlca.perception import wall_kernels

    sines, cosines, count = wall_kernels.trig_table(
        config.hough_rho_step, 0.0, math.pi, config.hough_theta_step_rad
    )
    step = np.float32(config.hough_theta_step_rad)
    angles = np.zeros((count, 3))
    angles[:, 2] = [float(np.float32(0.0) + np.float32(n) * step) for n in range(count)]
    theta = angles[:, 2:3]
    trig64 = np.stack([np.cos(theta).ravel(), np.sin(theta).ravel()])
    return np.stack([sines, cosines]), trig64


_PARAMS: dict[tuple[PerceptionConfig, float], np.ndarray] = {}


def _search_params(config: PerceptionConfig, max_range: float) -> np.ndarray:
    """The numbers :func:`wall_kernels.search` takes, kept per configuration and range."""
    params = _PARAMS.get((config, max_range))
    if params is None:
        if len(_PARAMS) >= 16:
            _PARAMS.clear()
        params = np.array(
            [
                config.hough_candidates,
                config.wall_min_points,
                config.hough_rounds,
                max_range + 1.0,
                config.hough_rho_step,
                config.hough_theta_step_rad,
                config.hough_band,
                config.inlier_tolerance,
                config.wall_min_length,
                config.wall_split_gap,
                config.wall_split_gap_always,
            ],
            dtype=float,
        )
        params.flags.writeable = False
        _PARAMS[(config, max_range)] = params
    return params


def _exact_wall(
    centred_fit: np.ndarray, centred: np.ndarray, cx: float, cy: float, indices: np.ndarray
) -> WallSegment:
    """The wall of the points ``indices`` on the line :func:`fit_line` gives for the fitted
    points (``centred_fit``, less their centroid ``cx, cy``; ``centred``: the wall's points
    less it): :func:`_fit` then :func:`_spanning`, with the same numpy products."""
    (sxx, sxy), (_, syy) = (centred_fit.T @ centred_fit).tolist()
    angle = 0.5 * math.atan2(2.0 * sxy, sxx - syy)
    ux, uy = math.cos(angle), math.sin(angle)
    t = (centred @ np.array([ux, uy])).tolist()
    low, high = min(t), max(t)
    if t[-1] < t[0]:
        low, high = high, low
    return _wall(cx + low * ux, cy + low * uy, cx + high * ux, cy + high * uy, indices)


def search_walls(
    readings: LaserReadings, config: PerceptionConfig = DEFAULT_CONFIG
) -> tuple[WallSegment, ...]:
    """:func:`find_wall_segments` in numpy: the same walls, by the same steps.

    The candidates of one transform are taken in order, each in a fixed handful of array
    operations over all beams: a line fit is one product of the points' :func:`moments` with a
    0/1 weight vector, and the candidates whose bands have lost their points to earlier walls
    are passed over by a count of unclaimed points kept for every candidate at once.
    """
    points = readings.points()
    q = moments(points)
    qt, homogeneous = np.ascontiguousarray(q.T), q[:, (1, 2, 0)]
    xs, ys = qt[1], qt[2]
    live = readings.echo.astype(float)  # 1.0 where no wall has claimed the point
    max_rho = float(readings.max_range) + 1.0
    low, tol = config.wall_min_points, config.inlier_tolerance
    found: list[WallSegment] = []
    for _ in range(config.hough_rounds):
        available = live > 0.0
        if np.count_nonzero(available) < low:
            break
        lines = _hough(points[available], config, max_rho)
        # (L, B): every candidate's band over every beam, computed once
        theta = lines[:, 2:3]
        offsets = np.cos(theta) * xs + np.sin(theta) * ys
        bands = (np.abs(offsets - lines[:, 1:2]) <= config.hough_band).astype(float)
        counts = (bands @ live).tolist()  # unclaimed points in each band
        claimed_any = False
        k, last = 0, len(counts)
        while True:
            while k < last and counts[k] < low:
                k += 1
            if k == last:
                break
            line = fit_moments(np.dot(qt, bands[k] * live).tolist())
            k += 1
            inliers = _inliers(homogeneous, live, line, tol)
            weights = np.dot(qt, inliers).tolist()
            if weights[0] < low:
                continue
            line = fit_moments(weights)
            walls = _pieces(
                points, inliers, _inliers(homogeneous, live, line, tol), line[2:], config
            )
            for wall in walls:
                found.append(wall)
                live[wall.indices] = 0.0
            if walls:
                claimed_any = True
                if k < last:
                    counts = (bands @ live).tolist()
        if not claimed_any:
            break
    return tuple(found)


def wall_landmarks(segments: tuple[WallSegment, ...]) -> tuple[Landmark, ...]:
    """The ``w`` landmarks of ``segments``, by angle."""
    return tuple(sorted((s.landmark() for s in segments), key=lambda m: m.angle_deg))


def walls(scan: Scan, config: PerceptionConfig = DEFAULT_CONFIG) -> tuple[Landmark, ...]:
    """The wall landmarks (``w``) of one scan, by angle."""
    return wall_landmarks(find_wall_segments(laser_readings(scan, config), config))
