"""Episodes of the two tasks in the simulator, seen as the learners see them.

:class:`TaskWorld` is the simulated :class:`~tsrrlca.sim.world.World` with one task: it executes
discrete actions, decides when the task is reached and gives the paper's rewards.
:class:`RelationalEnv` adds the robot's view: after every control step it reads the laser and
sonars and runs the frame through :func:`tsrrlca.pipeline.observe` (perception, then the Prolog
predicates), so that the learner sees the r-state and its key (:attr:`RState.key`, never built
here). The grid baseline (:mod:`tsrrlca.learning.rl_grid`) uses :class:`TaskWorld` alone.

Tasks (:class:`Task`, drawn by :func:`draw_task` with the recorder's
:class:`~tsrrlca.traces.recording.TaskSampler`):

* **navigate**: from a start pose to a goal point in another region of the map, 2-18 m apart
  (Manhattan). The goal the robot perceives is the point's distance and bearing from the
  robot's pose (its localisation).
* **follow**: a second robot drives the target path at constant speed; the goal is the
  target's position as the robot perceives it (distance and bearing of its centre, every
  step).

A task's reward and end are those of the Gymnasium environments, defined once in
:mod:`tsrrlca.sim.tasks` (:class:`~tsrrlca.sim.tasks.Rewards`,
:func:`~tsrrlca.sim.tasks.task_reached`): navigation is reached within ``goal_tolerance``
(0.5 m) of the goal, the test of ``tsrrlca/Navigation-v0`` and of the r-state predicate
``goal_reached``; following when the gap between the two discs is at most ``goal_tolerance``
once the target has come to the end of its path, the test of ``tsrrlca/Following-v0`` with
``wait_for_target=True``. (Without it Following-v0 ends an episode as soon as the gap is
small; the sampler's tasks start the target only 1-1.5 m ahead of the robot, so that test alone
would end most episodes within a step or two, before anything had been followed.) The r-state
predicate ``goal_reached`` is the centre distance within 0.5 m, which two discs of 0.25 m never
reach: in following it is always false, and only this test ends an episode. Rewards: +100 on
the step the task is reached; otherwise -20 on a step with a hit; 0 otherwise. A hit does not
end the episode (as in the Gymnasium environments' default).

Units: metres, seconds, radians; r-action turns are degrees only inside
:func:`~tsrrlca.learning.actions.command_of`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from tsrrlca.errors import TsrrlcaError
from tsrrlca.learning.actions import command_of
from tsrrlca.perception import PlaceClassifier
from tsrrlca.pipeline import Observation, frame_facts, goal_in_robot_frame, observe
from tsrrlca.relational.prolog import PrologBridge
from tsrrlca.relational.rstate import RAction, RActionKey, RState, RStateKey
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.maps import Map
from tsrrlca.sim.sensors import Scan
from tsrrlca.sim.tasks import TASKS, Rewards, task_reached
from tsrrlca.sim.world import SimConfig, StepResult, World
from tsrrlca.traces.demonstrator import Demonstrator, PlanningError, TaskState
from tsrrlca.traces.recording import TaskSampler, manhattan
from tsrrlca.traces.route import GoalView
from tsrrlca.traces.safety import Safety, safe_command

#: Distance (m) a ``go front`` step covers: 0.5 m/s for one 0.5 s control step.
FRONT_STEP = 0.25


@dataclass(frozen=True)
class Task:
    """One episode's task.

    Attributes:
        kind: ``navigate`` or ``follow``.
        start: the robot's start pose (map frame).
        goal: the navigation goal point (m); None when following.
        target_path: ``(K, 2)`` waypoints (m) the followed target drives; None in navigation.
        target_speed: the target's speed (m/s).
    """

    kind: str
    start: Pose
    goal: tuple[float, float] | None = None
    target_path: np.ndarray | None = None
    target_speed: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in TASKS:
            raise ValueError(f"Task.kind: expected one of {', '.join(TASKS)}, got {self.kind!r}")
        if self.kind == "navigate" and self.goal is None:
            raise ValueError("Task.goal: a navigate task needs a goal point")
        if self.kind == "follow":
            if self.target_path is None or len(self.target_path) < 2:
                raise ValueError("Task.target_path: a follow task needs at least 2 waypoints")
            object.__setattr__(self, "target_path", np.asarray(self.target_path, dtype=float))

    @property
    def end(self) -> tuple[float, float]:
        """Where the task ends: the goal, or the end of the target's path (m)."""
        if self.kind == "navigate":
            assert self.goal is not None
            return self.goal
        assert self.target_path is not None
        return float(self.target_path[-1, 0]), float(self.target_path[-1, 1])

    def path_length(self) -> float:
        """Navigate: the Manhattan distance start-goal; follow: the target's path length (m)."""
        if self.kind == "navigate":
            return manhattan((self.start.x, self.start.y), self.end)
        assert self.target_path is not None
        return float(np.linalg.norm(np.diff(self.target_path, axis=0), axis=1).sum())

    def near(self, other: Task, radius: float) -> bool:
        """True when both the starts and the ends of the two tasks are within ``radius`` m."""

        def close(a: tuple[float, float], b: tuple[float, float]) -> bool:
            return math.hypot(a[0] - b[0], a[1] - b[1]) <= radius

        return (
            self.kind == other.kind
            and close((self.start.x, self.start.y), (other.start.x, other.start.y))
            and close(self.end, other.end)
        )

    def to_json(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "start": [self.start.x, self.start.y, self.start.theta],
            "goal": None if self.goal is None else [self.goal[0], self.goal[1]],
            "target_path": None if self.target_path is None else self.target_path.tolist(),
            "target_speed": self.target_speed,
        }

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> Task:
        goal = data.get("goal")
        path = data.get("target_path")
        return cls(
            kind=str(data["kind"]),
            start=Pose(*(float(v) for v in data["start"])),
            goal=None if goal is None else (float(goal[0]), float(goal[1])),
            target_path=None if path is None else np.asarray(path, dtype=float),
            target_speed=float(data.get("target_speed", 0.0)),
        )


