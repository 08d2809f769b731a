"""A human-like demonstrator: what a person with a joystick would do, for both tasks.

The paper's traces come from a user driving the robot. This module stands in for that user:

* it plans where to go on the map's free space (:mod:`tsrrlca.traces.planner`: A* on an
  inflated grid with a clearance cost, smoothed), the way a person keeps to the middle of doors
  and corridors;
* it drives along that path like a pure-pursuit controller: it steers towards a point a
  *lookahead* distance ahead on the path (longer lookahead, more corner cutting), slows down in
  bends and before the goal, stops and turns on the spot when the path lies far to one side,
  and changes speed smoothly (a bounded acceleration);
* it varies from trace to trace and within a trace as people do: each trace draws a
  :class:`HumanStyle` (cruise speed, lookahead, acceleration, turn rate, heading wobble, pauses,
  how close to the goal it stops, how far behind a target it follows) from a seeded
  :class:`numpy.random.Generator`, and the wobble and the pauses are drawn step by step from it;
* it never drives into things: before each command it checks the arc the command would drive
  against the map's walls and obstacles (and the target) and slows down until the arc is clear,
  as a person watching the robot would.

Commands go through :meth:`World.step`, so the odometer records what the robot really did.

For following, the target drives a scripted path and the demonstrator follows its trail,
controlling the gap along the trail towards a preferred distance (about 1-1.5 m), stopping when
closer than :data:`FOLLOW_STOP_DISTANCE` and speeding up when the target gets away.

:meth:`Demonstrator.command_for` is the same driver as a stateless *teacher*: given the robot's
pose and the goal (or the target's pose) it returns the command it would give now, without
wobble or pauses.

Units: metres, seconds, radians (degrees only in the names of style fields that say so).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any

import numpy as np

from tsrrlca.sim.geometry import Pose, segment_clearance, wrap_angle
from tsrrlca.sim.maps import ROBOT_RADIUS, Map
from tsrrlca.sim.world import SimConfig, World
from tsrrlca.traces.format import Command, SensorSetup, TraceRecorder
from tsrrlca.traces.planner import Planner, PlannerConfig, PlanningError, arc_length

#: The demonstrator stops when the target is closer than this (m, centre to centre).
FOLLOW_STOP_DISTANCE = 0.7
#: The band the follower tries to keep the target in (m, centre to centre).
FOLLOW_BAND = (0.5, 2.0)
#: A navigation task is reached when the robot's centre is this close to the goal (m).
GOAL_REACHED_DISTANCE = 0.5
#: Slowest approach speed (m/s): below it a person would simply stop.
STOPPING_SPEED = 0.08
#: A demonstration gives up when the safety check has held the robot this many steps in a row.
STUCK_STEPS = 20
#: Extra clearance (m) beyond the robot's radius the safety check keeps from walls.
SAFETY_MARGIN = 0.04


@dataclass(frozen=True)
class HumanStyle:
    """How one person drives one trace. :data:`STYLE_RANGES` gives the range each is drawn from.

    Attributes:
        cruise_speed: preferred forward speed on straight stretches (m/s).
        lookahead: distance ahead on the path the driver steers to (m); larger cuts corners.
        accel: largest change of speed per second (m/s^2); braking may be twice as hard.
        max_turn_rate: largest turn rate the person asks for (rad/s).
        turn_in_place: heading error (rad) above which the person stops and turns on the spot.
        wobble: standard deviation (rad per step) of the heading wobble while moving.
        wobble_corr: step-to-step correlation of the wobble (an AR(1) process), 0..1.
        pause_rate: chance per moving step of letting go of the joystick for a while.
        pause_steps: longest pause (control steps); a pause lasts 2..pause_steps steps.
        goal_tolerance: distance (m) from the goal at which the person stops.
        clearance_weight: how strongly the person's route avoids walls (planner cost weight).
        follow_gap: preferred distance (m, along the trail) behind a followed target.
        dead_zone: turns smaller than this (rad per step) read as exactly 0 (joystick dead zone).
    """

    cruise_speed: float = 0.5
    lookahead: float = 0.8
    accel: float = 0.5
    max_turn_rate: float = math.radians(90.0)
    turn_in_place: float = math.radians(60.0)
    wobble: float = 0.0
    wobble_corr: float = 0.7
    pause_rate: float = 0.0
    pause_steps: int = 4
    goal_tolerance: float = 0.25
    clearance_weight: float = 4.0
    follow_gap: float = 1.2
    dead_zone: float = math.radians(1.0)

    @classmethod
    def draw(cls, rng: np.random.Generator) -> HumanStyle:
        """A style with every field drawn uniformly from :data:`STYLE_RANGES`."""
        values: dict[str, Any] = {}
        for f in fields(cls):
            lo, hi = STYLE_RANGES[f.name]
            if f.name == "pause_steps":
                values[f.name] = int(rng.integers(lo, hi + 1))
            else:
                values[f.name] = float(rng.uniform(lo, hi))
        return cls(**values)

    @classmethod
    def nominal(cls) -> HumanStyle:
        """The middle of every range, without wobble or pauses: the automatic teacher."""
        return cls()

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


#: Ranges (inclusive) :meth:`HumanStyle.draw` draws each field from, uniformly.
STYLE_RANGES: dict[str, tuple[float, float]] = {
    "cruise_speed": (0.35, 0.65),
    "lookahead": (0.5, 1.1),
    "accel": (0.3, 0.8),
    "max_turn_rate": (math.radians(60.0), math.radians(120.0)),
    "turn_in_place": (math.radians(45.0), math.radians(80.0)),
    "wobble": (math.radians(0.5), math.radians(4.0)),
    "wobble_corr": (0.5, 0.9),
    "pause_rate": (0.0, 0.03),
    "pause_steps": (2, 6),
    "goal_tolerance": (0.15, 0.35),
    "clearance_weight": (2.0, 8.0),
    "follow_gap": (0.9, 1.5),
    "dead_zone": (math.radians(0.5), math.radians(2.0)),
}


# --------------------------------------------------------------------------- kinematics


def arc_points(pose: Pose, speed: float, turn: float, dt: float, samples: int = 4) -> np.ndarray:
    """Positions ``(samples, 2)`` (m) along the unicycle arc of one command, at fractions
    ``1/samples .. 1`` of the control period: forward ``speed`` (m/s) while the heading
    changes uniformly by ``turn`` (rad) over ``dt`` (s)."""
    frac = np.arange(1, samples + 1) / samples
    dist = speed * dt * frac
    dtheta = turn * frac
    with np.errstate(invalid="ignore", divide="ignore"):
        chord = np.where(np.abs(dtheta) > 1e-9, 2.0 * np.sin(dtheta / 2.0) / dtheta, 1.0)
    heading = pose.theta + dtheta / 2.0
    return np.stack(
        [pose.x + dist * chord * np.cos(heading), pose.y + dist * chord * np.sin(heading)], axis=1
    )


# --------------------------------------------------------------------------- path tracking


class PathTracker:
    """Progress along a path: the arc length of the point nearest the robot, searched in a
    window ahead of the last progress so that a path passing close to itself is not skipped."""

    def __init__(self, path: np.ndarray) -> None:
        self.path = np.asarray(path, dtype=float).reshape(-1, 2)
        self.s = arc_length(self.path)
        self.length = float(self.s[-1])
        self.progress = 0.0

    def update(self, xy: np.ndarray, back: float = 0.3, ahead: float = 2.0) -> float:
        """Move the progress to the nearest path point within ``[progress - back, progress +
        ahead]`` (m) of arc length and return it."""
        lo = np.searchsorted(self.s, self.progress - back)
        hi = max(np.searchsorted(self.s, self.progress + ahead, side="right"), lo + 1)
        seg = self.path[lo:hi]
        k = int(np.argmin(np.hypot(seg[:, 0] - xy[0], seg[:, 1] - xy[1])))
        self.progress = max(self.progress, float(self.s[lo + k]))
        return self.progress

    def point_at(self, s: float) -> np.ndarray:
        """The path point at arc length ``s`` (m, clipped)."""
        s = min(max(s, 0.0), self.length)
        return np.array(
            [np.interp(s, self.s, self.path[:, 0]), np.interp(s, self.s, self.path[:, 1])]
        )


# --------------------------------------------------------------------------- the driver


@dataclass
class DriverState:
    """What a person remembers from one step to the next."""

    speed: float = 0.0  # the last forward speed asked for (m/s)
    wobble: float = 0.0  # the current heading wobble (rad per step)
    pause_left: int = 0  # control steps of pause still to come
    stuck_steps: int = 0  # consecutive steps the safety check held the robot


class Driver:
    """Pure pursuit with a person's habits; one instance drives one trace.

    Args:
        map_: the building (for the safety check against walls and obstacles).
        style: the person's driving style.
        rng: the source of wobble and pauses; None drives without them.
        dt: the control period (s).
        robot_radius: the robot's radius (m).
    """

    def __init__(
        self,
        map_: Map,
        style: HumanStyle,
        rng: np.random.Generator | None = None,
        *,
        dt: float = 0.5,
        robot_radius: float = ROBOT_RADIUS,
        max_speed: float = 0.7,
    ) -> None:
        self.map = map_
        self.style = style
        self.rng = rng
        self.dt = dt
        self.robot_radius = robot_radius
        self.max_speed = max_speed
        self.state = DriverState()

    def steer(
        self, pose: Pose, aim: np.ndarray, desired_speed: float, *, humanlike: bool = True
    ) -> Command:
        """The command that heads for the point ``aim`` (m, map frame) at up to
        ``desired_speed`` (m/s), with the person's turn limits, smoothing, wobble and pauses."""
        st, style, dt = self.state, self.style, self.dt
        max_turn = style.max_turn_rate * dt
        dx, dy = float(aim[0]) - pose.x, float(aim[1]) - pose.y
        distance = math.hypot(dx, dy)
        alpha = float(wrap_angle(math.atan2(dy, dx) - pose.theta)) if distance > 1e-6 else 0.0
        # Speed: full on straight stretches, less in bends, none when the aim is far aside.
        ratio = abs(alpha) / style.turn_in_place
        target_speed = 0.0 if ratio >= 1.0 else desired_speed * (1.0 - ratio**2)
        if humanlike and self.rng is not None:
            if st.pause_left > 0:
                st.pause_left -= 1
                target_speed = 0.0
            elif st.speed > 0.1 and self.rng.random() < style.pause_rate:
                st.pause_left = int(self.rng.integers(2, max(style.pause_steps, 2) + 1)) - 1
                target_speed = 0.0
        speed = float(
            np.clip(target_speed, st.speed - 2.0 * style.accel * dt, st.speed + style.accel * dt)
        )
        speed = float(np.clip(speed, 0.0, self.max_speed))
        # Turn: pure-pursuit curvature while moving, a proportional turn on the spot.
        if speed > 0.05 and distance > 1e-6:
            curvature = 2.0 * math.sin(alpha) / max(distance, 0.1)
            turn = curvature * speed * dt
            turn = math.copysign(max(abs(turn), 0.3 * abs(alpha) * (1.0 - speed / 0.7)), alpha)
        else:
            turn = 0.8 * alpha
        turn = float(np.clip(turn, -max_turn, max_turn))
        if humanlike and self.rng is not None and speed > 0.05 and style.wobble > 0.0:
            rho = style.wobble_corr
            st.wobble = rho * st.wobble + style.wobble * math.sqrt(1.0 - rho * rho) * float(
                self.rng.normal()
            )
            turn += st.wobble
        if abs(turn) < style.dead_zone:
            turn = 0.0
        return Command(speed, float(np.clip(turn, -max_turn, max_turn)))

    def make_safe(self, pose: Pose, command: Command, others: np.ndarray | None = None) -> Command:
        """``command`` with its speed reduced until the arc it drives keeps the robot
        ``SAFETY_MARGIN`` clear of walls and obstacles and of the discs ``others`` (K, 3)."""
        speed, turn = command.speed, command.turn
        floor = self.robot_radius + SAFETY_MARGIN
        for _ in range(6):
            if abs(speed) < 1e-3 or self._arc_clear(pose, speed, turn, floor, others):
                break
            speed *= 0.5
        else:
            speed = 0.0
        if abs(speed) < 1e-3:
            speed = 0.0
        held = speed < command.speed - 1e-9
        self.state.stuck_steps = self.state.stuck_steps + 1 if held and speed == 0.0 else 0
        self.state.speed = speed
        return Command(speed, turn)

    def _arc_clear(
        self, pose: Pose, speed: float, turn: float, floor: float, others: np.ndarray | None
    ) -> bool:
        points = arc_points(pose, speed, turn, self.dt)
        lowest = float(self.map.clearance(points).min())
        if lowest < floor:
            # Already closer than the floor (after a tight corner): only moves that do not get
            # closer still, and keep a real gap, are allowed, so the robot can back off.
            now = float(self.map.clearance(pose.xy[None, :])[0])
            if lowest < min(now, floor) - 1e-3 or lowest < self.robot_radius + 0.01:
                return False
        if not _inside_free_space(self.map, points):
            return False
        if others is not None and len(others):
            for x, y, r in np.asarray(others, dtype=float).reshape(-1, 3):
                gap = np.hypot(points[:, 0] - x, points[:, 1] - y) - r - self.robot_radius
                now = math.hypot(pose.x - x, pose.y - y) - r - self.robot_radius
                if gap.min() < min(0.15, now):
                    return False
        return True


