"""The second robot, the object of the following task: a disc moving along a scripted path.

The path is a polyline of waypoints (map frame, metres) travelled at a constant speed (m/s) from
the first waypoint to the last, where the robot stops. It is a kinematic body: nothing pushes it,
the simulated robot bumps into it (a hit) and the laser and the sonars see it as a disc. It never
drives into the simulated robot: when its next position would bring the two discs closer than a
small gap, it waits where it is until the way is clear.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import pymunk

from tsrrlca.sim.geometry import Pose, segment_clearance
from tsrrlca.sim.maps import Map


@dataclass(frozen=True)
class ScriptedPath:
    """A polyline of ``(K, 2)`` waypoints (m) travelled at ``speed`` (m/s); ``K >= 1``.

    A single waypoint is a target that stands still (heading 0).
    """

    waypoints: np.ndarray
    speed: float

    def __post_init__(self) -> None:
        points = np.asarray(self.waypoints, dtype=float)
        if points.ndim != 2 or points.shape[1] != 2 or len(points) < 1:
            raise ValueError(
                f"ScriptedPath.waypoints: expected a (K, 2) array with K >= 1, got shape "
                f"{points.shape}"
            )
        if not np.isfinite(points).all():
            raise ValueError("ScriptedPath.waypoints: expected finite coordinates")
        if not (math.isfinite(self.speed) and self.speed >= 0.0):
            raise ValueError(
                f"ScriptedPath.speed: expected a finite speed >= 0 m/s, got {self.speed}"
            )
        object.__setattr__(self, "waypoints", points)

    @cached_property
    def cumulative(self) -> np.ndarray:
        """``(K,)`` arc length (m) from the first waypoint to each waypoint."""
        legs = np.linalg.norm(np.diff(self.waypoints, axis=0), axis=1)
        return np.concatenate([[0.0], np.cumsum(legs)])

    @property
    def length(self) -> float:
        """Total length (m)."""
        return float(self.cumulative[-1])

    def pose_at(self, s: float) -> Pose:
        """The pose at arc length ``s`` (m, clipped to the path): position on the polyline and
        heading of the leg it lies on (the last leg's heading past the end)."""
        if len(self.waypoints) == 1:
            return Pose(self.waypoints[0, 0], self.waypoints[0, 1], 0.0)
        s = min(max(s, 0.0), self.length)
        leg = int(np.searchsorted(self.cumulative, s, side="right")) - 1
        leg = min(max(leg, 0), len(self.waypoints) - 2)
        a, b = self.waypoints[leg], self.waypoints[leg + 1]
        span = self.cumulative[leg + 1] - self.cumulative[leg]
        frac = 0.0 if span == 0.0 else (s - self.cumulative[leg]) / span
        x, y = a + frac * (b - a)
        return Pose(x, y, _leg_heading(self.waypoints, leg))


def _leg_heading(waypoints: np.ndarray, leg: int) -> float:
    """Heading (rad) of the last non-degenerate leg at or before ``leg``, 0 if there is none."""
    for i in range(leg, -1, -1):
        dx, dy = waypoints[i + 1] - waypoints[i]
        if dx != 0.0 or dy != 0.0:
            return math.atan2(dy, dx)
    return 0.0


class TargetRobot:
    """The moving target as a kinematic disc in a pymunk space, following a :class:`ScriptedPath`.

    Args:
        space: the space to add the body and the shape to.
        path: the path and its speed.
        radius: the disc's radius (m).
        min_gap: the smallest gap (m) it leaves between itself and the simulated robot.
    """

    def __init__(
        self, space: pymunk.Space, path: ScriptedPath, *, radius: float, min_gap: float
    ) -> None:
        self.path = path
        self.radius = radius
        self.min_gap = min_gap
        self.travelled = 0.0  # arc length reached along the path (m)
        start = path.pose_at(0.0)
        self.body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        self.body.position = (start.x, start.y)
        self.body.angle = start.theta
        self.shape = pymunk.Circle(self.body, radius)
        self.shape.friction = 0.0
        space.add(self.body, self.shape)

    @property
    def pose(self) -> Pose:
        """Position of the body and heading of the path leg it is on."""
        x, y = self.body.position
        return Pose(x, y, self.path.pose_at(self.travelled).theta)

    @property
    def circle(self) -> tuple[float, float, float]:
        """``(x, y, radius)`` in metres, as the sensors' ``circles`` argument wants it."""
        x, y = self.body.position
        return (x, y, self.radius)

    def drive(self, substep: float, robot_xy: tuple[float, float], robot_radius: float) -> None:
        """Set the body's velocity so that the next physics substep takes it along the path.

        It waits (zero velocity) when the step would bring it closer to the robot at
        ``robot_xy`` than ``robot_radius + radius + min_gap`` and closer than it is now.
        """
        ahead = min(self.travelled + self.path.speed * substep, self.path.length)
        goal = self.path.pose_at(ahead)
        x, y = self.body.position
        keep = robot_radius + self.radius + self.min_gap
        now = math.hypot(x - robot_xy[0], y - robot_xy[1])
        then = math.hypot(goal.x - robot_xy[0], goal.y - robot_xy[1])
        if then < keep and then < now:
            self.body.velocity = (0.0, 0.0)
            return
        self.travelled = ahead
        self.body.velocity = ((goal.x - x) / substep, (goal.y - y) / substep)
        self.body.angle = goal.theta


def path_clearance(waypoints: np.ndarray, segments: np.ndarray) -> float:
    """The smallest distance (m) between the polyline ``waypoints`` (K, 2) and ``segments``."""
    points = np.asarray(waypoints, dtype=float).reshape(-1, 2)
    if len(points) == 1:
        return segment_clearance(points[0], points[0], segments)
    return min(segment_clearance(a, b, segments) for a, b in itertools.pairwise(points))


def random_path(
    map: Map,
    rng: np.random.Generator,
    start: tuple[float, float],
    *,
    clearance: float,
    legs: int = 4,
    leg_length: tuple[float, float] = (1.0, 4.0),
    attempts: int = 200,
) -> np.ndarray:
    """A random polyline through the map's free space, starting at ``start``.

    Each leg has a direction drawn uniformly and a length drawn uniformly from ``leg_length`` (m);
    a draw is kept when its end lies in free space and the whole leg stays ``clearance`` (m) away
    from walls and obstacles. After ``attempts`` rejected draws for one leg the path ends early.

    Returns:
        ``(K, 2)`` waypoints with ``2 <= K <= legs + 1``.

    Raises:
        ValueError: if not even one leg can be drawn from ``start``.
    """
    points = [np.asarray(start, dtype=float)]
    for _ in range(legs):
        leg = _draw_leg(map, rng, points[-1], clearance, leg_length, attempts)
        if leg is None:
            break
        points.append(leg)
    if len(points) < 2:
        raise ValueError(
            f"random_path: no free straight leg of {leg_length[0]}-{leg_length[1]} m with "
            f"{clearance} m clearance leaves ({start[0]:.2f}, {start[1]:.2f}) in map {map.name!r}"
        )
    return np.array(points)


def _draw_leg(
    map: Map,
    rng: np.random.Generator,
    origin: np.ndarray,
    clearance: float,
    leg_length: tuple[float, float],
    attempts: int,
) -> np.ndarray | None:
    for _ in range(attempts):
        direction = rng.uniform(-math.pi, math.pi)
        length = rng.uniform(*leg_length)
        end = origin + length * np.array([math.cos(direction), math.sin(direction)])
        # The cheap vectorised test first: most rejected legs run into a wall.
        if segment_clearance(origin, end, map.segments) < clearance:
            continue
        if map.is_free(end[0], end[1], clearance):
            return end
    return None
