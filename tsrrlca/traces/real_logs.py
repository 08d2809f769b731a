"""Demonstrations from real drives: a laser log becomes a trace file.

A real robot's log (CARMEN, ROS 1 or ROS 2; read by :func:`tsrrlca.perception.logs.read_log`)
holds laser scans, the robot's pose and its odometry. :func:`drive_trace` makes of it a
navigation trace (``docs/traces.md``), so that cloning, counting and the offline agreement read
a real drive as they read a simulated demonstration:

* **one frame per scan**, at the scan's time (from 0 at the first scan; ``scan_period`` gives
  times to a log that has none);
* **the laser as it is**: its beam count, field of view and maximum range go into the header
  (perception takes any laser, and reads a range beyond the paper's 8 m as no echo). The trace
  format centres the beams about straight ahead (``linspace(-fov/2, fov/2, beams)``); a laser
  whose beams are off centre by at most half a beam (a SICK's 180 beams from -90 to +89
  degrees: half a degree) is kept with that offset recorded in the header
  (``demonstrator.laser.offset``), one further off centre is cut to the beams within the same
  angle either side (a full circle is turned instead); sonars (ROS ``sensor_msgs/Range``) come
  in the order given;
* **the odometry between frames as the demonstrated motion** (:func:`demonstrated_motion`):
  frame ``j``'s speed is the forward displacement from scan ``j`` to scan ``j + 1`` over their
  time apart, its turn the heading change over that time scaled to one control period
  (0.5 s), the turn rate the r-action describes. The last frame holds a stop;
* **a goal by hindsight** (:class:`GoalSpec`, :func:`hindsight_goals`): a log has no goal, so
  each frame takes the robot's own position ``SECONDS`` later, or ``METRES`` further along its
  path, as its goal (the last position near the end); ``end`` takes the drive's last position.
  The default, 2.5 m ahead, is the route relation's lookahead
  (:data:`tsrrlca.traces.route.LOOKAHEAD`): the sub-goal in sight that the project's policies
  relate to. Goal distance and bearing come from the log's pose (CARMEN's corrected pose, a
  bag's odometry), as a localisation system reports them.

The header's ``demonstrator`` is ``{"kind": "log", ...}`` (format, file, its SHA-256, topics,
the laser's angles); the map is named after the log and has no file, and the trace's own goal
columns are what every goal relation reads for it (:func:`tsrrlca.learning.cloning.trace_goal`).
``truth`` holds the log's poses and the hindsight goals, never a hit, and the demonstrated
motion as the command.

Errors (:class:`~tsrrlca.perception.logs.LogError`) name the file and the line or topic: time
stamps that do not increase, a beam count or laser geometry that changes, a log with no scans.
"""

from __future__ import annotations

import hashlib
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from tsrrlca.limits import MAX_ODOMETRY_SPEED, MAX_ODOMETRY_TURN, MAX_TRACE_FRAMES
from tsrrlca.perception.logs import LogError, RealLog
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.sensors import LaserConfig, SonarConfig
from tsrrlca.traces.format import (
    Command,
    Odometry,
    SensorSetup,
    Trace,
    TraceRecorder,
    creation_info,
)
from tsrrlca.traces.route import LOOKAHEAD

#: The control period (s) an imported trace's turns are scaled to: the simulator's.
CONTROL_PERIOD = 0.5
#: The ``demonstrator.kind`` of an imported trace.
LOG_KIND = "log"
#: The sonar range (m) a header states when the log has no sonars (the simulator's).
NO_SONAR_RANGE = 6.0


@dataclass(frozen=True)
class GoalSpec:
    """The goal of every frame of an imported drive.

    Attributes:
        kind: ``hindsight`` (the robot's position ``amount`` ahead) or ``end`` (the last one).
        amount: how far ahead (s or m); 0 for ``end``.
        unit: ``s`` (seconds later) or ``m`` (metres further along the path).
    """

    kind: Literal["hindsight", "end"] = "hindsight"
    amount: float = LOOKAHEAD
    unit: Literal["s", "m"] = "m"

    @classmethod
    def parse(cls, text: str, option: str = "--goal") -> GoalSpec:
        """``end``, ``hindsight:SECONDS`` (``hindsight:10`` or ``hindsight:10s``) or
        ``hindsight:METRESm`` (``hindsight:2.5m``).

        Raises:
            LogError: anything else, or an amount that is not a positive finite number.
        """
        if text.strip() == "end":
            return cls("end", 0.0, "m")
        match = re.fullmatch(r"\s*hindsight:\s*([^\s]+?)\s*(s|m)?\s*", text)
        if match is None:
            raise LogError(
                f"{option} {text}: expected end, hindsight:SECONDS (hindsight:10s) or "
                "hindsight:METRES (hindsight:2.5m)"
            )
        try:
            amount = float(match.group(1))
        except ValueError:
            amount = math.nan
        if not (math.isfinite(amount) and amount > 0.0):
            raise LogError(f"{option} {text}: expected a positive number of seconds or metres")
        return cls("hindsight", amount, "m" if match.group(2) == "m" else "s")

    def text(self) -> str:
        """The spec as :meth:`parse` reads it."""
        return "end" if self.kind == "end" else f"hindsight:{self.amount:g}{self.unit}"