def _inside_free_space(map_: Map, points: np.ndarray) -> bool:
    """True if none of ``points`` (P, 2) lies inside an obstacle."""
    return all(not obstacle.contains(points).any() for obstacle in map_.obstacles)


# --------------------------------------------------------------------------- tasks

#: A person shortens the lookahead when the straight line to the aim point passes closer than
#: this to a wall or an obstacle (m): no cutting corners at door jambs.
AIM_CLEARANCE = ROBOT_RADIUS + 0.08


def clear_aim(
    map_: Map, tracker: PathTracker, pose: Pose, s: float, lookahead: float
) -> np.ndarray:
    """The path point ``lookahead`` metres ahead of progress ``s``, brought closer (halving the
    lookahead, at least 0.15 m) until the straight line from the robot to it keeps
    :data:`AIM_CLEARANCE` from walls and obstacles."""
    reach = lookahead
    aim = tracker.point_at(s + reach)
    while reach > 0.15:
        if segment_clearance(pose.xy, aim, map_.segments) >= AIM_CLEARANCE:
            break
        reach *= 0.5
        aim = tracker.point_at(s + reach)
    return aim


def braking_speed(distance: float, deceleration: float, dt: float) -> float:
    """The highest speed (m/s) from which braking by ``deceleration * dt`` per control step of
    ``dt`` seconds comes to rest within ``distance`` metres: the root of
    ``v^2 / (2 b) + v dt / 2 = distance`` (0 when ``distance <= 0``)."""
    if distance <= 0.0:
        return 0.0
    half = 0.5 * deceleration * dt
    return -half + math.sqrt(half * half + 2.0 * deceleration * distance)


