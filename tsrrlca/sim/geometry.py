"""Plane geometry for the simulator: poses, angle wrapping and vectorised ray casting.

Frames follow REP 103: the map frame has x to the right of the drawing and y up, metres; a pose's
heading ``theta`` is in radians, counter-clockwise from the map's x axis. In the robot frame x is
forward and y to the left.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True)
class Pose:
    """A planar pose in the map frame: position in metres, heading in radians."""

    x: float
    y: float
    theta: float

    def __post_init__(self) -> None:
        for name in ("x", "y", "theta"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ValueError(f"Pose.{name}: expected a finite number, got {value!r}")
            object.__setattr__(self, name, float(value))

    @property
    def xy(self) -> np.ndarray:
        return np.array([self.x, self.y])

    def to_robot_frame(self, points: np.ndarray) -> np.ndarray:
        """Map-frame points ``(N, 2)`` expressed in this pose's robot frame ``(N, 2)``."""
        c, s = math.cos(self.theta), math.sin(self.theta)
        d = np.asarray(points, dtype=float) - (self.x, self.y)
        return np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1)

    def to_map_frame(self, points: np.ndarray) -> np.ndarray:
        """Robot-frame points ``(N, 2)`` expressed in the map frame ``(N, 2)``."""
        c, s = math.cos(self.theta), math.sin(self.theta)
        p = np.asarray(points, dtype=float)
        return np.stack(
            [self.x + c * p[:, 0] - s * p[:, 1], self.y + s * p[:, 0] + c * p[:, 1]], axis=1
        )


def wrap_angle(angle: float | np.ndarray) -> float | np.ndarray:
    """Angle(s) in radians wrapped to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def cast_rays(
    origin: tuple[float, float] | np.ndarray,
    angles: np.ndarray,
    max_range: float,
    segments: np.ndarray,
    circles: np.ndarray | None = None,
) -> np.ndarray:
    """Distance along each ray to the first segment or circle it meets.

    Args:
        origin: ray origin ``(x, y)`` in metres, map frame.
        angles: ``(B,)`` ray directions in radians, map frame.
        max_range: rays that meet nothing closer report exactly this (m).
        segments: ``(N, 4)`` occluding segments ``x1, y1, x2, y2`` (m).
        circles: optional ``(K, 3)`` occluding discs ``x, y, radius`` (m), e.g. other robots.

    Returns:
        ``(B,)`` float64 ranges in ``[0, max_range]``. A ray starting inside a disc reports 0.
    """
    ox, oy = float(origin[0]), float(origin[1])
    angles = np.asarray(angles, dtype=float)
    dx = np.cos(angles)[:, None]
    dy = np.sin(angles)[:, None]
    best = np.full(angles.shape, float(max_range))
    segments = np.asarray(segments, dtype=float).reshape(-1, 4)
    if len(segments):
        x1, y1, x2, y2 = (segments[:, i][None, :] for i in range(4))
        ex, ey = x2 - x1, y2 - y1
        denom = dx * ey - dy * ex  # (B, N)
        wx, wy = x1 - ox, y1 - oy
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (wx * ey - wy * ex) / denom  # distance along the ray
            u = (wx * dy - wy * dx) / denom  # position along the segment, 0..1
        hit = (np.abs(denom) > 1e-12) & (t >= 0.0) & (u >= 0.0) & (u <= 1.0)
        t = np.where(hit, t, np.inf)
        best = np.minimum(best, t.min(axis=1))
    if circles is not None and len(circles):
        circles = np.asarray(circles, dtype=float).reshape(-1, 3)
        cx = circles[:, 0][None, :] - ox
        cy = circles[:, 1][None, :] - oy
        r = circles[:, 2][None, :]
        along = cx * dx + cy * dy
        perp2 = cx * cx + cy * cy - along * along
        disc = r * r - perp2
        inside = cx * cx + cy * cy <= r * r
        with np.errstate(invalid="ignore"):
            t = along - np.sqrt(disc)
        t = np.where(inside, 0.0, np.where((disc >= 0.0) & (t >= 0.0), t, np.inf))
        best = np.minimum(best, t.min(axis=1))
    return best


def point_segment_distances(points: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """Distance from each point to each segment.

    Args:
        points: ``(P, 2)`` points (m).
        segments: ``(N, 4)`` segments ``x1, y1, x2, y2`` (m); a zero-length segment is a point.

    Returns:
        ``(P, N)`` float64 distances (m).
    """
    p = np.asarray(points, dtype=float).reshape(-1, 2)[:, None, :]
    s = np.asarray(segments, dtype=float).reshape(-1, 4)
    a, b = s[None, :, :2], s[None, :, 2:]
    ab = b - a
    length2 = (ab * ab).sum(-1)
    t = np.clip(((p - a) * ab).sum(-1) / np.maximum(length2, 1e-18), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)


def segment_clearance(
    start: tuple[float, float] | np.ndarray,
    end: tuple[float, float] | np.ndarray,
    segments: np.ndarray,
) -> float:
    """The smallest distance (m) between the segment ``start``-``end`` and any of ``segments``.

    Zero when the segment crosses or touches one of them; ``inf`` when ``segments`` is empty.
    Used to check that a straight leg of a path stays clear of walls and obstacles.
    """
    s = np.asarray(segments, dtype=float).reshape(-1, 4)
    if not len(s):
        return math.inf
    leg = np.array([[start[0], start[1], end[0], end[1]]], dtype=float)
    ends_to_walls = point_segment_distances(leg.reshape(2, 2), s).min()
    walls_to_leg = point_segment_distances(s.reshape(-1, 2), leg).min()
    if _segments_cross(leg[0], s).any():
        return 0.0
    return float(min(ends_to_walls, walls_to_leg))


def _segments_cross(leg: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """``(N,)`` True where the segment ``leg`` (4,) properly crosses each of ``segments`` (N, 4)."""
    p, r = leg[:2], leg[2:] - leg[:2]
    q, s = segments[:, :2], segments[:, 2:] - segments[:, :2]
    denom = r[0] * s[:, 1] - r[1] * s[:, 0]
    qp = q - p
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (qp[:, 0] * s[:, 1] - qp[:, 1] * s[:, 0]) / denom
        u = (qp[:, 0] * r[1] - qp[:, 1] * r[0]) / denom
    return (np.abs(denom) > 1e-12) & (t >= 0.0) & (t <= 1.0) & (u >= 0.0) & (u <= 1.0)
