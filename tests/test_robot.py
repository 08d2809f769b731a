"""The simulated robot and its world, against hand-computed motion, contacts and paths."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from pytest import approx

from tsrrlca.sim.geometry import Pose, wrap_angle
from tsrrlca.sim.sensors import LaserConfig, SonarConfig
from tsrrlca.sim.target import ScriptedPath, random_path
from tsrrlca.sim.world import ContactKind, SimConfig, World

NOISELESS = SimConfig(laser=LaserConfig(noise_std=0.0), sonar=SonarConfig(noise_std=0.0))
# Where the centre stops against a wall: robot radius + wall half thickness from its line.
STOP = 0.25 + 0.02
# How far the disc may overlap a wall's surface: the solver's slop and one substep's overshoot.
OVERLAP = 0.003


def world_at(map, pose, rng, config=NOISELESS, **target):
    world = World(map, rng=rng, config=config)
    world.reset(pose, **target)
    return world


# ------------------------------------------------------------------------------------- motion
def test_four_steps_at_half_a_metre_per_second_drive_one_metre(box_map, rng):
    # 0.5 m/s for a 0.5 s control period is 0.25 m per step: four steps are 1 m.
    world = world_at(box_map, Pose(1.0, 2.0, 0.0), rng)
    for k in range(1, 5):
        result = world.step(0.5, 0.0)
        assert (result.pose.x, result.pose.y, result.pose.theta) == approx(
            (1.0 + 0.25 * k, 2.0, 0.0), abs=1e-9
        )
        assert result.odometry.speed == approx(0.5, abs=1e-9)
        assert result.odometry.turn == 0.0
        assert not result.hit
        assert result.time == approx(0.5 * k)
    assert world.time == approx(2.0)


@pytest.mark.parametrize("heading", [math.pi / 2, math.pi, -3 * math.pi / 4, 0.3])
def test_one_metre_along_any_heading(box_map, rng, heading):
    world = world_at(box_map, Pose(3.0, 2.0, heading), rng)
    for _ in range(4):
        world.step(0.5, 0.0)
    expected = (3.0 + math.cos(heading), 2.0 + math.sin(heading))
    assert (world.pose.x, world.pose.y) == approx(expected, abs=1e-9)
    assert wrap_angle(world.pose.theta - heading) == approx(0.0, abs=1e-12)


def test_reversing_drives_backwards(box_map, rng):
    world = world_at(box_map, Pose(3.0, 2.0, 0.0), rng)
    result = world.step(-0.5, 0.0)
    assert (result.pose.x, result.pose.y) == approx((2.75, 2.0), abs=1e-9)
    assert result.odometry.speed == approx(-0.5, abs=1e-9)


def test_turning_90_degrees_in_place(box_map, rng):
    world = world_at(box_map, Pose(3.0, 2.0, 0.0), rng)
    result = world.step(0.0, math.pi / 2)
    assert result.pose.theta == approx(math.pi / 2, abs=1e-9)
    assert (result.pose.x, result.pose.y) == approx((3.0, 2.0), abs=1e-12)
    assert result.odometry.turn == approx(math.pi / 2, abs=1e-9)
    assert result.odometry.speed == approx(0.0, abs=1e-12)
    # The turn ends with the step: a following straight step turns by exactly nothing.
    after = world.step(0.5, 0.0)
    assert after.odometry.turn == approx(0.0, abs=1e-12)
    assert (after.pose.x, after.pose.y) == approx((3.0, 2.25), abs=1e-9)


def test_a_turn_while_driving_follows_the_unicycle_arc(box_map, rng):
    # v = 0.5 m/s, omega = (pi/2) / 0.5 s = pi rad/s: radius v/omega = 0.5/pi. A quarter circle
    # to the left from heading +x ends one radius ahead and one radius to the left.
    world = world_at(box_map, Pose(3.0, 2.0, 0.0), rng)
    result = world.step(0.5, math.pi / 2)
    radius = 0.5 / math.pi
    assert (result.pose.x, result.pose.y) == approx((3.0 + radius, 2.0 + radius), abs=1e-5)
    assert result.pose.theta == approx(math.pi / 2, abs=1e-9)
    assert result.odometry.speed == approx(0.5, abs=1e-9)
    assert result.odometry.turn == approx(math.pi / 2, abs=1e-9)


def test_commands_are_clipped_to_the_limits(box_map, rng):
    world = world_at(box_map, Pose(3.0, 2.0, 0.0), rng)
    result = world.step(5.0, -4.0)
    max_turn = math.radians(300.0) * 0.5  # 150 deg in one 0.5 s step
    assert result.command == approx((0.7, -max_turn))
    assert result.odometry.speed == approx(0.7, abs=1e-9)
    assert result.odometry.turn == approx(-max_turn, abs=1e-9)
    assert world.step(-3.0, 0.0).command == approx((-0.7, 0.0))


def test_non_finite_commands_are_refused(box_map, rng):
    world = world_at(box_map, Pose(3.0, 2.0, 0.0), rng)
    with pytest.raises(ValueError, match="finite"):
        world.step(math.nan, 0.0)


def test_step_before_reset_is_refused(box_map, rng):
    with pytest.raises(RuntimeError, match="reset"):
        World(box_map, rng=rng).step(0.5, 0.0)


# ------------------------------------------------------------------------------------- contacts
def test_full_speed_into_a_wall_is_a_hit_and_never_passes_it(box_map, rng):
    # From x = 4.5 at 0.35 m a step the centre reaches the wall's stop (6 - 0.27) in step 4.
    world = world_at(box_map, Pose(4.5, 2.0, 0.0), rng)
    hits = []
    for _ in range(10):
        result = world.step(0.7, 0.0)
        assert result.pose.x <= 6.0 - STOP + OVERLAP
        hits.append(result.hit)
    assert hits == [False, False, False] + [True] * 7
    assert result.pose.x == approx(6.0 - STOP, abs=OVERLAP)
    (contact,) = result.contacts
    assert contact.kind is ContactKind.WALL
    assert contact.name == "wall 1"  # the second row of the map's walls: x = 6
    assert contact.point[0] == approx(6.0 - 0.02, abs=OVERLAP)


def test_diagonal_into_a_corner_at_full_speed(box_map, rng):
    world = world_at(box_map, Pose(5.0, 3.0, math.pi / 4), rng)
    for _ in range(10):
        result = world.step(0.7, 0.0)
        assert result.pose.x <= 6.0 - STOP + OVERLAP
        assert result.pose.y <= 4.0 - STOP + OVERLAP
    assert result.hit
    assert {c.name for c in result.contacts} <= {"wall 1", "wall 2"}


def test_walls_hold_with_the_fewest_substeps_allowed(box_map, rng):
    # 18 substeps: 0.0194 m per substep at full speed, just under the walls' half thickness, so
    # the disc never reaches the wall's centre line (the line the sensors see).
    coarse = SimConfig(substeps=18)
    world = world_at(box_map, Pose(4.5, 2.0, 0.0), rng, config=coarse)
    for _ in range(10):
        assert world.step(0.7, 0.0).pose.x + 0.25 < 6.0


def test_too_few_substeps_are_refused():
    with pytest.raises(ValueError, match="substep"):
        SimConfig(substeps=17)


def test_backing_away_after_a_hit_is_not_a_hit(box_map, rng):
    world = world_at(box_map, Pose(5.5, 2.0, 0.0), rng)
    assert world.step(0.7, 0.0).hit
    result = world.step(-0.5, 0.0)
    assert not result.hit
    assert result.pose.x < 6.0 - STOP - 0.2


def test_standing_or_turning_against_a_wall_is_not_a_hit(box_map, rng):
    world = world_at(box_map, Pose(5.5, 2.0, 0.0), rng)
    assert world.step(0.7, 0.0).hit
    assert not world.step(0.0, 0.0).hit  # the drive stops pushing with the new command
    assert not world.step(0.0, math.pi / 2).hit
    assert world.pose.x == approx(6.0 - STOP, abs=OVERLAP)
    world.step(0.0, -math.pi / 2)
    assert world.step(0.7, 0.0).hit  # pushing again


def test_sliding_along_a_wall_keeps_out_of_it(box_map, rng):
    # Heading 30 deg into the top wall: blocked across it, the robot slides along it.
    world = world_at(box_map, Pose(2.0, 3.5, math.radians(30.0)), rng)
    for _ in range(4):
        result = world.step(0.5, 0.0)
        assert result.pose.y <= 4.0 - STOP + OVERLAP
    assert result.hit
    assert result.pose.x > 2.5


def test_hitting_an_obstacle_names_it(make_box_map, make_square, rng):
    table = make_square("table", 3.0, 3.0, 3.5, 3.5)
    world = world_at(make_box_map(table), Pose(3.25, 2.0, math.pi / 2), rng)
    results = [world.step(0.7, 0.0) for _ in range(4)]
    assert [r.hit for r in results] == [False, False, True, True]
    assert results[-1].contacts[0].kind is ContactKind.OBSTACLE
    assert results[-1].contacts[0].name == "table"
    assert results[-1].pose.y == approx(3.0 - STOP, abs=OVERLAP)


def test_driving_into_the_target_is_a_hit(box_map, rng):
    world = world_at(box_map, Pose(2.0, 2.0, 0.0), rng, target_path=np.array([[3.5, 2.0]]))
    results = [world.step(0.7, 0.0) for _ in range(4)]
    assert results[-1].hit
    assert results[-1].contacts[0].kind is ContactKind.TARGET
    # The target is a fixed disc of 0.25 m: the robot stops with the discs touching.
    assert results[-1].pose.x == approx(3.5 - 0.5, abs=OVERLAP)
    assert world.target_pose.x == approx(3.5)


# ------------------------------------------------------------------------------------- target
def test_the_target_follows_its_path_at_its_speed(box_map, rng):
    path = np.array([[1.0, 1.0], [4.0, 1.0], [4.0, 3.0]])  # 3 m then 2 m, at 0.5 m/s
    world = world_at(box_map, Pose(1.0, 3.3, 0.0), rng, target_path=path, target_speed=0.5)
    truth = {8: (3.0, 1.0, 0.0), 14: (4.0, 1.5, math.pi / 2), 30: (4.0, 3.0, math.pi / 2)}
    for k in range(1, 31):
        world.step(0.0, 0.0)
        if k in truth:
            target = world.target_pose
            assert (target.x, target.y, target.theta) == approx(truth[k], abs=1e-9)
    assert world.target_finished


def test_the_target_is_seen_by_the_laser(box_map, rng):
    path = np.array([[1.0, 1.0], [4.0, 1.0], [4.0, 3.0]])
    world = world_at(box_map, Pose(1.0, 3.0, 0.0), rng, target_path=path, target_speed=0.5)
    for _ in range(8):
        world.step(0.0, 0.0)
    # The target is at (3, 1): 2 sqrt(2) m away at -45 deg, beam 45 of 181 (1 deg apart).
    scan = world.scan()
    assert scan.laser_angles[45] == approx(-math.pi / 4)
    assert scan.laser_ranges[45] == approx(2.0 * math.sqrt(2.0) - 0.25, abs=1e-9)
    # Beam 35 (-55 deg) passes 2 sqrt(2) sin(10 deg) = 0.49 m from its centre: it meets the
    # bottom wall, 3 m below, 3 / sin(55 deg) m away.
    assert scan.laser_ranges[35] == approx(3.0 / math.sin(math.radians(55.0)), abs=1e-9)


def test_the_target_is_seen_by_the_back_sonars(box_map, rng):
    world = world_at(box_map, Pose(5.0, 2.0, 0.0), rng, target_path=np.array([[3.5, 2.0]]))
    scan = world.scan()
    # The 170 deg sonars' rays nearest the target are at +-177.5 deg: 1.5 sin(2.5 deg) off its
    # centre, they meet the 0.25 m disc 1.5 cos(2.5 deg) - sqrt(0.25^2 - off^2) m away.
    off = 1.5 * math.sin(math.radians(2.5))
    echo = 1.5 * math.cos(math.radians(2.5)) - math.sqrt(0.25**2 - off**2)
    by_angle = dict(zip(np.round(np.degrees(scan.sonar_angles)), scan.sonar_ranges, strict=True))
    assert by_angle[-170.0] == approx(echo, abs=1e-9)
    assert by_angle[170.0] == approx(echo, abs=1e-9)
    # The 150 deg sonars' rays pass 1.5 sin(22.5 deg) = 0.57 m or more from its centre: they see
    # the walls, nearest along the rays at +-142.5 deg, the wall 2 m to the side.
    assert by_angle[-150.0] == approx(2.0 / math.sin(math.radians(37.5)), abs=1e-9)
    assert by_angle[150.0] == approx(2.0 / math.sin(math.radians(37.5)), abs=1e-9)


def test_the_target_waits_while_the_robot_is_in_its_way(box_map, rng):
    path = np.array([[1.0, 2.0], [5.0, 2.0]])
    world = world_at(box_map, Pose(3.0, 2.0, math.pi / 2), rng, target_path=path, target_speed=0.5)
    for _ in range(12):
        assert not world.step(0.0, 0.0).hit
    assert world.target_pose.x == approx(3.0 - 0.5 - 0.05, abs=0.01)
    for _ in range(6):  # out of the way: 1.5 m up
        world.step(0.5, 0.0)
    for _ in range(12):
        world.step(0.0, 0.0)
    assert (world.target_pose.x, world.target_pose.y) == approx((5.0, 2.0))


def test_scripted_path_arc_length():
    path = ScriptedPath(np.array([[0.0, 0.0], [3.0, 4.0], [3.0, 6.0]]), speed=1.0)
    assert path.length == approx(7.0)
    middle = path.pose_at(2.5)
    assert (middle.x, middle.y, middle.theta) == approx((1.5, 2.0, math.atan2(4.0, 3.0)))
    end = path.pose_at(100.0)
    assert (end.x, end.y, end.theta) == approx((3.0, 6.0, math.pi / 2))


def test_random_paths_keep_clear_of_walls(make_box_map, make_square, rng):
    world_map = make_box_map(make_square("table", 2.5, 1.5, 3.5, 2.5))
    for _ in range(5):
        path = random_path(world_map, rng, (1.0, 1.0), clearance=0.4)
        assert 2 <= len(path) <= 5
        samples = np.concatenate([np.linspace(a, b, 50) for a, b in itertools.pairwise(path)])
        assert world_map.clearance(samples).min() >= 0.4 - 1e-9
        assert not world_map.obstacles[0].contains(samples).any()


# ------------------------------------------------------------------------------------- reset
def test_reset_refuses_a_pose_in_a_wall(box_map, rng):
    world = World(box_map, rng=rng)
    with pytest.raises(ValueError, match="not free"):
        world.reset(Pose(0.1, 2.0, 0.0))


def test_reset_refuses_a_target_path_through_a_wall(box_map, rng):
    world = World(box_map, rng=rng)
    with pytest.raises(ValueError, match="target_path"):
        world.reset(Pose(3.0, 2.0, 0.0), target_path=np.array([[1.0, 1.0], [7.0, 1.0]]))


def test_reset_refuses_a_target_faster_than_a_robot(box_map, rng):
    world = World(box_map, rng=rng)
    with pytest.raises(ValueError, match="target_speed"):
        world.reset(Pose(3.0, 2.0, 0.0), target_path=np.array([[1.0, 1.0]]), target_speed=0.9)


def test_reset_starts_over(box_map, rng):
    world = world_at(box_map, Pose(3.0, 2.0, 0.0), rng)
    world.step(0.5, 1.0)
    world.reset(Pose(1.0, 1.0, 0.5))
    assert world.time == 0.0
    assert (world.pose.x, world.pose.y, world.pose.theta) == approx((1.0, 1.0, 0.5))
    assert world.step(0.0, 0.0).pose.x == approx(1.0)


# ------------------------------------------------------------------------------------- determinism
def rollout(world_map, seed):
    world = World(world_map, rng=np.random.default_rng(seed))
    world.reset(Pose(1.0, 1.0, 0.3), target_path=np.array([[4.0, 3.0], [5.0, 1.0]]))
    commands = np.random.default_rng(99).uniform([0.2, -1.0], [0.7, 1.0], size=(40, 2))
    out = []
    for speed, turn in commands:
        result = world.step(speed, turn)
        scan = world.scan()
        out.append((result, scan.laser_ranges, scan.sonar_ranges, world.target_pose))
    return out


def test_two_rollouts_with_the_same_seed_are_identical(box_map):
    first, second = rollout(box_map, 5), rollout(box_map, 5)
    for (r1, l1, s1, t1), (r2, l2, s2, t2) in zip(first, second, strict=True):
        assert r1 == r2
        assert t1 == t2
        assert np.array_equal(l1, l2) and np.array_equal(s1, s2)
    assert any(r.hit for r, *_ in first)  # the rollout does exercise contacts


def test_another_seed_changes_the_noise_only(box_map):
    first, other = rollout(box_map, 5), rollout(box_map, 6)
    assert [r.pose for r, *_ in first] == [r.pose for r, *_ in other]
    assert not np.array_equal(first[0][1], other[0][1])
