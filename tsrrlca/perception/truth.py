"""What a map says the robot should see from a pose: the ground truth perception is measured by.

From the map alone (no laser readings):

* **wall lines** — the map's wall segments, collinear pieces that touch merged into one (a wall
  drawn in several pieces is one wall; a door gap still separates two walls), then every obstacle
  edge (the laser sees a table's side as a short wall);
* **corners** — points where two lines meet (both contain the point) at an angle between 45
  and 135 degrees: room corners, T-junctions, obstacle vertices.

Recall is measured on the walls and on the corners between two walls, as the paper's landmarks
are; a detection on an obstacle's side or vertex is still a correct detection.
* **doors** — the map's doors and their jamb points.

From a pose, with the laser's field, range and line of sight (ray casts against ``Map.segments``):

* a point of a wall is **visible** when it is in the field, within range, in line of sight, and
  the beam towards it meets the wall at an incidence of at least ``MIN_INCIDENCE_DEG`` (10 deg):
  a laser with 1-degree beams does not see a wall edge-on (below 10 deg its points are more than
  5.7 beam spacings apart along the wall);
* a **visible wall** has at least ``MIN_VISIBLE_WALL`` (0.15 m) of visible length (sampled every
  ``WALL_SAMPLE_STEP``); its nearest visible point is kept for matching;
* a **visible corner** is in the field, within range and in line of sight, and both of its walls
  have at least ``MIN_VISIBLE_WALL`` of visible length within ``CORNER_WALL_REACH`` (1 m) of it:
  two walls meet in view. Where the corner is in the middle of one wall (a T), the other wall
  must be seen on the robot's side of it: a T seen from its top is a straight wall;
* a **visible door** has both jambs in the field, in line of sight and within
  ``DOOR_VISIBLE_RANGE`` (4 m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tsrrlca.sim.geometry import Pose, cast_rays
from tsrrlca.sim.maps import Map
from tsrrlca.sim.sensors import LaserConfig

DEFAULT_LASER = LaserConfig()
MIN_VISIBLE_WALL = 0.15
WALL_SAMPLE_STEP = 0.02
CORNER_WALL_REACH = 1.0
MIN_INCIDENCE_DEG = 10.0
DOOR_VISIBLE_RANGE = 4.0
CORNER_MIN_ANGLE_DEG = 45.0
#: A point is in line of sight when the ray towards it stops no nearer than this (m) before it
#: (the ray meets the point's own wall at the point; anything in front of it hides it).
SIGHT_TOLERANCE = 0.005


def merge_collinear(segments: np.ndarray, tolerance: float = 0.01) -> np.ndarray:
    """``(N, 4)`` segments with collinear, touching or overlapping pieces merged, ``(M, 4)``.

    Two pieces merge when their lines agree within ``tolerance`` (m, and ``tolerance`` rad) and
    the gap between them along the line is at most ``tolerance``.
    """
    segments = np.asarray(segments, dtype=float).reshape(-1, 4)
    segments = segments[
        np.hypot(segments[:, 2] - segments[:, 0], segments[:, 3] - segments[:, 1]) > 1e-9
    ]
    angle = np.arctan2(segments[:, 3] - segments[:, 1], segments[:, 2] - segments[:, 0]) % np.pi
    merged: list[np.ndarray] = []
    used = np.zeros(len(segments), dtype=bool)
    for i in range(len(segments)):
        if used[i]:
            continue
        u = np.array([math.cos(angle[i]), math.sin(angle[i])])
        n = np.array([-u[1], u[0]])
        origin = segments[i, :2]
        off_start = np.abs((segments[:, :2] - origin) @ n)
        off_end = np.abs((segments[:, 2:] - origin) @ n)
        turn = np.abs(angle - angle[i])
        parallel = np.minimum(turn, math.pi - turn) <= tolerance
        same = np.flatnonzero(
            ~used & parallel & (off_start <= tolerance) & (off_end <= tolerance)
        ).tolist()
        intervals = sorted(
            tuple(sorted(((segments[j, :2] - origin) @ u, (segments[j, 2:] - origin) @ u)))
            for j in same
        )
        used[same] = True
        lo, hi = intervals[0]
        for a, b in intervals[1:]:
            if a <= hi + tolerance:
                hi = max(hi, b)
            else:
                merged.append(np.concatenate([origin + lo * u, origin + hi * u]))
                lo, hi = a, b
        merged.append(np.concatenate([origin + lo * u, origin + hi * u]))
    return np.array(merged).reshape(-1, 4)


def _point_segment_distance(point: np.ndarray, segment: np.ndarray) -> float:
    a, b = segment[:2], segment[2:]
    ab = b - a
    t = float(np.clip(np.dot(point - a, ab) / max(float(np.dot(ab, ab)), 1e-12), 0.0, 1.0))
    return float(np.linalg.norm(point - (a + t * ab)))


def find_map_corners(lines: np.ndarray, tolerance: float = 0.02) -> tuple[np.ndarray, np.ndarray]:
    """Where two of ``lines`` ``(G, 4)`` meet at 45-135 degrees.

    Returns:
        ``points (C, 2)`` and ``pairs (C, 2)``, the indices of the two lines of each corner.
        Points closer than 5 cm are one corner (the first pair found is kept).
    """
    points: list[np.ndarray] = []
    pairs: list[tuple[int, int]] = []
    d = lines[:, 2:] - lines[:, :2]
    u = d / np.linalg.norm(d, axis=1, keepdims=True)
    cos_limit = math.cos(math.radians(CORNER_MIN_ANGLE_DEG))
    for i in range(len(lines)):
        for j in range(i + 1, len(lines)):
            if abs(float(np.dot(u[i], u[j]))) > cos_limit + 1e-9:
                continue
            denom = u[i, 0] * u[j, 1] - u[i, 1] * u[j, 0]
            w = lines[j, :2] - lines[i, :2]
            s = (w[0] * u[j, 1] - w[1] * u[j, 0]) / denom
            x = lines[i, :2] + s * u[i]
            if (
                _point_segment_distance(x, lines[i]) <= tolerance
                and _point_segment_distance(x, lines[j]) <= tolerance
                and all(np.linalg.norm(x - p) > 0.05 for p in points)
            ):
                points.append(x)
                pairs.append((i, j))
    return np.array(points).reshape(-1, 2), np.array(pairs, dtype=int).reshape(-1, 2)


@dataclass(frozen=True)
class MapTruth:
    """The map's perceivable features (map frame, m); see the module docstring."""

    world: Map
    lines: np.ndarray  # (G, 4) wall lines: merged walls, then obstacle edges
    wall_count: int  # lines[:wall_count] are walls
    corners: np.ndarray  # (C, 2)
    corner_lines: np.ndarray  # (C, 2) indices into lines
    door_jambs: np.ndarray  # (D, 2, 2)
    samples: np.ndarray  # (P, 2) points along the lines, every WALL_SAMPLE_STEP
    sample_line: np.ndarray  # (P,) the line of each sample

    @property
    def door_centres(self) -> np.ndarray:
        return self.door_jambs.mean(axis=1)

    def line_direction_deg(self, index: int) -> float:
        """Direction of a wall line (deg) in [0, 180)."""
        x1, y1, x2, y2 = self.lines[index]
        return math.degrees(math.atan2(y2 - y1, x2 - x1)) % 180.0


