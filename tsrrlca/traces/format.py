"""Trace files: the frames of one demonstration, self-describing, versioned and written atomically.

A trace ``T_k = {f_k1, ..., f_kn}`` (Section 5 of the paper) is the log of the robot's sensors
while a person performs a task. One trace is one ``.npz`` file (format in ``docs/traces.md``):
a JSON header (format version, task, sensor set-up, map name and hash, seed, demonstrator
parameters, creation info) and one array per column, one row per frame.

What the learner may use and what it may not is split in the API:

* :class:`Frame` carries what the robot perceives: laser and sonar ranges, the odometer's speed
  and turn, the time, and the goal (or the followed target) as distance and bearing in the robot
  frame (the input of the ``goal-position`` predicate).
* ``frame.truth`` (:class:`FrameTruth`) carries what only the simulator knows: the true pose,
  the goal point or the target's pose in the map frame, whether the robot touched something,
  and the command the demonstrator gave. It is kept for evaluation and plots; learning code
  must not read it.

Frame ``j`` is the reading at time ``t_j`` together with the motion the demonstrator made from
there: its odometry is the realised mean speed and heading change of the control step
``[t_j, t_j + dt]``. So each frame is directly one r-state/r-action pair of Algorithm 1.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import hashlib
import json
import math
import os
import zipfile
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from tsrrlca import __version__
from tsrrlca.atomic import atomic_write
from tsrrlca.errors import TraceError
from tsrrlca.limits import (
    CONTROL_PERIOD_RANGE,
    MAX_GOAL_DISTANCE,
    MAX_HEADER_BYTES,
    MAX_LASER_BEAMS,
    MAX_NESTING,
    MAX_ODOMETRY_SPEED,
    MAX_ODOMETRY_TURN,
    MAX_SENSOR_RANGE,
    MAX_SONARS,
    MAX_TRACE_BYTES,
    MAX_TRACE_FRAMES,
    MAX_TRACE_VALUES,
    clipped,
    nesting_depth,
    shown,
)
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.sensors import LaserConfig, Scan, SonarConfig

if TYPE_CHECKING:
    from tsrrlca.sim.world import StepResult

#: The ``format`` value of every trace header.
TRACE_FORMAT = "tsrrlca-trace"
#: The version this code writes and the only one it reads.
TRACE_VERSION = 1
#: File name suffix of trace files.
TRACE_SUFFIX = ".npz"

Task = Literal["navigate", "follow"]
TASKS: tuple[str, ...] = ("navigate", "follow")


@dataclass(frozen=True, slots=True)
class Odometry:
    """The odometer over one control step: mean forward speed (m/s), heading change (rad)."""

    speed: float
    turn: float


@dataclass(frozen=True, slots=True)
class Command:
    """A drive command: forward speed (m/s) and heading change over the control period (rad)."""

    speed: float
    turn: float


@dataclass(frozen=True, slots=True)
class FrameTruth:
    """Simulator ground truth for one frame. **For evaluation only; never for learning.**

    Attributes:
        pose: the robot's true pose when the frame was read (m, rad, map frame).
        goal: navigation goal point ``(x, y)`` (m, map frame); the target's position when
            following.
        target_pose: the followed target's pose (following only), else None.
        hit: True if the robot touched a wall, an obstacle or the target during the step.
        command: what the demonstrator asked for during the step.
    """

    pose: Pose
    goal: tuple[float, float]
    target_pose: Pose | None
    hit: bool
    command: Command


@dataclass(frozen=True, slots=True)
class Frame:
    """One frame: the robot's readings at ``time`` and the motion made from there.

    Attributes:
        index: position in the trace, from 0.
        time: simulated time (s) since the trace began.
        laser_ranges: ``(B,)`` ranges (m) of the front laser, right to left.
        sonar_ranges: ``(S,)`` ranges (m) of the back sonars, in header order.
        odometry: what the odometer measured over ``[time, time + dt]``.
        goal_distance: distance (m) from the robot to the goal (the target when following).
        goal_bearing: bearing (rad) of the goal in the robot frame, CCW positive, in [-pi, pi).
        truth: simulator ground truth, for evaluation only (see :class:`FrameTruth`).
    """

    index: int
    time: float
    laser_ranges: np.ndarray
    sonar_ranges: np.ndarray
    odometry: Odometry
    goal_distance: float
    goal_bearing: float
    truth: FrameTruth = field(repr=False)


@dataclass(frozen=True)
class SensorSetup:
    """The sensors a trace was recorded with (stored in the header)."""

    laser: LaserConfig = field(default_factory=LaserConfig)
    sonar: SonarConfig = field(default_factory=SonarConfig)
    control_period: float = 0.5  # s

    def to_json(self) -> dict[str, Any]:
        return {
            "control_period": self.control_period,
            "laser": {
                "beams": self.laser.beams,
                "fov": self.laser.fov,
                "max_range": self.laser.max_range,
                "noise_std": self.laser.noise_std,
                "angles": "linspace(-fov/2, fov/2, beams), robot frame, rad",
            },
            "sonar": {
                "angles_deg": list(self.sonar.angles_deg),
                "max_range": self.sonar.max_range,
                "cone_deg": self.sonar.cone_deg,
                "rays_per_cone": self.sonar.rays_per_cone,
                "noise_std": self.sonar.noise_std,
            },
        }

    @classmethod
    def from_json(cls, data: dict[str, Any], where: str) -> SensorSetup:
        """The set-up of a trace header's ``sensors`` object, every value checked against the
        bounds of :mod:`tsrrlca.limits`.

        Raises:
            TraceError: a field is missing, of the wrong type or out of bounds; the message
                names the file and the field (``sensors.laser.max_range``).
        """
        laser = _object(data, "laser", "sensors", where)
        sonar = _object(data, "sonar", "sensors", where)
        angles = _field(sonar, "angles_deg", "sensors.sonar", where)
        if not isinstance(angles, list) or len(angles) > MAX_SONARS:
            raise TraceError(
                f"{where}: header field 'sensors.sonar.angles_deg': expected a list of at most "
                f"{MAX_SONARS} angles (degrees), got {shown(angles)}"
            )
        try:
            return cls(
                laser=LaserConfig(
                    beams=_integer(laser, "beams", "sensors.laser", where, 2, MAX_LASER_BEAMS),
                    fov=_real(laser, "fov", "sensors.laser", where, 1e-3, 2.0 * math.pi),
                    max_range=_real(
                        laser, "max_range", "sensors.laser", where, 0.05, MAX_SENSOR_RANGE
                    ),
                    noise_std=_real(laser, "noise_std", "sensors.laser", where, 0.0, 1.0),
                ),
                sonar=SonarConfig(
                    angles_deg=tuple(
                        _real(
                            dict(enumerate(angles)),
                            i,
                            "sensors.sonar.angles_deg",
                            where,
                            -360.0,
                            360.0,
                        )
                        for i in range(len(angles))
                    ),
                    max_range=_real(
                        sonar, "max_range", "sensors.sonar", where, 0.05, MAX_SENSOR_RANGE
                    ),
                    cone_deg=_real(sonar, "cone_deg", "sensors.sonar", where, 0.0, 360.0),
                    rays_per_cone=_integer(sonar, "rays_per_cone", "sensors.sonar", where, 1, 256),
                    noise_std=_real(sonar, "noise_std", "sensors.sonar", where, 0.0, 1.0),
                ),
                control_period=_real(
                    data, "control_period", "sensors", where, *CONTROL_PERIOD_RANGE
                ),
            )
        except ValueError as exc:  # the configs' own checks
            raise TraceError(f"{where}: header field 'sensors': {clipped(str(exc), 200)}") from None


def _field(data: dict[str, Any], key: Any, parent: str, where: str) -> Any:
    if key not in data:
        raise TraceError(f"{where}: header field '{parent}.{key}': missing")
    return data[key]


def _object(data: dict[str, Any], key: str, parent: str, where: str) -> dict[str, Any]:
    value = _field(data, key, parent, where)
    if not isinstance(value, dict):
        raise TraceError(
            f"{where}: header field '{parent}.{key}': expected a JSON object, got {shown(value)}"
        )
    return value


def _real(
    data: dict[Any, Any], key: Any, parent: str, where: str, low: float, high: float
) -> float:
    """A finite number in ``[low, high]`` (a float or an integer), else TraceError."""
    value = _field(data, key, parent, where)
    name = f"{parent}[{key}]" if isinstance(key, int) else f"{parent}.{key}"
    ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    if ok and isinstance(value, int):
        ok = abs(value) <= 10**15
    if not ok or not math.isfinite(value) or not low <= value <= high:
        raise TraceError(
            f"{where}: header field '{name}': expected a number in [{low:g}, {high:g}], "
            f"got {shown(value)}"
        )
    return float(value)


def _integer(data: dict[str, Any], key: str, parent: str, where: str, low: int, high: int) -> int:
    value = _field(data, key, parent, where)
    if isinstance(value, float) and value.is_integer():
        value = int(value)
    if not isinstance(value, int) or isinstance(value, bool) or not low <= value <= high:
        raise TraceError(
            f"{where}: header field '{parent}.{key}': expected an integer in [{low}, {high}], "
            f"got {shown(value)}"
        )
    return value


@dataclass(frozen=True)
class TraceHeader:
    """Everything about a trace except its frames.

    Attributes:
        task: ``navigate`` or ``follow``.
        frame_count: number of frames.
        sensors: the sensor set-up and control period.
        map_name, map_file, map_sha256: the map the trace was recorded on; the hash is of the
            map file's bytes (empty if the map was built in code).
        seed: the seed the demonstration was drawn from (None for a person at the keyboard).
        demonstrator: who drove and with what parameters (``{"kind": "planner", ...}`` or
            ``{"kind": "teleop", ...}``).
        task_spec: the task: start pose, goal point and name, target path and speed.
        outcome: how it ended: ``reached``, ``collisions``, ``duration`` and more.
        created: creation info (UTC time, tsrrlca version, command line).
        version: the format version.
    """

    task: str
    frame_count: int
    sensors: SensorSetup
    map_name: str
    map_file: str
    map_sha256: str
    seed: int | None
    demonstrator: dict[str, Any]
    task_spec: dict[str, Any]
    outcome: dict[str, Any]
    created: dict[str, Any]
    version: int = TRACE_VERSION

    def to_json(self) -> dict[str, Any]:
        return {
            "format": TRACE_FORMAT,
            "version": self.version,
            "task": self.task,
            "frame_count": self.frame_count,
            "sensors": self.sensors.to_json(),
            "map": {"name": self.map_name, "file": self.map_file, "sha256": self.map_sha256},
            "seed": self.seed,
            "demonstrator": self.demonstrator,
            "task_spec": self.task_spec,
            "outcome": self.outcome,
            "created": self.created,
        }


#: Per-frame columns: name -> (dtype kind, trailing shape as a function of the header, meaning).
def _columns(header: TraceHeader) -> dict[str, tuple[str, tuple[int, ...], str]]:
    beams = header.sensors.laser.beams
    sonars = len(header.sensors.sonar.angles_deg)
    cols: dict[str, tuple[str, tuple[int, ...], str]] = {
        "time": ("f", (), "s"),
        "laser_ranges": ("f", (beams,), "m"),
        "sonar_ranges": ("f", (sonars,), "m"),
        "odometry_speed": ("f", (), "m/s"),
        "odometry_turn": ("f", (), "rad"),
        "goal_distance": ("f", (), "m"),
        "goal_bearing": ("f", (), "rad"),
        "truth_pose": ("f", (3,), "m, m, rad"),
        "truth_goal": ("f", (2,), "m"),
        "truth_hit": ("b", (), ""),
        "truth_command": ("f", (2,), "m/s, rad"),
    }
    if header.task == "follow":
        cols["truth_target_pose"] = ("f", (3,), "m, m, rad")
    return cols


#: The per-frame arrays of a trace file, each named as the :class:`Trace` attribute it fills.
FRAME_ARRAYS = (
    "time",
    "laser_ranges",
    "sonar_ranges",
    "odometry_speed",
    "odometry_turn",
    "goal_distance",
    "goal_bearing",
)
#: The ground-truth arrays of a trace file and the :class:`TraceTruth` attributes they fill
#: (``truth_target_pose`` only in following traces; ``truth_target_path`` is not per frame).
_TRUTH_ARRAYS = {
    "truth_pose": "poses",
    "truth_goal": "goals",
    "truth_hit": "hits",
    "truth_command": "commands",
    "truth_target_pose": "target_poses",
}

_FINITE_COLUMNS = (
    "time",
    "odometry_speed",
    "odometry_turn",
    "goal_distance",
    "goal_bearing",
    "truth_pose",
    "truth_goal",
    "truth_command",
    "truth_target_pose",
)


@dataclass(frozen=True, eq=False)
class TraceTruth:
    """Column view of a trace's ground truth. **For evaluation only; never for learning.**"""

    poses: np.ndarray  # (N, 3) x, y (m), theta (rad)
    goals: np.ndarray  # (N, 2) goal point / target position (m)
    hits: np.ndarray  # (N,) bool
    commands: np.ndarray  # (N, 2) speed (m/s), turn (rad)
    target_poses: np.ndarray | None  # (N, 3) following only
    target_path: np.ndarray | None  # (K, 2) the target's scripted path (following only)


