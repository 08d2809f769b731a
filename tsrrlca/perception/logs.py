"""Real laser logs: ``sensor_msgs/LaserScan``-style readings, CARMEN logs and ROS bags.

Perception reads any planar laser as the paper's: a :class:`~tsrrlca.sim.sensors.Scan` built by
:func:`laser_scan` from ``angle_min``, ``angle_increment`` and ``range_max`` (any beam count and
field of view), and no sonars unless the log has them. Ranges beyond the paper's 8 m laser read
as "saw nothing" (:mod:`tsrrlca.perception.readings`).

This module is the one reader of real logs: :func:`read_log` reads a CARMEN log (``.log``,
``.log.gz``, any other name that is not a bag) with :func:`read_carmen_log`, or a ROS bag (ROS 1
``.bag``, ROS 2 directory, ``.mcap`` or ``.db3``) with
:func:`tsrrlca.perception.ros_logs.read_ros_bag`, and gives a :class:`RealLog`: one
:class:`LoggedScan` per laser scan, with the robot's pose and its odometry at the scan's time.
``tsrrlca import-log``, ``perceive --log`` and ``eval-perception --log`` read through it.

A CARMEN log holds one scan per line. :func:`read_carmen_log` reads

* ``FLASER n r_1 ... r_n x y theta odom_x odom_y odom_theta ipc_time host logger_time``: ``n``
  readings right to left over 180 degrees, starting at -90 degrees, 1 degree apart for 180 or 181
  beams and 0.5 degrees for 360 or 361 (in general ``pi / (n - 1)`` for an odd ``n``, ``pi / n``
  for an even one); ``x y theta`` is the robot's (corrected) pose, ``odom_*`` its odometry. A
  line has ``n + 11`` fields, or ``n + 5`` (pose only) or ``n + 8`` (no time stamps) in older
  logs; any other count is a truncated line or a beam count that does not match the readings;
* ``ROBOTLASER1 type start_angle fov resolution max_range accuracy remission_mode n r_1 ... r_n
  m e_1 ... e_m laser_x laser_y laser_theta x y theta tv rv forward_safety side_safety
  turn_axis ipc_time host logger_time``: the angles as the line gives them; ``x y theta`` is the
  robot's pose, taken as its odometry too.

Every other line (``#`` comments, ``PARAM``, ``ODOM``, ``NEFF``, ...) is skipped. A laser line
that cannot be read raises :class:`LogError` naming the file, the line and what was expected.
"""

from __future__ import annotations

import gzip
import math
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from tsrrlca.errors import TsrrlcaError
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.sensors import Scan

#: The range (m) a CARMEN FLASER line does not state: SICK lasers of these logs report 50-82 m
#: for "no echo"; any value works, since perception reads beyond 8 m as nothing.
FLASER_MAX_RANGE = 81.91
#: File name endings of ROS bags (a ROS 2 bag may also be a directory).
BAG_SUFFIXES = (".bag", ".mcap", ".db3")


class LogError(TsrrlcaError):
    """A real log that cannot be read: names the file, the line or topic, and what was expected."""


@dataclass(frozen=True)
class LoggedScan:
    """One laser scan of a log.

    Attributes:
        scan: the readings (robot frame; sonars when the log has them).
        pose: the robot's pose in the log's map frame (m, rad) as the log gives it (CARMEN: the
            corrected pose; a bag: the odometry's, or the pose topic's).
        timestamp: the logger's time stamp (s), NaN when the line has none.
        line: 1-based line number in the file (a bag: the 1-based message number on the
            scan topic).
        odometry: the robot's odometry pose at the scan (m, rad, the odometry's own frame);
            None when the line has none.
    """

    scan: Scan
    pose: Pose
    timestamp: float
    line: int
    odometry: Pose | None = None


@dataclass(frozen=True)
class RealLog:
    """The laser scans of one real log, in time order as the file holds them.

    Attributes:
        path: the file (or ROS 2 bag directory).
        kind: ``carmen``, ``ros1`` or ``ros2``.
        scans: one entry per laser scan.
        where: how a scan's position is named in messages: ``line`` (CARMEN) or ``topic
            /scan, message`` (a bag).
        sources: what was read: topics and their message types for a bag, the laser line
            types for CARMEN (JSON values, kept in an imported trace's header).
        sonar_cone: the sonars' cone (rad; 0 when there are none or the log does not say).
    """

    path: Path
    kind: str
    scans: list[LoggedScan]
    where: str = "line"
    sources: dict[str, Any] = field(default_factory=dict)
    sonar_cone: float = 0.0

    def position(self, scan: LoggedScan) -> str:
        """``FILE: line 12`` or ``FILE: topic /scan, message 12``: where ``scan`` is."""
        return f"{self.path}: {self.where} {scan.line}"


