"""Walls: straight runs of laser points found by a Hough transform and fitted by least squares.

The steps, on the laser points that met something (max-range readings carry no surface):

1. ``cv2.HoughLinesPointSet`` votes the points into a ``(rho, theta)`` accumulator
   (``hough_rho_step`` m by ``hough_theta_step_deg``) and returns candidate lines by votes.
2. Candidates are taken greedily: the points not yet claimed by a wall that lie within
   ``hough_band`` of the candidate seed an orthogonal (total) least-squares line fit; the points
   within ``inlier_tolerance`` of the fitted line are its inliers, and the line is fitted again
   on them.
3. The inliers are split where consecutive points along the line are more than
   ``wall_split_gap`` apart with a beam between them that saw something else (a door in the wall,
   an obstacle in front of it), or more than ``wall_split_gap_always`` apart in any case.
4. Each piece with at least ``wall_min_points`` points is fitted once more (an unsplit line
   keeps its fit); a piece at least ``wall_min_length`` long is a wall, and its points are
   claimed. Up to ``hough_rounds``
   transforms run, each over the points still unclaimed.

The wall landmark ``(DL, thetaL, A, w)``: ``A`` is the visible length, the extent of its points
projected on the fitted line; ``DL`` and ``thetaL`` are the distance and bearing of the wall's
**nearest point** to the robot (the foot of the perpendicular from the robot when it falls on the
visible part, else the nearer end).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from tsrrlca.perception.config import DEFAULT_CONFIG, PerceptionConfig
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

    def __post_init__(self) -> None:
        d = self.end - self.start
        length = math.hypot(float(d[0]), float(d[1]))
        object.__setattr__(self, "length", length)
        object.__setattr__(self, "direction", d / max(length, 1e-12))

    @property
    def direction_deg(self) -> float:
        """Direction of the wall line (deg) in [0, 180): a line has no sense."""
        return math.degrees(math.atan2(self.direction[1], self.direction[0])) % 180.0

    def nearest_point(self, origin: np.ndarray | None = None) -> np.ndarray:
        """``(2,)`` the point of the segment nearest to ``origin`` (default: the robot)."""
        o = np.zeros(2) if origin is None else np.asarray(origin, dtype=float)
        d = self.end - self.start
        t = float(np.dot(o - self.start, d)) / max(float(np.dot(d, d)), 1e-12)
        return self.start + min(max(t, 0.0), 1.0) * d

    def distance_to(self, point: np.ndarray) -> float:
        """Distance (m) from ``point`` to the segment."""
        return float(np.linalg.norm(self.nearest_point(point) - np.asarray(point, dtype=float)))

    def landmark(self) -> Landmark:
        """The ``w`` landmark: nearest point's distance and bearing, visible length."""
        p = self.nearest_point()
        return Landmark(
            distance=float(math.hypot(p[0], p[1])),
            angle_deg=math.degrees(math.atan2(p[1], p[0])),
            attribute=self.length,
            kind=LandmarkKind.WALL,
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


def split_at_gaps(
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


def find_wall_segments(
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
            pieces = split_at_gaps(points, inliers, direction, config)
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


def wall_landmarks(segments: tuple[WallSegment, ...]) -> tuple[Landmark, ...]:
    """The ``w`` landmarks of ``segments``, by angle."""
    return tuple(sorted((s.landmark() for s in segments), key=lambda m: m.angle_deg))


def walls(scan: Scan, config: PerceptionConfig = DEFAULT_CONFIG) -> tuple[Landmark, ...]:
    """The wall landmarks (``w``) of one scan, by angle."""
    return wall_landmarks(find_wall_segments(laser_readings(scan, config), config))
