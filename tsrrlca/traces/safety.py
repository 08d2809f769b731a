"""A safety layer under the policy: change the command before the laser says the robot would touch.

The robot's r-state says "wall at hit distance" only once it touches one, and one r-state covers
poses a few decimetres apart, so a policy that is right in most of its poses still scrapes door
jambs and corners in the others. Real mobile robots (the paper's PeopleBot among them) run a
safety controller below whatever drives them. This one reads only the current laser scan, not
the map: every laser return closer than its beam's maximum range is an obstacle point, and the
command's arc over the control step (the unicycle arc of the simulator, sampled) is *clear* when
no sampled point of it comes within ``clearance`` of an obstacle point, or when the robot is
already closer than that and the arc moves it away from the nearest point. Two layers
(:class:`Safety`):

* ``slow`` (:func:`safe_speed`): the forward speed is halved until the arc is clear, and set to
  0 after a few halvings. The turn is never changed. A policy that keeps asking to go on into a
  door jamb is stopped in front of it for good.
* ``steer`` (:func:`steer`): the command nearest the policy's that is clear, among the policy's
  speed, its half and its quarter and turns in steps of :data:`TURN_STEP` on either side of the
  policy's turn, up to the robot's limit. Nearest means the least ``|turn change| /``
  :data:`TURN_STEP` ``+`` :data:`SPEED_COST` ``x`` (the share of speed given up), the first
  in the order full, half, quarter speed on a tie, so the robot swerves around a jamb rather
  than stops in front of it, the way a dynamic-window local planner does. When no arc keeps
  the margin it settles for one that keeps :data:`SQUEEZE` (a narrow door passed off its
  centre line); with none at all it turns on the spot (a disc can always do that) away from
  the nearest return.

Neither does anything for backward motion (the laser looks forward) or for a command the arc of
which is already clear. Metres, seconds, radians; robot frame.
"""

from __future__ import annotations

import math
from enum import StrEnum

import numpy as np

from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.maps import ROBOT_RADIUS
from tsrrlca.sim.sensors import Scan
from tsrrlca.traces.demonstrator import arc_points

#: Gap (m) kept between the robot's surface and a laser return along the command's arc.
MARGIN = 0.05
#: Halvings of the speed tried before stopping (``slow``).
HALVINGS = 3
#: The turns ``steer`` tries differ from the policy's by multiples of this (rad per step).
TURN_STEP = math.radians(15.0)
#: The largest turn of one control step (rad), the robot's limit of 150 degrees per step.
MAX_TURN = math.radians(150.0)
#: The share of the forward speed ``steer`` may keep: all, half, a quarter.
SPEED_SHARES = (1.0, 0.5, 0.25)
#: The gap (m) ``steer`` settles for when no arc keeps :data:`MARGIN`: twice the laser's
#: range noise, so that a door 0.9 m wide can still be passed off its centre line.
SQUEEZE = 0.02
#: What ``steer`` charges for the whole speed given up, in turn steps: halving the speed costs
#: as much as turning 30 degrees more, so the robot swerves round a jamb rather than creeps.
SPEED_COST = 4.0
_ORIGIN = Pose(0.0, 0.0, 0.0)


class Safety(StrEnum):
    """Which safety layer runs under the policy (module docstring)."""

    OFF = "off"
    SLOW = "slow"
    STEER = "steer"


def obstacle_points(scan: Scan, reach: float = 2.0) -> np.ndarray:
    """Laser returns ``(K, 2)`` (robot frame, m) nearer than ``reach`` and than the beam's
    maximum range: the points a step could touch."""
    ranges = np.asarray(scan.laser_ranges, dtype=float)
    near = (ranges < min(reach, scan.laser_max_range - 1e-6)) & np.isfinite(ranges)
    angles = np.asarray(scan.laser_angles, dtype=float)[near]
    return np.stack([ranges[near] * np.cos(angles), ranges[near] * np.sin(angles)], axis=1)