@dataclass(frozen=True, eq=False)
class Trace(Sequence[Frame]):
    """One demonstration: a header and its frames, stored column-wise.

    Columns (``N`` frames): ``time (N,)``, ``laser_ranges (N, B)``, ``sonar_ranges (N, S)``,
    ``odometry_speed (N,)``, ``odometry_turn (N,)``, ``goal_distance (N,)``, ``goal_bearing
    (N,)``; ground truth under :attr:`truth`. ``trace[j]`` is a :class:`Frame`.
    """

    header: TraceHeader
    time: np.ndarray
    laser_ranges: np.ndarray
    sonar_ranges: np.ndarray
    odometry_speed: np.ndarray
    odometry_turn: np.ndarray
    goal_distance: np.ndarray
    goal_bearing: np.ndarray
    truth: TraceTruth = field(repr=False)
    source: Path | None = None

    def __len__(self) -> int:
        return len(self.time)

    def __getitem__(self, index: int) -> Frame:  # type: ignore[override]
        if not isinstance(index, (int, np.integer)):
            raise TypeError(f"trace frames are indexed by int, got {type(index).__name__}")
        n = len(self)
        if index < 0:
            index += n
        if not 0 <= index < n:
            raise IndexError(f"frame {index} out of range for a trace of {n} frames")
        t = self.truth
        x, y, th = t.poses[index]
        target = None
        if t.target_poses is not None:
            target = Pose(*(float(v) for v in t.target_poses[index]))
        return Frame(
            index=int(index),
            time=float(self.time[index]),
            laser_ranges=self.laser_ranges[index],
            sonar_ranges=self.sonar_ranges[index],
            odometry=Odometry(float(self.odometry_speed[index]), float(self.odometry_turn[index])),
            goal_distance=float(self.goal_distance[index]),
            goal_bearing=float(self.goal_bearing[index]),
            truth=FrameTruth(
                pose=Pose(float(x), float(y), float(th)),
                goal=(float(t.goals[index, 0]), float(t.goals[index, 1])),
                target_pose=target,
                hit=bool(t.hits[index]),
                command=Command(float(t.commands[index, 0]), float(t.commands[index, 1])),
            ),
        )

    def __iter__(self) -> Iterator[Frame]:
        for j in range(len(self)):
            yield self[j]

    @property
    def task(self) -> str:
        return self.header.task

    @property
    def laser_angles(self) -> np.ndarray:
        """``(B,)`` beam directions (rad, robot frame), from the header's sensor set-up."""
        return self.header.sensors.laser.angles

    @property
    def sonar_angles(self) -> np.ndarray:
        """``(S,)`` sonar axes (rad, robot frame), from the header's sensor set-up."""
        return self.header.sensors.sonar.angles

    def columns(self) -> dict[str, np.ndarray]:
        """Every stored array by its file name (``header`` excluded)."""
        t = self.truth
        cols = {name: getattr(self, name) for name in FRAME_ARRAYS}
        for name, attribute in _TRUTH_ARRAYS.items():
            if getattr(t, attribute) is not None:
                cols[name] = getattr(t, attribute)
        if t.target_path is not None:
            cols["truth_target_path"] = t.target_path
        return cols


