"""Corners: where two detected walls meet at an angle, and the meeting point is seen (Figure 1(d)).

Two walls make a corner when

* the angle between their lines is between ``corner_min_angle_deg`` (45) and 180 minus it (135):
  nearly parallel walls do not meet;
* their lines' intersection lies within ``corner_reach`` (0.3 m) of both walls' visible segments:
  the walls really reach the point (an ``L``, or the end of one wall against the other, a ``T``);
* the corner is seen: a laser beam within one step of the corner's bearing reads its distance
  within ``corner_seen_tolerance`` (0.3 m). A corner hidden behind something, or the virtual
  meeting point of two walls across an opening, is not a corner.

The corner landmark is ``(DL, thetaL, 0, c)``, the distance and bearing of the intersection point.
Corners closer together than ``corner_merge_distance`` are reported once.
"""

from __future__ import annotations

import bisect
import math

import numpy as np

from tsrrlca.perception.config import DEFAULT_CONFIG, PerceptionConfig
from tsrrlca.perception.marks import landmark
from tsrrlca.perception.readings import LaserReadings, laser_readings
from tsrrlca.perception.walls import WallSegment, find_wall_segments
from tsrrlca.sim.sensors import Scan
from tsrrlca.vocabulary import Landmark, LandmarkKind


def line_intersection(a: WallSegment, b: WallSegment) -> np.ndarray | None:
    """``(2,)`` the intersection of the two walls' lines, None when they are parallel."""
    da, db = a.direction, b.direction
    denom = da[0] * db[1] - da[1] * db[0]
    if abs(denom) < 1e-9:
        return None
    w = b.start - a.start
    s = (w[0] * db[1] - w[1] * db[0]) / denom
    return a.start + s * da


def wall_angle_deg(a: WallSegment, b: WallSegment) -> float:
    """The angle (deg) between the two walls' lines, in [0, 90]."""
    c = abs(float(np.dot(a.direction, b.direction)))
    return math.degrees(math.acos(min(c, 1.0)))


def is_seen(
    point: np.ndarray | tuple[float, float], readings: LaserReadings, tolerance: float
) -> bool:
    """True if a beam within one step of ``point``'s bearing (``(2,)``, m) reads its distance
    (m) within ``tolerance``."""
    x, y = float(point[0]), float(point[1])
    return _seen(math.atan2(y, x), math.hypot(x, y), readings, tolerance)


def _seen(bearing: float, distance: float, readings: LaserReadings, tolerance: float) -> bool:
    """:func:`is_seen` of the point at ``bearing`` (rad) and ``distance`` (m)."""
    angles = readings.angle_list
    n = len(angles)
    if n == 0 or bearing < angles[0] or bearing > angles[-1]:
        return False
    i = bisect.bisect_left(angles, bearing)  # numpy's searchsorted, side "left"
    ranges = readings.range_list
    return any(abs(ranges[j] - distance) <= tolerance for j in range(max(i - 1, 0), min(i + 2, n)))


def seen_mask(points: np.ndarray, readings: LaserReadings, tolerance: float) -> np.ndarray:
    """``(K,)`` :func:`is_seen` of each of ``(K, 2)`` points, the bearings and distances taken
    at once (numpy's ``arctan2`` and ``hypot``)."""
    if len(readings) == 0 or len(points) == 0:
        return np.zeros(len(points), dtype=bool)
    bearings = np.arctan2(points[:, 1], points[:, 0]).tolist()
    distances = np.hypot(points[:, 0], points[:, 1]).tolist()
    return np.array(
        [_seen(b, d, readings, tolerance) for b, d in zip(bearings, distances, strict=True)],
        dtype=bool,
    )


def _segment_distances(points: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """``(K,)`` distance (m) from each point to its segment, all arrays ``(K, 2)``."""
    d = ends - starts
    t = ((points - starts) * d).sum(axis=1) / np.maximum((d * d).sum(axis=1), 1e-12)
    foot = starts + np.clip(t, 0.0, 1.0)[:, None] * d
    return np.hypot(*(points - foot).T)


def _reach(px: float, py: float, wall: tuple[float, ...]) -> float:
    """Distance (m) from ``(px, py)`` to the segment of ``wall`` (:attr:`WallSegment.coords`)."""
    x1, y1, x2, y2 = wall[:4]
    dx, dy = x2 - x1, y2 - y1
    t = ((px - x1) * dx + (py - y1) * dy) / max(dx * dx + dy * dy, 1e-12)
    t = min(max(t, 0.0), 1.0)
    return math.hypot(px - (x1 + t * dx), py - (y1 + t * dy))


def find_corner_points(
    segments: tuple[WallSegment, ...],
    readings: LaserReadings,
    config: PerceptionConfig = DEFAULT_CONFIG,
) -> list[np.ndarray]:
    """``(2,)`` corner points (m, robot frame) of the detected walls, by the rules above.

    The pairs of walls are walked in one compiled call
    (:func:`tsrrlca.perception.corner_kernels.corner_points`); :func:`corner_points_in_python`
    is the same search in Python.
    """
    if len(segments) < 2:
        return []
    from tsrrlca.perception import corner_kernels  # here: importing loads no numba

    found = corner_kernels.corner_points(
        np.array([s.coords for s in segments]),
        readings.angles,
        readings.ranges,
        math.sin(math.radians(config.corner_min_angle_deg)) - 1e-12,
        config.corner_reach,
        config.corner_seen_tolerance,
        config.corner_merge_distance,
    )
    return list(found)


def corner_points_in_python(
    segments: tuple[WallSegment, ...],
    readings: LaserReadings,
    config: PerceptionConfig = DEFAULT_CONFIG,
) -> list[np.ndarray]:
    """:func:`find_corner_points` in Python: the pairs of walls walked in plain Python, the
    beams near the candidate points read at once (:func:`seen_mask`)."""
    if len(segments) < 2:
        return []
    walls = [s.coords for s in segments]
    steep = math.sin(math.radians(config.corner_min_angle_deg)) - 1e-12
    candidates = []
    for i, a in enumerate(walls):
        ax, ay, _, _, aux, auy = a
        for b in walls[i + 1 :]:
            bx, by, _, _, bux, buy = b
            cross = aux * buy - auy * bux  # sine of the angle between the lines
            if abs(cross) < steep:
                continue
            along = ((bx - ax) * buy - (by - ay) * bux) / cross
            px, py = ax + along * aux, ay + along * auy
            if max(_reach(px, py, a), _reach(px, py, b)) <= config.corner_reach:
                candidates.append((px, py))
    if not candidates:
        return []
    points = np.array(candidates)
    corners: list[np.ndarray] = []
    for point in points[seen_mask(points, readings, config.corner_seen_tolerance)]:
        if any(math.dist(point, c) < config.corner_merge_distance for c in corners):
            continue
        corners.append(point)
    return corners


def corner_landmarks(points: list[np.ndarray]) -> tuple[Landmark, ...]:
    """The ``c`` landmarks of corner points, by angle."""
    marks = (
        landmark(math.hypot(x, y), math.degrees(math.atan2(y, x)), 0.0, LandmarkKind.CORNER)
        for x, y in (p.tolist() for p in points)
    )
    return tuple(sorted(marks, key=lambda m: m.angle_deg))


def corners(scan: Scan, config: PerceptionConfig = DEFAULT_CONFIG) -> tuple[Landmark, ...]:
    """The corner landmarks (``c``) of one scan, by angle."""
    readings = laser_readings(scan, config)
    segments = find_wall_segments(readings, config)
    return corner_landmarks(find_corner_points(segments, readings, config))
