"""Gymnasium environments of the paper's two tasks: navigating to a goal and following a robot.

Importing this module registers them (see :func:`register_envs`)::

    import gymnasium as gym
    import tsrrlca.sim.env  # noqa: F401  (registers the ids)

    env = gym.make("tsrrlca/Navigation-v0")              # Map 1 (maps/map1.yaml)
    env = gym.make("tsrrlca/Following-v0", map="map3")    # or a path to any map file
    obs, info = env.reset(seed=0, options={"start": (2.0, 4.5, 0.0), "goal": "office_1"})

The tasks' rewards and ends are defined once, in :mod:`tsrrlca.sim.tasks`, for these
environments and for the learners' episodes (:mod:`tsrrlca.learning.episodes`).

The action is normalised to ``[-1, 1]^2`` (Gymnasium's recommendation for Box actions); it maps
linearly onto ``(speed, turn)`` within the robot's limits, see :func:`action_to_command`.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from tsrrlca.sim.geometry import Pose, segment_clearance, wrap_angle
from tsrrlca.sim.mapfile import load_map, resolve_map_path
from tsrrlca.sim.maps import Map
from tsrrlca.sim.sensors import Scan
from tsrrlca.sim.target import random_path
from tsrrlca.sim.tasks import Rewards, task_reached
from tsrrlca.sim.world import SimConfig, StepResult, World

NAVIGATION_ID = "tsrrlca/Navigation-v0"
FOLLOWING_ID = "tsrrlca/Following-v0"
MAX_EPISODE_STEPS = 400  # 200 s of simulated time
DEFAULT_MAP = "map1"  # the paper's training map, maps/map1.yaml

_REGISTRATIONS = (
    (NAVIGATION_ID, "tsrrlca.sim.env:NavigationEnv"),
    (FOLLOWING_ID, "tsrrlca.sim.env:FollowingEnv"),
)


def register_envs() -> None:
    """Register the environments with Gymnasium; calling it again does nothing."""
    for env_id, entry_point in _REGISTRATIONS:
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry_point, max_episode_steps=MAX_EPISODE_STEPS)


def action_to_command(action: np.ndarray, config: SimConfig) -> tuple[float, float]:
    """A normalised action ``(a_speed, a_turn)`` in ``[-1, 1]^2`` as ``(speed m/s, turn rad)``.

    ``speed = a_speed * max_speed`` and ``turn = a_turn * max_turn`` (0.7 m/s and 150 deg by
    default); values outside ``[-1, 1]`` are clipped.
    """
    a = np.clip(np.asarray(action, dtype=float).reshape(2), -1.0, 1.0)
    return float(a[0] * config.max_speed), float(a[1] * config.max_turn)


def command_to_action(speed: float, turn: float, config: SimConfig) -> np.ndarray:
    """The normalised action (float32, shape (2,)) of a ``(speed m/s, turn rad)`` command.

    For instance the paper's ``go front, turn left`` (0.5 m/s, 90 deg) is about (0.714, 0.6).
    """
    action = np.array([speed / config.max_speed, turn / config.max_turn])
    return np.clip(action, -1.0, 1.0).astype(np.float32)


def load_env_map(map: Map | str | Path) -> Map:
    """A :class:`Map` as given, or read from a map file, or a bundled map by name (``"map1"``)."""
    if isinstance(map, Map):
        return map
    return load_map(resolve_map_path(map))


def draw_free_point(
    map: Map,
    rng: np.random.Generator,
    clearance: float,
    accept: Callable[[float, float], bool] | None = None,
    attempts: int = 1000,
) -> tuple[float, float]:
    """A point drawn uniformly from the map's free space with ``clearance`` (m) to walls and
    obstacles (:meth:`Map.sample_free_point`) that also meets ``accept(x, y)``, if given.

    Raises:
        ValueError: if no such point is found in ``attempts`` draws.
    """
    for _ in range(attempts):
        x, y = map.sample_free_point(rng, clearance)
        if accept is None or accept(x, y):
            return x, y
    raise ValueError(
        f"map {map.name!r}: no free point with {clearance:.2f} m clearance meets the task's "
        f"conditions in {attempts} draws; pass the start and goal in the reset options"
    )


def observation_space(map: Map, config: SimConfig) -> spaces.Box:
    """The float32 Box of ``[laser ranges, sonar ranges, goal distance, goal bearing]``."""
    beams, sonars = config.laser.beams, len(config.sonar.angles_deg)
    low = np.concatenate([np.zeros(beams + sonars + 1), [-math.pi]])
    high = np.concatenate(
        [
            np.full(beams, config.laser.max_range),
            np.full(sonars, config.sonar.max_range),
            [math.hypot(map.width, map.height), math.pi],
        ]
    )
    return spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)


def _as_pose(value: Any, map: Map, field: str) -> Pose:
    """``options[field]`` as a Pose: a Pose, an ``(x, y, theta)`` triple or a start's name."""
    if isinstance(value, Pose):
        return value
    if isinstance(value, str):
        if value not in map.starts:
            raise ValueError(
                f"options[{field!r}]: map {map.name!r} has no start {value!r}; it has "
                f"{sorted(map.starts)}"
            )
        return map.starts[value]
    return Pose(*_floats(value, 3, field, "(x, y, theta)"))


