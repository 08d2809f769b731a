"""Real laser logs in ROS bags: ROS 1 ``.bag``, ROS 2 directories, ``.mcap`` and ``.db3`` files.

:func:`read_ros_bag` reads a bag through the ``rosbags`` library (pure Python, no ROS install)
into the :class:`~tsrrlca.perception.logs.RealLog` every real log becomes:

* the laser: the messages of one ``sensor_msgs/LaserScan`` topic (``scan_topic``, or the bag's
  only topic of that type), one :class:`~tsrrlca.perception.logs.LoggedScan` each, at the time
  of its header stamp (the bag's receive time when the stamp is zero). Ranges that are NaN,
  infinite, below ``range_min`` or above ``range_max`` are no echo (``range_max``). A laser
  whose ``angle_increment`` is negative (mounted upside down) is turned right to left. Every
  message must have the first one's beam count;
* the odometry: one ``nav_msgs/Odometry`` topic (``odom_topic``, or the only topic of that type;
  ``geometry_msgs/PoseStamped`` and ``PoseWithCovarianceStamped`` are read too when named),
  interpolated at each scan's time (positions linearly, the heading along the shorter turn).
  It is both the scan's ``odometry`` and its ``pose``: a bag's localisation is its odometry.
  Scans before the first or after the last odometry message are left out (counted in
  ``RealLog.sources``);
* sonars, optional: ``sensor_msgs/Range`` topics, each with its axis (rad, robot frame); a
  scan holds each sonar's latest range no older than :data:`SONAR_STALE` seconds, else no echo.

Errors (:class:`~tsrrlca.perception.logs.LogError`) name the bag, the topic, the message number
and what was expected: no laser topic, a topic of another message type, a message type the bag
does not define, time stamps that go back, a beam count that changes.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from tsrrlca.perception.logs import LogError, LoggedScan, RealLog, laser_scan
from tsrrlca.sim.geometry import Pose

#: Message types read, as ``rosbags`` names them (ROS 1 names are mapped to these).
LASER_TYPE = "sensor_msgs/msg/LaserScan"
ODOMETRY_TYPES = (
    "nav_msgs/msg/Odometry",
    "geometry_msgs/msg/PoseStamped",
    "geometry_msgs/msg/PoseWithCovarianceStamped",
)
RANGE_TYPE = "sensor_msgs/msg/Range"
#: A sonar reading older than this (s) at a scan's time is no echo.
SONAR_STALE = 1.0


def _short(msgtype: str | None) -> str:
    return str(msgtype).replace("/msg/", "/")


def _stamp(msg: Any, received_ns: int) -> float:
    """The header stamp (s), or the bag's receive time when the stamp is zero."""
    stamp = msg.header.stamp
    seconds = float(stamp.sec) + 1e-9 * float(stamp.nanosec)
    return seconds if seconds > 0.0 else 1e-9 * received_ns


