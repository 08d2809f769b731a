"""Landmarks against hand-computed geometry: a room with a door, its walls and corners.

The scene (metres, map frame): the robot at the origin facing +x. A room x -1..3, y -3..3 whose
front wall x = 3 has a door between the jambs (3, -0.5) and (3, 0.4); behind it a second room
reaching x = 7. The laser beams are at whole degrees, so the edges the laser sees are the beams
just outside the door: -10 deg (y = 3 tan(-10 deg) = -0.529) and +8 deg (y = 0.422).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tsrrlca.perception import (
    corners,
    discontinuities,
    find_doors,
    laser_readings,
    obstacles,
    walls,
)
from tsrrlca.perception.corners import find_corner_points
from tsrrlca.perception.walls import find_wall_segments
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.sensors import LaserConfig, Scan, read_scan
from tsrrlca.vocabulary import Landmark, LandmarkKind

ROOM_WALLS = np.array(
    [
        [-1.0, -3.0, 3.0, -3.0],  # right wall (y = -3)
        [-1.0, 3.0, 3.0, 3.0],  # left wall (y = 3)
        [-1.0, -3.0, -1.0, 3.0],  # back wall
        [3.0, -3.0, 3.0, -0.5],  # front wall, right of the door
        [3.0, 0.4, 3.0, 3.0],  # front wall, left of the door
        [3.0, -3.0, 7.0, -3.0],  # the second room
        [3.0, 3.0, 7.0, 3.0],
        [7.0, -3.0, 7.0, 3.0],
    ]
)
ORIGIN = Pose(0.0, 0.0, 0.0)


def scene_scan(pose: Pose = ORIGIN, walls_: np.ndarray = ROOM_WALLS) -> Scan:
    return read_scan(pose, walls_)  # noise-free


def polar(distance: float, angle_deg: float) -> np.ndarray:
    a = math.radians(angle_deg)
    return np.array([distance * math.cos(a), distance * math.sin(a)])


def test_door_discontinuities_at_the_beams_beside_the_jambs():
    marks = discontinuities(scene_scan())
    door_edges = [m for m in marks if abs(m.angle_deg) < 20.0]
    assert [m.kind for m in door_edges] == [
        LandmarkKind.RIGHT_DISCONTINUITY,
        LandmarkKind.LEFT_DISCONTINUITY,
    ]
    right, left = door_edges
    # the edge is the nearer reading: the front wall at x = 3
    assert right.angle_deg == pytest.approx(-10.0)
    assert right.distance == pytest.approx(3.0 / math.cos(math.radians(10.0)), abs=1e-9)
    assert left.angle_deg == pytest.approx(8.0)
    assert left.distance == pytest.approx(3.0 / math.cos(math.radians(8.0)), abs=1e-9)
    # depth: the far reading (the second room's wall x = 7) minus the edge
    assert right.attribute == pytest.approx(
        7.0 / math.cos(math.radians(9.0)) - right.distance, abs=1e-9
    )
    assert left.attribute == pytest.approx(
        7.0 / math.cos(math.radians(7.0)) - left.distance, abs=1e-9
    )


def test_door_is_the_mean_of_its_discontinuities():
    marks = discontinuities(scene_scan())
    doors = find_doors(marks)
    assert len(doors) == 1
    door = doors[0]
    r10 = 3.0 / math.cos(math.radians(10.0))
    r8 = 3.0 / math.cos(math.radians(8.0))
    assert door.distance == pytest.approx((r10 + r8) / 2.0)
    assert door.angle_deg == pytest.approx(-1.0)
    jambs = (3.0 * math.tan(math.radians(-10.0)), 3.0 * math.tan(math.radians(8.0)))
    assert door.width == pytest.approx(jambs[1] - jambs[0], abs=1e-9)


def test_table_1_door_gives_table_2_numbers():
    # The paper's Table 1 discontinuities give doors-detected([front, close, -12.57, 1.27]).
    right = Landmark(0.92, -17.60, 4.80, LandmarkKind.RIGHT_DISCONTINUITY)
    left = Landmark(1.62, -7.54, 3.00, LandmarkKind.LEFT_DISCONTINUITY)
    lone_left = Landmark(1.78, 17.60, 2.39, LandmarkKind.LEFT_DISCONTINUITY)
    doors = find_doors([right, left, lone_left])
    assert len(doors) == 1
    assert round(doors[0].angle_deg, 2) == -12.57
    assert round(doors[0].distance, 2) == 1.27


def test_table_1_frame_round_trip():
    """A synthetic frame whose readings jump where Table 1's discontinuities are."""
    angles = np.radians(np.array([-19.0, -17.6, -17.5, -10.0, -7.64, -7.54, -6.0]))
    ranges = np.array([0.92, 0.92, 0.92 + 4.80, 5.0, 1.62 + 3.00, 1.62, 1.62])
    scan = Scan(
        angles,
        ranges,
        8.0,
        np.radians([-170.0, -150.0, 170.0, 150.0]),
        np.array([1.87, 1.63, 1.22, 1.43]),
        6.0,
    )
    marks = discontinuities(scan)
    assert [
        (round(m.distance, 2), round(m.angle_deg, 2), round(m.attribute, 2), m.kind.value)
        for m in marks
    ] == [(0.92, -17.60, 4.80, "r"), (1.62, -7.54, 3.00, "l")]
    # Table 1's obstacles, ordered by angle
    assert [m.as_tuple() for m in obstacles(scan)] == [
        (1.87, -170.0, 0.0, "o"),
        (1.63, -150.0, 0.0, "o"),
        (1.43, 150.0, 0.0, "o"),
        (1.22, 170.0, 0.0, "o"),
    ]


