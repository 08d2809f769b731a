"""The r-state's doors (Prolog ``door/2``) on perceived scans, against the maps' doors.

A door is a right discontinuity followed by a left one (docs/relational.md, Doors); the frame
carries the wall segments perception fitted, so that a door must be a gap in a wall. Checked
here, on noise-free scans against the maps' doors: a door in a hand-built wall, a door seen
through a door, and the false doors between two jambs and a table seen through them. Then:
agreement with perception's own door finder on random noisy frames, the frame's wall segments
across the bridge, and ``eval-perception --doors``.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from tsrrlca.cli import main
from tsrrlca.perception.percept import Analysis, analyse
from tsrrlca.perception.sampling import random_free_poses
from tsrrlca.pipeline import frame_facts
from tsrrlca.relational import reference
from tsrrlca.relational.prolog import bridge, frame_to_prolog, raction_from_prolog
from tsrrlca.relational.rstate import Distance, Element, FrameFacts, Orientation
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.mapfile import bundled_map
from tsrrlca.sim.maps import Door, Map, Region
from tsrrlca.sim.sensors import read_scan
from tsrrlca.vocabulary import Landmark, LandmarkKind, Place


def perceived(world: Map, pose: Pose, rng: np.random.Generator | None = None) -> Analysis:
    return analyse(read_scan(pose, world.segments, rng=rng))


def facts_of(analysis: Analysis, walls: bool = True) -> FrameFacts:
    """The frame's facts as the pipeline builds them (with its wall segments), or without them."""
    facts = frame_facts(analysis.percept, goal_distance=2.0, goal_bearing=0.0)
    ends = tuple(
        (float(s.start[0]), float(s.start[1]), float(s.end[0]), float(s.end[1]))
        for s in analysis.segments
    )
    assert facts.wall_segments == ends
    return facts if walls else dataclasses.replace(facts, wall_segments=())


def door_points(doors: tuple[Element, ...], pose: Pose) -> np.ndarray:
    """``(N, 2)`` the doors' mean points in the map frame (m)."""
    local = np.array(
        [
            [
                d.distance_m * math.cos(math.radians(d.angle_deg)),
                d.distance_m * math.sin(math.radians(d.angle_deg)),
            ]
            for d in doors
        ]
    ).reshape(-1, 2)
    return pose.to_map_frame(local)


def nearest_door(world: Map, point: np.ndarray) -> tuple[str, float]:
    """The map door whose centre is nearest to ``point``, and that distance (m)."""
    return min(
        ((door.name, float(np.linalg.norm(door.centre - point))) for door in world.doors),
        key=lambda pair: pair[1],
    )


def room_with_a_door() -> Map:
    """A 6 x 4 m room split by a wall at x = 3 m with a 0.9 m door, y = 1.5 to 2.4 m."""
    corners = np.array([[0.0, 0.0], [6.0, 0.0], [6.0, 4.0], [0.0, 4.0]])
    outer = np.hstack([corners, np.roll(corners, -1, axis=0)])
    split = np.array([[3.0, 0.0, 3.0, 1.5], [3.0, 2.4, 3.0, 4.0]])
    return Map(
        name="room with a door",
        width=6.0,
        height=4.0,
        walls=np.vstack([outer, split]),
        doors=(Door("door", np.array([[3.0, 1.5], [3.0, 2.4]])),),
        regions=(Region("room", Place.ROOM, corners),),
    )


def test_a_door_in_a_wall_straight_ahead() -> None:
    # The jambs (3, 1.5) and (3, 2.4) are 1.57 m from a robot at (1.5, 1.95), 16.7 degrees
    # either side of straight ahead: the door is in front, 1.57 m away (near).
    world = room_with_a_door()
    pose = Pose(1.5, 1.95, 0.0)
    rstate = bridge().rstate(facts_of(perceived(world, pose)))
    assert [(d.orientation, d.distance) for d in rstate.doors] == [
        (Orientation.FRONT, Distance.NEAR)
    ]
    (door,) = rstate.doors
    assert door.angle_deg == pytest.approx(0.0, abs=1.0)
    assert door.distance_m == pytest.approx(math.hypot(1.5, 0.45), abs=0.05)


def test_a_door_seen_through_a_door() -> None:
    # Map 3's living room: the kitchen door, the hallway door and, through the hallway door,
    # the bathroom door (r r l l).
    world = bundled_map("map3")
    pose = Pose(4.38, 2.0, math.radians(100.0))
    rstate = bridge().rstate(facts_of(perceived(world, pose)))
    found = [nearest_door(world, p) for p in door_points(rstate.doors, pose)]
    assert sorted(name for name, _ in found) == ["bathroom_door", "hallway_door", "kitchen_door"]
    assert all(gap <= 0.3 for _, gap in found)


