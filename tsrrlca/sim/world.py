"""The simulated world: a map's walls and obstacles, the robot, an optional moving target.

One :meth:`World.step` is one control period of :attr:`SimConfig.dt` seconds (0.5 s), run as a
fixed number of physics substeps (50 of 10 ms). A command is ``(speed, turn)``: forward speed in
m/s and the heading change in radians requested over the period, clipped to the robot's limits
(|speed| <= 0.7 m/s, |turn| / dt <= 300 deg/s, so one step turns at most 150 deg). The step
reports the pose reached, the odometer (realised mean forward speed and heading change), and every
wall, obstacle or target the robot hit. See ``docs/simulator.md`` for the model in full.

Everything random (sensor noise) comes from the generator passed to :class:`World`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np
import pymunk

from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.maps import Map
from tsrrlca.sim.robot import Robot
from tsrrlca.sim.sensors import LaserConfig, Scan, SonarConfig, read_scan
from tsrrlca.sim.target import ScriptedPath, TargetRobot, path_clearance


@dataclass(frozen=True)
class SimConfig:
    """Every number of the simulation. Units: s, m, kg, N, rad."""

    dt: float = 0.5  # control period (s)
    substeps: int = 50  # physics steps per control period
    robot_radius: float = 0.25  # (m)
    robot_mass: float = 30.0  # (kg)
    max_speed: float = 0.7  # |forward speed| limit (m/s)
    max_turn_rate: float = math.radians(300.0)  # |turn rate| limit (rad/s)
    drive_max_force: float = 3.0e3  # the drive's force limit (N): 0.7 m/s in 7 ms
    drive_max_torque: float = 1.0e3  # the drive's torque limit (N m): reverses a turn in 10 ms
    wall_radius: float = 0.02  # half thickness of walls and obstacle edges (m)
    collision_slop: float = 0.001  # overlap the contact solver allows (m)
    solver_iterations: int = 10
    hit_impulse: float = 1.0e-3  # smallest contact impulse (N s) that counts as a hit
    target_radius: float = 0.25  # the moving target's disc (m)
    target_min_gap: float = 0.05  # the target waits rather than come closer to the robot (m)
    laser: LaserConfig = field(default_factory=LaserConfig)
    sonar: SonarConfig = field(default_factory=SonarConfig)

    def __post_init__(self) -> None:
        positive = (
            "dt",
            "robot_radius",
            "robot_mass",
            "max_speed",
            "max_turn_rate",
            "drive_max_force",
            "drive_max_torque",
            "target_radius",
        )
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"SimConfig.{name}: expected a finite number > 0, got {value!r}")
        if self.substeps < 1 or self.solver_iterations < 1:
            raise ValueError(
                f"SimConfig: expected substeps >= 1 and solver_iterations >= 1, got "
                f"{self.substeps} and {self.solver_iterations}"
            )
        travel = self.max_speed * self.substep
        if travel > self.wall_radius:
            raise ValueError(
                f"SimConfig.substeps: one substep at max_speed moves {travel:.4f} m, more than "
                f"the walls' half thickness ({self.wall_radius} m); use more substeps so that the "
                f"robot never reaches a wall's centre line"
            )

    @property
    def substep(self) -> float:
        """Length of one physics substep (s)."""
        return self.dt / self.substeps

    @property
    def max_turn(self) -> float:
        """The largest heading change of one control step (rad): 150 deg by default."""
        return self.max_turn_rate * self.dt


class ContactKind(StrEnum):
    """What the robot touched."""

    WALL = "wall"
    OBSTACLE = "obstacle"
    TARGET = "target"


@dataclass(frozen=True, slots=True)
class Contact:
    """The first moment, in one control step, the robot pressed against one thing."""

    kind: ContactKind
    name: str  # "wall 3" (row 3 of Map.walls), the obstacle's name, or "target"
    point: tuple[float, float]  # where the two touched (m, map frame)
    time: float  # simulated time (s) at the end of the substep it happened in


@dataclass(frozen=True, slots=True)
class Odometry:
    """What the odometer measured over the last control step."""

    speed: float  # realised mean forward speed (m/s)
    turn: float  # realised heading change (rad)


@dataclass(frozen=True, slots=True)
class StepResult:
    """The outcome of one control step."""

    pose: Pose  # after the step (map frame)
    odometry: Odometry
    hit: bool  # the robot hit a wall, an obstacle or the target during the step
    contacts: tuple[Contact, ...]  # one per thing hit, in time order
    time: float  # simulated time at the end of the step (s)
    command: tuple[float, float]  # the (speed m/s, turn rad) executed, after the limits


class _ContactLog:
    """Collects the robot's contacts from pymunk's post-solve callback during a control step."""

    def __init__(
        self,
        labels: dict[pymunk.Shape, tuple[ContactKind, str]],
        threshold: float,
        clock: Callable[[], float],
    ) -> None:
        self.labels = labels
        self.threshold = threshold
        self.clock = clock  # the simulated time at the end of the running substep (s)
        self._found: dict[tuple[ContactKind, str], Contact] = {}

    def post_solve(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: object) -> None:
        """A contact counts when it had to push the robot back (impulse above the threshold)."""
        if arbiter.total_impulse.length <= self.threshold:
            return
        first, second = arbiter.shapes
        label = self.labels.get(second) or self.labels.get(first)
        if label is None or label in self._found:
            return
        points = arbiter.contact_point_set.points
        x, y = points[0].point_a if points else (math.nan, math.nan)
        self._found[label] = Contact(label[0], label[1], (x, y), self.clock())

    def take(self) -> tuple[Contact, ...]:
        """The contacts collected since the last call, in time order; the log is emptied."""
        found = tuple(self._found.values())
        self._found = {}
        return found


@dataclass
class _Physics:
    """The pymunk objects of one episode."""

    space: pymunk.Space
    robot: Robot
    target: TargetRobot | None
    log: _ContactLog


class World:
    """A map with walls and obstacles, the robot and, optionally, a moving target.

    Args:
        map: the building (walls, obstacles); its segments are walls of ``wall_radius``.
        rng: the source of all randomness (sensor noise).
        config: every number of the simulation.

    Call :meth:`reset` before the first :meth:`step`.
    """

    def __init__(self, map: Map, *, rng: np.random.Generator, config: SimConfig = SimConfig()):
        self.map = map
        self.config = config
        self._rng = rng
        self._segments = map.segments
        self._physics: _Physics | None = None
        self._substeps_done = 0

    # ----------------------------------------------------------------------------- episode
    def reset(
        self,
        pose: Pose,
        target_path: np.ndarray | None = None,
        target_speed: float = 0.3,
    ) -> None:
        """Place the robot at ``pose`` at rest, time 0, and the target (if any) at the start of
        ``target_path`` ((K, 2) waypoints, m) that it will follow at ``target_speed`` (m/s).

        Raises:
            ValueError: the robot or the target path overlaps a wall or an obstacle, the target
                starts on the robot, or the target is faster than the robot's speed limit.
        """
        self._check_pose(pose)
        path = None
        if target_path is not None:
            path = ScriptedPath(np.asarray(target_path, dtype=float), float(target_speed))
            self._check_path(path, pose)
        self._physics = self._build(pose, path)
        self._substeps_done = 0

    def step(self, speed: float, turn: float) -> StepResult:
        """Run one control period with forward ``speed`` (m/s) and heading change ``turn`` (rad).

        Both are clipped to the limits of :class:`SimConfig`; ``StepResult.command`` holds what
        was executed.
        """
        physics = self._require_reset()
        speed, turn = self.clip_command(speed, turn)
        h = self.config.substep
        start_angle = physics.robot.angle
        physics.robot.command(speed, turn / self.config.dt, h)
        forward = self._run_substeps(physics, h)
        contacts = physics.log.take()
        odometry = Odometry(forward / self.config.dt, physics.robot.angle - start_angle)
        return StepResult(
            pose=physics.robot.pose,
            odometry=odometry,
            hit=bool(contacts),
            contacts=contacts,
            time=self.time,
            command=(speed, turn),
        )

    def scan(self) -> Scan:
        """The laser and sonar readings at the robot's current pose, with noise from the world's
        generator; the target, if any, is an occluding disc."""
        physics = self._require_reset()
        circles = None if physics.target is None else np.array([physics.target.circle])
        cfg = self.config
        return read_scan(
            physics.robot.pose, self._segments, circles, cfg.laser, cfg.sonar, rng=self._rng
        )

    def clip_command(self, speed: float, turn: float) -> tuple[float, float]:
        """``(speed, turn)`` clipped to the speed and turn-rate limits; ValueError if not finite."""
        if not (math.isfinite(speed) and math.isfinite(turn)):
            raise ValueError(f"World.step: expected finite speed and turn, got {speed!r}, {turn!r}")
        cfg = self.config
        return (
            float(min(max(speed, -cfg.max_speed), cfg.max_speed)),
            float(min(max(turn, -cfg.max_turn), cfg.max_turn)),
        )

    # ----------------------------------------------------------------------------- state
    @property
    def pose(self) -> Pose:
        """The robot's pose (map frame)."""
        return self._require_reset().robot.pose

    @property
    def time(self) -> float:
        """Simulated time since :meth:`reset` (s)."""
        return self._substeps_done * self.config.substep

    @property
    def target_pose(self) -> Pose | None:
        """The moving target's pose, or None when the episode has no target."""
        target = self._require_reset().target
        return None if target is None else target.pose

    @property
    def target_trail(self) -> np.ndarray | None:
        """``(K, 2)`` where the target has been (m): the waypoints of its path it has passed,
        oldest first, then its position now; None when the episode has no target."""
        target = self._require_reset().target
        if target is None:
            return None
        path, pose = target.path, target.pose
        passed = path.waypoints[path.cumulative < target.travelled]
        return np.vstack([passed, [[pose.x, pose.y]]])

    @property
    def target_finished(self) -> bool:
        """True once the target has reached the end of its path (False without a target)."""
        target = self._require_reset().target
        return target is not None and target.travelled >= target.path.length

    # ----------------------------------------------------------------------------- internals
    def _run_substeps(self, physics: _Physics, h: float) -> float:
        """The physics substeps of one control period; the forward distance travelled (m).

        Forward travel is summed substep by substep along the heading at the substep's middle.
        """
        robot, target, space = physics.robot, physics.target, physics.space
        body = robot.body
        (x0, y0), a0 = body.position, body.angle
        forward = 0.0
        for _ in range(self.config.substeps):
            robot.drive(h, a0)
            if target is not None:
                target.drive(h, (x0, y0), self.config.robot_radius)
            self._substeps_done += 1
            space.step(h)
            (x1, y1), a1 = body.position, body.angle
            mid = 0.5 * (a0 + a1)
            forward += (x1 - x0) * math.cos(mid) + (y1 - y0) * math.sin(mid)
            x0, y0, a0 = x1, y1, a1
        return forward

    def _build(self, pose: Pose, path: ScriptedPath | None) -> _Physics:
        cfg = self.config
        space = pymunk.Space()
        space.collision_slop = cfg.collision_slop
        space.iterations = cfg.solver_iterations
        labels = _add_static_geometry(space, self.map, cfg.wall_radius)
        robot = Robot(
            space,
            pose,
            radius=cfg.robot_radius,
            mass=cfg.robot_mass,
            max_force=cfg.drive_max_force,
            max_torque=cfg.drive_max_torque,
        )
        target = None
        if path is not None:
            target = TargetRobot(space, path, radius=cfg.target_radius, min_gap=cfg.target_min_gap)
            labels[target.shape] = (ContactKind.TARGET, "target")
        log = _ContactLog(labels, cfg.hit_impulse, clock=lambda: self.time)
        robot.shape.collision_type = _ROBOT_COLLISION_TYPE
        space.on_collision(_ROBOT_COLLISION_TYPE, None, post_solve=log.post_solve)
        return _Physics(space, robot, target, log)

    def _require_reset(self) -> _Physics:
        if self._physics is None:
            raise RuntimeError("World: call reset(pose) before step(), scan() or the state")
        return self._physics

    def _check_pose(self, pose: Pose) -> None:
        cfg = self.config
        inside = 0.0 <= pose.x <= self.map.width and 0.0 <= pose.y <= self.map.height
        gap = float(self.map.clearance(np.array([[pose.x, pose.y]]))[0])
        in_obstacle = any(o.contains(np.array([[pose.x, pose.y]]))[0] for o in self.map.obstacles)
        if not inside or in_obstacle or gap < cfg.robot_radius + cfg.wall_radius:
            raise ValueError(
                f"World.reset: pose ({pose.x:.3f}, {pose.y:.3f}) in map {self.map.name!r} is not "
                f"free: expected a point inside the map, outside obstacles, at least "
                f"{cfg.robot_radius + cfg.wall_radius:.3f} m from walls (got {gap:.3f} m)"
            )

    def _check_path(self, path: ScriptedPath, pose: Pose) -> None:
        cfg = self.config
        if path.speed > cfg.max_speed:
            raise ValueError(
                f"World.reset: target_speed {path.speed} m/s exceeds the robots' limit "
                f"{cfg.max_speed} m/s"
            )
        gap = path_clearance(path.waypoints, self._segments)
        if gap < cfg.target_radius + cfg.wall_radius:
            raise ValueError(
                f"World.reset: target_path comes {gap:.3f} m from a wall or obstacle in map "
                f"{self.map.name!r}; expected >= {cfg.target_radius + cfg.wall_radius:.3f} m"
            )
        start = path.pose_at(0.0)
        if math.hypot(start.x - pose.x, start.y - pose.y) < cfg.robot_radius + cfg.target_radius:
            raise ValueError("World.reset: target_path starts on the robot; expected two apart")


_ROBOT_COLLISION_TYPE = 1


def _add_static_geometry(
    space: pymunk.Space, map: Map, radius: float
) -> dict[pymunk.Shape, tuple[ContactKind, str]]:
    """Add the map's walls and obstacle edges as static segments of ``radius`` (m).

    Returns the label (kind, name) of every shape added, for the contact log.
    """
    labels: dict[pymunk.Shape, tuple[ContactKind, str]] = {}
    walls = np.asarray(map.walls, dtype=float).reshape(-1, 4)
    for i, (x1, y1, x2, y2) in enumerate(walls):
        labels[_static_segment(space, (x1, y1), (x2, y2), radius)] = (ContactKind.WALL, f"wall {i}")
    for obstacle in map.obstacles:
        for x1, y1, x2, y2 in obstacle.edges():
            shape = _static_segment(space, (x1, y1), (x2, y2), radius)
            labels[shape] = (ContactKind.OBSTACLE, obstacle.name)
    return labels


def _static_segment(
    space: pymunk.Space, a: tuple[float, float], b: tuple[float, float], radius: float
) -> pymunk.Segment:
    shape = pymunk.Segment(space.static_body, a, b, radius)
    shape.friction = 0.0
    space.add(shape)
    return shape