def draw_task(
    sampler: TaskSampler,
    kind: str,
    rng: np.random.Generator,
    *,
    goal: tuple[float, float] | None = None,
) -> Task:
    """A task drawn with ``sampler`` (the recorder's draws: start and goal in different regions
    2-18 m apart; following trails between regions), all draws from ``rng``; ``goal`` fixes
    the navigation goal and draws only the start."""
    if kind == "navigate":
        nav = sampler.navigation(rng, goal=goal)
        return Task("navigate", nav.start, goal=(float(nav.goal[0]), float(nav.goal[1])))
    if kind == "follow":
        fol = sampler.following(rng)
        return Task("follow", fol.start, target_path=fol.target_path, target_speed=fol.target_speed)
    raise TsrrlcaError(f"--task: expected one of {', '.join(TASKS)}, got {kind!r}")


def step_limit(task: Task, factor: float = 2.0, dt: float = 0.5, extra: int = 20) -> int:
    """Control steps a learning episode may last: ``factor`` times the steps of going straight
    (navigate: the Manhattan distance in 0.25 m ``front`` steps; follow: the target's path at
    the target's speed), plus ``extra``."""
    if task.kind == "navigate":
        steps = task.path_length() / FRONT_STEP
    else:
        steps = task.path_length() / (max(task.target_speed, 0.05) * dt)
    return math.ceil(factor * steps) + extra