# --------------------------------------------------------------------------- building


def file_sha256(path: str | os.PathLike[str]) -> str:
    """Hex SHA-256 of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 16), b""):
            digest.update(block)
    return digest.hexdigest()


def creation_info(command: Sequence[str] | None = None) -> dict[str, Any]:
    """UTC time, tsrrlca version, git revision of the checkout (when there is one) and command."""
    from tsrrlca import PROJECT_ROOT

    info: dict[str, Any] = {
        "utc": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "tsrrlca_version": __version__,
    }
    revision = _git_revision(PROJECT_ROOT)
    if revision:
        info["git_revision"] = revision
    if command is not None:
        info["command"] = list(command)
    return info


def _git_revision(root: Path) -> str | None:
    """The commit the checkout's HEAD points at, read from ``.git`` without running git (a
    ``.git`` file, as in a linked worktree, points at the checkout's own git directory, whose
    ``commondir`` holds the shared refs)."""
    try:
        git = root / ".git"
        if git.is_file():
            text = git.read_text().strip()
            if not text.startswith("gitdir: "):
                return None
            git = (root / text[8:]).resolve()
        common = git
        if (git / "commondir").is_file():
            common = (git / (git / "commondir").read_text().strip()).resolve()
        ref = (git / "HEAD").read_text().strip()
        if not ref.startswith("ref: "):
            return ref or None
        name = ref[5:]
        for base in (git, common):
            loose = base / name
            if loose.exists():
                return loose.read_text().strip()
        for line in (common / "packed-refs").read_text().splitlines():
            if line.endswith(" " + name):
                return line.split()[0]
    except OSError:
        return None
    return None


class TraceRecorder:
    """Collects frames while a task runs and builds the :class:`Trace` at the end.

    Call :meth:`add` once per control step with the reading taken *before* the step and the
    odometry and hit flag the step produced. Each frame is stored by a single list append, so
    an interruption (Ctrl-C) between frames never leaves a half-added frame.
    """

    def __init__(self, task: str, sensors: SensorSetup) -> None:
        if task not in TASKS:
            raise ValueError(f"task: expected one of {TASKS}, got {task!r}")
        self.task = task
        self.sensors = sensors
        self._frames: list[tuple[Any, ...]] = []

    def __len__(self) -> int:
        return len(self._frames)

    def add(
        self,
        *,
        time: float,
        laser_ranges: np.ndarray,
        sonar_ranges: np.ndarray,
        odometry: Odometry,
        pose: Pose,
        goal: tuple[float, float] | np.ndarray,
        hit: bool,
        command: Command,
        target_pose: Pose | None = None,
    ) -> None:
        """Append one frame; the goal's distance and bearing are computed from the true pose and
        the goal point (as a localisation system, or a laser tracking the target, reports them)."""
        if (target_pose is None) == (self.task == "follow"):
            raise ValueError(f"task {self.task}: target_pose is needed exactly when following")
        gx, gy = float(goal[0]), float(goal[1])
        distance, bearing = goal_in_robot_frame(pose, (gx, gy))
        target = (math.nan,) * 3
        if target_pose is not None:
            target = (target_pose.x, target_pose.y, target_pose.theta)
        self._frames.append(
            (
                float(time),
                np.array(laser_ranges, dtype=np.float32),
                np.array(sonar_ranges, dtype=np.float32),
                float(odometry.speed),
                float(odometry.turn),
                distance,
                bearing,
                (pose.x, pose.y, pose.theta),
                (gx, gy),
                bool(hit),
                (float(command.speed), float(command.turn)),
                target,
            )
        )

    def add_step(
        self,
        scan: Scan,
        pose: Pose,
        time: float,
        result: StepResult,
        goal: tuple[float, float] | np.ndarray,
        target_pose: Pose | None = None,
    ) -> None:
        """:meth:`add` of one simulated control step: ``scan``, ``pose`` and ``time`` as read
        before the step, the odometry, hit flag and executed command from its ``result``."""
        self.add(
            time=time,
            laser_ranges=scan.laser_ranges,
            sonar_ranges=scan.sonar_ranges,
            odometry=Odometry(result.odometry.speed, result.odometry.turn),
            pose=pose,
            goal=goal,
            hit=result.hit,
            command=Command(*result.command),
            target_pose=target_pose,
        )

    def build(
        self,
        *,
        map_name: str,
        map_file: str = "",
        map_sha256: str = "",
        seed: int | None = None,
        demonstrator: dict[str, Any] | None = None,
        task_spec: dict[str, Any] | None = None,
        outcome: dict[str, Any] | None = None,
        created: dict[str, Any] | None = None,
        target_path: np.ndarray | None = None,
    ) -> Trace:
        """The trace of the frames added so far."""
        frames = list(self._frames)
        n = len(frames)
        beams = self.sensors.laser.beams
        sonars = len(self.sensors.sonar.angles_deg)
        columns = list(zip(*frames, strict=True)) if frames else [()] * 12

        def col(i: int, dtype: Any, *trailing: int) -> np.ndarray:
            return np.array(columns[i], dtype=dtype).reshape(n, *trailing)

        header = TraceHeader(
            task=self.task,
            frame_count=n,
            sensors=self.sensors,
            map_name=map_name,
            map_file=map_file,
            map_sha256=map_sha256,
            seed=seed,
            demonstrator=_jsonable(demonstrator or {}),
            task_spec=_jsonable(task_spec or {}),
            outcome=_jsonable(outcome or {}),
            created=_jsonable(created if created is not None else creation_info()),
        )
        truth = TraceTruth(
            poses=col(7, np.float64, 3),
            goals=col(8, np.float64, 2),
            hits=col(9, bool),
            commands=col(10, np.float64, 2),
            target_poses=col(11, np.float64, 3) if self.task == "follow" else None,
            target_path=(
                None
                if target_path is None
                else np.asarray(target_path, dtype=np.float64).reshape(-1, 2)
            ),
        )
        return Trace(
            header=header,
            time=col(0, np.float64),
            laser_ranges=col(1, np.float32, beams),
            sonar_ranges=col(2, np.float32, sonars),
            odometry_speed=col(3, np.float64),
            odometry_turn=col(4, np.float64),
            goal_distance=col(5, np.float64),
            goal_bearing=col(6, np.float64),
            truth=truth,
        )


def goal_in_robot_frame(pose: Pose, goal: tuple[float, float]) -> tuple[float, float]:
    """Distance (m) and bearing (rad, robot frame, in [-pi, pi)) from ``pose`` to ``goal``."""
    dx, dy = goal[0] - pose.x, goal[1] - pose.y
    bearing = math.atan2(dy, dx) - pose.theta
    bearing = (bearing + math.pi) % (2.0 * math.pi) - math.pi
    return math.hypot(dx, dy), bearing


def _jsonable(value: Any) -> Any:
    """A copy of ``value`` with numpy scalars/arrays, tuples and Poses turned into JSON types."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Pose):
        return [value.x, value.y, value.theta]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Path):
        return str(value)
    return value