def _as_point(value: Any, map: Map, field: str) -> tuple[float, float]:
    """``options[field]`` as a point inside the map: an ``(x, y)`` pair or a goal's name."""
    if isinstance(value, str):
        if value not in map.goals:
            raise ValueError(
                f"options[{field!r}]: map {map.name!r} has no goal {value!r}; it has "
                f"{sorted(map.goals)}"
            )
        value = map.goals[value]
    x, y = _floats(value, 2, field, "(x, y)")
    if not (0.0 <= x <= map.width and 0.0 <= y <= map.height):
        raise ValueError(
            f"options[{field!r}]: ({x}, {y}) lies outside map {map.name!r} "
            f"(0..{map.width} x 0..{map.height} m)"
        )
    return x, y


def _floats(value: Any, count: int, field: str, form: str) -> list[float]:
    """``value`` as ``count`` finite floats, or a ValueError naming ``options[field]``."""
    try:
        numbers = [float(v) for v in value]
    except (TypeError, ValueError):
        numbers = []
    if len(numbers) != count or not all(math.isfinite(v) for v in numbers):
        raise ValueError(f"options[{field!r}]: expected {form} as finite numbers, got {value!r}")
    return numbers


def _check_options(options: dict[str, Any] | None, allowed: tuple[str, ...]) -> dict[str, Any]:
    options = dict(options or {})
    unknown = sorted(set(options) - set(allowed))
    if unknown:
        raise ValueError(f"reset options: unknown key(s) {unknown}; expected some of {allowed}")
    return options


@dataclass(frozen=True, slots=True)
class _Sensed:
    """What the robot perceives after a reset or a step: the observation's and info's source."""

    scan: Scan
    pose: Pose
    goal: tuple[float, float]
    goal_distance: float  # from the robot's centre to the goal's (m)
    goal_bearing: float  # in the robot frame, left positive (rad)
    reached: bool