class TaskWorld:
    """The simulator running one task: discrete actions in, reward and "reached" out.

    Args:
        map: the building.
        rng: the sensor noise generator (the world's only source of randomness).
        sim_config: the simulator's numbers.
        rewards: rewards and goal tolerance.
        goal_view: which goal the robot relates to (:mod:`tsrrlca.traces.route`): the far goal
            (default, the paper's) or the next sub-goal on its route.
    """

    def __init__(
        self,
        map: Map,
        rng: np.random.Generator,
        *,
        sim_config: SimConfig | None = None,
        rewards: Rewards | None = None,
        goal_view: GoalView | None = None,
        safety: str = "off",
    ) -> None:
        self.map = map
        self.sim_config = sim_config or SimConfig()
        self.rewards = rewards or Rewards()
        self.goal_view = goal_view or GoalView()
        #: The safety layer between the r-action and the simulator, reading the last scan
        #: (:mod:`tsrrlca.traces.safety`), as the executor's option.
        self.safety = Safety(safety)
        #: The scan of the current frame (RelationalEnv keeps it; the safety layer reads it).
        self.scan_now: Scan | None = None
        self.world = World(map, rng=rng, config=self.sim_config)
        self.task: Task | None = None
        self.last: StepResult | None = None
        self.steps = 0
        #: Seconds spent in the simulator (physics steps and, in RelationalEnv, scans).
        self.simulation_time = 0.0
        #: Seconds spent in perception and the Prolog predicates (none but in RelationalEnv).
        self.relational_time = 0.0

    def reset(self, task: Task) -> None:
        """Put the robot at the task's start (and the target at its path's start)."""
        started = time.perf_counter()
        if task.kind == "follow":
            self.world.reset(
                task.start, target_path=task.target_path, target_speed=task.target_speed
            )
        else:
            self.world.reset(task.start)
        self.simulation_time += time.perf_counter() - started
        self.task = task
        self.last = None
        self.steps = 0
        self._to_go = self.to_go() if self.rewards.progress else 0.0

    def execute(self, action: RActionKey) -> tuple[float, bool, bool]:
        """Execute ``action`` for one control step; ``(reward, reached, hit)``."""
        speed, turn = command_of(action)
        if self.safety != "off":
            speed, turn = safe_command(self.safety, self.scan_now, speed, turn, self.sim_config.dt)
        started = time.perf_counter()
        self.last = self.world.step(speed, turn)
        self.simulation_time += time.perf_counter() - started
        self.steps += 1
        reached = self.reached()
        gained = 0.0
        if self.rewards.progress:
            before, self._to_go = self._to_go, self.to_go()
            gained = before - self._to_go if math.isfinite(before - self._to_go) else 0.0
        return self.rewards.of(reached, self.last.hit, gained), reached, self.last.hit

    def to_go(self) -> float:
        """How far the robot is from the end of its task (m): navigation, the route's cost to
        the goal on the map (Euclidean when the world has no planner); following, the distance
        to the target."""
        task, pose = self._task(), self.world.pose
        goal = self.goal_xy()
        route = self.goal_view.route
        if task.kind == "navigate" and route is not None:
            return route.to_go((pose.x, pose.y), goal)
        return math.hypot(goal[0] - pose.x, goal[1] - pose.y)

    @property
    def pose(self) -> Pose:
        return self.world.pose

    def goal_xy(self) -> tuple[float, float]:
        """The goal now: the navigation point, or the target's centre (m, map frame)."""
        task = self._task()
        if task.kind == "navigate":
            assert task.goal is not None
            return task.goal
        target = self.world.target_pose
        assert target is not None, "a follow task always has a target"
        return target.x, target.y

    def goal_polar(self) -> tuple[float, float]:
        """The goal as the robot perceives it, under the world's goal relation: distance (m)
        and bearing (rad, robot frame) of the goal, or of the sub-goal on the route."""
        kind = self._task().kind
        trail = self.world.target_trail if kind == "follow" else None
        return self.goal_view.polar(self.world.pose, self.goal_xy(), kind, trail)

    def reached(self) -> bool:
        """Whether the task is reached now (module docstring): always the task's own goal."""
        distance = goal_in_robot_frame(self.world.pose, self.goal_xy())[0]
        return task_reached(
            self._task().kind,
            distance,
            self.rewards.goal_tolerance,
            self.sim_config,
            self.world.target_finished,
        )

    def _task(self) -> Task:
        if self.task is None:
            raise RuntimeError("TaskWorld: call reset(task) first")
        return self.task