# --------------------------------------------------------------------------- writing


def write_trace(trace: Trace, path: str | os.PathLike[str]) -> Path:
    """Write ``trace`` to ``path`` atomically: a temporary file in the same directory is written,
    flushed and fsynced, then renamed over ``path``. An interruption leaves either the whole new
    trace or whatever was there before (plus, after a hard kill, a ``.part`` file), never a
    partial trace under ``path``."""
    path = Path(path)
    if path.suffix != TRACE_SUFFIX:
        raise TraceError(f"{path}: expected a file name ending in {TRACE_SUFFIX}")
    header = trace.header
    if header.frame_count != len(trace):
        raise TraceError(f"{path}: header frame_count {header.frame_count} != {len(trace)} frames")
    arrays = dict(trace.columns())
    header_bytes = json.dumps(header.to_json(), indent=1, sort_keys=False).encode("utf-8")
    arrays = {"header": np.frombuffer(header_bytes, dtype=np.uint8), **arrays}
    return atomic_write(
        path, lambda fh: np.savez_compressed(fh, allow_pickle=False, **arrays), sync_dir=True
    )


# --------------------------------------------------------------------------- reading


_REQUIRED_HEADER = (
    "format",
    "version",
    "task",
    "frame_count",
    "sensors",
    "map",
    "seed",
    "demonstrator",
    "task_spec",
    "outcome",
    "created",
)


