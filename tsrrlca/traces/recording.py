"""Recording sets of training traces: task draws, retries, file names, the summary.

``tsrrlca record`` (see :mod:`tsrrlca.traces.commands`) calls :func:`record_traces`. Everything
random comes from ``numpy.random.SeedSequence(seed, spawn_key=(task, draw))`` for draw 0, 1, 2,
... (``task`` 0 for navigation, 1 for following, so the two sets are independent):
the draw's generator picks the task (start, goal or target path), the person's
:class:`HumanStyle`, the wobble and pauses, and a separate child gives the sensor noise. Trace
``i`` is the ``i``-th draw that succeeded; a draw that collides, does not reach its goal or
cannot be planned is not written, and the next draw is tried. So a set is deterministic given
the seed, and any single trace can be reproduced from the ``seed`` and ``draw`` in its header.

Navigation tasks: start and goal in different regions of the map (not doorways), at a
Manhattan distance of :data:`NAVIGATION_MANHATTAN` metres; each end is a named point of the map
(goals, starts) with probability :data:`NAMED_POINT_PROBABILITY`, else a point of free space with
at least :data:`POINT_CLEARANCE` clearance. Following tasks: a trail planned between two free
points in different regions; the target starts :data:`TARGET_HEAD_START` metres along it and
drives the rest at a speed drawn from :data:`TARGET_SPEED`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from tsrrlca.errors import TsrrlcaError
from tsrrlca.seeding import generator_pair
from tsrrlca.sim.geometry import Pose, wrap_angle
from tsrrlca.sim.maps import Map
from tsrrlca.sim.world import SimConfig, World
from tsrrlca.traces.demonstrator import Demonstration, Demonstrator, HumanStyle
from tsrrlca.traces.format import (
    TASKS,
    TRACE_SUFFIX,
    Trace,
    creation_info,
    file_sha256,
    write_trace,
)
from tsrrlca.traces.planner import Planner, PlanningError, arc_length, resample_path
from tsrrlca.vocabulary import Place

#: Manhattan distance (m) between a navigation task's start and goal.
NAVIGATION_MANHATTAN = (2.0, 18.0)
#: Manhattan distance (m) between a following trail's ends.
FOLLOW_MANHATTAN = (3.0, 18.0)
#: Chance that a task end is one of the map's named points (when the map has any).
NAMED_POINT_PROBABILITY = 0.4
#: Clearance (m) of a random task end from walls and obstacles.
POINT_CLEARANCE = 0.5
#: How far (m, along the trail) the target starts ahead of the robot.
TARGET_HEAD_START = (1.0, 1.5)
#: Speed (m/s) of the followed target.
TARGET_SPEED = (0.2, 0.4)
#: Spacing (m) of the waypoints handed to the simulator's target.
TARGET_WAYPOINT_SPACING = 0.2
#: Give up after this many failed draws per trace.
MAX_FAILED_DRAWS = 50


@dataclass(frozen=True)
class NavigationTask:
    """Start pose and goal point of one navigation demonstration."""

    start: Pose
    goal: tuple[float, float]
    start_name: str | None = None
    goal_name: str | None = None

    def to_json(self) -> dict[str, Any]:
        return {
            "start": [self.start.x, self.start.y, self.start.theta],
            "start_name": self.start_name,
            "goal": list(self.goal),
            "goal_name": self.goal_name,
        }


@dataclass(frozen=True)
class FollowingTask:
    """The robot's start, the trail the target drives (the robot's route too), its speed."""

    start: Pose
    trail: np.ndarray  # (K, 2) from the robot's start to the target's end (m)
    target_path: np.ndarray  # (J, 2) waypoints of the target (m)
    target_speed: float  # (m/s)

    def to_json(self) -> dict[str, Any]:
        return {
            "start": [self.start.x, self.start.y, self.start.theta],
            "target_start": self.target_path[0].tolist(),
            "target_end": self.target_path[-1].tolist(),
            "target_speed": self.target_speed,
            "target_path_length": float(arc_length(self.target_path)[-1]),
        }


def manhattan(a: Sequence[float], b: Sequence[float]) -> float:
    """``|ax - bx| + |ay - by|`` (m)."""
    return abs(float(a[0]) - float(b[0])) + abs(float(a[1]) - float(b[1]))


class TaskSampler:
    """Draws tasks on one map. Points come from the planner's grid cells with at least
    :data:`POINT_CLEARANCE` clearance, jittered within their cell."""

    def __init__(self, map_: Map, planner: Planner) -> None:
        self.map = map_
        self.planner = planner
        grid = planner.grid
        rows, cols = np.nonzero(grid.free & (grid.clearance >= POINT_CLEARANCE))
        if len(rows) == 0:
            raise TsrrlcaError(
                f"map {map_.name!r}: no free point with {POINT_CLEARANCE} m clearance"
            )
        self._cells = np.stack([rows, cols], axis=1)

    def region_name(self, xy: Sequence[float]) -> str | None:
        """The name of the region at ``xy``; None outside every region and in doorways (a task
        neither starts nor ends in a door)."""
        region = self.map.region_at(float(xy[0]), float(xy[1]))
        if region is None or region.place is Place.DOOR:
            return None
        return region.name

    def free_point(self, rng: np.random.Generator) -> tuple[float, float]:
        cell = self._cells[int(rng.integers(len(self._cells)))]
        centre = self.planner.grid.centre_of(cell)[0]
        half = 0.5 * self.planner.config.resolution
        x, y = centre + rng.uniform(-half, half, size=2)
        return float(x), float(y)

    def _named_or_free(
        self, rng: np.random.Generator, named: dict[str, tuple[float, float]]
    ) -> tuple[tuple[float, float], str | None]:
        if named and rng.random() < NAMED_POINT_PROBABILITY:
            names = sorted(named)
            name = names[int(rng.integers(len(names)))]
            x, y = named[name]
            return (float(x), float(y)), name
        return self.free_point(rng), None

    def navigation(
        self,
        rng: np.random.Generator,
        attempts: int = 500,
        *,
        start: Pose | None = None,
        goal: tuple[float, float] | None = None,
    ) -> NavigationTask:
        """A start and a goal in different regions, 2-18 m apart (Manhattan), connected.
        A given ``start`` or ``goal`` is kept and only the other end is drawn."""
        if start is not None and goal is not None:
            return NavigationTask(start, goal)
        starts = {k: (p.x, p.y) for k, p in self.map.starts.items()}
        goals = dict(self.map.goals)
        lo, hi = NAVIGATION_MANHATTAN
        for _ in range(attempts):
            if start is None:
                start_xy, start_name = self._named_or_free(rng, starts)
            else:
                start_xy, start_name = (start.x, start.y), None
            if goal is None:
                goal_xy, goal_name = self._named_or_free(rng, goals)
            else:
                goal_xy, goal_name = goal, None
            if not lo <= manhattan(start_xy, goal_xy) <= hi:
                continue
            a, b = self.region_name(start_xy), self.region_name(goal_xy)
            if a is None or b is None or a == b:
                continue
            if not self._connected(start_xy, goal_xy):
                continue
            if start is not None:
                theta = start.theta
            elif start_name is not None:
                theta = self.map.starts[start_name].theta
            else:
                theta = float(rng.uniform(-math.pi, math.pi))
            return NavigationTask(Pose(*start_xy, theta), goal_xy, start_name, goal_name)
        raise TsrrlcaError(
            f"map {self.map.name!r}: found no start and goal in different regions "
            f"{lo}-{hi} m apart in {attempts} draws"
        )

    def following(
        self, rng: np.random.Generator, attempts: int = 500, *, start: Pose | None = None
    ) -> FollowingTask:
        """A trail between free points in different regions and the target's part of it; from
        ``start`` (its position and heading kept) when given."""
        for _ in range(attempts):
            a = self.free_point(rng) if start is None else (start.x, start.y)
            b = self.free_point(rng)
            if not FOLLOW_MANHATTAN[0] <= manhattan(a, b) <= FOLLOW_MANHATTAN[1]:
                continue
            ra, rb = self.region_name(a), self.region_name(b)
            if ra is None or rb is None or ra == rb:
                continue
            try:
                trail = self.planner.plan(np.array(a), np.array(b))
            except PlanningError:
                continue
            s = arc_length(trail)
            head = float(rng.uniform(*TARGET_HEAD_START))
            if s[-1] < head + 2.0:
                continue
            k = int(np.searchsorted(s, head))
            target_path = resample_path(trail[k:], TARGET_WAYPOINT_SPACING)
            ahead = trail[min(int(np.searchsorted(s, 0.4)), len(trail) - 1)]
            heading = math.atan2(ahead[1] - a[1], ahead[0] - a[0])
            heading = float(wrap_angle(heading + rng.uniform(-0.35, 0.35)))
            if start is not None:
                heading = start.theta
            speed = float(rng.uniform(*TARGET_SPEED))
            return FollowingTask(Pose(a[0], a[1], heading), trail, target_path, speed)
        raise TsrrlcaError(
            f"map {self.map.name!r}: found no trail between regions in {attempts} draws"
        )

    def _connected(self, a: tuple[float, float], b: tuple[float, float]) -> bool:
        return self.planner.grid.connected(np.array(a), np.array(b))


@dataclass
class Attempt:
    """One draw: its index, what it was, how it went."""

    draw: int
    task: dict[str, Any]
    outcome: dict[str, Any]
    error: str | None = None
    file: Path | None = None


@dataclass
class RecordSummary:
    """What a :func:`record_traces` run did."""

    task: str
    seed: int
    files: list[Path] = field(default_factory=list)
    attempts: list[Attempt] = field(default_factory=list)
    frames: int = 0
    simulated_time: float = 0.0  # s
    wall_time: float = 0.0  # s

    @property
    def failures(self) -> list[Attempt]:
        return [a for a in self.attempts if a.file is None]


def draw_generators(
    seed: int, task: str, draw: int
) -> tuple[np.random.Generator, np.random.Generator]:
    """The generator of draw ``draw`` of ``task`` (task, style, wobble, pauses) and that of its
    sensor noise, both from ``SeedSequence(seed, spawn_key=(TASKS.index(task), draw))``."""
    return generator_pair(seed, (TASKS.index(task), draw))


def demonstrate(
    demonstrator: Demonstrator,
    sampler: TaskSampler,
    task: str,
    seed: int,
    draw: int,
) -> tuple[Demonstration, NavigationTask | FollowingTask, HumanStyle]:
    """Draw task ``draw`` of ``seed`` and drive it once (no retry)."""
    rng, noise = draw_generators(seed, task, draw)
    style = HumanStyle.draw(rng)
    world = World(demonstrator.map, rng=noise, config=demonstrator.sim_config)
    if task == "navigate":
        nav = sampler.navigation(rng)
        return demonstrator.navigate(world, nav.start, nav.goal, style, rng), nav, style
    fol = sampler.following(rng)
    demo = demonstrator.follow(
        world, fol.start, fol.trail, fol.target_path, fol.target_speed, style, rng
    )
    return demo, fol, style


def _map_file_on_disk(map_file: str | Path) -> Path:
    """``map_file`` as given, or, for a path shown relative to the bundled data
    (``maps/map1.yaml``), under :data:`tsrrlca.DATA_ROOT`."""
    from tsrrlca import DATA_ROOT

    path = Path(map_file)
    return path if path.exists() or path.is_absolute() else DATA_ROOT / path


def record_traces(
    map_: Map,
    task: str,
    count: int,
    seed: int,
    out_dir: str | Path,
    *,
    map_file: str | Path | None = None,
    sim_config: SimConfig | None = None,
    command: Sequence[str] | None = None,
    on_attempt: Callable[[Attempt, int], None] | None = None,
) -> RecordSummary:
    """Record ``count`` successful ``task`` demonstrations on ``map_`` into ``out_dir``
    (``{task}-{i:03d}.npz``). ``on_attempt(attempt, written_so_far)`` is called after each draw
    (for a progress bar). Raises TsrrlcaError after :data:`MAX_FAILED_DRAWS` failures in a row."""
    if task not in ("navigate", "follow"):
        raise TsrrlcaError(f"--task: expected navigate or follow, got {task!r}")
    if count < 1:
        raise TsrrlcaError(f"--traces: expected at least 1, got {count}")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    demonstrator = Demonstrator(map_, sim_config=sim_config)
    sampler = TaskSampler(map_, demonstrator.planner())
    map_hash = file_sha256(_map_file_on_disk(map_file)) if map_file is not None else ""
    created = creation_info(command)
    summary = RecordSummary(task=task, seed=seed)
    started = time.perf_counter()
    draw, failed_in_row = 0, 0
    while len(summary.files) < count:
        try:
            demo, spec, style = demonstrate(demonstrator, sampler, task, seed, draw)
            attempt = Attempt(draw, spec.to_json(), demo.outcome)
        except PlanningError as exc:
            demo, attempt = None, Attempt(draw, {}, {"success": False}, error=str(exc))
        if demo is not None and demo.succeeded:
            index = len(summary.files)
            trace = _build_trace(demo, spec, style, map_, map_file, map_hash, seed, draw, created)
            path = write_trace(trace, out_dir / f"{task}-{index:03d}{TRACE_SUFFIX}")
            attempt.file = path
            summary.files.append(path)
            summary.frames += len(trace)
            summary.simulated_time += float(demo.outcome["duration"])
            failed_in_row = 0
        else:
            if attempt.error is None:
                attempt.error = _failure_text(attempt.outcome)
            failed_in_row += 1
        summary.attempts.append(attempt)
        if on_attempt is not None:
            on_attempt(attempt, len(summary.files))
        if failed_in_row >= MAX_FAILED_DRAWS:
            raise TsrrlcaError(
                f"{MAX_FAILED_DRAWS} draws in a row failed on map {map_.name!r} "
                f"(last: {attempt.error}); {len(summary.files)} traces written to {out_dir}"
            )
        draw += 1
    summary.wall_time = time.perf_counter() - started
    return summary


def _failure_text(outcome: dict[str, Any]) -> str:
    reasons = []
    if outcome.get("collisions"):
        reasons.append(f"{outcome['collisions']} collision step(s)")
    if "reached" in outcome and not outcome["reached"]:
        reasons.append(f"goal not reached ({outcome.get('final_distance', math.nan):.2f} m away)")
    if "stopped_by" in outcome and outcome["stopped_by"] not in ("goal", "closed-up"):
        reasons.append(f"stopped by {outcome['stopped_by']}")
    return ", ".join(reasons) or "failed"


def _build_trace(
    demo: Demonstration,
    spec: NavigationTask | FollowingTask,
    style: HumanStyle,
    map_: Map,
    map_file: str | Path | None,
    map_hash: str,
    seed: int,
    draw: int,
    created: dict[str, Any],
) -> Trace:
    demonstrator_info = {
        "kind": "planner",
        "style": style.to_json(),
        "planner": demo.planner,
        "draw": draw,
        "reproduce": (
            "numpy.random.SeedSequence(seed, spawn_key=(TASKS.index(task), draw)).spawn(2): "
            "(task, style, wobble and pauses), (sensor noise); TASKS = (navigate, follow)"
        ),
    }
    return demo.recorder.build(
        map_name=map_.name,
        map_file=str(map_file) if map_file is not None else "",
        map_sha256=map_hash,
        seed=seed,
        demonstrator=demonstrator_info,
        task_spec=spec.to_json(),
        outcome=demo.outcome,
        created=created,
        target_path=spec.target_path if isinstance(spec, FollowingTask) else None,
    )


def summary_json(summary: RecordSummary) -> dict[str, Any]:
    """The record run as JSON: every draw with its task, outcome and file."""
    return {
        "task": summary.task,
        "seed": summary.seed,
        "traces": len(summary.files),
        "frames": summary.frames,
        "simulated_time": summary.simulated_time,
        "wall_time": summary.wall_time,
        "failed_draws": len(summary.failures),
        "draws": [
            {
                "draw": a.draw,
                "file": None if a.file is None else a.file.name,
                "error": a.error,
                "task": a.task,
                "outcome": a.outcome,
            }
            for a in summary.attempts
        ],
    }
