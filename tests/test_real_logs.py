"""Real robots' logs as traces: CARMEN logs and ROS bags read back frame by frame.

``tests/data/aces-drive.log`` holds the first six scans of a real CARMEN log (the file's header
names its source); the ROS 1 and ROS 2 bags are written here with ``rosbags`` itself, of a drive
whose every pose is known: 2 s straight ahead at 0.4 m/s on a heading of 0.3 rad, then 2 s
turning on the spot at 0.5 rad/s, odometry at 20 Hz, laser at 5 Hz between the odometry's
times, two sonars at 10 Hz.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from tsrrlca.cli import main
from tsrrlca.perception.logs import LogError, LoggedScan, RealLog, laser_scan, read_log
from tsrrlca.sim.geometry import Pose
from tsrrlca.traces.format import read_trace
from tsrrlca.traces.real_logs import (
    GoalSpec,
    demonstrated_motion,
    drive_trace,
    hindsight_goals,
    laser_layout,
)
from tsrrlca.traces.route import LOOKAHEAD

DRIVE = Path(__file__).parent / "data" / "aces-drive.log"


def _flaser_lines(path: Path) -> list[list[str]]:
    return [line.split() for line in path.read_text().splitlines() if line.startswith("FLASER")]


# ------------------------------------------------------------------------------ CARMEN


def test_a_carmen_drive_is_read_back_frame_by_frame(tmp_path, capsys):
    assert main(["import-log", str(DRIVE), "-o", str(tmp_path / "out"), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    trace = read_trace(tmp_path / "out" / "aces-drive.npz")
    assert summary["frames"] == len(trace) == 6
    laser = trace.header.sensors.laser
    assert (laser.beams, laser.max_range) == (180, 81.91)
    assert laser.fov == pytest.approx(math.radians(179.0))  # -90 to +89 degrees, 1 apart
    assert trace.header.demonstrator["laser"]["offset"] == pytest.approx(math.radians(-0.5))
    assert trace.sonar_ranges.shape == (6, 0)
    lines = _flaser_lines(DRIVE)
    stamps = [float(f[-1]) for f in lines]
    for j, fields in enumerate(lines):
        frame = trace[j]
        assert frame.laser_ranges.tolist() == pytest.approx(
            [float(v) for v in fields[2:182]], abs=1e-5
        )
        assert frame.time == pytest.approx(stamps[j] - stamps[0])
        assert frame.truth.pose == Pose(*(float(v) for v in fields[182:185]))
    # frame 0 to 1 (the log's own numbers): 0.9603 s apart; from (0.89706, -0.180771) heading
    # -0.454003 rad to (0.829539, -0.206873): -0.04923 m along the heading, heading change
    # -0.553357 rad, i.e. -0.28812 rad per 0.5 s control step
    assert trace.odometry_speed[0] == pytest.approx(-0.051269, abs=1e-5)
    assert trace.odometry_turn[0] == pytest.approx(-0.288117, abs=1e-5)
    assert (trace.odometry_speed[-1], trace.odometry_turn[-1]) == (0.0, 0.0)  # the stop
    # frame 4 to 5: 10.31 s apart, (0.0396975, -1.11351) at -2.12432 rad to (-0.230123, -1.92897)
    dx, dy, dt = -0.230123 - 0.0396975, -1.92897 + 1.11351, 35.7203 - 25.4099
    forward = math.cos(-2.12432) * dx + math.sin(-2.12432) * dy
    assert trace.odometry_speed[4] == pytest.approx(forward / dt)
    assert trace.odometry_turn[4] == pytest.approx((-1.48881 + 2.12432) * 0.5 / dt)
    # the goal: 2.5 m ahead on the path; frame 5 is the end, its goal its own position
    assert trace.header.task_spec["goal"] == f"hindsight:{LOOKAHEAD:g}m"
    assert trace.goal_distance[-1] == pytest.approx(0.0)


def test_the_imported_drive_is_cloned_and_counted(tmp_path, capsys):
    traces = tmp_path / "traces"
    assert main(["import-log", str(DRIVE), "-o", str(traces)]) == 0
    capsys.readouterr()
    db = tmp_path / "db"
    # the project's set-up relates to the route's sub-goal on a map; a drive has its own goal
    assert main(["clone", str(traces), "-o", str(db), "--goal-relation", "trail", "--json"]) == 0
    cloned = json.loads(capsys.readouterr().out)
    assert cloned["frames"] == 6
    assert 1 <= cloned["rstates"] <= cloned["pairs"] <= 6
    assert main(["count-rstates", "--traces", str(traces), "--json"]) == 0
    counts = json.loads(capsys.readouterr().out)
    paper = counts["paper"]["traces"]
    assert paper["aces-drive"] == paper["all"]
    assert paper["all"]["frames"] == 6
    assert (paper["all"]["rstates"], paper["all"]["pairs"]) == (cloned["rstates"], cloned["pairs"])
    for setup in ("paper", "tsrrlca"):
        c = counts[setup]["traces"]["all"]
        assert 1 <= c["rstates"] <= c["pairs"] <= 6


def test_robotlaser1_lines_of_another_laser(tmp_path):
    # a made-up log in the ROBOTLASER1 layout: 361 beams over 180 degrees, 0.5 apart, to 30 m;
    # the robot drives 0.3 m along x each second
    lines = []
    for k in range(3):
        ranges = " ".join(f"{1.0 + 0.01 * i + k:.2f}" for i in range(361))
        lines.append(
            f"ROBOTLASER1 0 {-math.pi / 2} {math.pi} {math.pi / 360} 30.0 0.01 0 361 {ranges} 0 "
            f"{0.3 * k} 0 0 {0.3 * k} 0 0 0.3 0 0 0 0 {10.0 + k} host {10.0 + k}"
        )
    log = tmp_path / "other.clf"
    log.write_text("\n".join(lines) + "\n")
    out = tmp_path / "out"
    assert main(["import-log", str(log), "-o", str(out)]) == 0
    trace = read_trace(out / "other.npz")
    laser = trace.header.sensors.laser
    assert (laser.beams, laser.max_range) == (361, 30.0)
    assert laser.fov == pytest.approx(math.pi)
    assert trace.laser_ranges[2, :3].tolist() == pytest.approx([3.0, 3.01, 3.02])
    assert trace.odometry_speed.tolist() == pytest.approx([0.3, 0.3, 0.0])
    assert trace.time.tolist() == [0.0, 1.0, 2.0]


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "bad.log"
    path.write_text(text)
    return path


def _bad_import(tmp_path: Path, log: Path, capsys, *extra: str) -> str:
    out = tmp_path / "out"
    assert main(["import-log", str(log), "-o", str(out), *extra]) == 1
    assert not out.exists()  # nothing half-written
    return capsys.readouterr().err


def test_a_truncated_carmen_line_is_named(tmp_path, capsys):
    lines = DRIVE.read_text().splitlines()
    cut = len(lines) - 2  # the last FLASER line
    assert lines[cut].startswith("FLASER")
    lines[cut] = lines[cut][: len(lines[cut]) - 30]
    err = _bad_import(tmp_path, _write(tmp_path, "\n".join(lines) + "\n"), capsys)
    assert f"bad.log: line {cut + 1}: FLASER with 180 beams" in err
    assert "truncated" in err


def test_a_wrong_beam_count_is_named(tmp_path, capsys):
    lines = DRIVE.read_text().splitlines()
    first = next(i for i, line in enumerate(lines) if line.startswith("FLASER"))
    lines[first] = lines[first].replace("FLASER 180 ", "FLASER 181 ", 1)
    err = _bad_import(tmp_path, _write(tmp_path, "\n".join(lines) + "\n"), capsys)
    assert f"line {first + 1}: FLASER with 181 beams: expected 192 fields" in err
    # a line that is whole but has another laser's beam count than the first scan
    lines = DRIVE.read_text().splitlines()
    last = max(i for i, line in enumerate(lines) if line.startswith("FLASER"))
    fields = lines[last].split()
    lines[last] = " ".join(["FLASER", "181", *fields[2:182], "5.0", *fields[182:]])
    err = _bad_import(tmp_path, _write(tmp_path, "\n".join(lines) + "\n"), capsys)
    assert f"line {last + 1}: 181 laser beams; expected 180 as the log's first scan" in err


def test_time_that_goes_back_is_named_and_a_scan_period_reads_a_log_without_times(tmp_path, capsys):
    text = DRIVE.read_text().replace("22.74 pippo 22.74", "21.5 pippo 21.5")
    log = _write(tmp_path, text)
    number = next(
        i
        for i, line in enumerate(text.splitlines(), 1)
        if line.startswith("FLASER") and "21.5 pippo 21.5" in line
    )
    err = _bad_import(tmp_path, log, capsys)
    assert f"bad.log: line {number}: time stamp 21.5 s is not after" in err
    assert "--scan-period" in err
    out = tmp_path / "ok"
    assert main(["import-log", str(log), "-o", str(out), "--scan-period", "2"]) == 0
    assert read_trace(out / "bad.npz").time.tolist() == [0.0, 2.0, 4.0, 6.0, 8.0, 10.0]


def test_a_log_with_no_scans_and_a_missing_file(tmp_path, capsys):
    err = _bad_import(tmp_path, _write(tmp_path, "# nothing\nODOM 0 0 0 0 0 0 1 h 1\n"), capsys)
    assert "bad.log: no laser scans" in err
    err = _bad_import(tmp_path, tmp_path / "none.log", capsys)
    assert "none.log: no such log file or bag" in err


# ------------------------------------------------------------------------------ hindsight


def test_hindsight_goals_on_a_hand_made_path():
    # an L: (0,0) -> (2,0) -> (2,2), one metre per second, standing still for a second at (2,0)
    times = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
    path = np.array([[0, 0], [1, 0], [2, 0], [2, 0], [2, 1], [2, 2]], dtype=float)
    metres = hindsight_goals(times, path, GoalSpec("hindsight", 1.5, "m"))
    np.testing.assert_allclose(metres, [[1.5, 0], [2, 0.5], [2, 1.5], [2, 1.5], [2, 2], [2, 2]])
    seconds = hindsight_goals(times, path, GoalSpec("hindsight", 2.5, "s"))
    np.testing.assert_allclose(seconds, [[2, 0], [2, 0.5], [2, 1.5], [2, 2], [2, 2], [2, 2]])
    assert hindsight_goals(times, path, GoalSpec.parse("end")).tolist() == [[2, 2]] * 6


def test_hindsight_goal_distance_and_bearing_in_the_trace():
    scans = []
    poses = [(0, 0, 0.0), (1, 0, 0.0), (2, 0, math.pi / 2), (2, 1, math.pi / 2)]
    for j, (x, y, th) in enumerate(poses):
        scan = laser_scan(np.full(181, 3.0), -math.pi / 2, math.pi / 180, 8.0)
        scans.append(LoggedScan(scan, Pose(x, y, th), float(j), j + 1, Pose(x, y, th)))
    log = RealLog(Path("hand.log"), "carmen", scans)
    trace = drive_trace(log, GoalSpec.parse("hindsight:1.5m"))
    # goals (1.5, 0), (2, 0.5), (2, 1), (2, 1)
    assert trace.goal_distance.tolist() == pytest.approx([1.5, math.sqrt(1.25), 1.0, 0.0])
    assert trace.goal_bearing[:3].tolist() == pytest.approx([0.0, math.atan2(0.5, 1.0), 0.0])
    # 1 m forward every second; pi/2 turned in the second from frame 1: pi/4 per 0.5 s
    assert trace.odometry_speed.tolist() == pytest.approx([1.0, 1.0, 1.0, 0.0])
    assert trace.odometry_turn.tolist() == pytest.approx([0.0, math.pi / 4, 0.0, 0.0])


@pytest.mark.parametrize(
    ("text", "spec"),
    [
        ("hindsight:10", GoalSpec("hindsight", 10.0, "s")),
        ("hindsight:10s", GoalSpec("hindsight", 10.0, "s")),
        ("hindsight:2.5m", GoalSpec("hindsight", 2.5, "m")),
        ("end", GoalSpec("end", 0.0, "m")),
    ],
)
def test_goal_specs(text, spec):
    assert GoalSpec.parse(text) == spec


@pytest.mark.parametrize("text", ["hindsight:", "hindsight:-1m", "hindsight:nan", "ahead:2m", ""])
def test_bad_goal_specs(text):
    with pytest.raises(LogError, match="--goal"):
        GoalSpec.parse(text)


def test_demonstrated_motion_backwards_and_across_pi():
    times = np.array([0.0, 2.0, 3.0])
    odometry = np.array([[0.0, 0.0, 3.0], [-1.0, 0.0, -3.0], [-1.0, 0.0, -3.0]])
    speed, turn = demonstrated_motion(times, odometry)
    # heading 3 rad (nearly backwards): moving to -x is forwards, 1 m in 2 s (cos 3 = -0.99)
    assert speed[0] == pytest.approx(-math.cos(3.0) * 1.0 / 2.0)
    # from 3 to -3 rad is +0.283 rad the short way, over 2 s: 0.0708 rad per 0.5 s
    assert turn[0] == pytest.approx((2 * math.pi - 6.0) * 0.25)
    assert (speed[1], turn[1]) == (0.0, 0.0)


def test_laser_layouts():
    sick = laser_layout(-math.pi / 2, math.pi / 180, 180, "x")
    assert (sick.beams, sick.keep.tolist()) == (180, list(range(180)))
    assert sick.offset == pytest.approx(math.radians(-0.5))
    # a 270 degree laser from -90 degrees: cut to -90..+90
    side = laser_layout(-math.pi / 2, math.pi / 180, 271, "x")
    assert (side.beams, side.keep[0], side.keep[-1]) == (181, 0, 180)
    assert side.offset == pytest.approx(0.0, abs=1e-12)
    # a full circle from 0: turned to start behind the robot
    ring = laser_layout(0.0, math.pi / 180, 360, "x")
    assert ring.keep[:2].tolist() == [180, 181] and ring.keep[-1] == 179
    with pytest.raises(LogError, match="looks ahead"):
        laser_layout(0.2, 0.01, 50, "x")


# ------------------------------------------------------------------------------ ROS bags


def _time(typestore, t: float):
    sec = math.floor(t)
    return typestore.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=round((t - sec) * 1e9))


def _header(typestore, t: float, frame: str):
    fields = {"stamp": _time(typestore, t), "frame_id": frame}
    if any(name == "seq" for name, _ in typestore.fielddefs["std_msgs/msg/Header"][1]):
        fields["seq"] = 0  # ROS 1
    return typestore.types["std_msgs/msg/Header"](**fields)


def _true_pose(t: float) -> tuple[float, float, float]:
    """The drive: straight at 0.4 m/s on heading 0.3 for 2 s, then turning at 0.5 rad/s."""
    if t <= 2.0:
        return 0.4 * t * math.cos(0.3), 0.4 * t * math.sin(0.3), 0.3
    return 0.8 * math.cos(0.3), 0.8 * math.sin(0.3), 0.3 + 0.5 * (t - 2.0)


SCAN_TIMES = [0.1 + 0.2 * k for k in range(20)]  # 0.1 ... 3.9 s


def _ranges(k: int, beams: int) -> np.ndarray:
    return (1.0 + 0.01 * np.arange(beams) + 0.1 * k).astype(np.float32)


def _messages(typestore, laser: dict, sonars: bool):
    """(topic, msgtype, time s, message) of the whole drive."""
    t = typestore.types
    out = []
    for i in range(81):  # odometry, 0 to 4 s at 20 Hz
        time = 0.05 * i
        x, y, th = _true_pose(time)
        pose = t["geometry_msgs/msg/Pose"](
            position=t["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
            orientation=t["geometry_msgs/msg/Quaternion"](
                x=0.0, y=0.0, z=math.sin(th / 2), w=math.cos(th / 2)
            ),
        )
        twist = t["geometry_msgs/msg/Twist"](
            linear=t["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
            angular=t["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
        )
        odom = t["nav_msgs/msg/Odometry"](
            header=_header(typestore, 100.0 + time, "odom"),
            child_frame_id="base_link",
            pose=t["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
            twist=t["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=np.zeros(36)),
        )
        out.append(("/odom", "nav_msgs/msg/Odometry", time, odom))
    for k, time in enumerate(SCAN_TIMES):
        ranges = _ranges(k, laser["beams"])
        ranges[3] = np.inf  # no echo
        ranges[4] = 0.01  # below range_min: no echo
        scan = t["sensor_msgs/msg/LaserScan"](
            header=_header(typestore, 100.0 + time, "laser"),
            angle_min=laser["angle_min"],
            angle_max=laser["angle_min"] + laser["increment"] * (laser["beams"] - 1),
            angle_increment=laser["increment"],
            time_increment=0.0,
            scan_time=0.2,
            range_min=0.05,
            range_max=30.0,
            ranges=ranges,
            intensities=np.zeros(0, dtype=np.float32),
        )
        out.append(("/scan", "sensor_msgs/msg/LaserScan", time, scan))
    if sonars:
        for i in range(40):  # 10 Hz
            time = 0.1 * i + 0.05
            for topic, value in (("/sonar_left", 0.5 + time), ("/sonar_right", 1.0)):
                msg = t["sensor_msgs/msg/Range"](
                    header=_header(typestore, 100.0 + time, topic),
                    radiation_type=0,
                    field_of_view=0.26,
                    min_range=0.02,
                    max_range=3.0,
                    range=value,
                )
                out.append((topic, "sensor_msgs/msg/Range", time, msg))
    out.sort(key=lambda m: m[2])
    return out


def _write_ros2(path: Path, laser: dict, *, sonars=True, storage="sqlite3", only=None):
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    typestore = get_typestore(Stores.ROS2_HUMBLE)
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    with Writer(path, version=9, storage_plugin=plugin) as writer:
        connections = {}
        for topic, msgtype, time, msg in _messages(typestore, laser, sonars):
            if only is not None and topic not in only:
                continue
            if topic not in connections:
                connections[topic] = writer.add_connection(topic, msgtype, typestore=typestore)
            data = typestore.serialize_cdr(msg, msgtype)
            writer.write(connections[topic], int((100.0 + time) * 1e9), data)
    return path


def _write_ros1(path: Path, laser: dict):
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_typestore

    typestore = get_typestore(Stores.ROS1_NOETIC)
    with Writer(path) as writer:
        connections = {}
        for topic, msgtype, time, msg in _messages(typestore, laser, sonars=False):
            if topic not in connections:
                connections[topic] = writer.add_connection(topic, msgtype, typestore=typestore)
            writer.write(
                connections[topic],
                int((100.0 + time) * 1e9),
                typestore.serialize_ros1(msg, msgtype),
            )
    return path


LIDAR_270 = {"beams": 541, "angle_min": -0.75 * math.pi, "increment": math.pi / 360}
RING_360 = {"beams": 360, "angle_min": 0.0, "increment": math.pi / 180}


def _check_drive(trace, keep: np.ndarray, beams: int) -> None:
    """Every frame of the drive against the truth it was written from."""
    assert len(trace) == len(SCAN_TIMES)
    assert trace.time.tolist() == pytest.approx([t - SCAN_TIMES[0] for t in SCAN_TIMES])
    for k, time in enumerate(SCAN_TIMES):
        expected = _ranges(k, beams).astype(float)
        expected[[3, 4]] = 30.0  # no echo reads as the max range
        assert trace.laser_ranges[k].tolist() == pytest.approx(expected[keep].tolist(), abs=1e-5)
        assert trace.truth.poses[k].tolist() == pytest.approx(list(_true_pose(time)), abs=1e-7)
    speed, turn = trace.odometry_speed, trace.odometry_turn
    # 0.1 ... 1.9 s straight: 0.4 m/s, no turn; 1.9 -> 2.1 s: 0.04 m, then 0.05 rad in 0.2 s;
    # 2.1 ... 3.9 s on the spot: 0.5 rad/s = 0.25 rad per 0.5 s; the last frame stops
    assert speed[:9].tolist() == pytest.approx([0.4] * 9)
    assert turn[:9].tolist() == pytest.approx([0.0] * 9, abs=1e-7)
    assert (speed[9], turn[9]) == pytest.approx((0.2, 0.125))
    assert speed[10:19].tolist() == pytest.approx([0.0] * 9, abs=1e-7)
    assert turn[10:19].tolist() == pytest.approx([0.25] * 9)
    assert (speed[19], turn[19]) == (0.0, 0.0)


def test_a_ros2_bag_is_read_back_frame_by_frame(tmp_path, capsys):
    bag = _write_ros2(tmp_path / "drive", LIDAR_270)
    out = tmp_path / "traces"
    args = ["import-log", str(bag), "-o", str(out), "--sonar", "/sonar_left:30"]
    assert main([*args, "--sonar", "/sonar_right:-30", "--goal", "hindsight:1s"]) == 0
    trace = read_trace(out / "drive.npz")
    laser = trace.header.sensors.laser
    # 270 degrees from -135, centred: kept as it is
    assert (laser.beams, laser.max_range) == (541, 30.0)
    assert laser.fov == pytest.approx(1.5 * math.pi)
    _check_drive(trace, np.arange(541), 541)
    assert trace.header.sensors.sonar.angles_deg == pytest.approx((30.0, -30.0))
    assert trace.header.sensors.sonar.max_range == 3.0
    # the left sonar reads 0.5 + t at t = 0.05, 0.15, ...: the latest at a scan's time t is
    # 0.5 + t - 0.05; beyond 3 m it is no echo (3 m)
    left = [t + 0.45 if t + 0.45 <= 3.0 else 3.0 for t in SCAN_TIMES]
    assert trace.sonar_ranges[:, 0].tolist() == pytest.approx(left, abs=1e-5)
    assert trace.sonar_ranges[:, 1].tolist() == pytest.approx([1.0] * 20)
    # hindsight 1 s: during the straight part the goal is 0.4 m ahead, straight ahead
    assert trace.goal_distance[:4].tolist() == pytest.approx([0.4] * 4)
    assert trace.goal_bearing[:4].tolist() == pytest.approx([0.0] * 4, abs=1e-9)
    header = trace.header.demonstrator
    assert header["format"] == "ros2" and header["sources"]["scan_topic"] == "/scan"
    assert "drive" in capsys.readouterr().out


def test_perceive_reads_a_bag_too(tmp_path, capsys):
    bag = _write_ros2(tmp_path / "drive", LIDAR_270, sonars=False)
    assert main(["perceive", "--log", str(bag), "--scan", "3"]) == 0
    assert "541 beams" in capsys.readouterr().out


def test_an_mcap_file_is_read_too(tmp_path):
    bag = _write_ros2(tmp_path / "drive", LIDAR_270, sonars=False, storage="mcap")
    (mcap,) = bag.glob("*.mcap")
    log = read_log(mcap)
    assert log.kind == "ros2" and len(log.scans) == 20
    assert log.scans[0].scan.laser_angles[0] == pytest.approx(-0.75 * math.pi, abs=1e-6)


def test_a_ros1_bag_is_read_back_frame_by_frame(tmp_path):
    bag = _write_ros1(tmp_path / "drive.bag", RING_360)
    out = tmp_path / "traces"
    assert main(["import-log", str(bag), "-o", str(out)]) == 0
    trace = read_trace(out / "drive.npz")
    assert trace.header.demonstrator["format"] == "ros1"
    assert trace.header.sensors.laser.beams == 360
    # a full circle from 0 degrees, turned to start behind the robot: beam 180 comes first
    _check_drive(trace, np.r_[180:360, 0:180], 360)


def test_bags_without_a_laser_or_with_the_wrong_topic_are_named(tmp_path, capsys):
    bag = _write_ros2(tmp_path / "odom-only", LIDAR_270, only={"/odom"})
    err = _bad_import(tmp_path, bag, capsys)
    assert "odom-only: no laser topic: expected a topic of type sensor_msgs/LaserScan" in err
    assert "/odom (nav_msgs/Odometry)" in err
    bag = _write_ros2(tmp_path / "drive", LIDAR_270)
    err = _bad_import(tmp_path, bag, capsys, "--scan-topic", "/odom")
    assert (
        "drive: topic /odom: message type nav_msgs/Odometry; expected sensor_msgs/LaserScan" in err
    )
    err = _bad_import(tmp_path, bag, capsys, "--sonar", "/scan:0")
    assert "topic /scan: message type sensor_msgs/LaserScan; expected sensor_msgs/Range" in err
    err = _bad_import(tmp_path, bag, capsys, "--odom-topic", "/tf")
    assert "topic /tf: not in the bag" in err


def test_bag_time_that_goes_back_is_named(tmp_path, capsys):
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    typestore = get_typestore(Stores.ROS2_HUMBLE)
    messages = _messages(typestore, LIDAR_270, sonars=False)
    scans = [m for m in messages if m[0] == "/scan"]
    scans[5][3].header.stamp = _time(typestore, 100.0)  # scan 6 stamped before scan 5
    with Writer(tmp_path / "late", version=9) as writer:
        connections = {}
        for topic, msgtype, time, msg in messages:
            if topic not in connections:
                connections[topic] = writer.add_connection(topic, msgtype, typestore=typestore)
            writer.write(
                connections[topic], int((100 + time) * 1e9), typestore.serialize_cdr(msg, msgtype)
            )
    err = _bad_import(tmp_path, tmp_path / "late", capsys)
    assert "late: topic /scan, message 6: time stamp 100.000000 s is not after message 5" in err


def test_topics_are_for_bags_only(tmp_path):
    with pytest.raises(LogError, match=r"a CARMEN log .* has no topics"):
        read_log(DRIVE, scan_topic="/scan")


def test_a_real_drive_and_simulated_demonstrations_in_one_db_and_learned_from(tmp_path, capsys):
    # A DB holds one sensor set-up unless asked: the real laser (180 beams, no sonars) beside
    # the simulator's (181 beams, four sonars) is refused, then mixed with --mixed-sensors;
    # the clone record keeps each trace's set-up and learning reads the mixed DB.
    from tsrrlca.learning.cloning import CloneRecord
    from tsrrlca.learning.rq_learning import RQConfig, learn
    from tsrrlca.sim.mapfile import bundled_map
    from tsrrlca.traces.recording import record_traces

    real = tmp_path / "real"
    assert main(["import-log", str(DRIVE), "-o", str(real)]) == 0
    simulated = tmp_path / "sim"
    record_traces(bundled_map("map1"), "navigate", 2, 5, simulated)
    db = tmp_path / "db"
    assert main(["clone", str(simulated), str(real), "-o", str(db), "--quiet"]) != 0
    assert "one sensor set-up: clone these into another DB, or mix" in capsys.readouterr().err
    assert (
        main(["clone", str(simulated), str(real), "-o", str(db), "--mixed-sensors", "--json"]) == 0
    )
    out = capsys.readouterr()
    cloned = json.loads(out.out)
    assert cloned["traces"] == 3 and "mixed in one DB as asked" in out.err
    origins = CloneRecord.read(db).origins.values()
    sensors = {Path(o["file"]).parent.name: o["sensors"] for o in origins}
    assert sensors["real"]["laser"]["beams"] == 180 and sensors["sim"]["laser"]["beams"] == 181
    result = learn(
        RQConfig(seed=4, iterations=60, checkpoint_every=60, eval_every=60, eval_tasks=1),
        tmp_path / "run",
        db,
    )
    assert result.counters.iteration == 60
