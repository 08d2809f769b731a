"""Doors from discontinuities: a right discontinuity followed by a left one (Section 4).

Walking the discontinuities by angle (right to left), every ``r`` opens a candidate door and an
``l`` closes the most recent open ``r`` that makes a plausible door with it; ``r``'s opened after
that one are dropped. So a door seen through another door (``r r l l``) gives both doors, and the
paper's plain case (``r l``, Table 1) gives one. An ``r`` and an ``l`` make a plausible door when

* the distance between their edge points (law of cosines on ``DL``/``thetaL``) is between
  ``door_min_width`` (0.5 m) and ``door_max_width`` (1.4 m): wider openings are corridor mouths;
* a door is a gap in a wall: when walls were detected, a wall that ends at a jamb (within
  ``door_jamb_reach``) must run along the line between the two jambs (within
  ``door_wall_angle_deg``). The gap between a jamb and the corner of a table, whose side meets the
  jamb line square, is not a door.

The door's distance and angle are the means of its two discontinuities' (as in Table 2:
``[0.92, -17.60, r]`` and ``[1.62, -7.54, l]`` give ``1.27 m`` at ``-12.57`` degrees).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from tsrrlca.perception.config import DEFAULT_CONFIG, PerceptionConfig
from tsrrlca.perception.walls import WallSegment
from tsrrlca.vocabulary import Landmark, LandmarkKind


@dataclass(frozen=True, slots=True)
class Doorway:
    """A door seen by the laser.

    Attributes:
        distance: mean ``DL`` of the two discontinuities (m).
        angle_deg: mean ``thetaL`` (deg).
        width: distance between the two jamb points (m).
        right, left: the ``r`` and ``l`` landmarks.
    """

    distance: float
    angle_deg: float
    width: float
    right: Landmark
    left: Landmark


def edge_point(mark: Landmark) -> np.ndarray:
    """``(2,)`` the landmark's point in the robot frame (m)."""
    a = math.radians(mark.angle_deg)
    return np.array([mark.distance * math.cos(a), mark.distance * math.sin(a)])


def jamb_distance(right: Landmark, left: Landmark) -> float:
    """Distance (m) between two discontinuities' edge points (law of cosines)."""
    gap = math.radians(left.angle_deg - right.angle_deg)
    squared = (
        right.distance**2 + left.distance**2 - 2.0 * right.distance * left.distance * math.cos(gap)
    )
    return math.sqrt(max(squared, 0.0))


def in_wall_line(
    right: Landmark,
    left: Landmark,
    segments: Sequence[WallSegment],
    config: PerceptionConfig = DEFAULT_CONFIG,
) -> bool:
    """False when a wall ending at a jamb runs across the jamb-to-jamb line (see above)."""
    a, b = _edge(right), _edge(left)
    heading = math.atan2(b[1] - a[1], b[0] - a[0])
    limit = math.radians(config.door_wall_angle_deg)
    walls = [s.coords for s in segments]
    for jx, jy in (a, b):
        ending_here = [
            w
            for w in walls
            if min(math.hypot(w[0] - jx, w[1] - jy), math.hypot(w[2] - jx, w[3] - jy))
            <= config.door_jamb_reach
        ]
        if not ending_here:
            continue
        turns = (abs(math.atan2(w[5], w[4]) - heading) % math.pi for w in ending_here)
        if not any(min(t, math.pi - t) <= limit for t in turns):
            return False
    return True


def _edge(mark: Landmark) -> tuple[float, float]:
    """:func:`edge_point` as Python numbers."""
    a = math.radians(mark.angle_deg)
    return mark.distance * math.cos(a), mark.distance * math.sin(a)


def find_doors(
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
            if segments is not None and not in_wall_line(right, mark, segments, config):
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