class RelationalEnv(TaskWorld):
    """The simulator seen through the robot's sensors, perception and the r-state predicates.

    After :meth:`reset` and every :meth:`step` the current frame has been observed:
    :attr:`observation` holds its landmarks, place, facts and r-state, and :attr:`key` the
    r-state's key. The goal is given to the predicates as the robot perceives it
    (:meth:`TaskWorld.goal_polar`).

    Args:
        map, rng, sim_config, rewards, goal_view: as :class:`TaskWorld`.
        bridge: the Prolog bridge.
        demonstrator: the automatic teacher for :meth:`teacher_pair` (built on ``map`` if
            not given).
        classifier: the place classifier (default: perception's).
    """

    def __init__(
        self,
        map: Map,
        rng: np.random.Generator,
        bridge: PrologBridge,
        *,
        sim_config: SimConfig | None = None,
        rewards: Rewards | None = None,
        demonstrator: Demonstrator | None = None,
        classifier: PlaceClassifier | None = None,
        goal_view: GoalView | None = None,
        safety: str = "off",
    ) -> None:
        super().__init__(
            map, rng, sim_config=sim_config, rewards=rewards, goal_view=goal_view, safety=safety
        )
        self.bridge = bridge
        self.classifier = classifier
        self.demonstrator = demonstrator
        self.observation: Observation | None = None

    @property
    def key(self) -> RStateKey:
        """The key of the current r-state."""
        return self._observation().rstate.key

    @property
    def rstate(self) -> RState:
        return self._observation().rstate

    def reset(self, task: Task) -> RStateKey:
        """Start ``task``; the key of the first r-state."""
        super().reset(task)
        self._observe()
        return self.key

    def step(self, action: RActionKey) -> tuple[RStateKey, float, bool, bool]:
        """Execute ``action``, read the sensors, observe; ``(key, reward, reached, hit)``."""
        reward, reached, hit = self.execute(action)
        self._observe()
        return self.key, reward, reached, hit

    def teacher_pair(self) -> tuple[RState, RAction] | None:
        """What the automatic teacher would do in the current frame, as an r-state/r-action
        pair: the demonstrator's command (:meth:`Demonstrator.command_for`) turned into an
        r-action by the same predicates as a demonstration's odometry (the frame's percept
        and goal with the command's speed and turn). None when the teacher cannot plan from
        here."""
        if self.demonstrator is None:
            self.demonstrator = Demonstrator(self.map, sim_config=self.sim_config)
        task, observation = self._task(), self._observation()
        speed = 0.0 if self.last is None else self.last.odometry.speed
        target = self.world.target_pose
        state = TaskState(
            pose=self.world.pose,
            task=task.kind,
            goal=task.goal,
            target_pose=target,
            speed=speed,
            target_speed=task.target_speed,
        )
        try:
            command = self.demonstrator.command_for(state)
        except PlanningError:
            return None
        distance, bearing = self.goal_polar()
        facts = frame_facts(observation.percept, distance, bearing, command.speed, command.turn)
        return self.bridge.rstate_raction(facts)

    def _observe(self) -> None:
        started = time.perf_counter()
        scan = self.scan_now = self.world.scan()
        scanned = time.perf_counter()
        distance, bearing = self.goal_polar()
        self.observation = observe(self.bridge, scan, distance, bearing, classifier=self.classifier)
        self.simulation_time += scanned - started
        self.relational_time += time.perf_counter() - scanned

    def _observation(self) -> Observation:
        if self.observation is None:
            raise RuntimeError("RelationalEnv: call reset(task) first")
        return self.observation
