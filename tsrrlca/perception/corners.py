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

import math

import numpy as np

from tsrrlca.perception.config import DEFAULT_CONFIG, PerceptionConfig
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


def is_seen(point: np.ndarray, readings: LaserReadings, tolerance: float) -> bool:
    """True if a beam within one step of ``point``'s bearing reads its distance (m) within
    ``tolerance``."""
    if len(readings) == 0:
        return False
    bearing = math.atan2(point[1], point[0])
    distance = math.hypot(point[0], point[1])
    angles = readings.angles
    if bearing < angles[0] or bearing > angles[-1]:
        return False
    i = int(np.searchsorted(angles, bearing))
    near = readings.ranges[max(i - 1, 0) : min(i + 2, len(readings))]
    return bool(np.any(np.abs(near - distance) <= tolerance))


def _segment_distances(points: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """``(K,)`` distance (m) from each point to its segment, all arrays ``(K, 2)``."""
    d = ends - starts
    t = ((points - starts) * d).sum(axis=1) / np.maximum((d * d).sum(axis=1), 1e-12)
    foot = starts + np.clip(t, 0.0, 1.0)[:, None] * d
    return np.hypot(*(points - foot).T)


def find_corner_points(
    segments: tuple[WallSegment, ...],
    readings: LaserReadings,
    config: PerceptionConfig = DEFAULT_CONFIG,
) -> list[np.ndarray]:
    """``(2,)`` corner points (m, robot frame) of the detected walls, by the rules above."""
    if len(segments) < 2:
        return []
    starts = np.array([s.start for s in segments])
    ends = np.array([s.end for s in segments])
    u = np.array([s.direction for s in segments])
    i, j = np.triu_indices(len(segments), k=1)
    cross = u[i, 0] * u[j, 1] - u[i, 1] * u[j, 0]  # sine of the angle between the lines
    steep = np.abs(cross) >= math.sin(math.radians(config.corner_min_angle_deg)) - 1e-12
    i, j, cross = i[steep], j[steep], cross[steep]
    w = starts[j] - starts[i]
    along = (w[:, 0] * u[j, 1] - w[:, 1] * u[j, 0]) / cross
    x = starts[i] + along[:, None] * u[i]
    reach = np.maximum(
        _segment_distances(x, starts[i], ends[i]), _segment_distances(x, starts[j], ends[j])
    )
    corners: list[np.ndarray] = []
    for point in x[reach <= config.corner_reach]:
        if not is_seen(point, readings, config.corner_seen_tolerance):
            continue
        if any(math.dist(point, c) < config.corner_merge_distance for c in corners):
            continue
        corners.append(point)
    return corners


def corner_landmarks(points: list[np.ndarray]) -> tuple[Landmark, ...]:
    """The ``c`` landmarks of corner points, by angle."""
    marks = (
        Landmark(
            distance=float(math.hypot(p[0], p[1])),
            angle_deg=math.degrees(math.atan2(p[1], p[0])),
            attribute=0.0,
            kind=LandmarkKind.CORNER,
        )
        for p in points
    )
    return tuple(sorted(marks, key=lambda m: m.angle_deg))


def corners(scan: Scan, config: PerceptionConfig = DEFAULT_CONFIG) -> tuple[Landmark, ...]:
    """The corner landmarks (``c``) of one scan, by angle."""
    readings = laser_readings(scan, config)
    segments = find_wall_segments(readings, config)
    return corner_landmarks(find_corner_points(segments, readings, config))