def path_lengths(poses: np.ndarray) -> np.ndarray:
    """``(N,)`` distance (m) travelled along ``(N, >=2)`` positions up to each one, from 0."""
    steps = np.hypot(np.diff(poses[:, 0]), np.diff(poses[:, 1]))
    return np.concatenate([[0.0], np.cumsum(steps)])


def hindsight_goals(times: np.ndarray, poses: np.ndarray, spec: GoalSpec) -> np.ndarray:
    """``(N, 2)`` the goal point of each frame (module docstring), map frame (m).

    Args:
        times: ``(N,)`` strictly increasing times (s).
        poses: ``(N, >=2)`` the robot's positions (m) at those times.
        spec: how far ahead.
    """
    xy = np.asarray(poses, dtype=float)[:, :2]
    if spec.kind == "end":
        return np.repeat(xy[-1:], len(xy), axis=0)
    if spec.unit == "s":
        along, ahead = np.asarray(times, dtype=float), spec.amount
    else:
        along, ahead = path_lengths(xy), spec.amount
    target = np.minimum(along + ahead, along[-1])
    # along is non-decreasing; where it stays level the robot stood still and the positions
    # are the same, so any of them is the point at that time or distance
    return np.stack([np.interp(target, along, xy[:, 0]), np.interp(target, along, xy[:, 1])], 1)


def demonstrated_motion(
    times: np.ndarray, odometry: np.ndarray, control_period: float = CONTROL_PERIOD
) -> tuple[np.ndarray, np.ndarray]:
    """``(speed (N,) m/s, turn (N,) rad per control period)`` from each scan to the next.

    Frame ``j``'s speed is the displacement from odometry pose ``j`` to ``j + 1`` along
    heading ``j`` over the time between them; its turn is the heading change between them
    (the shorter way) times ``control_period / dt``. The last frame holds a stop (0, 0).
    """
    t = np.asarray(times, dtype=float)
    o = np.asarray(odometry, dtype=float)
    dt = np.diff(t)
    dx, dy = np.diff(o[:, 0]), np.diff(o[:, 1])
    heading = o[:-1, 2]
    forward = np.cos(heading) * dx + np.sin(heading) * dy
    dtheta = (np.diff(o[:, 2]) + math.pi) % (2.0 * math.pi) - math.pi
    speed = np.concatenate([forward / dt, [0.0]])
    turn = np.concatenate([dtheta * (control_period / dt), [0.0]])
    return speed, turn


@dataclass(frozen=True)
class LaserLayout:
    """How a log's beams become a trace's centred laser.

    Attributes:
        keep: ``(B,)`` indices of the log's beams, in trace order (right to left).
        beams, fov: the trace's beam count and field of view (rad).
        offset: the kept beams' centre (rad, robot frame; within half a beam of 0).
        angle_min, angle_increment: the log's first beam and spacing (rad).
    """

    keep: np.ndarray
    beams: int
    fov: float
    offset: float
    angle_min: float
    angle_increment: float