def navigation_step(
    driver: Driver, tracker: PathTracker, pose: Pose, goal: np.ndarray, *, humanlike: bool = True
) -> tuple[Command, bool]:
    """One navigation command along ``tracker``'s path to ``goal``; True once at the goal."""
    style = driver.style
    goal = np.asarray(goal, dtype=float)
    to_goal = math.hypot(goal[0] - pose.x, goal[1] - pose.y)
    if to_goal <= style.goal_tolerance:
        driver.state.speed = 0.0
        return Command(0.0, 0.0), True
    s = tracker.update(pose.xy)
    remaining = max(tracker.length - s, to_goal)
    aim = clear_aim(driver.map, tracker, pose, s, style.lookahead)
    if remaining < style.lookahead:
        aim = goal
    desired = min(
        style.cruise_speed,
        max(
            braking_speed(to_goal - style.goal_tolerance, 2.0 * style.accel, driver.dt),
            STOPPING_SPEED,
        ),
    )
    command = driver.steer(pose, aim, desired, humanlike=humanlike)
    return driver.make_safe(pose, command), False


@dataclass
class FollowState:
    """The follower's memory of the target: its progress along the trail and its speed."""

    tracker: PathTracker
    target_progress: float = 0.0
    target_speed: float = 0.0  # estimated (m/s)
    estimate: bool = True  # update the speed estimate from the target's progress