def read_header(path: str | os.PathLike[str]) -> TraceHeader:
    """Only the validated header of a trace file (the frames are not loaded)."""
    path = Path(path)
    with _open_npz(path) as data:
        return _parse_header(data, str(path))


def read_trace(path: str | os.PathLike[str]) -> Trace:
    """Read and validate a trace file. Raises TraceError naming the file and the bad field."""
    path = Path(path)
    where = str(path)
    with _open_npz(path) as data:
        header = _parse_header(data, where)
        columns = _columns(header)
        n = header.frame_count
        arrays: dict[str, np.ndarray] = {}
        values = n * max(header.sensors.laser.beams, len(header.sensors.sonar.angles_deg))
        if values > MAX_TRACE_VALUES:
            raise TraceError(
                f"{where}: header fields 'frame_count' and 'sensors': {n} frames of "
                f"{header.sensors.laser.beams} beams; expected at most {MAX_TRACE_VALUES:,} "
                "readings in one trace"
            )
        for name, (kind, trailing, _unit) in columns.items():
            if name not in data.files:
                raise TraceError(f"{where}: field {name!r}: missing")
            shape = (n, *trailing)
            _check_member(data, name, where, shape)
            arr = _load(data, name, where)
            if arr.ndim != len(shape) or arr.shape[1:] != trailing:
                raise TraceError(
                    f"{where}: field {name!r}: expected shape {_shape_text(shape)}, got {arr.shape}"
                )
            if arr.shape[0] != n:
                raise TraceError(
                    f"{where}: field {name!r}: {arr.shape[0]} rows but header frame_count is {n}"
                )
            if arr.dtype.kind != kind:
                expected = "bool" if kind == "b" else "a floating-point dtype"
                raise TraceError(f"{where}: field {name!r}: expected {expected}, got {arr.dtype}")
            if name in _FINITE_COLUMNS and not np.all(np.isfinite(arr)):
                bad = int(np.argwhere(~np.isfinite(arr.reshape(n, -1)).all(axis=1))[0, 0])
                raise TraceError(f"{where}: field {name!r}: non-finite value in frame {bad}")
            arrays[name] = arr
        for name, limit in (
            ("laser_ranges", header.sensors.laser.max_range),
            ("sonar_ranges", header.sensors.sonar.max_range),
        ):
            arr = arrays[name]
            if not np.all(np.isfinite(arr)) or np.any(arr < 0.0) or np.any(arr > limit + 1e-4):
                raise TraceError(
                    f"{where}: field {name!r}: expected finite ranges in [0, {limit}] m"
                )
        if n > 1 and np.any(np.diff(arrays["time"]) <= 0.0):
            raise TraceError(f"{where}: field 'time': expected strictly increasing times")
        _check_frame_values(arrays, where)
        target_path = None
        if "truth_target_path" in data.files:
            _check_member(data, "truth_target_path", where, None)
            target_path = _load(data, "truth_target_path", where)
            if target_path.ndim != 2 or target_path.shape[1] != 2 or target_path.dtype.kind != "f":
                raise TraceError(
                    f"{where}: field 'truth_target_path': expected shape (K, 2) floats, got "
                    f"{target_path.shape} {target_path.dtype}"
                )
    truth = TraceTruth(
        **{attribute: arrays.get(name) for name, attribute in _TRUTH_ARRAYS.items()},
        target_path=target_path,
    )
    frames = {name: arrays[name] for name in FRAME_ARRAYS}
    return Trace(header=header, **frames, truth=truth, source=path)