def _yaw(q: Any) -> float:
    """Heading (rad) of quaternion ``q`` about the vertical axis."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def _planar_pose(msg: Any, msgtype: str) -> tuple[float, float, float]:
    pose = msg.pose if msgtype == "geometry_msgs/msg/PoseStamped" else msg.pose.pose
    return float(pose.position.x), float(pose.position.y), _yaw(pose.orientation)


def _pick_topic(
    topics: dict[str, Any], given: str | None, types: tuple[str, ...], role: str, path: Path
) -> str:
    """The topic of ``role`` (``laser``, ``odometry``): ``given``, checked, or the only topic
    of one of ``types``."""
    expected = " or ".join(_short(t) for t in types)
    if given is not None:
        if given not in topics:
            listing = ", ".join(f"{n} ({_short(i.msgtype)})" for n, i in sorted(topics.items()))
            raise LogError(
                f"{path}: topic {given}: not in the bag (its topics: {listing or 'none'}); "
                f"expected a {role} topic of type {expected}"
            )
        if topics[given].msgtype not in types:
            raise LogError(
                f"{path}: topic {given}: message type {_short(topics[given].msgtype)}; "
                f"expected {expected} for the {role}"
            )
        return given
    found = sorted(name for name, info in topics.items() if info.msgtype in types)
    if not found:
        listing = ", ".join(f"{n} ({_short(i.msgtype)})" for n, i in sorted(topics.items()))
        raise LogError(
            f"{path}: no {role} topic: expected a topic of type {expected}; the bag has "
            f"{listing or 'no topics'}"
        )
    if len(found) > 1:
        option = "--scan-topic" if role == "laser" else "--odom-topic"
        raise LogError(
            f"{path}: {len(found)} {role} topics ({', '.join(found)}); choose one with {option}"
        )
    return found[0]


def _messages(reader: Any, topic: str, path: Path) -> list[tuple[float, Any]]:
    """``(time s, message)`` of every message on ``topic``, in bag order, times checked."""
    from rosbags.highlevel import AnyReaderError

    connections = [c for c in reader.connections if c.topic == topic]
    out: list[tuple[float, Any]] = []
    for number, (connection, received, raw) in enumerate(
        reader.messages(connections=connections), start=1
    ):
        try:
            msg = reader.deserialize(raw, connection.msgtype)
        except (AnyReaderError, KeyError, ValueError, IndexError) as exc:
            raise LogError(
                f"{path}: topic {topic}, message {number}: cannot decode a "
                f"{_short(connection.msgtype)} ({exc})"
            ) from None
        time = _stamp(msg, received)
        if out and not time > out[-1][0]:
            raise LogError(
                f"{path}: topic {topic}, message {number}: time stamp {time:.6f} s is not after "
                f"message {number - 1}'s {out[-1][0]:.6f} s; expected strictly increasing times"
            )
        out.append((time, msg))
    return out


def _laser(msg: Any, number: int, topic: str, path: Path) -> tuple[np.ndarray, float, float, float]:
    """Ranges right to left, ``angle_min``, ``angle_increment`` (> 0) and ``range_max``."""
    ranges = np.asarray(msg.ranges, dtype=float)
    low, top = float(msg.range_min), float(msg.range_max)
    step, start = float(msg.angle_increment), float(msg.angle_min)
    where = f"{path}: topic {topic}, message {number}"
    if len(ranges) < 2 or not math.isfinite(step) or step == 0.0:
        raise LogError(
            f"{where}: {len(ranges)} ranges, angle_increment {step}; expected at least 2 beams "
            "and a non-zero increment"
        )
    if not (math.isfinite(top) and top > 0.0 and math.isfinite(start)):
        raise LogError(
            f"{where}: range_max {top}, angle_min {start}; expected finite, range_max > 0"
        )
    if step < 0.0:  # right to left, as perception reads
        ranges, start, step = ranges[::-1], start + step * (len(ranges) - 1), -step
    bad = ~np.isfinite(ranges) | (ranges < low) | (ranges > top)
    return np.where(bad, top, ranges), start, step, top


def _interpolate(times: np.ndarray, poses: np.ndarray, at: np.ndarray) -> np.ndarray:
    """``(M, 3)`` poses at times ``at`` (inside ``times``' span): positions linearly, headings
    along the shorter turn between neighbours."""
    heading = np.unwrap(poses[:, 2])
    x = np.interp(at, times, poses[:, 0])
    y = np.interp(at, times, poses[:, 1])
    theta = np.interp(at, times, heading)
    theta = (theta + math.pi) % (2.0 * math.pi) - math.pi
    return np.stack([x, y, theta], axis=1)


def read_ros_bag(
    path: str | Path,
    *,
    scan_topic: str | None = None,
    odom_topic: str | None = None,
    sonars: tuple[tuple[str, float], ...] = (),
) -> RealLog:
    """The laser scans of a ROS bag with the odometry at their times (module docstring).

    Args:
        path: a ROS 1 ``.bag``, a ROS 2 bag directory, or an ``.mcap`` / ``.db3`` file.
        scan_topic: the ``sensor_msgs/LaserScan`` topic (default: the bag's only one).
        odom_topic: the odometry topic (default: the bag's only ``nav_msgs/Odometry``).
        sonars: ``(topic, axis rad)`` of each ``sensor_msgs/Range`` sonar, in trace order.

    Raises:
        LogError: naming the bag, the topic and message, and what was expected.
    """
    from rosbags.highlevel import AnyReader, AnyReaderError
    from rosbags.typesys import Stores, get_typestore

    path = Path(path)
    ros2 = path.is_dir() or path.suffix != ".bag"
    store = get_typestore(Stores.ROS2_HUMBLE if ros2 else Stores.ROS1_NOETIC)
    try:
        with AnyReader([path], default_typestore=store) as reader:
            topics = reader.topics
            laser_topic = _pick_topic(topics, scan_topic, (LASER_TYPE,), "laser", path)
            odometry_topic = _pick_topic(topics, odom_topic, ODOMETRY_TYPES, "odometry", path)
            for topic, _axis in sonars:
                _pick_topic(topics, topic, (RANGE_TYPE,), "sonar", path)
            for topic in {laser_topic, odometry_topic, *(t for t, _ in sonars)}:
                msgtype = topics[topic].msgtype
                if msgtype not in reader.typestore.types:
                    raise LogError(
                        f"{path}: topic {topic}: message type {_short(msgtype)} is not defined "
                        "in the bag (expected its definition in the bag or a standard ROS type)"
                    )
            lasers = _messages(reader, laser_topic, path)
            odometry = _messages(reader, odometry_topic, path)
            ranges = {topic: _messages(reader, topic, path) for topic, _ in sonars}
            odometry_type = topics[odometry_topic].msgtype
    except LogError:
        raise
    except (AnyReaderError, OSError, ValueError, KeyError) as exc:
        raise LogError(f"{path}: cannot read the bag: {exc}") from None
    except Exception as exc:  # rosbags' storage readers raise their own error classes
        raise LogError(f"{path}: cannot read the bag: {type(exc).__name__}: {exc}") from None
    if not lasers:
        raise LogError(f"{path}: topic {laser_topic}: no messages; expected laser scans")
    if len(odometry) < 2:
        raise LogError(
            f"{path}: topic {odometry_topic}: {len(odometry)} message(s); expected the odometry "
            "over the drive (at least 2 messages)"
        )
    odo_times = np.array([t for t, _ in odometry])
    odo_poses = np.array([_planar_pose(m, odometry_type) for _, m in odometry], dtype=float)
    scan_times = np.array([t for t, _ in lasers])
    inside = (scan_times >= odo_times[0]) & (scan_times <= odo_times[-1])
    if not inside.any():
        raise LogError(
            f"{path}: topic {laser_topic}: no scan between the first and the last odometry "
            f"message ({odo_times[0]:.3f}-{odo_times[-1]:.3f} s on {odometry_topic}); expected "
            "the laser and the odometry of one drive"
        )
    at = _interpolate(odo_times, odo_poses, scan_times[inside])
    sonar_angles = np.array([axis for _, axis in sonars], dtype=float)
    sonar_top = max((float(m.max_range) for msgs in ranges.values() for _, m in msgs), default=0.0)
    cone = max((float(m.field_of_view) for msgs in ranges.values() for _, m in msgs), default=0.0)
    sonar_times = {
        topic: (np.array([t for t, _ in msgs]), [m for _, m in msgs])
        for topic, msgs in ranges.items()
    }
    beams = None
    scans: list[LoggedScan] = []
    row = 0
    for number, ((time, msg), keep) in enumerate(zip(lasers, inside, strict=True), start=1):
        if not keep:
            continue
        values, start, step, top = _laser(msg, number, laser_topic, path)
        if beams is None:
            beams = len(values)
        elif len(values) != beams:
            raise LogError(
                f"{path}: topic {laser_topic}, message {number}: {len(values)} ranges; expected "
                f"{beams} as the topic's first message (one laser, one beam count)"
            )
        sonar_ranges = np.array(
            [_sonar_at(*sonar_times[topic], time, sonar_top) for topic, _ in sonars], dtype=float
        )
        x, y, theta = at[row]
        row += 1
        pose = Pose(float(x), float(y), float(theta))
        scan = laser_scan(values, start, step, top, sonar_angles, sonar_ranges, sonar_top)
        scans.append(LoggedScan(scan, pose, time, number, pose))
    outside = int((~inside).sum())
    sources = {
        "format": "ros2" if ros2 else "ros1",
        "scan_topic": laser_topic,
        "odom_topic": odometry_topic,
        "odom_type": _short(odometry_type),
        "sonar_topics": [topic for topic, _ in sonars],
        "scans_in_bag": len(lasers),
        "scans_outside_odometry": outside,
    }
    kind = "ros2" if ros2 else "ros1"
    return RealLog(path, kind, scans, f"topic {laser_topic}, message", sources, cone)


def _sonar_at(times: np.ndarray, messages: list[Any], time: float, top: float) -> float:
    """The latest range (m) of a sonar at ``time`` no older than :data:`SONAR_STALE`, else
    ``top`` (no echo); out-of-range and non-finite readings are no echo too."""
    i = int(np.searchsorted(times, time, side="right")) - 1
    if i < 0 or time - times[i] > SONAR_STALE:
        return top
    msg = messages[i]
    value = float(msg.range)
    if not math.isfinite(value) or value < float(msg.min_range) or value > float(msg.max_range):
        return top
    return value