def _lowest_gaps(
    points: np.ndarray, speeds: np.ndarray, turns: np.ndarray, dt: float
) -> np.ndarray:
    """For each command ``(speeds[i], turns[i])``, the least distance (m) from a sampled point
    of its arc to an obstacle point."""
    arcs = np.stack([arc_points(_ORIGIN, s, t, dt) for s, t in zip(speeds, turns, strict=True)])
    gaps = np.hypot(
        arcs[:, :, None, 0] - points[None, None, :, 0],
        arcs[:, :, None, 1] - points[None, None, :, 1],
    )
    return gaps.min(axis=(1, 2))


def _clear(lowest: np.ndarray, now: float, clearance: float) -> np.ndarray:
    return (lowest >= clearance) | ((now < clearance) & (lowest > now + 1e-3))


def safe_speed(
    scan: Scan,
    speed: float,
    turn: float,
    dt: float,
    *,
    clearance: float = ROBOT_RADIUS + MARGIN,
) -> float:
    """The forward speed (m/s) to execute with ``turn`` (rad over ``dt`` s) so that the arc of
    the step is clear (``slow``, module docstring)."""
    if speed <= 0.0:
        return speed
    points = obstacle_points(scan, reach=speed * dt + clearance + 0.5)
    if len(points) == 0:
        return speed
    now = float(np.min(np.hypot(points[:, 0], points[:, 1])))
    trials = speed * 0.5 ** np.arange(HALVINGS + 1)
    clear = _clear(_lowest_gaps(points, trials, np.full_like(trials, turn), dt), now, clearance)
    return float(trials[np.argmax(clear)]) if clear.any() else 0.0


def steer(
    scan: Scan,
    speed: float,
    turn: float,
    dt: float,
    *,
    clearance: float = ROBOT_RADIUS + MARGIN,
) -> tuple[float, float]:
    """The command ``(speed m/s, turn rad over dt s)`` nearest ``(speed, turn)`` whose arc is
    clear (``steer``, module docstring)."""
    if speed <= 0.0:
        return speed, turn
    points = obstacle_points(scan, reach=speed * dt + clearance + 0.5)
    if len(points) == 0:
        return speed, turn
    distances = np.hypot(points[:, 0], points[:, 1])
    now = float(distances.min())
    if _clear(_lowest_gaps(points, np.array([speed]), np.array([turn]), dt), now, clearance)[0]:
        return speed, turn
    steps = int(2 * MAX_TURN / TURN_STEP) + 1
    offsets = TURN_STEP * np.concatenate([np.arange(1, steps), -np.arange(1, steps)])
    turns = turn + np.concatenate([[0.0], offsets])
    turns = turns[np.abs(turns) <= MAX_TURN + 1e-9]
    shares = np.repeat(SPEED_SHARES, len(turns))
    turns = np.tile(turns, len(SPEED_SHARES))
    cost = np.abs(turns - turn) / TURN_STEP + SPEED_COST * (1.0 - shares)
    # The candidates nearest the policy's first (the first of a tie as argmin takes it), each
    # arc measured only when it is reached: usually one of the first few is clear.
    order = np.lexsort((np.arange(len(cost)), cost))
    lowest = np.full(len(cost), np.nan)
    for needed in (clearance, min(clearance, ROBOT_RADIUS + SQUEEZE)):
        for best in order:
            if np.isnan(lowest[best]):
                lowest[best] = _lowest_gaps(
                    points, speed * shares[best : best + 1], turns[best : best + 1], dt
                )[0]
            if _clear(lowest[best : best + 1], now, needed)[0]:
                return float(speed * shares[best]), float(turns[best])
    # nothing clear even squeezing: turn on the spot, away from the nearest return
    nearest = points[int(np.argmin(distances))]
    away = -math.copysign(1.0, nearest[1]) if abs(nearest[1]) > 1e-9 else 1.0
    spot = turn if turn != 0.0 and math.copysign(1.0, turn) == away else away * math.radians(45.0)
    return 0.0, float(spot)


def safe_command(
    safety: Safety | str, scan: Scan | None, speed: float, turn: float, dt: float
) -> tuple[float, float]:
    """``(speed, turn)`` through the layer ``safety``; unchanged when it is off or no scan
    is at hand."""
    safety = Safety(safety)
    if safety is Safety.OFF or scan is None:
        return speed, turn
    if safety is Safety.SLOW:
        return safe_speed(scan, speed, turn, dt), turn
    return steer(scan, speed, turn, dt)