def laser_layout(angle_min: float, angle_increment: float, beams: int, where: str) -> LaserLayout:
    """The centred layout of a laser of ``beams`` beams from ``angle_min`` every
    ``angle_increment`` (rad, > 0): all of them when their centre is within half a beam of
    straight ahead; a full circle turned to start behind the robot; else the beams within the
    same angle either side (module docstring).

    Raises:
        LogError: fewer than 2 beams look to both sides of straight ahead.
    """
    step = float(angle_increment)
    index = np.arange(beams)
    if beams * step >= 2.0 * math.pi - 1e-6:  # a full circle: start behind the robot
        angles = (angle_min + step * index + math.pi) % (2.0 * math.pi) - math.pi
        angles[angles > math.pi - 1e-6] -= 2.0 * math.pi  # straight behind starts the circle
        keep = np.argsort(angles, kind="stable")
    else:
        angles = angle_min + step * index
        centre = angle_min + step * (beams - 1) / 2.0
        keep = index
        if abs(centre) > step / 2.0 + 1e-9:
            half = min(-angles[0], angles[-1]) + step / 2.0 + 1e-9
            keep = index[np.abs(angles) <= half]
            if len(keep) < 2:
                raise LogError(
                    f"{where}: the laser's beams run from {math.degrees(angles[0]):.1f} to "
                    f"{math.degrees(angles[-1]):.1f} degrees; expected a laser that looks "
                    "ahead (beams on both sides of straight ahead)"
                )
    kept = angles[keep]
    fov = step * (len(keep) - 1)
    offset = float((kept[0] + kept[-1]) / 2.0)
    return LaserLayout(keep, len(keep), fov, offset, float(angle_min), step)


def _check_times(log: RealLog, scan_period: float | None) -> np.ndarray:
    """The frames' times (s, from 0): the log's stamps, checked, or ``scan_period`` apart."""
    n = len(log.scans)
    if scan_period is not None:
        if not (math.isfinite(scan_period) and scan_period > 0.0):
            raise LogError(f"--scan-period {scan_period}: expected a positive number of seconds")
        return scan_period * np.arange(n, dtype=float)
    stamps = np.array([s.timestamp for s in log.scans], dtype=float)
    for j, scan in enumerate(log.scans):
        if not math.isfinite(stamps[j]):
            raise LogError(
                f"{log.position(scan)}: the scan has no time stamp; expected one on every laser "
                "line (a log without time stamps: give --scan-period SECONDS)"
            )
        if j and not stamps[j] > stamps[j - 1]:
            raise LogError(
                f"{log.position(scan)}: time stamp {stamps[j]:.6g} s is not after the previous "
                f"scan's {stamps[j - 1]:.6g} s ({log.where} {log.scans[j - 1].line}); expected "
                "strictly increasing times (a log without time stamps: give --scan-period "
                "SECONDS)"
            )
    return stamps - stamps[0]


def _laser(log: RealLog) -> tuple[LaserLayout, np.ndarray, float]:
    """The layout, ``(N, B)`` ranges (no echo = the laser's max range) and the max range."""
    first = log.scans[0]
    beams = len(first.scan.laser_ranges)
    angles = first.scan.laser_angles
    step = float(angles[1] - angles[0])
    top = max(float(s.scan.laser_max_range) for s in log.scans)
    for scan in log.scans:
        count = len(scan.scan.laser_ranges)
        if count != beams:
            raise LogError(
                f"{log.position(scan)}: {count} laser beams; expected {beams} as the log's first "
                f"scan ({log.where} {first.line}): one laser, one beam count"
            )
        a = scan.scan.laser_angles
        if abs(a[0] - angles[0]) > 1e-4 or abs((a[1] - a[0]) - step) > 1e-6:
            raise LogError(
                f"{log.position(scan)}: laser from {math.degrees(a[0]):.3f} degrees every "
                f"{math.degrees(a[1] - a[0]):.4f}; expected the first scan's "
                f"{math.degrees(angles[0]):.3f} every {math.degrees(step):.4f} (one laser)"
            )
    if not (step > 0.0 and top >= 0.05):
        raise LogError(
            f"{log.position(first)}: laser increment {step} rad, max range {top} m; expected a "
            "positive increment and a max range of at least 0.05 m"
        )
    layout = laser_layout(float(angles[0]), step, beams, log.position(first))
    ranges = np.stack([s.scan.laser_ranges for s in log.scans]).astype(float)[:, layout.keep]
    ranges = np.where(np.isfinite(ranges) & (ranges >= 0.0) & (ranges <= top), ranges, top)
    return layout, ranges, top


def _sha256(path: Path) -> str | None:
    if not path.is_file():
        return None
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def log_name(path: str | Path) -> str:
    """The name of a log without its suffixes: ``aces-corrected`` for
    ``aces-corrected.log.gz``, ``drive`` for ``drive.bag`` or a ROS 2 directory ``drive/``."""
    name = Path(path).name
    for suffix in (".gz", ".log", ".clf", ".txt", ".bag", ".mcap", ".db3"):
        if name.endswith(suffix) and len(name) > len(suffix):
            name = name[: -len(suffix)]
    return name


