"""The map's ground truth (what is visible from a pose) and the evaluation against it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tsrrlca.perception.evaluation import (
    Evaluation,
    evaluate_map,
    format_evaluation,
    match_points,
    wall_is_correct,
)
from tsrrlca.perception.truth import find_map_corners, map_truth, merge_collinear, visible_from
from tsrrlca.pipeline import rstate_door_reader
from tsrrlca.relational.prolog import bridge
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.maps import Door, Map, Obstacle, Region
from tsrrlca.vocabulary import Place


def rect(x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])


def two_rooms() -> Map:
    """Room A x -1..3, room B x 3..7, y -3..3; a door (3, -0.5)-(3, 0.4) between them."""
    walls = np.array(
        [
            [-1.0, -3.0, 3.0, -3.0],
            [3.0, -3.0, 7.0, -3.0],  # collinear with the one before: one wall
            [-1.0, 3.0, 7.0, 3.0],
            [-1.0, -3.0, -1.0, 3.0],
            [7.0, -3.0, 7.0, 3.0],
            [3.0, -3.0, 3.0, -0.5],
            [3.0, 0.4, 3.0, 3.0],
        ]
    )
    door = Door("door", np.array([[3.0, -0.5], [3.0, 0.4]]))
    regions = (
        Region("door", Place.DOOR, rect(2.6, -0.5, 3.4, 0.4)),
        Region("a", Place.ROOM, rect(-1.0, -3.0, 3.0, 3.0)),
        Region("b", Place.ROOM, rect(3.0, -3.0, 7.0, 3.0)),
    )
    return Map("two_rooms", 8.0, 6.0, walls, doors=(door,), regions=regions)


def test_merge_collinear_keeps_gaps():
    merged = merge_collinear(
        np.array([[0.0, 0.0, 1.0, 0.0], [2.0, 0.0, 1.0, 0.0], [3.0, 0.0, 4.0, 0.0]])
    )
    assert sorted(merged.round(6).tolist()) == [[0.0, 0.0, 2.0, 0.0], [3.0, 0.0, 4.0, 0.0]]


def test_map_corners_of_a_box_and_a_tee():
    box = np.array([[0, 0, 4, 0], [4, 0, 4, 3], [4, 3, 0, 3], [0, 3, 0, 0]], dtype=float)
    points, _ = find_map_corners(box)
    assert sorted(points.round(6).tolist()) == [[0, 0], [0, 3], [4, 0], [4, 3]]
    tee = np.array([[0, 0, 4, 0], [2, 0, 2, 3]], dtype=float)
    points, pairs = find_map_corners(tee)
    assert points.round(6).tolist() == [[2, 0]]
    assert sorted(pairs[0].tolist()) == [0, 1]
    # parallel and shallow (30 degree) meetings are not corners
    shallow = np.array([[0, 0, 4, 0], [4, 0, 4 + 3 * math.cos(0.5236), 3 * math.sin(0.5236)]])
    assert len(find_map_corners(shallow)[0]) == 0


def test_visible_from_the_room():
    truth = map_truth(two_rooms())
    seen = visible_from(truth, Pose(0.0, 0.0, 0.0))
    assert seen.doors.tolist() == [0]
    corners = sorted(truth.corners[seen.corners].round(6).tolist())
    # the far room's corners (7, +-3) are hidden by the front wall; (-1, +-3) are behind
    assert corners == [[3.0, -3.0], [3.0, 3.0]]
    lines = {tuple(truth.lines[w.line].round(6)) for w in seen.walls}
    assert (7.0, -3.0, 7.0, 3.0) in lines  # the far wall, through the door
    assert (-1.0, -3.0, -1.0, 3.0) not in lines  # the back wall is behind the robot
    far = next(w for w in seen.walls if tuple(truth.lines[w.line].round(6)) == (7, -3, 7, 3))
    # seen through the 0.9 m door from 3 m: y within 7/3 * [-0.5, 0.4]
    assert far.length == pytest.approx(7.0 / 3.0 * 0.9, abs=0.05)
    assert far.nearest == pytest.approx([7.0, 0.0], abs=0.02)


def test_door_beyond_four_metres_is_not_visible():
    truth = map_truth(two_rooms())
    # from room B facing west: both jambs 3.04 m away, then 4.4 and 4.6 m away
    assert visible_from(truth, Pose(6.0, 0.0, math.pi)).doors.tolist() == [0]
    assert visible_from(truth, Pose(6.9, 2.5, math.pi)).doors.tolist() == []
    # facing away, the door is out of the laser's field
    assert visible_from(truth, Pose(6.0, 0.0, 0.0)).doors.tolist() == []


def test_tee_seen_from_its_top_is_not_a_corner():
    walls = np.array([[0.0, 0.0, 6.0, 0.0], [3.0, 0.0, 3.0, -3.0]])
    world = Map("tee", 6.0, 6.0, walls, regions=(Region("r", Place.ROOM, rect(0, -3, 6, 3)),))
    truth = map_truth(world)
    from_top = visible_from(truth, Pose(3.0, 2.0, -math.pi / 2))
    assert from_top.corners.tolist() == []
    from_stem_side = visible_from(truth, Pose(1.0, -2.0, math.pi / 4))
    assert truth.corners[from_stem_side.corners].round(6).tolist() == [[3.0, 0.0]]


def test_obstacle_edges_count_for_precision_not_recall():
    world = Map(
        "box",
        8.0,
        6.0,
        np.array([[0, 0, 8, 0], [8, 0, 8, 6], [8, 6, 0, 6], [0, 6, 0, 0]], float),
        obstacles=(Obstacle("table", rect(4.0, 2.0, 5.0, 3.0)),),
        regions=(Region("r", Place.ROOM, rect(0, 0, 8, 6)),),
    )
    truth = map_truth(world)
    assert truth.wall_count == 4 and len(truth.lines) == 8
    seen = visible_from(truth, Pose(1.0, 2.5, 0.0))
    assert all(w.line < truth.wall_count for w in seen.walls)
    # a detection along the table's west side is a correct wall
    assert wall_is_correct(
        np.array([4.0, 2.1]), np.array([4.0, 2.9]), np.array([4.0, 2.5]), 90.0, truth
    )
    assert not wall_is_correct(
        np.array([3.0, 2.1]), np.array([3.0, 2.9]), np.array([3.0, 2.5]), 90.0, truth
    )


def test_match_points_one_to_one_nearest_first():
    detected = np.array([[0.0, 0.0], [0.1, 0.0], [5.0, 5.0]])
    truth = np.array([[0.05, 0.0], [0.25, 0.0]])
    matched = match_points(detected, truth, 0.3)
    assert matched == {0: 0, 1: 1}


def test_evaluation_of_a_small_map():
    result = evaluate_map(two_rooms(), poses=25, seed=2, doors=rstate_door_reader(bridge()))
    data = result.as_dict()
    assert set(data) >= {"doors", "corners", "walls", "place", "poses"}
    assert data["poses"] == 25
    for kind in ("doors", "corners", "walls"):
        assert set(data[kind]) >= {"precision", "recall"}
    assert data["doors"]["precision"] == 1.0
    assert data["walls"]["precision"] >= 0.9
    total = sum(sum(row.values()) for row in data["place"]["confusion"].values())
    assert total == 25
    assert 0.0 <= data["place"]["accuracy"] <= 1.0
    text = format_evaluation(result, seed=2)
    assert "precision" in text and "in-room" in text and "matching:" in text


def test_empty_evaluation_has_no_rates():
    data = Evaluation("none").as_dict()
    assert data["doors"]["precision"] is None and data["place"]["accuracy"] is None