def map_truth(world: Map) -> MapTruth:
    """The perceivable features of ``world``."""
    walls = merge_collinear(world.walls)
    edges = [o.edges() for o in world.obstacles]
    lines = np.vstack([walls, *edges]) if edges else walls
    corners, pairs = find_map_corners(lines)
    samples, owner = [], []
    for g, (x1, y1, x2, y2) in enumerate(lines):
        n = max(math.ceil(math.hypot(x2 - x1, y2 - y1) / WALL_SAMPLE_STEP), 1)
        t = (np.arange(n) + 0.5) / n
        samples.append(np.stack([x1 + t * (x2 - x1), y1 + t * (y2 - y1)], axis=1))
        owner.append(np.full(n, g))
    jambs = np.array([d.jambs for d in world.doors], dtype=float).reshape(-1, 2, 2)
    return MapTruth(
        world, lines, len(walls), corners, pairs, jambs, np.vstack(samples), np.concatenate(owner)
    )


def in_sight(
    pose: Pose, points: np.ndarray, world: Map, laser: LaserConfig, max_range: float
) -> np.ndarray:
    """``(P,)`` True for map points in the laser's field, within ``max_range`` and in sight."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    local = pose.to_robot_frame(points)
    distance = np.hypot(local[:, 0], local[:, 1])
    bearing = np.arctan2(local[:, 1], local[:, 0])
    ok = (np.abs(bearing) <= laser.fov / 2.0 + 1e-9) & (distance <= max_range)
    if ok.any():
        angles = np.arctan2(points[ok, 1] - pose.y, points[ok, 0] - pose.x)
        reach = cast_rays((pose.x, pose.y), angles, max_range + 1.0, world.segments)
        ok[ok] = reach >= distance[ok] - SIGHT_TOLERANCE
    return ok


@dataclass(frozen=True)
class VisibleWall:
    """A wall line seen from a pose: its index, visible length (m), nearest visible point."""

    line: int
    length: float
    nearest: np.ndarray  # (2,) map frame


@dataclass(frozen=True)
class PoseTruth:
    """What the map says is visible from one pose: walls, and corners between two walls."""

    walls: tuple[VisibleWall, ...]
    corners: np.ndarray  # indices into MapTruth.corners
    doors: np.ndarray  # indices into MapTruth.door_jambs


def _incidence_ok(truth: MapTruth, pose: Pose) -> np.ndarray:
    """``(P,)`` True where the beam from ``pose`` meets the sample's wall at >= 10 degrees."""
    d = truth.lines[:, 2:] - truth.lines[:, :2]
    u = (d / np.linalg.norm(d, axis=1, keepdims=True))[truth.sample_line]
    v = truth.samples - (pose.x, pose.y)
    v /= np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-12)
    return np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]) >= math.sin(
        math.radians(MIN_INCIDENCE_DEG)
    )


