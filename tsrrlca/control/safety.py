"""A safety layer under the policy: slow down before the laser says the robot would touch.

The robot's r-state says "wall at hit distance" only once it touches one, and one r-state covers
poses a few decimetres apart, so a policy that is right in most of its poses still scrapes door
jambs and corners in the others. Real mobile robots (the paper's PeopleBot among them) run a
safety controller below whatever drives them; :func:`safe_speed` is a small one that reads only
the current laser scan, not the map:

* the command's arc over the control step is sampled (the unicycle arc of the simulator);
* every laser return closer than its beam's maximum range is an obstacle point;
* the forward speed is halved until no sampled point of the arc comes within ``clearance`` of an
  obstacle point, and set to 0 after a few halvings. The turn is never changed, so a robot that
  has stopped can still turn away.

It does nothing for backward motion (the laser looks forward) or for a robot already closer than
``clearance`` that drives away from the nearest point. Metres, seconds, radians; robot frame.
"""

from __future__ import annotations

import numpy as np

from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.maps import ROBOT_RADIUS
from tsrrlca.sim.sensors import Scan
from tsrrlca.traces.demonstrator import arc_points

#: Gap (m) kept between the robot's surface and a laser return along the command's arc.
MARGIN = 0.05
#: Halvings of the speed tried before stopping.
HALVINGS = 3
_ORIGIN = Pose(0.0, 0.0, 0.0)


def obstacle_points(scan: Scan, reach: float = 2.0) -> np.ndarray:
    """Laser returns ``(K, 2)`` (robot frame, m) nearer than ``reach`` and than the beam's
    maximum range: the points a step could touch."""
    ranges = np.asarray(scan.laser_ranges, dtype=float)
    near = (ranges < min(reach, scan.laser_max_range - 1e-6)) & np.isfinite(ranges)
    angles = np.asarray(scan.laser_angles, dtype=float)[near]
    return np.stack([ranges[near] * np.cos(angles), ranges[near] * np.sin(angles)], axis=1)


def safe_speed(
    scan: Scan,
    speed: float,
    turn: float,
    dt: float,
    *,
    clearance: float = ROBOT_RADIUS + MARGIN,
) -> float:
    """The forward speed (m/s) to execute with ``turn`` (rad over ``dt`` s) so that the arc of
    the step keeps ``clearance`` from every laser return (module docstring)."""
    if speed <= 0.0:
        return speed
    points = obstacle_points(scan, reach=speed * dt + clearance + 0.5)
    if len(points) == 0:
        return speed
    now = float(np.min(np.hypot(points[:, 0], points[:, 1])))
    trial = speed
    for _ in range(HALVINGS + 1):
        arc = arc_points(_ORIGIN, trial, turn, dt)
        gaps = np.hypot(arc[:, None, 0] - points[None, :, 0], arc[:, None, 1] - points[None, :, 1])
        lowest = float(gaps.min())
        if lowest >= clearance or (now < clearance and lowest > now + 1e-3):
            return trial
        trial *= 0.5
    return 0.0