def following_step(
    driver: Driver,
    tracker: PathTracker,
    follow: FollowState,
    pose: Pose,
    target: Pose,
    target_radius: float,
    *,
    target_finished: bool = False,
    humanlike: bool = True,
) -> tuple[Command, bool]:
    """One following command along the target's trail; True once the target has finished its
    path and the robot has closed up and stopped behind it."""
    style, dt = driver.style, driver.dt
    s = tracker.update(pose.xy)
    before = follow.target_progress
    follow.tracker.progress = max(follow.tracker.progress, before)
    s_target = follow.tracker.update(target.xy, back=0.1, ahead=1.5)
    if follow.estimate:
        measured = (s_target - before) / dt
        follow.target_speed = 0.5 * follow.target_speed + 0.5 * measured
    follow.target_progress = s_target
    gap = s_target - s
    distance = math.hypot(target.x - pose.x, target.y - pose.y)
    desired = follow.target_speed + 0.8 * (gap - style.follow_gap)
    if distance < FOLLOW_STOP_DISTANCE or gap < FOLLOW_STOP_DISTANCE:
        desired = 0.0
    desired = float(np.clip(desired, 0.0, min(driver.max_speed, style.cruise_speed + 0.1)))
    reach = max(min(style.lookahead, gap - 0.3), 0.2)
    aim = clear_aim(driver.map, tracker, pose, s, reach)
    if distance < style.lookahead:
        aim = target.xy
    done = target_finished and gap <= style.follow_gap + 0.25 and driver.state.speed < 0.05
    if done:
        driver.state.speed = 0.0
        return Command(0.0, 0.0), True
    command = driver.steer(pose, aim, desired, humanlike=humanlike)
    others = np.array([[target.x, target.y, target_radius]])
    return driver.make_safe(pose, command, others), False


