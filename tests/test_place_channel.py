"""The channel features (tsrrlca.perception.place_channel) against hand-worked geometry: a
straight corridor, a square room, a corridor with a door in one wall."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tsrrlca.perception import laser_readings
from tsrrlca.perception.place_channel import CHANNEL_FEATURES, channel_features
from tsrrlca.perception.walls import find_wall_segments
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.sensors import read_scan

#: A corridor 3 m wide along x, 40 m long; the robot in its middle.
CORRIDOR = np.array([[-20.0, 1.5, 20.0, 1.5], [-20.0, -1.5, 20.0, -1.5]])
#: A room 6 m wide (y -3..3), its far wall 2.5 m ahead of the robot.
ROOM = np.array(
    [[-3.0, -3.0, 2.5, -3.0], [2.5, -3.0, 2.5, 3.0], [2.5, 3.0, -3.0, 3.0], [-3.0, 3.0, -3.0, -3.0]]
)


def features_at(pose: Pose, walls: np.ndarray) -> dict[str, float]:
    laser = laser_readings(read_scan(pose, walls))  # noise-free
    return channel_features(laser, find_wall_segments(laser))


def test_a_corridor_is_a_long_channel_between_two_walls():
    f = features_at(Pose(0.0, 0.0, 0.0), CORRIDOR)
    assert tuple(f) == CHANNEL_FEATURES
    assert f["log_channel_width"] == pytest.approx(math.log(3.0), abs=0.02)
    assert f["channel_support"] > 0.97  # every echo is on one of the two walls
    # each wall is seen from abeam (x 0) to the last beam that meets it within the laser's 8 m:
    # 1.5 / sin(angle) < 8 from 11 deg on, x = 1.5 / tan(11 deg) = 7.72 m
    assert math.exp(f["log_channel_span"]) == pytest.approx(1.5 / math.tan(math.radians(11)))
    assert f["channel_inside"] == 0.0
    # beams within 20 deg of ahead reach 5 m when 1.5 / sin(angle) >= 5: |angle| <= 17 deg,
    # 35 of the 39-41 beams (the two at exactly 20 deg are in or out by rounding; the laser has
    # no beams behind)
    assert 35 / 41 <= f["channel_far"] <= 35 / 39
    # no opening, but the last two beams on each wall (11 and 12 deg) meet it
    # 1.5 (cot 11 deg - cot 12 deg) = 0.66 m apart: one gap of the laser's spacing a wall
    assert f["channel_gaps"] == 2.0


def test_a_room_is_wide_with_its_far_wall_inside():
    f = features_at(Pose(0.0, 0.0, 0.0), ROOM)
    assert f["log_channel_width"] == pytest.approx(math.log(6.0), abs=0.02)
    # the side walls (and the far wall's ends within 0.15 m of them) hold the beams beyond
    # atan(2.85 / 2.5) = 48.7 deg either side: 2 x 42 of 181; the far wall's other 97 are
    # inside (within 3 m ahead, between the walls)
    assert f["channel_support"] == pytest.approx(84 / 181, abs=0.012)
    assert f["channel_inside"] == pytest.approx(97 / 181, abs=0.012)
    assert math.exp(f["log_channel_span"]) == pytest.approx(2.5, abs=0.05)
    assert f["channel_far"] == 0.0  # nothing ahead is further than 2.5 / cos(20 deg)


def test_a_door_in_a_corridor_wall_is_one_more_gap():
    walls = np.array([[-20.0, 1.5, 2.0, 1.5], [3.0, 1.5, 20.0, 1.5], [-20.0, -1.5, 20.0, -1.5]])
    plain = features_at(Pose(0.0, 0.0, 0.0), CORRIDOR)
    door = features_at(Pose(0.0, 0.0, 0.0), walls)
    # the laser's own spacing far along the walls gives the same gaps in both (above); the door
    # 2-3 m ahead is one more
    assert door["channel_gaps"] == plain["channel_gaps"] + 1.0
    assert door["log_channel_width"] == pytest.approx(math.log(3.0), abs=0.02)


def test_the_channel_does_not_depend_on_the_heading_along_it():
    ahead = features_at(Pose(0.0, 0.0, 0.0), CORRIDOR)
    back = features_at(Pose(0.0, 0.0, math.pi), CORRIDOR)
    for name in CHANNEL_FEATURES:
        assert ahead[name] == pytest.approx(back[name], abs=0.02)