def test_jump_to_nothing_is_a_discontinuity_with_depth_to_max_range():
    # a single wall x = 2 for y in [-1, 1]: beyond its ends the laser sees nothing
    scan = read_scan(ORIGIN, np.array([[2.0, -1.0, 2.0, 1.0]]))
    marks = discontinuities(scan)
    assert [m.kind for m in marks] == [
        LandmarkKind.LEFT_DISCONTINUITY,  # nothing -> wall, scanning right to left
        LandmarkKind.RIGHT_DISCONTINUITY,  # wall -> nothing
    ]
    edge = math.degrees(math.atan2(1.0, 2.0))  # 26.57 deg: the last beam on the wall is 26
    assert marks[1].angle_deg == pytest.approx(26.0)
    assert marks[1].attribute == pytest.approx(8.0 - 2.0 / math.cos(math.radians(26.0)))
    assert marks[0].angle_deg == pytest.approx(-26.0)
    assert edge > 26.0


def test_wall_beside_the_robot_length_and_nearest_point():
    # the right wall y = -3 is seen from beam -90 (x = 0) to beam -45 (the corner x = 3); the
    # corner's point belongs to one of the two walls, so the length ends at beam -45 or -46
    marks = walls(scene_scan())
    right = min(marks, key=lambda m: abs(m.angle_deg + 90.0))
    assert right.angle_deg == pytest.approx(-90.0, abs=0.5)
    assert right.distance == pytest.approx(3.0, abs=0.01)
    last_beams = (3.0, 3.0 / math.tan(math.radians(46.0)))
    assert any(right.attribute == pytest.approx(x, abs=0.01) for x in last_beams)


