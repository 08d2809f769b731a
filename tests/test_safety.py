"""The safety layer (tsrrlca.control.safety), worked by hand in the 6 x 4 m box room: facing the
wall x = 6 with 0.15 m between the robot's surface and it, a 0.5 m/s step would drive through
it; halved twice (0.125 m/s, 6.25 cm) it keeps 0.05 m."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tsrrlca.control.safety import MARGIN, safe_speed
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.maps import ROBOT_RADIUS
from tsrrlca.sim.sensors import read_scan


def scan_at(box_map, x: float, y: float, theta: float):
    return read_scan(Pose(x, y, theta), box_map.segments)


def test_a_step_into_the_wall_is_slowed_until_it_keeps_the_margin(box_map) -> None:
    scan = scan_at(box_map, 6.0 - ROBOT_RADIUS - 0.15, 2.0, 0.0)  # surface 0.15 m from the wall
    # centre to wall after the step: 0.5 m/s 0.15 m, 0.25 m/s 0.275 m, 0.125 m/s 0.3375 m,
    # the first at least the robot's radius plus the margin (0.30 m)
    assert pytest.approx(0.30) == ROBOT_RADIUS + MARGIN
    assert safe_speed(scan, 0.5, 0.0, 0.5) == pytest.approx(0.125)


def test_open_space_turns_and_backing_off_are_left_alone(box_map) -> None:
    free = scan_at(box_map, 2.0, 2.0, 0.0)  # 3.75 m of room ahead
    assert safe_speed(free, 0.5, math.radians(45.0), 0.5) == 0.5
    walled = scan_at(box_map, 6.0 - ROBOT_RADIUS - 0.05, 2.0, 0.0)
    assert safe_speed(walled, 0.0, math.radians(90.0), 0.5) == 0.0  # turning on the spot
    assert safe_speed(walled, -0.5, 0.0, 0.5) == -0.5  # backward: the laser looks forward
    assert safe_speed(walled, 0.5, 0.0, 0.5) == 0.0  # pressed against it: stop


def test_a_robot_too_close_may_still_drive_away_along_the_wall(box_map) -> None:
    # 0.02 m from the wall on its left (closer than the margin), heading slightly away
    scan = scan_at(box_map, 2.0, 4.0 - ROBOT_RADIUS - 0.02, math.radians(-10.0))
    assert safe_speed(scan, 0.5, 0.0, 0.5) > 0.0


@pytest.mark.parametrize("theta", np.linspace(-math.pi, math.pi, 9))
def test_the_slowed_arc_never_ends_inside_the_margin(box_map, theta: float) -> None:
    x, y = 5.2, 0.7
    scan = scan_at(box_map, x, y, theta)
    speed = safe_speed(scan, 0.5, 0.0, 0.5)
    end = (x + speed * 0.5 * math.cos(theta), y + speed * 0.5 * math.sin(theta))
    gap = min(end[0], 6.0 - end[0], end[1], 4.0 - end[1]) - ROBOT_RADIUS
    now = min(x, 6.0 - x, y, 4.0 - y) - ROBOT_RADIUS
    assert speed == 0.0 or gap >= min(MARGIN, now) - 1e-6


def test_the_learners_world_executes_through_the_layer_when_asked(box_map) -> None:
    from tsrrlca.learning.episodes import Task, TaskWorld
    from tsrrlca.relational.rstate import RActionKey

    def moved(safety: bool) -> float:
        env = TaskWorld(box_map, np.random.default_rng(0), safety=safety)
        start = Pose(6.0 - ROBOT_RADIUS - 0.15, 2.0, 0.0)
        env.reset(Task("navigate", start, goal=(1.0, 2.0)))
        env.scan_now = read_scan(start, box_map.segments)
        env.execute(RActionKey("front", "nil"))
        return env.pose.x - start.x

    assert moved(safety=True) == pytest.approx(0.0625, abs=0.01)  # 0.125 m/s for 0.5 s
    assert moved(safety=False) > 0.1  # into the wall as far as the physics lets it