# --------------------------------------------------------------------------- episodes


@dataclass
class Demonstration:
    """One recorded demonstration and how it went."""

    recorder: TraceRecorder
    path: np.ndarray  # (K, 2) the route planned (navigation) or the target's trail (following)
    outcome: dict[str, Any] = field(default_factory=dict)
    planner: dict[str, Any] = field(default_factory=dict)  # the planner's settings

    @property
    def succeeded(self) -> bool:
        return bool(self.outcome.get("success"))


class Demonstrator:
    """The stand-in for a person: plans on ``map_`` and drives a :class:`World` with it.

    Args:
        map_: the building.
        planner_config: grid and cost settings of the planner; the style's ``clearance_weight``
            overrides ``clearance_weight`` per trace.
        sim_config: the simulator's numbers (control period, radii, limits).
    """

    def __init__(
        self,
        map_: Map,
        planner_config: PlannerConfig | None = None,
        sim_config: SimConfig | None = None,
    ) -> None:
        self.map = map_
        self.planner_config = planner_config or PlannerConfig()
        self.sim_config = sim_config or SimConfig()
        self._planners: dict[float, Planner] = {}

    def planner(self, clearance_weight: float | None = None) -> Planner:
        """The planner for a clearance weight (rounded to 0.5 so grids are shared)."""
        weight = (
            self.planner_config.clearance_weight if clearance_weight is None else clearance_weight
        )
        key = round(weight * 2.0) / 2.0
        planner = self._planners.get(key)
        if planner is None:
            if self._planners:
                planner = next(iter(self._planners.values())).reweighted(key)
            else:
                planner = Planner(self.map, replace(self.planner_config, clearance_weight=key))
            self._planners[key] = planner
        return planner

    def driver(self, style: HumanStyle, rng: np.random.Generator | None) -> Driver:
        cfg = self.sim_config
        return Driver(
            self.map, style, rng, dt=cfg.dt, robot_radius=cfg.robot_radius, max_speed=cfg.max_speed
        )

    def sensors(self) -> SensorSetup:
        cfg = self.sim_config
        return SensorSetup(laser=cfg.laser, sonar=cfg.sonar, control_period=cfg.dt)

    # -- recording -----------------------------------------------------------------------------

    def navigate(
        self,
        world: World,
        start: Pose,
        goal: tuple[float, float],
        style: HumanStyle,
        rng: np.random.Generator,
        *,
        max_steps: int | None = None,
    ) -> Demonstration:
        """Drive ``world`` from ``start`` to ``goal`` and record every frame."""
        goal_xy = np.asarray(goal, dtype=float)
        planner = self.planner(style.clearance_weight)
        path = planner.plan(start.xy, goal_xy)
        length = float(arc_length(path)[-1])
        if max_steps is None:
            max_steps = int(60 + 3.0 * length / (style.cruise_speed * self.sim_config.dt))
        world.reset(start)
        driver = self.driver(style, rng)
        tracker = PathTracker(path)
        recorder = TraceRecorder("navigate", self.sensors())
        collisions, finished = 0, False
        for _ in range(max_steps):
            scan, pose, t = world.scan(), world.pose, world.time
            command, finished = navigation_step(driver, tracker, pose, goal_xy)
            result = world.step(command.speed, command.turn)
            collisions += int(result.hit)
            recorder.add_step(scan, pose, t, result, goal_xy)
            if finished or driver.state.stuck_steps > STUCK_STEPS:
                break
        final = world.pose
        final_distance = math.hypot(final.x - goal_xy[0], final.y - goal_xy[1])
        reached = final_distance <= GOAL_REACHED_DISTANCE
        outcome = {
            "success": bool(reached and collisions == 0),
            "reached": bool(reached),
            "final_distance": final_distance,
            "collisions": collisions,
            "frames": len(recorder),
            "duration": world.time,
            "path_length_planned": length,
            "stopped_by": _stopped_by(finished, driver, "goal"),
        }
        return Demonstration(recorder, path, outcome, asdict(planner.config))

    def follow(
        self,
        world: World,
        start: Pose,
        trail: np.ndarray,
        target_path: np.ndarray,
        target_speed: float,
        style: HumanStyle,
        rng: np.random.Generator,
        *,
        max_steps: int | None = None,
    ) -> Demonstration:
        """Follow the target along ``target_path`` (starting ahead of the robot on ``trail``,
        the robot's own route along the same line) and record every frame."""
        trail = np.asarray(trail, dtype=float)
        length = float(arc_length(np.asarray(target_path))[-1])
        if max_steps is None:
            max_steps = int(60 + 2.0 * length / (max(target_speed, 0.05) * self.sim_config.dt))
        world.reset(start, target_path=target_path, target_speed=target_speed)
        driver = self.driver(style, rng)
        tracker = PathTracker(trail)
        follow = FollowState(PathTracker(trail))
        follow.tracker.update(
            np.asarray(target_path[0]), back=0.0, ahead=float(arc_length(trail)[-1])
        )
        follow.target_progress = follow.tracker.progress
        recorder = TraceRecorder("follow", self.sensors())
        collisions, finished = 0, False
        distances = []
        for _ in range(max_steps):
            scan, pose, t = world.scan(), world.pose, world.time
            target = world.target_pose
            assert target is not None
            distances.append(math.hypot(target.x - pose.x, target.y - pose.y))
            command, finished = following_step(
                driver,
                tracker,
                follow,
                pose,
                target,
                self.sim_config.target_radius,
                target_finished=world.target_finished,
            )
            result = world.step(command.speed, command.turn)
            collisions += int(result.hit)
            recorder.add_step(scan, pose, t, result, (target.x, target.y), target)
            if finished or driver.state.stuck_steps > STUCK_STEPS:
                break
        d = np.asarray(distances)
        in_band = float(np.mean((d >= FOLLOW_BAND[0]) & (d <= FOLLOW_BAND[1]))) if len(d) else 0.0
        outcome = {
            "success": bool(finished and collisions == 0),
            "target_finished": bool(world.target_finished),
            "collisions": collisions,
            "frames": len(recorder),
            "duration": world.time,
            "distance_min": float(d.min()) if len(d) else math.nan,
            "distance_max": float(d.max()) if len(d) else math.nan,
            "distance_mean": float(d.mean()) if len(d) else math.nan,
            "in_band_fraction": in_band,
            "band": list(FOLLOW_BAND),
            "target_path_length": length,
            "stopped_by": _stopped_by(finished, driver, "closed-up"),
        }
        return Demonstration(recorder, trail, outcome, asdict(self.planner().config))

    # -- the automatic teacher --------------------------------------------------------------

    def command_for(self, state: TaskState) -> Command:
        """The command the demonstrator would give now in ``state`` (stateless, nominal style,
        no wobble or pauses). Raises PlanningError when the goal or target cannot be reached."""
        style = state.style or HumanStyle.nominal()
        driver = self.driver(style, None)
        driver.state.speed = max(float(state.speed), 0.0)
        if state.task == "navigate":
            if state.goal is None:
                raise ValueError("TaskState.goal: needed for the navigate task")
            goal = np.asarray(state.goal, dtype=float)
            path = self.planner(style.clearance_weight).path_to(state.pose.xy, goal)
            command, _ = navigation_step(
                driver, PathTracker(path), state.pose, goal, humanlike=False
            )
            return command
        if state.task == "follow":
            if state.target_pose is None:
                raise ValueError("TaskState.target_pose: needed for the follow task")
            target = state.target_pose
            path = self.planner(style.clearance_weight).plan(state.pose.xy, target.xy)
            tracker = PathTracker(path)
            follow = FollowState(PathTracker(path), estimate=False)
            follow.tracker.progress = max(tracker.length - 0.5, 0.0)
            follow.target_progress = tracker.length
            follow.target_speed = float(state.target_speed)
            command, _ = following_step(
                driver,
                tracker,
                follow,
                state.pose,
                target,
                self.sim_config.target_radius,
                humanlike=False,
            )
            return command
        raise ValueError(f"TaskState.task: expected 'navigate' or 'follow', got {state.task!r}")