def test_door_splits_the_front_wall_nearest_point_is_its_end():
    segments = find_wall_segments(laser_readings(scene_scan()))
    front = [s for s in segments if abs(s.start[0] - 3.0) < 0.05 and abs(s.end[0] - 3.0) < 0.05]
    assert len(front) == 2  # the door gap splits the wall x = 3 in two
    right_piece = min(front, key=lambda s: s.start[1])
    # the foot of the perpendicular (3, 0) is in the door: the nearest point is the jamb edge
    nearest = right_piece.nearest_point()
    assert nearest == pytest.approx([3.0, 3.0 * math.tan(math.radians(-10.0))], abs=0.01)
    mark = right_piece.landmark()
    assert mark.distance == pytest.approx(3.0 / math.cos(math.radians(10.0)), abs=0.01)
    assert mark.angle_deg == pytest.approx(-10.0, abs=0.2)
    # from the room corner (3, -3) to the jamb edge
    assert mark.attribute == pytest.approx(3.0 - 0.529, abs=0.03)


def test_far_wall_through_the_door():
    marks = walls(scene_scan())
    far = [m for m in marks if m.distance > 6.0]
    assert len(far) == 1
    # foot of the perpendicular to x = 7 is straight ahead
    assert far[0].distance == pytest.approx(7.0, abs=0.01)
    assert far[0].angle_deg == pytest.approx(0.0, abs=0.5)


def test_room_corners_where_the_walls_meet():
    marks = corners(scene_scan())
    points = sorted((polar(m.distance, m.angle_deg) for m in marks), key=lambda p: p[1])
    assert len(points) == 2
    assert points[0] == pytest.approx([3.0, -3.0], abs=0.05)
    assert points[1] == pytest.approx([3.0, 3.0], abs=0.05)
    assert all(m.attribute == 0.0 for m in marks)


def test_no_corner_where_parallel_walls_or_an_opening_meet():
    # two parallel walls: a corridor, no corner
    corridor = np.array([[-1.0, -1.0, 6.0, -1.0], [-1.0, 1.0, 6.0, 1.0]])
    assert corners(scene_scan(walls_=corridor)) == ()
    # an L whose walls stop 0.6 m short of their meeting point (3, 3): the point is not seen
    gap = np.array([[0.5, 3.0, 2.4, 3.0], [3.0, 0.5, 3.0, 2.4]])
    readings = laser_readings(scene_scan(walls_=gap))
    assert find_corner_points(find_wall_segments(readings), readings) == []


def test_corner_in_the_robot_frame_turns_with_the_robot():
    # the same room seen by a robot at (0, 0) heading 30 deg: corner (3, 3) moves to -30 + 45
    turned = Pose(0.0, 0.0, math.radians(30.0))
    marks = corners(scene_scan(pose=turned))
    bearings = sorted(m.angle_deg for m in marks)
    assert any(b == pytest.approx(15.0, abs=1.0) for b in bearings)
    target = next(m for m in marks if abs(m.angle_deg - 15.0) < 1.0)
    assert target.distance == pytest.approx(math.hypot(3.0, 3.0), abs=0.05)


def test_short_walls_are_dropped():
    # a 0.1 m piece of wall at 1 m: fewer than 0.15 m long
    piece = np.array([[1.0, -0.05, 1.0, 0.05]])
    assert walls(scene_scan(walls_=piece)) == ()


def test_obstacle_from_sonar_only_within_range():
    # one box behind the robot to its right: only the sonars aimed at it echo
    box = np.array([[-2.0, -1.5, -2.0, -0.2]])
    scan = read_scan(ORIGIN, box, laser=LaserConfig())
    marks = obstacles(scan)
    assert {m.angle_deg for m in marks} <= {-170.0, -150.0}
    assert marks, "the box must echo"
    for m in marks:
        assert m.distance < 6.0
        assert m.attribute == 0.0


def test_percept_doors_point_at_their_landmarks():
    from tsrrlca.perception import perceive

    percept = perceive(scene_scan())
    assert len(percept.doors) == 1
    ((right, left),) = percept.door_indices()
    assert percept.landmarks[right] is percept.doors[0].right
    assert percept.landmarks[left].kind == LandmarkKind.LEFT_DISCONTINUITY
    assert percept.landmarks[left].angle_deg == pytest.approx(8.0)
