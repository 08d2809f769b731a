"""Importing a real robot's log: a 5,000-scan CARMEN log and a 5,000-scan ROS 2 bag to traces.

The logs are made here, so that nothing outside the project is read: the CARMEN log repeats the
six real 180-beam scans of ``tests/data/aces-drive.log`` along a made-up drive of 5,000 scans
0.2 s apart, with four ``ODOM`` lines between scans as the real logs have, gzip-compressed
(the form the public logs come in); the ROS 2 bag (sqlite3) holds 5,000
``sensor_msgs/LaserScan`` messages of 541 beams (a 270-degree lidar) and 20,000
``nav_msgs/Odometry`` messages. Each is imported with ``tsrrlca import-log`` in this process
(read, check, motion, hindsight goals, the trace written atomically); the figure is the fastest
of ``repeats`` imports. The goal: under 10 s for the 5,000-scan log on one core.
"""

from __future__ import annotations

import gzip
import math
import tempfile
from pathlib import Path

import numpy as np
from timing import best_seconds, row

from tsrrlca.cli import main

SCANS = 5_000
EXCERPT = Path(__file__).resolve().parents[1] / "tests" / "data" / "aces-drive.log"


def carmen_log(path: Path, scans: int) -> Path:
    """A CARMEN log of ``scans`` FLASER lines: the excerpt's ranges along a made-up drive."""
    ranges = [
        line.split()[2:182] for line in EXCERPT.read_text().splitlines() if line[:6] == "FLASER"
    ]
    with gzip.open(path, "wt", encoding="ascii") as out:
        out.write("# made-up drive over the ranges of six real scans of aces-corrected.log\n")
        for k in range(scans):
            t = 0.2 * k
            x, y, th = 2.0 * math.cos(0.01 * k), 2.0 * math.sin(0.01 * k), 0.01 * k + math.pi / 2
            th = (th + math.pi) % (2 * math.pi) - math.pi
            for i in range(4):
                out.write(
                    f"ODOM {x:.6f} {y:.6f} {th:.6f} 0.1 0 0 {t - 0.04 * i:.4f} host {t:.4f}\n"
                )
            pose = f"{x:.6f} {y:.6f} {th:.6f}"
            out.write(f"FLASER 180 {' '.join(ranges[k % 6])} {pose} {pose} {t:.4f} host {t:.4f}\n")
    return path


def ros2_bag(path: Path, scans: int) -> Path:
    """A ROS 2 bag of ``scans`` 541-beam scans at 5 Hz and odometry at 20 Hz."""
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    t = store.types

    def header(s: float, frame: str):
        sec = math.floor(s)
        stamp = t["builtin_interfaces/msg/Time"](sec=sec, nanosec=round((s - sec) * 1e9))
        return t["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)

    rng = np.random.default_rng(0)
    with Writer(path, version=9) as writer:
        scan_topic = writer.add_connection("/scan", "sensor_msgs/msg/LaserScan", typestore=store)
        odom_topic = writer.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=store)
        zero3 = t["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
        for i in range(4 * scans + 4):
            s = 100.0 + 0.05 * i
            th = 0.002 * i
            pose = t["geometry_msgs/msg/Pose"](
                position=t["geometry_msgs/msg/Point"](x=0.02 * i, y=0.0, z=0.0),
                orientation=t["geometry_msgs/msg/Quaternion"](
                    x=0.0, y=0.0, z=math.sin(th / 2), w=math.cos(th / 2)
                ),
            )
            odom = t["nav_msgs/msg/Odometry"](
                header=header(s, "odom"),
                child_frame_id="base_link",
                pose=t["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
                twist=t["geometry_msgs/msg/TwistWithCovariance"](
                    twist=t["geometry_msgs/msg/Twist"](linear=zero3, angular=zero3),
                    covariance=np.zeros(36),
                ),
            )
            writer.write(
                odom_topic, int(s * 1e9), store.serialize_cdr(odom, "nav_msgs/msg/Odometry")
            )
            if i % 4 == 2 and i // 4 < scans:
                scan = t["sensor_msgs/msg/LaserScan"](
                    header=header(s, "laser"),
                    angle_min=-0.75 * math.pi,
                    angle_max=0.75 * math.pi,
                    angle_increment=math.pi / 360,
                    time_increment=0.0,
                    scan_time=0.2,
                    range_min=0.05,
                    range_max=30.0,
                    ranges=rng.uniform(0.3, 12.0, 541).astype(np.float32),
                    intensities=np.zeros(0, dtype=np.float32),
                )
                writer.write(
                    scan_topic, int(s * 1e9), store.serialize_cdr(scan, "sensor_msgs/msg/LaserScan")
                )
    return path


def _text_bytes(path: Path) -> int:
    with gzip.open(path, "rb") as fh:
        return len(fh.read())


def _import_seconds(log: Path, out: Path, repeats: int) -> float:
    """Seconds of one ``tsrrlca import-log`` of ``log`` into ``out``, fastest of ``repeats``."""

    def import_log() -> None:
        if main(["import-log", str(log), "-o", str(out), "--json"]) != 0:
            raise RuntimeError(f"import-log {log} failed")

    return best_seconds(import_log, 1, repeats)


def run(quick: bool) -> list[dict]:
    import contextlib
    import io

    scans = 500 if quick else SCANS
    repeats = 1 if quick else 3
    with tempfile.TemporaryDirectory() as tmp, contextlib.redirect_stdout(io.StringIO()):
        root = Path(tmp)
        log = carmen_log(root / "drive.log.gz", scans)
        carmen = _import_seconds(log, root / "out", repeats)
        text_mb = _text_bytes(log) / 1e6
        bag = ros2_bag(root / "drive", scans)
        ros2 = _import_seconds(bag, root / "out", repeats)
    return [
        row(
            f"import-log: CARMEN log of {scans:,} scans (180 beams, gzip)",
            carmen,
            "s",
            f"fastest of {repeats}; {scans / carmen:,.0f} scans/s; "
            f"{text_mb:.1f} MB of text, gzip; goal < 10 s for 5,000",
        ),
        row(
            f"import-log: ROS 2 bag of {scans:,} scans (541 beams, sqlite3)",
            ros2,
            "s",
            f"fastest of {repeats}; {scans / ros2:,.0f} scans/s; "
            f"{4 * scans + 4:,} odometry messages",
        ),
    ]


if __name__ == "__main__":
    for result in run(quick=False):
        print(f"{result['benchmark']}: {result['value']:.2f} {result['unit']} ({result['note']})")
