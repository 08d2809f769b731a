"""The demonstrator as an automatic teacher: the command it would give now, for a given state."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tsrrlca import MAPS_DIR
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.mapfile import load_map
from tsrrlca.sim.maps import Map
from tsrrlca.sim.world import World
from tsrrlca.traces.demonstrator import (
    FOLLOW_STOP_DISTANCE,
    GOAL_REACHED_DISTANCE,
    Demonstrator,
    HumanStyle,
    TaskState,
    teacher_command,
)
from tsrrlca.traces.planner import PlanningError


@pytest.fixture(scope="module")
def map1() -> Map:
    return load_map(MAPS_DIR / "map1.yaml")


@pytest.fixture(scope="module")
def teacher(map1: Map) -> Demonstrator:
    return Demonstrator(map1)


EAST_END = (14.2, 4.5)  # the east end of Map 1's east-west corridor


def test_facing_the_goal_down_a_corridor_drives_straight(teacher: Demonstrator) -> None:
    state = TaskState(Pose(1.0, 4.5, 0.0), "navigate", goal=EAST_END, speed=0.5)
    command = teacher.command_for(state)
    assert command.speed == pytest.approx(HumanStyle.nominal().cruise_speed, abs=0.01)
    assert abs(command.turn) < math.radians(3.0)


def test_goal_behind_on_the_right_turns_right_on_the_spot(teacher: Demonstrator) -> None:
    # Heading +y (north) with the goal due east: 90 deg to the right, beyond the 60 deg at
    # which the nominal person stops and turns.
    command = teacher.command_for(TaskState(Pose(1.0, 4.5, math.pi / 2), "navigate", EAST_END))
    assert command.speed == 0.0
    assert command.turn < -math.radians(30.0)
    mirrored = teacher.command_for(TaskState(Pose(1.0, 4.5, -math.pi / 2), "navigate", EAST_END))
    assert mirrored.speed == 0.0 and mirrored.turn == pytest.approx(-command.turn)


def test_at_the_goal_it_stops(teacher: Demonstrator) -> None:
    command = teacher.command_for(TaskState(Pose(14.1, 4.5, 0.3), "navigate", EAST_END, speed=0.2))
    assert command.speed == 0.0 and command.turn == 0.0


def test_speed_changes_smoothly_from_the_current_speed(teacher: Demonstrator) -> None:
    nominal = HumanStyle.nominal()
    command = teacher.command_for(TaskState(Pose(1.0, 4.5, 0.0), "navigate", EAST_END, speed=0.0))
    assert command.speed == pytest.approx(nominal.accel * 0.5)


def test_teacher_drives_a_whole_task_without_touching_anything(map1: Map) -> None:
    """Asked at every step, the teacher alone takes the robot from the lab to office 2."""
    teacher = Demonstrator(map1)
    goal = map1.goals["office_2"]
    world = World(map1, rng=np.random.default_rng(0))
    world.reset(map1.starts["lab"])
    speed = 0.0
    for _ in range(200):
        pose = world.pose
        if math.hypot(goal[0] - pose.x, goal[1] - pose.y) <= GOAL_REACHED_DISTANCE:
            break
        command = teacher_command(map1, TaskState(pose, "navigate", goal, speed=speed), teacher)
        result = world.step(command.speed, command.turn)
        assert not result.hit, pose
        speed = result.odometry.speed
    final = world.pose
    assert math.hypot(goal[0] - final.x, goal[1] - final.y) <= GOAL_REACHED_DISTANCE


def test_following_teacher_keeps_its_distance(teacher: Demonstrator) -> None:
    robot = Pose(3.0, 4.5, 0.0)

    def ask(gap: float, speed: float = 0.3) -> float:
        target = Pose(robot.x + gap, robot.y, 0.0)
        state = TaskState(robot, "follow", target_pose=target, speed=speed, target_speed=0.3)
        return teacher.command_for(state).speed

    assert ask(FOLLOW_STOP_DISTANCE - 0.1) == 0.0
    preferred = ask(HumanStyle.nominal().follow_gap)
    assert preferred == pytest.approx(0.3, abs=0.02)  # as fast as the target
    assert ask(3.0, speed=0.5) > preferred


def test_following_teacher_steers_towards_a_target_round_the_corner(
    teacher: Demonstrator,
) -> None:
    # In the crossing facing east, the target 1.5 m up the north corridor: turn left.
    state = TaskState(Pose(9.9, 4.5, 0.0), "follow", target_pose=Pose(9.9, 6.0, math.pi / 2))
    assert teacher.command_for(state).turn > math.radians(20.0)


def test_bad_questions_are_refused(teacher: Demonstrator) -> None:
    with pytest.raises(ValueError, match="goal"):
        teacher.command_for(TaskState(Pose(1.0, 4.5, 0.0), "navigate"))
    with pytest.raises(ValueError, match="target_pose"):
        teacher.command_for(TaskState(Pose(1.0, 4.5, 0.0), "follow"))
    with pytest.raises(ValueError, match="task"):
        teacher.command_for(TaskState(Pose(1.0, 4.5, 0.0), "dance", goal=EAST_END))


def test_goal_inside_an_obstacle_snaps_to_free_space_but_outside_the_map_fails(
    map1: Map,
) -> None:
    teacher = Demonstrator(map1)
    # The lab bench covers x 1.5-3.5, y 1.0-1.8: a goal on it is planned to the nearest free cell.
    command = teacher.command_for(TaskState(Pose(1.0, 4.5, -math.pi / 2), "navigate", (2.5, 1.4)))
    assert math.isfinite(command.speed)
    empty = Map(name="empty", width=2.0, height=2.0, walls=np.zeros((0, 4)))
    with pytest.raises(PlanningError, match="no free space"):
        Demonstrator(empty).command_for(TaskState(Pose(1.0, 1.0, 0.0), "navigate", (1.5, 1.5)))
