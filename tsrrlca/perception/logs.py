"""Real laser scans: ``sensor_msgs/LaserScan``-style readings and CARMEN log files.

Perception reads any planar laser as the paper's: a :class:`~tsrrlca.sim.sensors.Scan` built by
:func:`laser_scan` from ``angle_min``, ``angle_increment`` and ``range_max`` (any beam count and
field of view), and no sonars. Ranges beyond the paper's 8 m laser read as "saw nothing"
(:mod:`tsrrlca.perception.readings`).

A CARMEN log (``.log`` or ``.log.gz``) holds one scan per line. :func:`read_carmen_log` reads

* ``FLASER n r_1 ... r_n x y theta odom_x odom_y odom_theta ipc_time host logger_time``: ``n``
  readings right to left over 180 degrees, starting at -90 degrees, 1 degree apart for 180 or 181
  beams and 0.5 degrees for 360 or 361 (in general ``pi / (n - 1)`` for an odd ``n``, ``pi / n``
  for an even one); ``x y theta`` is the robot's (corrected) pose;
* ``ROBOTLASER1 type start_angle fov resolution max_range accuracy remission_mode n r_1 ... r_n
  m e_1 ... e_m laser_x laser_y laser_theta x y theta ...``: the angles as the line gives them.

Every other line (``#`` comments, ``PARAM``, ``ODOM``, ``NEFF``, ...) is skipped. A laser line
that cannot be read raises :class:`~tsrrlca.errors.TsrrlcaError` naming the file and the line.
"""

from __future__ import annotations

import gzip
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tsrrlca.errors import TsrrlcaError
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.sensors import Scan

#: The range (m) a CARMEN FLASER line does not state: SICK lasers of these logs report 50-82 m
#: for "no echo"; any value works, since perception reads beyond 8 m as nothing.
FLASER_MAX_RANGE = 81.91


@dataclass(frozen=True)
class LoggedScan:
    """One laser scan of a log.

    Attributes:
        scan: the readings (robot frame, no sonars).
        pose: the robot's pose in the log's map frame (m, rad) as the log gives it.
        timestamp: the logger's time stamp (s), NaN when the line has none.
        line: 1-based line number in the file.
    """

    scan: Scan
    pose: Pose
    timestamp: float
    line: int


def laser_scan(
    ranges: np.ndarray | list[float],
    angle_min: float,
    angle_increment: float,
    range_max: float,
) -> Scan:
    """A :class:`Scan` of a planar laser alone, as a ``sensor_msgs/LaserScan`` describes it.

    Args:
        ranges: ``(B,)`` ranges (m), right to left; ``inf`` or ``range_max`` means no echo.
        angle_min: bearing (rad, robot frame) of the first beam.
        angle_increment: angle (rad) between consecutive beams, positive.
        range_max: the laser's maximum range (m).
    """
    r = np.asarray(ranges, dtype=float).ravel()
    angles = angle_min + angle_increment * np.arange(len(r))
    return Scan(
        laser_angles=angles,
        laser_ranges=r,
        laser_max_range=float(range_max),
        sonar_angles=np.zeros(0),
        sonar_ranges=np.zeros(0),
        sonar_max_range=0.0,
    )


def flaser_increment(beams: int) -> float:
    """Angle (rad) between the beams of a FLASER line of ``beams`` readings over 180 degrees."""
    return math.pi / (beams - 1) if beams % 2 else math.pi / beams


def _open(path: Path):
    if path.suffix == ".gz":
        return gzip.open(path, "rt", encoding="ascii", errors="replace")
    return path.open(encoding="ascii", errors="replace")


def _numbers(fields: list[str], where: str) -> np.ndarray:
    try:
        return np.array([float(f) for f in fields])
    except ValueError as exc:
        raise TsrrlcaError(f"{where}: not a number: {exc}") from None


def _flaser(fields: list[str], where: str) -> tuple[Scan, Pose, float]:
    if len(fields) < 2:
        raise TsrrlcaError(f"{where}: FLASER without a beam count")
    try:
        n = int(fields[1])
    except ValueError:
        raise TsrrlcaError(f"{where}: FLASER beam count {fields[1]!r} is not an integer") from None
    if n < 2 or len(fields) < 2 + n + 3:
        raise TsrrlcaError(f"{where}: FLASER with {n} beams needs {n} ranges and a pose")
    values = _numbers(fields[2 : 2 + n + 3], where)
    ranges, (x, y, theta) = values[:n], values[n:]
    scan = laser_scan(ranges, -math.pi / 2.0, flaser_increment(n), FLASER_MAX_RANGE)
    stamp = float(fields[-1]) if len(fields) >= 2 + n + 9 else math.nan
    return scan, Pose(float(x), float(y), float(theta)), stamp


def _robotlaser(fields: list[str], where: str) -> tuple[Scan, Pose, float]:
    try:
        start, _fov, step, top = _numbers(fields[2:6], where)
        n = int(fields[8])
        ranges = _numbers(fields[9 : 9 + n], where)
        m = int(fields[9 + n])
        x, y, theta = _numbers(fields[13 + n + m : 16 + n + m], where)
    except (IndexError, ValueError):
        raise TsrrlcaError(f"{where}: ROBOTLASER1 line too short or malformed") from None
    if len(ranges) != n or n < 2:
        raise TsrrlcaError(f"{where}: ROBOTLASER1 with {n} beams has {len(ranges)} ranges")
    stamp = float(fields[-3]) if len(fields) >= 22 + n + m else math.nan
    return laser_scan(ranges, start, step, top), Pose(float(x), float(y), float(theta)), stamp


def read_carmen_log(path: str | Path) -> list[LoggedScan]:
    """The laser scans of a CARMEN log (``FLASER`` and ``ROBOTLASER1`` lines), in file order."""
    path = Path(path)
    scans: list[LoggedScan] = []
    try:
        with _open(path) as lines:
            for number, text in enumerate(lines, start=1):
                fields = text.split()
                if not fields or fields[0] not in ("FLASER", "ROBOTLASER1"):
                    continue
                where = f"{path}: line {number}"
                parse = _flaser if fields[0] == "FLASER" else _robotlaser
                scan, pose, stamp = parse(fields, where)
                scans.append(LoggedScan(scan, pose, stamp, number))
    except OSError as exc:
        raise TsrrlcaError(f"{path}: cannot read the log: {exc.strerror or exc}") from None
    return scans
