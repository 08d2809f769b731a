"""The per-candidate implementation that the vectorized detectors replaced, kept as a reference.

:func:`reference_geometry` runs the detectors as they were written before they were vectorized
(one least-squares fit, one distance pass and one split per Hough candidate, each on the points
gathered for it); the detectors of :mod:`tsrrlca.perception` must give the same landmarks and
the same place (``tests/test_perception_vectorized.py``; the whole of the ``eval-perception``
poses of every bundled map: ``benchmarks/bench_perception.py --check``). Nothing else uses it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from tsrrlca.perception.config import DEFAULT_CONFIG, PerceptionConfig
from tsrrlca.perception.corners import _segment_distances
from tsrrlca.perception.discontinuities import breakpoint_distance
from tsrrlca.perception.doors import Doorway, edge_point, jamb_distance
from tsrrlca.perception.obstacles import find_obstacles
from tsrrlca.perception.percept import Geometry
from tsrrlca.perception.readings import LaserReadings, laser_readings, sonar_readings
from tsrrlca.perception.walls import WallSegment, _hough, fit_line
from tsrrlca.sim.sensors import Scan
from tsrrlca.vocabulary import Landmark, LandmarkKind


def _line_distance(points: np.ndarray, centroid: np.ndarray, direction: np.ndarray) -> np.ndarray:
    d = points - centroid
    return np.abs(d[:, 0] * direction[1] - d[:, 1] * direction[0])


def _segment(
    points: np.ndarray, indices: np.ndarray, line: tuple[np.ndarray, np.ndarray] | None = None
) -> WallSegment:
    """The wall fitted to ``points[indices]`` (indices ascending), spanning its points.

    ``line`` (centroid, direction), when given, is the fit of exactly these points.
    """
    own = points[indices]
    centroid, direction = line if line is not None else fit_line(own)
    t = (own - centroid) @ direction
    if t[-1] < t[0]:
        direction, t = -direction, -t
    return WallSegment(
        start=centroid + t.min() * direction,
        end=centroid + t.max() * direction,
        indices=indices,
    )


def _split_at_gaps(
    points: np.ndarray, indices: np.ndarray, direction: np.ndarray, config: PerceptionConfig
) -> list[np.ndarray]:
    """``indices`` (ascending) cut where consecutive points along ``direction`` leave a gap."""
    if len(indices) < 2:
        return [indices]
    t = points[indices] @ direction
    gap = np.abs(np.diff(t))
    skipped = np.diff(indices) > 1
    cut = ((gap > config.wall_split_gap) & skipped) | (gap > config.wall_split_gap_always)
    if not cut.any():
        return [indices]
    return np.split(indices, np.flatnonzero(cut) + 1)


def reference_wall_segments(
    readings: LaserReadings, config: PerceptionConfig = DEFAULT_CONFIG
) -> tuple[WallSegment, ...]:
    """The walls of ``readings``, by the steps of the module docstring, in no particular order."""
    points = readings.points()
    available = readings.echo.copy()
    max_rho = float(readings.max_range) + 1.0
    found: list[WallSegment] = []
    for _ in range(config.hough_rounds):
        if np.count_nonzero(available) < config.wall_min_points:
            break
        lines = _hough(points[available], config, max_rho)
        # (L, B): every candidate's band over every beam, computed once
        offsets = (
            np.outer(np.cos(lines[:, 2]), points[:, 0])
            + np.outer(np.sin(lines[:, 2]), points[:, 1])
            - lines[:, 1:2]
        )
        bands = np.abs(offsets) <= config.hough_band
        claimed_any = False
        pool = np.flatnonzero(available)
        p = points[pool]
        for band_mask in bands[(bands & available).sum(axis=1) >= config.wall_min_points]:
            band = np.flatnonzero(band_mask & available)
            if len(band) < config.wall_min_points:
                continue
            centroid, direction = fit_line(points[band])
            inliers = pool[_line_distance(p, centroid, direction) <= config.inlier_tolerance]
            if len(inliers) < config.wall_min_points:
                continue
            centroid, direction = fit_line(points[inliers])
            inliers = pool[_line_distance(p, centroid, direction) <= config.inlier_tolerance]
            pieces = _split_at_gaps(points, inliers, direction, config)
            whole = len(pieces) == 1
            for piece in pieces:
                if len(piece) < config.wall_min_points:
                    continue
                wall = _segment(points, piece, (centroid, direction) if whole else None)
                if wall.length >= config.wall_min_length:
                    found.append(wall)
                    available[piece] = False
                    claimed_any = True
                    pool = np.flatnonzero(available)
                    p = points[pool]
        if not claimed_any:
            break
    return tuple(found)


# --- discontinuities ------------------------------------------------------------------


def _discontinuity_indices(
    readings: LaserReadings, config: PerceptionConfig = DEFAULT_CONFIG
) -> tuple[np.ndarray, np.ndarray]:
    """Where the discontinuities are.

    Returns:
        ``near, far``: ``(K,)`` indices into ``readings`` of the near (edge) reading and of the far
        reading of each discontinuity, in scan order. ``far == near + 1`` is a right
        discontinuity, ``far == near - 1`` a left one.
    """
    if len(readings) < 2:
        empty = np.zeros(0, dtype=int)
        return empty, empty
    r = readings.ranges
    step = np.diff(readings.angles)
    comparable = (step > 0.0) & (step <= math.radians(config.max_beam_gap_deg))
    comparable &= step < math.radians(config.discontinuity_incidence_deg)
    near_range = np.minimum(r[:-1], r[1:])
    jump = np.abs(np.diff(r))
    with np.errstate(invalid="ignore"):
        threshold = breakpoint_distance(near_range, np.where(comparable, step, 0.0), config)
    pairs = np.flatnonzero(comparable & (jump > threshold))
    rising = r[pairs + 1] > r[pairs]
    near = np.where(rising, pairs, pairs + 1)
    far = np.where(rising, pairs + 1, pairs)
    keep = ~_reference_continues_surface(readings, near, far, config)
    return near[keep], far[keep]


def _offset_from_line(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """``(K,)`` distance (m) of points ``c`` from the lines through ``a`` and ``b`` (``(K, 2)``)."""
    ab, ac = b - a, c - a
    length = np.maximum(np.hypot(ab[:, 0], ab[:, 1]), 1e-9)
    return np.abs(ab[:, 0] * ac[:, 1] - ab[:, 1] * ac[:, 0]) / length


def _reference_continues_surface(
    readings: LaserReadings, near: np.ndarray, far: np.ndarray, config: PerceptionConfig
) -> np.ndarray:
    """``(K,)`` True where the far point continues the straight surface of the near side.

    The near side is the near point and the two readings before it (away from the jump); they
    must be on one line themselves (the middle one within ``continuation_tolerance``) for the
    test to apply, and the far point must lie beyond the near point along that line.
    """
    if len(near) == 0:
        return np.zeros(0, dtype=bool)
    step = near - far  # +1 for a left discontinuity, -1 for a right one
    behind = near + 2 * step
    valid = (behind >= 0) & (behind < len(readings))
    behind = np.clip(behind, 0, len(readings) - 1)
    middle = np.clip(near + step, 0, len(readings) - 1)
    points = readings.points()
    a, m, b, c = points[behind], points[middle], points[near], points[far]
    valid &= readings.echo[far] & readings.echo[behind] & readings.echo[middle]
    valid &= _offset_from_line(a, b, m) <= config.continuation_tolerance
    ab, ac = b - a, c - a
    ahead = (ac * ab).sum(axis=1) > (ab * ab).sum(axis=1)  # c is beyond b, seen from a
    jump = np.abs(readings.ranges[far] - readings.ranges[near])
    tolerance = config.continuation_tolerance + 0.05 * jump
    return valid & ahead & (_offset_from_line(a, b, c) <= tolerance)


def reference_discontinuities(
    readings: LaserReadings, config: PerceptionConfig = DEFAULT_CONFIG
) -> tuple[Landmark, ...]:
    """The ``r`` and ``l`` landmarks of ``readings``, in scan order (by angle)."""
    near, far = _discontinuity_indices(readings, config)
    r, a = readings.ranges, readings.angles
    return tuple(
        Landmark(
            distance=float(r[n]),
            angle_deg=math.degrees(float(a[n])),
            attribute=float(r[f] - r[n]),
            kind=LandmarkKind.RIGHT_DISCONTINUITY if f > n else LandmarkKind.LEFT_DISCONTINUITY,
        )
        for n, f in zip(near.tolist(), far.tolist(), strict=True)
    )


# --- corners --------------------------------------------------------------------------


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


def reference_corner_points(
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


# --- doors ----------------------------------------------------------------------------


def _reference_in_wall_line(
    right: Landmark,
    left: Landmark,
    segments: Sequence[WallSegment],
    config: PerceptionConfig = DEFAULT_CONFIG,
) -> bool:
    """False when a wall ending at a jamb runs across the jamb-to-jamb line (see above)."""
    a, b = edge_point(right), edge_point(left)
    line = b - a
    heading = math.atan2(line[1], line[0])
    limit = math.radians(config.door_wall_angle_deg)
    for jamb in (a, b):
        ending_here = [
            s
            for s in segments
            if min(np.hypot(*(s.start - jamb)), np.hypot(*(s.end - jamb))) <= config.door_jamb_reach
        ]
        if not ending_here:
            continue
        turns = (
            abs(math.atan2(s.direction[1], s.direction[0]) - heading) % math.pi for s in ending_here
        )
        if not any(min(t, math.pi - t) <= limit for t in turns):
            return False
    return True


def reference_doors(
    landmarks: Sequence[Landmark],
    config: PerceptionConfig = DEFAULT_CONFIG,
    segments: Sequence[WallSegment] | None = None,
) -> tuple[Doorway, ...]:
    """The doors among ``landmarks`` (only ``r`` and ``l`` are used), by the left jamb's angle.

    Args:
        landmarks: landmarks of one frame, any order.
        segments: the frame's fitted walls; None skips the wall-line check.
    """
    edges = sorted(
        (
            m
            for m in landmarks
            if m.kind in (LandmarkKind.RIGHT_DISCONTINUITY, LandmarkKind.LEFT_DISCONTINUITY)
        ),
        key=lambda m: m.angle_deg,
    )
    doors: list[Doorway] = []
    open_rights: list[Landmark] = []
    for mark in edges:
        if mark.kind == LandmarkKind.RIGHT_DISCONTINUITY:
            open_rights.append(mark)
            continue
        for k in range(len(open_rights) - 1, -1, -1):
            right = open_rights[k]
            width = jamb_distance(right, mark)
            if not config.door_min_width <= width <= config.door_max_width:
                continue
            if segments is not None and not _reference_in_wall_line(right, mark, segments, config):
                continue
            doors.append(
                Doorway(
                    distance=(right.distance + mark.distance) / 2.0,
                    angle_deg=(right.angle_deg + mark.angle_deg) / 2.0,
                    width=width,
                    right=right,
                    left=mark,
                )
            )
            del open_rights[k:]
            break
    return tuple(doors)


# --- wall landmarks -------------------------------------------------------------------


def reference_wall_landmark(segment: WallSegment) -> Landmark:
    """:meth:`WallSegment.landmark` as it was computed, with numpy on ``(2,)`` arrays."""
    o = np.zeros(2)
    d = segment.end - segment.start
    t = float(np.dot(o - segment.start, d)) / max(float(np.dot(d, d)), 1e-12)
    p = segment.start + min(max(t, 0.0), 1.0) * d
    return Landmark(
        distance=float(math.hypot(p[0], p[1])),
        angle_deg=math.degrees(math.atan2(p[1], p[0])),
        attribute=segment.length,
        kind=LandmarkKind.WALL,
    )


def reference_geometry(scan: Scan, config: PerceptionConfig = DEFAULT_CONFIG) -> Geometry:
    """:func:`tsrrlca.perception.percept.frame_geometry` with the reference detectors."""
    laser = laser_readings(scan, config)
    sonar = sonar_readings(scan, config)
    edges = reference_discontinuities(laser, config)
    segments = reference_wall_segments(laser, config)
    return Geometry(
        laser=laser,
        sonar=sonar,
        discontinuities=edges,
        segments=segments,
        corner_points=tuple(reference_corner_points(segments, laser, config)),
        obstacles=find_obstacles(sonar),
        doors=reference_doors(edges, config, segments),
    )
