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
