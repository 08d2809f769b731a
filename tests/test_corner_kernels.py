"""The compiled corner search finds the corner points of the Python search, to the bit."""

from __future__ import annotations

import importlib
import math

import numpy as np

from tsrrlca.perception.logs import read_carmen_log
from tsrrlca.perception.readings import LaserReadings, laser_readings
from tsrrlca.perception.sampling import random_free_poses
from tsrrlca.sim.mapfile import load_map, resolve_map_path
from tsrrlca.sim.sensors import LaserConfig, read_scan

corners = importlib.import_module("tsrrlca.perception.corners")
walls = importlib.import_module("tsrrlca.perception.walls")


def both(readings: LaserReadings) -> tuple[list, list]:
    segments = walls.find_wall_segments(readings)
    compiled = [p.tolist() for p in corners.find_corner_points(segments, readings)]
    python = [p.tolist() for p in corners.corner_points_in_python(segments, readings)]
    return compiled, python


def test_same_corners_on_simulated_and_real_scans():
    found = 0
    for name in ("map1", "maps/validation/val2.yaml"):
        world = load_map(resolve_map_path(name))
        rng = np.random.default_rng(4)
        for beams in (181, 361):
            for pose in random_free_poses(world, 20, rng):
                scan = read_scan(pose, world.segments, laser=LaserConfig(beams=beams), rng=rng)
                compiled, python = both(laser_readings(scan))
                assert compiled == python
                found += len(compiled)
    for frame in read_carmen_log("tests/data/real-scans.log"):
        compiled, python = both(laser_readings(frame.scan))
        assert compiled == python
    assert found > 20  # the maps' rooms have corners to find


def test_the_corners_of_a_room_ahead():
    """Hand-made truth: a 4 x 4 m room centred on the robot seen over 178 degrees has its
    two far corners at (2, -2) and (2, 2)."""
    angles = np.radians(np.arange(-89.0, 90.0, 1.0))
    ranges = np.minimum(2.0 / np.abs(np.cos(angles)), 2.0 / np.abs(np.sin(angles) + 1e-300))
    compiled, python = both(LaserReadings(angles, ranges, 8.0))
    assert compiled == python
    assert len(compiled) == 2
    for (x, y), expected in zip(
        sorted(compiled, key=lambda p: p[1]), [(2, -2), (2, 2)], strict=True
    ):
        assert math.isclose(x, expected[0], abs_tol=1e-6) and math.isclose(
            y, expected[1], abs_tol=1e-6
        )