def drive_trace(
    log: RealLog,
    goal: GoalSpec | None = None,
    *,
    scan_period: float | None = None,
    control_period: float = CONTROL_PERIOD,
    command: Sequence[str] | None = None,
) -> Trace:
    """The navigation trace of a real drive (module docstring).

    Args:
        log: the scans of the log.
        goal: the frames' goal (default: 2.5 m ahead on the path).
        scan_period: seconds between scans, for a log without time stamps (its stamps are
            then not read).
        control_period: the period (s) the turns are scaled to.
        command: the command line, for the header.

    Raises:
        LogError: no scans, times that do not increase, a laser that changes (named).
    """
    goal = goal or GoalSpec()
    if not log.scans:
        raise LogError(f"{log.path}: no laser scans; expected FLASER/ROBOTLASER1 lines or a "
                       "laser topic")  # fmt: skip
    if len(log.scans) > MAX_TRACE_FRAMES:
        raise LogError(
            f"{log.path}: {len(log.scans):,} scans; a trace holds at most {MAX_TRACE_FRAMES:,} "
            "frames"
        )
    times = _check_times(log, scan_period)
    layout, ranges, top = _laser(log)
    poses = np.array([(s.pose.x, s.pose.y, s.pose.theta) for s in log.scans], dtype=float)
    odometry = np.array(
        [
            (o.x, o.y, o.theta)
            for o in (s.odometry if s.odometry is not None else s.pose for s in log.scans)
        ],
        dtype=float,
    )
    speed, turn = demonstrated_motion(times, odometry, control_period)
    too_fast = (np.abs(speed) > MAX_ODOMETRY_SPEED) | (np.abs(turn) > MAX_ODOMETRY_TURN)
    speed = np.clip(speed, -MAX_ODOMETRY_SPEED, MAX_ODOMETRY_SPEED)
    turn = np.clip(turn, -MAX_ODOMETRY_TURN, MAX_ODOMETRY_TURN)
    goals = hindsight_goals(times, poses, goal)
    first = log.scans[0].scan
    sonars = len(first.sonar_angles)
    sensors = SensorSetup(
        laser=LaserConfig(beams=layout.beams, fov=layout.fov, max_range=top, noise_std=0.0),
        sonar=SonarConfig(
            angles_deg=tuple(float(math.degrees(a)) for a in first.sonar_angles),
            max_range=float(first.sonar_max_range) if sonars else NO_SONAR_RANGE,
            cone_deg=math.degrees(log.sonar_cone),
            rays_per_cone=1,
            noise_std=0.0,
        ),
        control_period=control_period,
    )
    recorder = TraceRecorder("navigate", sensors)
    sonar_top = sensors.sonar.max_range
    for j, scan in enumerate(log.scans):
        sonar = np.clip(np.nan_to_num(scan.scan.sonar_ranges, nan=sonar_top), 0.0, sonar_top)
        recorder.add(
            time=float(times[j]),
            laser_ranges=ranges[j],
            sonar_ranges=sonar,
            odometry=Odometry(float(speed[j]), float(turn[j])),
            pose=Pose(*(float(v) for v in poses[j])),
            goal=goals[j],
            hit=False,
            command=Command(float(speed[j]), float(turn[j])),
        )
    length = float(path_lengths(poses)[-1])
    return recorder.build(
        map_name=log_name(log.path),
        demonstrator={
            "kind": LOG_KIND,
            "format": log.kind,
            "file": str(log.path),
            "sha256": _sha256(Path(log.path)),
            "sources": log.sources,
            "scans": len(log.scans),
            "first": log.scans[0].line,
            "last": log.scans[-1].line,
            "where": log.where,
            "laser": {
                "angle_min": layout.angle_min,
                "angle_increment": layout.angle_increment,
                "beams_in_log": len(first.laser_ranges),
                "offset": layout.offset,
            },
            "scan_period": scan_period,
            "motion": "odometry from each scan to the next: forward displacement / dt; heading "
            "change * control_period / dt",
        },
        task_spec={
            "goal": goal.text(),
            "start": poses[0].tolist(),
            "end": poses[-1].tolist(),
        },
        outcome=_outcome(times, length, too_fast),
        created=creation_info(command),
    )


def _outcome(times: np.ndarray, length: float, clipped: np.ndarray) -> dict[str, Any]:
    return {
        "success": True,
        "reached": True,
        "collisions": 0,
        "frames": len(times),
        "duration": float(times[-1]),
        "path_length": length,
        "clipped_motion_frames": int(clipped.sum()),
    }


def is_log_trace(trace: Trace) -> bool:
    """Whether ``trace`` was imported from a real log (its goal is its own, it has no map)."""
    return trace.header.demonstrator.get("kind") == LOG_KIND