def _stopped_by(finished: bool, driver: Driver, done: str) -> str:
    if finished:
        return done
    return "stuck" if driver.state.stuck_steps > STUCK_STEPS else "time"


@dataclass(frozen=True)
class TaskState:
    """What the teacher is asked about: the robot's pose and the task at this moment.

    Attributes:
        pose: the robot's pose (map frame).
        task: ``navigate`` or ``follow``.
        goal: the navigation goal point (m).
        target_pose: the followed target's pose.
        speed: the robot's current forward speed (m/s), for a smooth change of speed.
        target_speed: the target's speed (m/s) if known.
        style: the style to answer in; None is :meth:`HumanStyle.nominal`.
    """

    pose: Pose
    task: str
    goal: tuple[float, float] | None = None
    target_pose: Pose | None = None
    speed: float = 0.0
    target_speed: float = 0.0
    style: HumanStyle | None = None


def teacher_command(
    map_: Map, state: TaskState, demonstrator: Demonstrator | None = None
) -> Command:
    """The demonstrator's command for ``state`` on ``map_``; pass a :class:`Demonstrator` to
    reuse its planners across calls (its cost-to-go fields are cached per goal)."""
    demonstrator = demonstrator or Demonstrator(map_)
    return demonstrator.command_for(state)


__all__ = [
    "FOLLOW_BAND",
    "FOLLOW_STOP_DISTANCE",
    "GOAL_REACHED_DISTANCE",
    "STYLE_RANGES",
    "Demonstration",
    "Demonstrator",
    "Driver",
    "HumanStyle",
    "PathTracker",
    "PlanningError",
    "TaskState",
    "arc_points",
    "teacher_command",
]