class _RobotTaskEnv(gym.Env[np.ndarray, np.ndarray], ABC):
    """What both tasks share: the world, the spaces, the observation, the rewards."""

    metadata = {"render_modes": [], "render_fps": 2}  # noqa: RUF012 (Gymnasium's convention)

    def __init__(
        self,
        map: Map | str | Path = DEFAULT_MAP,
        *,
        config: SimConfig | None = None,
        goal_tolerance: float = 0.5,
        goal_reward: float = 100.0,
        hit_reward: float = -20.0,
        terminate_on_hit: bool = False,
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None:
            raise ValueError(f"render_mode: this environment does not render, got {render_mode!r}")
        self.map = load_env_map(map)
        self.config = config if config is not None else SimConfig()
        self.goal_tolerance = goal_tolerance
        self.goal_reward = goal_reward
        self.hit_reward = hit_reward
        #: The task's rewards (:mod:`tsrrlca.sim.tasks`, as the learners' episodes).
        self.rewards = Rewards(goal=goal_reward, hit=hit_reward, goal_tolerance=goal_tolerance)
        self.terminate_on_hit = terminate_on_hit
        self.render_mode = render_mode
        self.observation_space = observation_space(self.map, self.config)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.world: World | None = None
        self._last: StepResult | None = None
        self._sensed: _Sensed | None = None
        # Clearance kept by drawn starts, goals and paths (m).
        self._clearance = self.config.robot_radius + self.config.wall_radius + 0.1

    # ---------------------------------------------------------------- what a task defines
    @abstractmethod
    def goal_xy(self) -> tuple[float, float]:
        """The goal's position (map frame, m)."""

    @abstractmethod
    def goal_reached(self, distance: float) -> bool:
        """True when the robot, ``distance`` metres from the goal's centre, has reached it."""

    # ---------------------------------------------------------------- the Gymnasium API
    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        world = self._require_world()
        self._last = world.step(*action_to_command(action, self.config))
        self._sensed = self._sense()
        reward = self.rewards.of(self._sensed.reached, self._last.hit)
        terminated = self._sensed.reached or (self._last.hit and self.terminate_on_hit)
        return self._get_obs(), float(reward), bool(terminated), False, self._get_info()

    def _start_world(self, pose: Pose, **target: Any) -> None:
        """A fresh world on the env's generator, the robot at ``pose``, and its first reading."""
        self.world = World(self.map, rng=self.np_random, config=self.config)
        self.world.reset(pose, **target)
        self._last = None
        self._sensed = self._sense()

    def _sense(self) -> _Sensed:
        """Scan, and place the goal relative to the robot."""
        world = self._require_world()
        pose, (gx, gy) = world.pose, self.goal_xy()
        distance = math.hypot(gx - pose.x, gy - pose.y)
        bearing = float(wrap_angle(math.atan2(gy - pose.y, gx - pose.x) - pose.theta))
        return _Sensed(world.scan(), pose, (gx, gy), distance, bearing, self.goal_reached(distance))

    def _get_obs(self) -> np.ndarray:
        sensed = self._sensed
        goal = np.array([sensed.goal_distance, sensed.goal_bearing])
        obs = np.concatenate([sensed.scan.laser_ranges, sensed.scan.sonar_ranges, goal])
        return np.clip(obs, self.observation_space.low, self.observation_space.high).astype(
            np.float32
        )

    def _get_info(self) -> dict[str, Any]:
        sensed, last = self._sensed, self._last
        return {
            "pose": (sensed.pose.x, sensed.pose.y, sensed.pose.theta),
            "goal": sensed.goal,
            "goal_distance": sensed.goal_distance,
            "is_success": sensed.reached,
            "hit": bool(last is not None and last.hit),
            "contacts": () if last is None else tuple(c.kind.value for c in last.contacts),
            "odometry": (0.0, 0.0) if last is None else (last.odometry.speed, last.odometry.turn),
            "command": (0.0, 0.0) if last is None else last.command,
            "time": self._require_world().time,
        }

    def _require_world(self) -> World:
        if self.world is None:
            raise RuntimeError("call reset() before step()")
        return self.world

    def _draw_heading(self) -> float:
        return float(self.np_random.uniform(-math.pi, math.pi))


class NavigationEnv(_RobotTaskEnv):
    """Drive the robot to a goal position in a building.

    ## Description

    The navigation task of Zaragoza & Morales (2010): a differential-drive robot, a disc of
    0.25 m radius with a 180 deg front laser (181 beams, 8 m) and four back sonars (at -170,
    -150, 150 and 170 deg, 6 m), must reach a goal point in a house- or office-like map without
    hitting walls or obstacles. One step is a 0.5 s control period of the pymunk simulator
    (:mod:`tsrrlca.sim.world`).

    ## Action Space

    ``Box(-1, 1, (2,), float32)``, mapped linearly onto the robot's limits:

    | Num | Action | -1 | +1 | Unit |
    |-----|--------|----|----|------|
    | 0   | forward speed | -0.7 | 0.7 | m/s |
    | 1   | turn: heading change over the step, left positive | -150 | 150 | deg |

    Use :func:`command_to_action` to give ``(speed, turn)`` commands; the paper's discrete
    actions are speeds 0.5/0/-0.5 m/s and turns of 0, +-45, +-90, +-135 deg.

    ## Observation Space

    ``Box(float32)`` of ``B + S + 2`` values (187 with the default sensors):

    | Num | Observation | Min | Max | Unit |
    |-----|-------------|-----|-----|------|
    | 0 .. B-1 | laser ranges, right (-90 deg) to left (+90 deg) | 0 | 8 | m |
    | B .. B+S-1 | sonar ranges at -170, -150, 150, 170 deg | 0 | 6 | m |
    | B+S | distance to the goal | 0 | map diagonal | m |
    | B+S+1 | bearing of the goal in the robot frame, left positive | -pi | pi | rad |

    Ranges carry Gaussian noise (0.01 m) drawn from the env's ``np_random``; a beam that sees
    nothing reads the maximum range.

    ## Rewards

    +100 on the step the robot's centre comes within ``goal_tolerance`` (0.5 m) of the goal;
    otherwise -20 on a step in which the robot hit a wall or an obstacle; 0 otherwise.

    ## Starting State

    ``options["start"]`` (a :class:`~tsrrlca.sim.geometry.Pose`, ``(x, y, theta)`` or the name of
    one of the map's starts) and ``options["goal"]`` (``(x, y)`` or the name of one of the map's
    goals). Otherwise the start is drawn uniformly from the map's free space (0.1 m of margin
    beyond the robot's radius to walls), heading uniform, and the goal likewise at a Manhattan
    distance of ``task_length`` (2 to 18 m, the paper's range) from the start.

    ## Episode End

    1. Termination: the goal is reached.
    2. Termination: a hit, only with ``terminate_on_hit=True``.
    3. Truncation: 400 steps (200 s), set by the registration's ``max_episode_steps``.

    ## Info

    ``pose`` (x, y, theta), ``goal``, ``goal_distance``, ``is_success``, ``hit``, ``contacts``
    (kinds hit this step), ``odometry`` (realised speed m/s, turn rad), ``command`` (executed),
    ``time`` (s). ``env.unwrapped.world`` is the :class:`~tsrrlca.sim.world.World`.

    ## Arguments

    ``map`` (a :class:`~tsrrlca.sim.maps.Map` or a map file; Map 1 by default), ``config``
    (:class:`~tsrrlca.sim.world.SimConfig`), ``goal_tolerance``, ``goal_reward``, ``hit_reward``,
    ``terminate_on_hit``, ``task_length`` ((min, max) Manhattan distance of drawn goals, m).

    ## Version History

    * v0: first version.
    """

    def __init__(
        self,
        map: Map | str | Path = DEFAULT_MAP,
        *,
        task_length: tuple[float, float] = (2.0, 18.0),
        **kwargs: Any,
    ) -> None:
        super().__init__(map, **kwargs)
        self.task_length = task_length
        self._goal: tuple[float, float] = (0.0, 0.0)

    def goal_xy(self) -> tuple[float, float]:
        return self._goal

    def goal_reached(self, distance: float) -> bool:
        return task_reached("navigate", distance, self.goal_tolerance, self.config)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        options = _check_options(options, ("start", "goal"))
        if "start" in options:
            start = _as_pose(options["start"], self.map, "start")
        else:
            x, y = draw_free_point(self.map, self.np_random, self._clearance)
            start = Pose(x, y, self._draw_heading())
        if "goal" in options:
            self._goal = _as_point(options["goal"], self.map, "goal")
        else:
            self._goal = self._draw_goal(start)
        self._start_world(start)
        return self._get_obs(), self._get_info()

    def _draw_goal(self, start: Pose) -> tuple[float, float]:
        low, high = self.task_length

        def far_enough(x: float, y: float) -> bool:
            return low <= abs(x - start.x) + abs(y - start.y) <= high

        return draw_free_point(self.map, self.np_random, self._clearance, far_enough)


class FollowingEnv(_RobotTaskEnv):
    """Catch up with a second robot that drives along a path.

    ## Description

    The following task of Zaragoza & Morales (2010). The robot of :class:`NavigationEnv` must
    reach another robot (a disc of 0.25 m radius) that drives along a polyline at constant speed,
    seen by the laser and the sonars like any object and collidable; it stops at the path's end
    and waits whenever the robot stands in its way.

    ## Action Space

    As :class:`NavigationEnv`: ``Box(-1, 1, (2,), float32)`` onto (speed +-0.7 m/s, turn
    +-150 deg).

    ## Observation Space

    As :class:`NavigationEnv`, the goal being the target robot's centre: laser ranges, sonar
    ranges, then the distance (m) and the bearing (rad) of the target.

    ## Rewards

    +100 on the step the gap between the two discs (centre distance minus both radii) is at most
    ``goal_tolerance`` (0.5 m), with ``wait_for_target=True`` only once the target has come to
    the end of its path (the learners' test); otherwise -20 on a step in which the robot hit a
    wall, an obstacle or the target; 0 otherwise.

    ## Starting State

    ``options["target_path"]`` ((K, 2) waypoints, m) and ``options["target_speed"]`` (m/s,
    default ``target_speed`` = 0.3) give the target's route; otherwise a path of up to 4 straight
    legs of 1 to 4 m is drawn through free space. ``options["start"]`` gives the robot's pose;
    otherwise it is drawn 1.5 to 3.5 m from the path's first waypoint, with a free straight line
    to it, heading within 45 deg of the target.

    ## Episode End

    1. Termination: the target is reached.
    2. Termination: a hit, only with ``terminate_on_hit=True``.
    3. Truncation: 400 steps (200 s), set by the registration's ``max_episode_steps``.

    ## Info

    As :class:`NavigationEnv`, plus ``target_pose`` (x, y, theta) and ``target_finished``
    (the target reached the end of its path).

    ## Arguments

    As :class:`NavigationEnv` (without ``task_length``), plus ``target_speed`` (m/s) and
    ``wait_for_target`` (the task is reached only once the target has finished its path).

    ## Version History

    * v0: first version.
    """

    def __init__(
        self,
        map: Map | str | Path = DEFAULT_MAP,
        *,
        target_speed: float = 0.3,
        wait_for_target: bool = False,
        **kwargs: Any,
    ) -> None:
        super().__init__(map, **kwargs)
        self.target_speed = target_speed
        self.wait_for_target = wait_for_target

    def goal_xy(self) -> tuple[float, float]:
        target = self._require_world().target_pose
        assert target is not None, "a following episode always has a target"
        return target.x, target.y

    def goal_reached(self, distance: float) -> bool:
        finished = self._require_world().target_finished or not self.wait_for_target
        return task_reached("follow", distance, self.goal_tolerance, self.config, finished)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        options = _check_options(options, ("start", "target_path", "target_speed"))
        speed = float(options.get("target_speed", self.target_speed))
        given = _as_pose(options["start"], self.map, "start") if "start" in options else None
        if "target_path" in options:
            path = np.asarray(options["target_path"], dtype=float)
            start = given if given is not None else self._draw_start(path[0])
        else:
            path, start = self._draw_path_and_start(given)
        self._start_world(start, target_path=path, target_speed=speed)
        return self._get_obs(), self._get_info()

    def _get_info(self) -> dict[str, Any]:
        info = super()._get_info()
        world = self._require_world()
        target = world.target_pose
        assert target is not None, "a following episode always has a target"
        info["target_pose"] = (target.x, target.y, target.theta)
        info["target_finished"] = world.target_finished
        return info

    def _draw_path_and_start(
        self, start: Pose | None, attempts: int = 100
    ) -> tuple[np.ndarray, Pose]:
        """A drawn target path and, unless ``start`` is given, a robot start near its beginning.

        Raises:
            ValueError: if none is found in ``attempts`` tries.
        """
        keep = self.config.robot_radius + self.config.target_radius + 0.1
        for _ in range(attempts):
            x, y = self.map.sample_free_point(self.np_random, self._clearance)
            if start is not None and math.hypot(x - start.x, y - start.y) < keep:
                continue
            try:
                path = random_path(self.map, self.np_random, (x, y), clearance=self._clearance)
                return path, start if start is not None else self._draw_start(path[0])
            except ValueError:
                continue
        raise ValueError(
            f"map {self.map.name!r}: no following task found in {attempts} tries; pass "
            f"target_path (and start) in the reset options"
        )

    def _draw_start(self, target_xy: np.ndarray, attempts: int = 200) -> Pose:
        """A robot pose 1.5 to 3.5 m from ``target_xy``, free, with a clear line to it, facing
        it within 45 deg.

        Raises:
            ValueError: if none is found in ``attempts`` draws.
        """
        tx, ty = float(target_xy[0]), float(target_xy[1])
        for _ in range(attempts):
            distance = self.np_random.uniform(1.5, 3.5)
            direction = self.np_random.uniform(-math.pi, math.pi)
            x, y = tx + distance * math.cos(direction), ty + distance * math.sin(direction)
            if segment_clearance((x, y), (tx, ty), self.map.segments) == 0.0:
                continue  # a wall between them (the cheap test first)
            if self.map.is_free(x, y, self._clearance):
                facing = direction + math.pi + self.np_random.uniform(-math.pi / 4, math.pi / 4)
                return Pose(x, y, float(wrap_angle(facing)))
        raise ValueError(
            f"map {self.map.name!r}: no free start 1.5-3.5 m from the target at "
            f"({tx:.2f}, {ty:.2f}) with a clear line to it in {attempts} draws"
        )


register_envs()