def laser_scan(
    ranges: np.ndarray | list[float],
    angle_min: float,
    angle_increment: float,
    range_max: float,
    sonar_angles: np.ndarray | None = None,
    sonar_ranges: np.ndarray | None = None,
    sonar_max_range: float = 0.0,
) -> Scan:
    """A :class:`Scan` of a planar laser, as a ``sensor_msgs/LaserScan`` describes it.

    Args:
        ranges: ``(B,)`` ranges (m), right to left; ``inf`` or ``range_max`` means no echo.
        angle_min: bearing (rad, robot frame) of the first beam.
        angle_increment: angle (rad) between consecutive beams, positive.
        range_max: the laser's maximum range (m).
        sonar_angles, sonar_ranges: ``(S,)`` sonar axes (rad) and ranges (m); none by default.
        sonar_max_range: the sonars' maximum range (m).
    """
    r = np.asarray(ranges, dtype=float).ravel()
    angles = angle_min + angle_increment * np.arange(len(r))
    return Scan(
        laser_angles=angles,
        laser_ranges=r,
        laser_max_range=float(range_max),
        sonar_angles=np.zeros(0) if sonar_angles is None else np.asarray(sonar_angles, float),
        sonar_ranges=np.zeros(0) if sonar_ranges is None else np.asarray(sonar_ranges, float),
        sonar_max_range=float(sonar_max_range),
    )


def flaser_increment(beams: int) -> float:
    """Angle (rad) between the beams of a FLASER line of ``beams`` readings over 180 degrees."""
    return math.pi / (beams - 1) if beams % 2 else math.pi / beams


def _open(path: Path):
    if path.suffix == ".gz":
        return gzip.open(path, "rt", encoding="ascii", errors="replace")
    return path.open(encoding="ascii", errors="replace")


def _numbers(fields: list[str], where: str, what: str) -> np.ndarray:
    try:
        values = np.array([float(f) for f in fields])
    except ValueError as exc:
        raise LogError(f"{where}: {what}: not a number: {exc}") from None
    if not np.all(np.isfinite(values)):
        bad = values[~np.isfinite(values)][0]
        raise LogError(f"{where}: {what}: expected finite numbers, got {bad}")
    return values


def _flaser(fields: list[str], where: str) -> LoggedScan:
    if len(fields) < 2:
        raise LogError(f"{where}: FLASER without a beam count")
    try:
        n = int(fields[1])
    except ValueError:
        raise LogError(f"{where}: FLASER beam count {fields[1]!r} is not an integer") from None
    if n < 2 or len(fields) < 2 + n + 3:
        raise LogError(
            f"{where}: FLASER with {n} beams needs {n} ranges and a pose; the line has "
            f"{max(len(fields) - 2, 0)} values (a truncated line?)"
        )
    if len(fields) not in (n + 5, n + 8, n + 11):
        raise LogError(
            f"{where}: FLASER with {n} beams: expected {n + 11} fields ({n} ranges, pose, "
            f"odometry, ipc time, host, logger time), got {len(fields)}: a truncated line, or a "
            "beam count that does not match the ranges"
        )
    ranges = _numbers(fields[2 : 2 + n], where, "FLASER ranges")
    x, y, theta = _numbers(fields[2 + n : 5 + n], where, "FLASER pose")
    odometry = None
    if len(fields) >= n + 8:
        ox, oy, oth = _numbers(fields[5 + n : 8 + n], where, "FLASER odometry")
        odometry = Pose(float(ox), float(oy), float(oth))
    stamp = math.nan
    if len(fields) == n + 11:
        stamp = float(_numbers(fields[-1:], where, "FLASER logger time")[0])
    scan = laser_scan(ranges, -math.pi / 2.0, flaser_increment(n), FLASER_MAX_RANGE)
    return LoggedScan(scan, Pose(float(x), float(y), float(theta)), stamp, 0, odometry)