def read_traces(directory: str | os.PathLike[str]) -> list[Trace]:
    """Every trace file in ``directory`` (sorted by name; temporary ``.part`` files ignored)."""
    return [read_trace(p) for p in trace_files(directory)]


def trace_files(directory: str | os.PathLike[str]) -> list[Path]:
    """The trace files in ``directory``, sorted by name. Raises TraceError if it is not a
    directory."""
    directory = Path(directory)
    if not directory.is_dir():
        raise TraceError(f"{directory}: not a directory of traces")
    return sorted(
        p for p in directory.iterdir() if p.suffix == TRACE_SUFFIX and not p.name.startswith(".")
    )


#: Per-frame bounds: column -> (low, high, what the values are).
_FRAME_BOUNDS = {
    "time": (0.0, 1e7, "seconds since the trace began"),
    "goal_distance": (0.0, MAX_GOAL_DISTANCE, "metres"),
    "goal_bearing": (-math.pi - 1e-6, math.pi + 1e-6, "radians in [-pi, pi)"),
    "odometry_speed": (-MAX_ODOMETRY_SPEED, MAX_ODOMETRY_SPEED, "m/s"),
    "odometry_turn": (-MAX_ODOMETRY_TURN, MAX_ODOMETRY_TURN, "radians per control period"),
}