def test_no_door_between_a_jamb_and_a_table() -> None:
    # In Map 1's lounge, facing west through the kitchen door (x = 9 m, y = 1.2 to 2.1 m), the
    # kitchen table (x = 7 to 8 m) is seen through the door. Without the wall segments each jamb
    # pairs with an edge of the table: two false doors. With them, the jamb-to-table lines run
    # across the wall that ends at the jamb, and the one door is the kitchen door.
    world = bundled_map("map1")
    pose = Pose(10.09, 1.72, math.radians(176.5))
    analysis = perceived(world, pose)
    with_walls = bridge().rstate(facts_of(analysis)).doors
    without = bridge().rstate(facts_of(analysis, walls=False)).doors
    found = [nearest_door(world, p) for p in door_points(with_walls, pose)]
    assert len(found) == 1
    assert found[0][0] == "kitchen_door" and found[0][1] <= 0.3
    assert len(without) == 2
    assert all(nearest_door(world, p)[1] > 0.3 for p in door_points(without, pose))


@pytest.mark.parametrize("name", ["map1", "map2", "map3"])
def test_the_rstate_has_perceptions_doors(name: str) -> None:
    # Perception's find_doors applies the same rule (by angle, each l closes the most recent
    # open r that makes a plausible door, same widths, same wall check) in Python.
    world = bundled_map(name)
    rng = np.random.default_rng(11)
    compared = 0
    for pose in random_free_poses(world, 40, rng):
        analysis = perceived(world, pose, rng)
        rstate = bridge().rstate(facts_of(analysis))
        expected = sorted(
            (
                reference.round_value(d.angle_deg),
                reference.round_value(d.distance),
            )
            for d in analysis.percept.doors
        )
        assert sorted((d.angle_deg, d.distance_m) for d in rstate.doors) == expected
        compared += len(expected)
    assert compared >= 10  # the poses did show doors


def test_walls_cross_the_bridge() -> None:
    # The door of test_in_wall_line in prolog/rstate.plt, with a wall square to the door line
    # at its right jamb: no door; without the wall, a door.
    landmarks = (
        Landmark(2.0, -15.0, 2.0, LandmarkKind.RIGHT_DISCONTINUITY),
        Landmark(2.0, 15.0, 2.0, LandmarkKind.LEFT_DISCONTINUITY),
    )
    facts = FrameFacts(landmarks, Place.ROOM, Pose(0.0, 0.0, 0.0), (5.0, 0.0))
    across = dataclasses.replace(facts, wall_segments=((1.93, -0.52, 3.0, -0.52),))
    assert len(bridge().rstate(facts).doors) == 1
    assert bridge().rstate(across).doors == ()
    assert reference.rstate(across).doors == ()


def test_a_frame_without_walls_keeps_the_old_shape() -> None:
    # py_frame also reads the nine-element frame of earlier versions: a frame without walls.
    landmarks = (
        Landmark(0.92, -17.60, 4.80, LandmarkKind.RIGHT_DISCONTINUITY),
        Landmark(1.62, -7.54, 3.00, LandmarkKind.LEFT_DISCONTINUITY),
    )
    facts = FrameFacts(landmarks, Place.ROOM, Pose(0.0, 0.0, 0.0), (5.0, -3.0), 0.0, -92.0)
    full = frame_to_prolog(facts)
    assert len(full) == 10 and full[9] == []
    py_rstate, py_raction = bridge().call("py_rstate_raction", full[:9])
    assert py_rstate[1] == [["front", "close", -12.57, 1.27]]
    assert raction_from_prolog(py_raction) == reference.raction(facts)


@pytest.mark.parametrize("bad", [(1.0, 2.0, 3.0), (1.0, 2.0, 3.0, math.nan), "wall"])
def test_bad_walls_are_rejected(bad) -> None:
    with pytest.raises(ValueError, match=r"FrameFacts\.wall_segments\[0\]"):
        FrameFacts((), Place.ROOM, Pose(0.0, 0.0, 0.0), (1.0, 0.0), wall_segments=(bad,))


def test_eval_perception_measures_either_door_finder(capsys) -> None:
    counts = {}
    for source in ("prolog", "perception"):
        args = ["eval-perception", "--map", "map3", "--poses", "12", "--seed", "3", "--json"]
        assert main([*args, "--doors", source]) == 0
        data = json.loads(capsys.readouterr().out)
        assert data["door_source"] == source
        counts[source] = data["doors"]
    assert counts["prolog"] == counts["perception"]
    assert counts["prolog"]["visible"] > 0


def test_eval_perception_refuses_another_door_finder(capsys) -> None:
    with pytest.raises(SystemExit):
        main(["eval-perception", "--map", "map3", "--poses", "2", "--doors", "python"])
    assert "--doors" in capsys.readouterr().err
