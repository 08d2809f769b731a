"""The safety layer (tsrrlca.traces.safety), worked by hand in the 6 x 4 m box room: facing the
wall x = 6 with 0.15 m between the robot's surface and it, a 0.5 m/s step would drive through
it; halved twice (0.125 m/s, 6.25 cm) it keeps 0.05 m."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.maps import ROBOT_RADIUS
from tsrrlca.sim.sensors import read_scan
from tsrrlca.traces.demonstrator import arc_points
from tsrrlca.traces.safety import (
    MARGIN,
    MAX_TURN,
    SQUEEZE,
    Safety,
    safe_command,
    safe_speed,
    steer,
)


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


def test_steer_leaves_a_clear_command_alone(box_map) -> None:
    free = scan_at(box_map, 2.0, 2.0, 0.0)
    assert steer(free, 0.5, math.radians(30.0), 0.5) == (0.5, math.radians(30.0))
    assert safe_command(Safety.OFF, free, 0.5, 0.1, 0.5) == (0.5, 0.1)
    assert safe_command("steer", None, 0.5, 0.1, 0.5) == (0.5, 0.1)  # no scan at hand


def test_steer_swerves_away_from_a_wall_met_at_an_angle(box_map) -> None:
    # heading 30 degrees into the wall y = 4 with 0.10 m between surface and wall: straight on
    # would touch it, turning right along it keeps the whole speed
    y = 4.0 - ROBOT_RADIUS - 0.10
    scan = scan_at(box_map, 3.0, y, math.radians(30.0))
    speed, turn = steer(scan, 0.5, 0.0, 0.5)
    assert turn < 0.0
    assert speed > 0.0


def test_steer_turns_on_the_spot_when_no_arc_is_clear(box_map) -> None:
    # in the corner (5.75, 3.75) facing it, 0.02 m from both walls
    scan = scan_at(box_map, 6.0 - ROBOT_RADIUS - 0.02, 4.0 - ROBOT_RADIUS - 0.02, math.radians(45))
    speed, turn = steer(scan, 0.5, 0.0, 0.5)
    assert speed == 0.0
    assert turn != 0.0
    assert abs(turn) <= MAX_TURN


@pytest.mark.parametrize("theta", np.linspace(-math.pi, math.pi, 13))
@pytest.mark.parametrize("asked", [-0.6, 0.0, 0.6])
def test_the_steered_arc_never_ends_inside_the_margin(box_map, theta: float, asked: float) -> None:
    from tsrrlca.traces.demonstrator import arc_points

    x, y = 5.3, 0.65
    scan = scan_at(box_map, x, y, theta)
    speed, turn = steer(scan, 0.5, asked, 0.5)
    assert abs(turn) <= MAX_TURN + 1e-9
    points = arc_points(Pose(x, y, theta), speed, turn, 0.5)
    gap = (
        min(
            float(min(points[:, 0].min(), 6.0 - points[:, 0].max())),
            float(min(points[:, 1].min(), 4.0 - points[:, 1].max())),
        )
        - ROBOT_RADIUS
    )
    now = min(x, 6.0 - x, y, 4.0 - y) - ROBOT_RADIUS
    assert speed == 0.0 or gap >= min(SQUEEZE, now) - 1e-6


def test_steer_passes_a_narrow_door_off_its_centre_line(make_box_map, make_square) -> None:
    # a wall across the room at x 3.0-3.2 with a door 0.9 m wide (y 1.55-2.45); the robot
    # 0.15 m off the door's centre line, driving straight at it: straight on passes 0.05 m
    # from the jamb (the margin, not kept by the laser's noise-free sampling); steered, it
    # gets through without touching
    room = make_box_map(
        make_square("south", 3.0, 0.0, 3.2, 1.55), make_square("north", 3.0, 2.45, 3.2, 4.0)
    )
    from tsrrlca.traces.demonstrator import arc_points

    pose = Pose(2.0, 1.85, 0.0)
    jambs = np.array([(3.0, 1.55), (3.2, 1.55), (3.0, 2.45), (3.2, 2.45)])
    for _ in range(12):
        speed, turn = steer(read_scan(pose, room.segments), 0.5, 0.0, 0.5)
        points = arc_points(pose, speed, turn, 0.5)
        gap = np.hypot(*(points[:, None, :] - jambs[None, :, :]).transpose(2, 0, 1)).min()
        assert gap - ROBOT_RADIUS >= SQUEEZE - 1e-6
        x, y = points[-1]
        pose = Pose(float(x), float(y), pose.theta + turn)
    assert pose.x > 3.5  # through the door


def test_steer_squeezes_into_a_door_rather_than_turning_away(make_box_map, make_square) -> None:
    # in front of the same door, 0.05 m from the south jamb's line and 0.2 m off the centre
    # line: no arc keeps the margin, one keeps the squeeze gap and moves into the door
    room = make_box_map(
        make_square("south", 3.0, 0.0, 3.2, 1.55), make_square("north", 3.0, 2.45, 3.2, 4.0)
    )
    from tsrrlca.traces.demonstrator import arc_points

    pose = Pose(2.85, 1.80, 0.0)
    speed, turn = steer(read_scan(pose, room.segments), 0.5, 0.0, 0.5)
    assert speed > 0.0 and turn > 0.0  # forward, towards the door's centre line
    points = arc_points(pose, speed, turn, 0.5)
    jambs = np.array([(3.0, 1.55), (3.2, 1.55), (3.0, 2.45), (3.2, 2.45)])
    gap = np.hypot(*(points[:, None, :] - jambs[None, :, :]).transpose(2, 0, 1)).min()
    assert SQUEEZE - 1e-6 <= gap - ROBOT_RADIUS < MARGIN


def test_the_learners_world_executes_through_the_layer_when_asked(box_map) -> None:
    from tsrrlca.learning.episodes import Task, TaskWorld
    from tsrrlca.relational.rstate import RActionKey

    def moved(safety: str) -> float:
        env = TaskWorld(box_map, np.random.default_rng(0), safety=safety)
        start = Pose(6.0 - ROBOT_RADIUS - 0.15, 2.0, 0.0)
        env.reset(Task("navigate", start, goal=(1.0, 2.0)))
        env.scan_now = read_scan(start, box_map.segments)
        env.execute(RActionKey("front", "nil"))
        return env.pose.x - start.x

    assert moved(safety="slow") == pytest.approx(0.0625, abs=0.01)  # 0.125 m/s for 0.5 s
    assert moved(safety="off") > 0.1  # into the wall as far as the physics lets it


def _steer_by_every_candidate(scan, speed: float, turn: float, dt: float) -> tuple[float, float]:
    """The steering layer's rule written out over all its candidates at once (module
    docstring of tsrrlca.traces.safety): the least costly clear command, the first of a tie."""
    from tsrrlca.traces import safety

    clearance = ROBOT_RADIUS + safety.MARGIN
    points = safety.obstacle_points(scan, reach=speed * dt + clearance + 0.5)
    if speed <= 0.0 or len(points) == 0:
        return speed, turn
    now = float(np.hypot(points[:, 0], points[:, 1]).min())
    steps = int(2 * safety.MAX_TURN / safety.TURN_STEP) + 1
    offsets = safety.TURN_STEP * np.concatenate([np.arange(1, steps), -np.arange(1, steps)])
    turns = turn + np.concatenate([[0.0], offsets])
    turns = turns[np.abs(turns) <= safety.MAX_TURN + 1e-9]
    shares = np.repeat(safety.SPEED_SHARES, len(turns))
    turns = np.tile(turns, len(safety.SPEED_SHARES))
    lowest = np.array(
        [
            min(
                np.hypot(*(p - q))
                for p in arc_points(Pose(0, 0, 0), speed * a, t, dt)
                for q in points
            )
            for a, t in zip(shares, turns, strict=True)
        ]
    )
    cost = np.abs(turns - turn) / safety.TURN_STEP + safety.SPEED_COST * (1.0 - shares)
    if (lowest[0] >= clearance) or (now < clearance and lowest[0] > now + 1e-3):
        return speed, turn
    for needed in (clearance, min(clearance, ROBOT_RADIUS + safety.SQUEEZE)):
        clear = (lowest >= needed) | ((now < needed) & (lowest > now + 1e-3))
        if clear.any():
            best = int(np.argmin(np.where(clear, cost, np.inf)))
            return float(speed * shares[best]), float(turns[best])
    return steer(scan, speed, turn, dt)  # on the spot: the rule the other tests pin


@pytest.mark.parametrize("seed", range(4))
def test_steer_takes_the_least_costly_clear_command_of_all_its_candidates(box_map, seed) -> None:
    """Near the walls of the box, the layer's answer is that of measuring every candidate arc
    and taking the least costly clear one (it measures them lazily, in order of cost)."""
    rng = np.random.default_rng(seed)
    checked = 0
    while checked < 15:
        pose = Pose(rng.uniform(0.3, 5.7), rng.uniform(0.3, 3.7), rng.uniform(-math.pi, math.pi))
        scan = read_scan(pose, box_map.segments)
        speed, turn = float(rng.uniform(0.05, 0.6)), float(rng.uniform(-1.5, 1.5))
        if steer(scan, speed, turn, 0.5) == (speed, turn):
            continue  # clear already: nothing searched
        assert steer(scan, speed, turn, 0.5) == pytest.approx(
            _steer_by_every_candidate(scan, speed, turn, 0.5), abs=1e-12
        )
        checked += 1