def _check_frame_values(arrays: dict[str, np.ndarray], where: str) -> None:
    """Raise TraceError naming the field and the first frame whose value is out of bounds."""
    for name, (low, high, what) in _FRAME_BOUNDS.items():
        column = arrays[name]
        bad = (column < low) | (column > high)
        if bad.any():
            frame = int(np.argmax(bad))
            raise TraceError(
                f"{where}: field {name!r}, frame {frame}: {float(column[frame]):.6g}; expected "
                f"{low:g} to {high:g} ({what})"
            )


def _check_member(
    data: Any, name: str, where: str, shape: tuple[int, ...] | None, limit: int = 1 << 30
) -> None:
    """Read only the ``.npy`` header of archive member ``name`` and raise TraceError unless it
    holds an array of ``shape`` (any shape when None) whose data take at most ``limit`` bytes,
    so that nothing is allocated for an array a file merely claims to hold."""
    try:
        with data.zip.open(f"{name}.npy") as fh:
            version = np.lib.format.read_magic(fh)
            if version == (1, 0):
                found, _, dtype = np.lib.format.read_array_header_1_0(fh)
            else:
                found, _, dtype = np.lib.format.read_array_header_2_0(fh)
    except (KeyError, ValueError, OSError, zipfile.BadZipFile, EOFError, SyntaxError) as exc:
        raise TraceError(
            f"{where}: field {name!r}: unreadable ({clipped(str(exc), 120)})"
        ) from None
    found = tuple(found)
    if shape is not None and found != shape:
        if len(found) == len(shape) and found[1:] == shape[1:]:
            raise TraceError(
                f"{where}: field {name!r}: {found[0]} rows but header frame_count is {shape[0]}"
            )
        raise TraceError(
            f"{where}: field {name!r}: expected shape {_shape_text(shape)}, got {shown(found)}"
        )
    size = int(np.prod(found, dtype=object)) * dtype.itemsize
    if size > limit:
        raise TraceError(
            f"{where}: field {name!r}: {size:,} bytes of data; expected at most {limit:,}"
        )


