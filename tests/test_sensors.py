"""Laser, sonars and the ray geometry under them, against distances worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pytest import approx

from tsrrlca.sim.geometry import (
    Pose,
    cast_rays,
    point_segment_distances,
    segment_clearance,
)
from tsrrlca.sim.maps import Map
from tsrrlca.sim.sensors import LaserConfig, SonarConfig, read_scan
from tsrrlca.sim.world import SimConfig, World

NOISELESS_LASER = LaserConfig(noise_std=0.0)
NOISELESS_SONAR = SonarConfig(noise_std=0.0)


def noiseless_scan(world_map: Map, pose: Pose, circles=None):
    return read_scan(pose, world_map.segments, circles, NOISELESS_LASER, NOISELESS_SONAR)


def sonar_by_angle(scan) -> dict[float, float]:
    """Sonar ranges keyed by their axis in whole degrees."""
    degrees = np.round(np.degrees(scan.sonar_angles))
    return dict(zip(degrees.tolist(), scan.sonar_ranges.tolist(), strict=True))


# ------------------------------------------------------------------------------------- laser
def test_laser_beams_span_the_front_half_plane_one_degree_apart():
    angles = LaserConfig().angles
    assert len(angles) == 181
    assert np.degrees(angles[[0, 45, 90, 135, 180]]) == approx([-90, -45, 0, 45, 90])


def test_laser_ranges_in_the_box(box_map):
    # At (2, 1) heading +x: 1 m to the bottom wall, 4 m to the right one, 3 m to the top one.
    scan = noiseless_scan(box_map, Pose(2.0, 1.0, 0.0))
    truth = {
        0: 1.0,  # -90 deg: straight down
        45: math.sqrt(2.0),  # -45 deg: meets y = 0 at x = 3
        90: 4.0,  # ahead: x = 6
        135: 3.0 * math.sqrt(2.0),  # +45 deg: meets y = 4 at x = 5
        180: 3.0,  # +90 deg: straight up
        # +30 deg: meets x = 6 at y = 1 + 4 tan(30 deg) = 3.31 < 4.
        120: 4.0 / math.cos(math.radians(30.0)),
    }
    for beam, distance in truth.items():
        assert scan.laser_ranges[beam] == approx(distance, abs=1e-12), beam


def test_laser_turns_with_the_robot(box_map):
    # Heading +y at (2, 1): ahead is the top wall (3 m), right is x = 6 (4 m), left is x = 0.
    scan = noiseless_scan(box_map, Pose(2.0, 1.0, math.pi / 2))
    assert scan.laser_ranges[[0, 90, 180]] == approx([4.0, 3.0, 2.0], abs=1e-12)


def test_world_scan_matches_the_sensor_model(box_map, rng):
    config = SimConfig(laser=NOISELESS_LASER, sonar=NOISELESS_SONAR)
    world = World(box_map, rng=rng, config=config)
    world.reset(Pose(2.0, 1.0, 0.0))
    scan = world.scan()
    assert scan.laser_ranges[[0, 90, 180]] == approx([1.0, 4.0, 3.0], abs=1e-12)


def test_beams_that_meet_nothing_read_the_maximum_range(rng):
    hall = Map("hall", 30.0, 30.0, np.array([[0, 0, 30, 0], [30, 0, 30, 30], [30, 30, 0, 30]]))
    # At (2, 15) facing the open side x = 0; the right wall x = 30 is 28 m behind.
    scan = read_scan(Pose(2.0, 15.0, math.pi), hall.segments, rng=rng)
    ahead = scan.laser_ranges[60:121]  # within 30 deg of ahead: out through the open side
    assert (ahead == 8.0).all()
    assert scan.laser_ranges[0] == 8.0  # right, i.e. +y: 15 m to the top wall
    assert scan.sonar_ranges.tolist() == [6.0, 6.0, 6.0, 6.0]


def test_range_noise_has_the_configured_spread(box_map, rng):
    pose = Pose(2.0, 1.0, 0.3)
    truth = noiseless_scan(box_map, pose).laser_ranges
    residuals = np.concatenate(
        [read_scan(pose, box_map.segments, rng=rng).laser_ranges - truth for _ in range(40)]
    )
    assert abs(residuals.mean()) < 0.002
    assert residuals.std() == approx(0.01, rel=0.1)


def test_noise_never_leaves_the_sensor_range(rng):
    # The robot against a wall: true ranges near 0 must not read negative.
    corner = Map("corner", 4.0, 4.0, np.array([[0, 0, 4, 0], [0, 0, 0, 4]]))
    laser = LaserConfig(noise_std=0.5)
    for _ in range(20):
        scan = read_scan(Pose(0.001, 0.001, 0.0), corner.segments, laser=laser, rng=rng)
        assert (scan.laser_ranges >= 0.0).all() and (scan.laser_ranges <= 8.0).all()


# ------------------------------------------------------------------------------------- sonars
def test_sonar_cones_nearest_echo_in_the_box(box_map):
    # At (3, 2) heading +x, behind the robot x = 0 is 3 m and the side walls 2 m away. The
    # 170 deg cones (162.5..177.5 deg) are nearest along their ray at 177.5 deg, the 150 deg
    # cones (142.5..157.5 deg) along the ray at 157.5 deg: 3 / cos(22.5 deg) < 2 / sin(37.5 deg).
    sonar = sonar_by_angle(noiseless_scan(box_map, Pose(3.0, 2.0, 0.0)))
    assert sonar[-170.0] == approx(3.0 / math.cos(math.radians(2.5)), abs=1e-12)
    assert sonar[170.0] == approx(3.0 / math.cos(math.radians(2.5)), abs=1e-12)
    assert sonar[-150.0] == approx(3.0 / math.cos(math.radians(22.5)), abs=1e-12)
    assert sonar[150.0] == approx(3.0 / math.cos(math.radians(22.5)), abs=1e-12)


def test_an_obstacle_behind_left_is_seen_by_the_left_back_sonars_only(
    box_map, make_box_map, make_square
):
    # The box 1.6..2.2 x 2.2..2.8 lies 135..172 deg from the robot at (3, 2) heading +x: inside
    # the +150 and +170 cones, far from the -150 and -170 ones and behind the laser.
    crate = make_square("crate", 1.6, 2.2, 2.2, 2.8)
    pose = Pose(3.0, 2.0, 0.0)
    empty = noiseless_scan(box_map, pose)
    scan = noiseless_scan(make_box_map(crate), pose)
    sonar, before = sonar_by_angle(scan), sonar_by_angle(empty)
    nearest = math.hypot(3.0 - 2.2, 2.0 - 2.2)  # its corner (2.2, 2.2)
    for angle in (150.0, 170.0):
        assert nearest <= sonar[angle] <= 1.2 < before[angle]
    for angle in (-150.0, -170.0):
        assert sonar[angle] == before[angle]
    assert np.array_equal(scan.laser_ranges, empty.laser_ranges)


def test_the_170_degree_sonar_meets_the_crate_face_by_hand(make_box_map, make_square):
    # The cone's 7 rays are 2.5 deg apart, 162.5..177.5 deg. The crate's right face x = 2.2 is
    # 0.8 m behind the robot at (3, 2); a ray at 180 - a deg meets it after 0.8 / cos(a) at
    # height 2 + 0.8 tan(a), on the face (y >= 2.2) for a >= 14.04 deg: the rays at 162.5 and
    # 165 deg. The others pass under it to the bottom face y = 2.2, after 0.2 / sin(a) >= 0.92 m.
    # The nearest echo is the 165 deg ray's.
    crate = make_square("crate", 1.6, 2.2, 2.2, 2.8)
    scan = noiseless_scan(make_box_map(crate), Pose(3.0, 2.0, 0.0))
    assert sonar_by_angle(scan)[170.0] == approx(0.8 / math.cos(math.radians(15.0)), abs=1e-12)


# ------------------------------------------------------------------------------------- geometry
def test_rays_meet_discs_at_their_rim():
    disc = np.array([[3.0, 0.0, 0.5]])
    ranges = cast_rays((0.0, 0.0), np.array([0.0, math.pi]), 8.0, np.empty((0, 4)), disc)
    assert ranges.tolist() == approx([2.5, 8.0])
    inside = cast_rays((3.0, 0.1), np.array([0.0]), 8.0, np.empty((0, 4)), disc)
    assert inside.tolist() == [0.0]


def test_point_segment_distances_by_hand():
    segments = np.array([[0.0, 0.0, 2.0, 0.0], [5.0, 5.0, 5.0, 5.0]])
    points = np.array([[1.0, 1.0], [3.0, 0.0], [5.0, 8.0]])
    expected = [[1.0, math.hypot(4.0, 4.0)], [1.0, math.hypot(2.0, 5.0)], [math.hypot(3, 8), 3.0]]
    assert point_segment_distances(points, segments) == approx(np.array(expected))


@pytest.mark.parametrize(
    ("start", "end", "expected"),
    [
        ((0.0, 1.0), (4.0, 1.0), 1.0),  # parallel to the wall y = 0, 1 m above it
        ((1.0, -1.0), (1.0, 1.0), 0.0),  # crosses it
        ((3.0, 0.5), (5.0, 0.5), math.hypot(1.0, 0.5)),  # beyond its end at (2, 0)
    ],
)
def test_segment_clearance_by_hand(start, end, expected):
    wall = np.array([[0.0, 0.0, 2.0, 0.0]])
    assert segment_clearance(start, end, wall) == approx(expected)


def test_segment_clearance_without_segments_is_infinite():
    assert segment_clearance((0.0, 0.0), (1.0, 1.0), np.empty((0, 4))) == math.inf