def _side(line: np.ndarray, points: np.ndarray) -> np.ndarray:
    """``(P,)`` the sign of the side of ``line`` (x1, y1, x2, y2) each point lies on."""
    d = line[2:] - line[:2]
    rel = np.asarray(points, dtype=float).reshape(-1, 2) - line[:2]
    return np.sign(d[0] * rel[:, 1] - d[1] * rel[:, 0])


def _walls_meet_in_view(
    truth: MapTruth, corner: int, pose: Pose, seen_points: np.ndarray, seen_line: np.ndarray
) -> bool:
    """True if both walls of ``corner`` show ``MIN_VISIBLE_WALL`` of visible length within
    ``CORNER_WALL_REACH`` of it, on the robot's side of the other wall where the corner is in
    the middle of that other wall (a T seen from its top is a straight wall, not a corner)."""
    x = truth.corners[corner]
    lines = truth.corner_lines[corner]
    for own_line, other_line in ((lines[0], lines[1]), (lines[1], lines[0])):
        own = seen_points[seen_line == own_line]
        near = own[np.hypot(own[:, 0] - x[0], own[:, 1] - x[1]) <= CORNER_WALL_REACH]
        other = truth.lines[other_line]
        if min(np.hypot(*(other[:2] - x)), np.hypot(*(other[2:] - x))) > 0.05:
            robot_side = _side(other, np.array([pose.x, pose.y]))[0]
            near = near[_side(other, near) == robot_side]
        if len(near) * WALL_SAMPLE_STEP < MIN_VISIBLE_WALL:
            return False
    return True


def visible_from(truth: MapTruth, pose: Pose, laser: LaserConfig = DEFAULT_LASER) -> PoseTruth:
    """The walls, corners and doors of ``truth`` visible from ``pose``."""
    seen = in_sight(pose, truth.samples, truth.world, laser, laser.max_range)
    seen &= _incidence_ok(truth, pose)
    seen_points, seen_line = truth.samples[seen], truth.sample_line[seen]
    walls = []
    for g in np.unique(seen_line[seen_line < truth.wall_count]):
        own = seen_points[seen_line == g]
        length = len(own) * WALL_SAMPLE_STEP
        if length >= MIN_VISIBLE_WALL:
            d = np.hypot(own[:, 0] - pose.x, own[:, 1] - pose.y)
            walls.append(VisibleWall(int(g), length, own[int(np.argmin(d))]))
    corners = np.zeros(0, dtype=int)
    if len(truth.corners):
        ok = in_sight(pose, truth.corners, truth.world, laser, laser.max_range)
        ok &= (truth.corner_lines < truth.wall_count).all(axis=1)
        for c in np.flatnonzero(ok):
            ok[c] = _walls_meet_in_view(truth, c, pose, seen_points, seen_line)
        corners = np.flatnonzero(ok)
    doors = np.zeros(0, dtype=int)
    if len(truth.door_jambs):
        jambs = truth.door_jambs.reshape(-1, 2)
        ok = in_sight(pose, jambs, truth.world, laser, DOOR_VISIBLE_RANGE).reshape(-1, 2)
        doors = np.flatnonzero(ok.all(axis=1))
    return PoseTruth(tuple(walls), corners, doors)