def _robotlaser(fields: list[str], where: str) -> LoggedScan:
    try:
        start, _fov, step, top = _numbers(fields[2:6], where, "ROBOTLASER1 angles")
        n = int(fields[8])
        ranges = _numbers(fields[9 : 9 + n], where, "ROBOTLASER1 ranges")
        m = int(fields[9 + n])
        x, y, theta = _numbers(fields[13 + n + m : 16 + n + m], where, "ROBOTLASER1 pose")
    except (IndexError, ValueError):
        raise LogError(
            f"{where}: ROBOTLASER1 line too short or malformed (a truncated line?)"
        ) from None
    if len(ranges) != n or n < 2 or step <= 0.0:
        raise LogError(
            f"{where}: ROBOTLASER1 with {n} beams has {len(ranges)} ranges; expected at least "
            "2 beams and a positive resolution"
        )
    if len(fields) not in (16 + n + m, 24 + n + m):
        raise LogError(
            f"{where}: ROBOTLASER1 with {n} beams and {m} remissions: expected {24 + n + m} "
            f"fields, got {len(fields)}: a truncated line, or a beam count that does not match "
            "the ranges"
        )
    stamp = math.nan
    if len(fields) == 24 + n + m:
        stamp = float(_numbers(fields[-1:], where, "ROBOTLASER1 logger time")[0])
    pose = Pose(float(x), float(y), float(theta))
    return LoggedScan(laser_scan(ranges, start, step, top), pose, stamp, 0, pose)


_PARSERS = {"FLASER": _flaser, "ROBOTLASER1": _robotlaser}


def read_carmen_log(path: str | Path) -> list[LoggedScan]:
    """The laser scans of a CARMEN log (``FLASER`` and ``ROBOTLASER1`` lines), in file order.

    Raises:
        LogError: the file cannot be read, or a laser line cannot (named by its number).
    """
    path = Path(path)
    scans: list[LoggedScan] = []
    number = 0
    try:
        with _open(path) as lines:
            for number, text in enumerate(lines, start=1):
                fields = text.split()
                if not fields or fields[0] not in _PARSERS:
                    continue
                logged = _PARSERS[fields[0]](fields, f"{path}: line {number}")
                scans.append(
                    LoggedScan(logged.scan, logged.pose, logged.timestamp, number, logged.odometry)
                )
    except (EOFError, zlib.error, gzip.BadGzipFile) as exc:
        raise LogError(
            f"{path}: after line {number}: the compressed file ends early or is damaged ({exc})"
        ) from None
    except OSError as exc:
        raise LogError(f"{path}: cannot read the log: {exc.strerror or exc}") from None
    return scans


def is_bag(path: str | Path) -> bool:
    """Whether ``path`` is a ROS bag: a ``.bag``, ``.mcap`` or ``.db3`` file, or a directory
    (a ROS 2 bag holds ``metadata.yaml`` and its storage files)."""
    path = Path(path)
    return path.is_dir() or path.suffix in BAG_SUFFIXES


def read_log(
    path: str | Path,
    *,
    scan_topic: str | None = None,
    odom_topic: str | None = None,
    sonars: tuple[tuple[str, float], ...] = (),
) -> RealLog:
    """The laser scans of a real log: a ROS bag (:func:`is_bag`) or a CARMEN log.

    Args:
        path: the log file (or ROS 2 bag directory).
        scan_topic, odom_topic: a bag's laser and odometry topics (default: the one topic of
            type ``sensor_msgs/LaserScan``, and of ``nav_msgs/Odometry``).
        sonars: a bag's ``sensor_msgs/Range`` topics, each with its axis (rad, robot frame).

    Raises:
        LogError: the log cannot be read (the message names the file and the line or topic);
            topics or sonars given for a CARMEN log.
    """
    path = Path(path)
    if not path.exists():
        raise LogError(f"{path}: no such log file or bag")
    if is_bag(path):
        from tsrrlca.perception.ros_logs import read_ros_bag

        return read_ros_bag(path, scan_topic=scan_topic, odom_topic=odom_topic, sonars=sonars)
    if scan_topic is not None or odom_topic is not None or sonars:
        raise LogError(
            f"{path}: a CARMEN log (not a .bag, .mcap, .db3 or ROS 2 directory) has no topics; "
            "the scan, odometry and sonar topics are for ROS bags"
        )
    return RealLog(path, "carmen", read_carmen_log(path), "line", {"format": "carmen"})