@contextlib.contextmanager
def _open_npz(path: Path) -> Iterator[Any]:
    try:
        size = path.stat().st_size
    except FileNotFoundError:
        raise TraceError(f"{path}: no such trace file") from None
    except OSError as exc:
        raise TraceError(f"{path}: cannot read the trace file ({exc.strerror})") from None
    if size > MAX_TRACE_BYTES:
        raise TraceError(
            f"{path}: {size:,} bytes; expected a trace file of at most {MAX_TRACE_BYTES:,}"
        )
    try:
        data = np.load(path, allow_pickle=False)
    except FileNotFoundError:
        raise TraceError(f"{path}: no such trace file") from None
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise TraceError(f"{path}: not a trace file ({clipped(str(exc), 120)})") from None
    if not hasattr(data, "files"):
        raise TraceError(f"{path}: not a trace file (a bare array, expected an .npz archive)")
    try:
        yield data
    finally:
        data.close()


def _load(data: Any, name: str, where: str) -> np.ndarray:
    try:
        return np.asarray(data[name])
    except (ValueError, OSError, zipfile.BadZipFile, EOFError) as exc:
        raise TraceError(
            f"{where}: field {name!r}: unreadable ({clipped(str(exc), 120)})"
        ) from None


def _shape_text(shape: tuple[int, ...]) -> str:
    return "(" + ", ".join(str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"


def _parse_header(data: Any, where: str) -> TraceHeader:
    if "header" not in data.files:
        raise TraceError(f"{where}: field 'header': missing")
    _check_member(data, "header", where, None, MAX_HEADER_BYTES)
    raw = _load(data, "header", where)
    if raw.dtype != np.uint8 or raw.ndim != 1:
        raise TraceError(
            f"{where}: field 'header': expected a 1-D uint8 array of UTF-8 JSON, got "
            f"{raw.dtype} {raw.shape}"
        )
    try:
        obj = json.loads(raw.tobytes().decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise TraceError(
            f"{where}: field 'header': not UTF-8 JSON ({clipped(str(exc), 120)})"
        ) from None
    except RecursionError:
        obj = None
        depth = MAX_NESTING + 1
    else:
        depth = nesting_depth(obj)
    if depth > MAX_NESTING:
        raise TraceError(
            f"{where}: field 'header': JSON nested more than {MAX_NESTING} levels deep"
        )
    if not isinstance(obj, dict):
        raise TraceError(f"{where}: field 'header': expected a JSON object")
    for key in _REQUIRED_HEADER:
        if key not in obj:
            raise TraceError(f"{where}: header field {key!r}: missing")
    if obj["format"] != TRACE_FORMAT:
        raise TraceError(
            f"{where}: header field 'format': expected {TRACE_FORMAT!r}, got {shown(obj['format'])}"
        )
    if obj["version"] != TRACE_VERSION:
        raise TraceError(
            f"{where}: header field 'version': this tsrrlca reads version {TRACE_VERSION}, "
            f"got {shown(obj['version'])}"
        )
    if obj["task"] not in TASKS:
        raise TraceError(
            f"{where}: header field 'task': expected one of {TASKS}, got {shown(obj['task'])}"
        )
    n = obj["frame_count"]
    if not isinstance(n, int) or isinstance(n, bool) or not 0 <= n <= MAX_TRACE_FRAMES:
        raise TraceError(
            f"{where}: header field 'frame_count': expected an integer in [0, "
            f"{MAX_TRACE_FRAMES}], got {shown(n)}"
        )
    map_info = obj["map"]
    if not isinstance(map_info, dict) or not all(
        isinstance(map_info.get(k), str) and len(map_info[k]) <= 4096
        for k in ("name", "file", "sha256")
    ):
        raise TraceError(
            f"{where}: header field 'map': expected name, file and sha256 (text), got "
            f"{shown(map_info)}"
        )
    seed = obj["seed"]
    if seed is not None and (not isinstance(seed, int) or isinstance(seed, bool)):
        raise TraceError(
            f"{where}: header field 'seed': expected an int or null, got {shown(seed)}"
        )
    for key in ("demonstrator", "task_spec", "outcome", "created"):
        if not isinstance(obj[key], dict):
            raise TraceError(f"{where}: header field {key!r}: expected a JSON object")
    if not isinstance(obj["sensors"], dict):
        raise TraceError(f"{where}: header field 'sensors': expected a JSON object")
    return TraceHeader(
        task=obj["task"],
        frame_count=n,
        sensors=SensorSetup.from_json(obj["sensors"], where),
        map_name=str(map_info["name"]),
        map_file=str(map_info["file"]),
        map_sha256=str(map_info["sha256"]),
        seed=seed,
        demonstrator=obj["demonstrator"],
        task_spec=obj["task_spec"],
        outcome=obj["outcome"],
        created=obj["created"],
        version=obj["version"],
    )
