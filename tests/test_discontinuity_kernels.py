"""The compiled discontinuity test finds the beam pairs the Python test finds."""

from __future__ import annotations

import importlib

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from tsrrlca.perception.config import DEFAULT_CONFIG
from tsrrlca.perception.logs import read_carmen_log
from tsrrlca.perception.readings import LaserReadings, laser_readings
from tsrrlca.perception.sampling import random_free_poses
from tsrrlca.sim.mapfile import load_map, resolve_map_path
from tsrrlca.sim.sensors import LaserConfig, read_scan

discontinuities = importlib.import_module("tsrrlca.perception.discontinuities")
REAL_SCANS = "tests/data/real-scans.log"


def same(readings: LaserReadings) -> bool:
    compiled = discontinuities._found(readings, DEFAULT_CONFIG)
    return compiled == discontinuities._found_in_python(readings, DEFAULT_CONFIG)


def test_same_pairs_on_simulated_and_real_scans():
    world = load_map(resolve_map_path("map2"))
    rng = np.random.default_rng(3)
    for beams in (181, 360):
        for pose in random_free_poses(world, 25, rng):
            scan = read_scan(pose, world.segments, laser=LaserConfig(beams=beams), rng=rng)
            assert same(laser_readings(scan))
    for frame in read_carmen_log(REAL_SCANS):
        assert same(laser_readings(frame.scan))


@settings(max_examples=100, deadline=None)
@given(
    ranges=st.lists(
        st.one_of(st.floats(min_value=0.0, max_value=8.0), st.just(8.0)), min_size=0, max_size=60
    ),
    step_deg=st.sampled_from([0.25, 0.5, 1.0, 4.0, 6.0, 12.0]),
)
def test_same_pairs_on_random_readings(ranges, step_deg):
    angles = np.radians(np.arange(len(ranges)) * step_deg - 90.0)
    assert same(LaserReadings(angles, np.array(ranges, dtype=float), 8.0))


def test_a_door_gives_its_two_jambs():
    """Hand-made truth: a wall 2 m ahead with a gap (beams reading 6 m) from beam 10 to 14:
    a right discontinuity at beam 9 (near) / 10 (far), a left one at 15 / 14."""
    ranges = np.full(25, 2.0)
    ranges[10:15] = 6.0
    angles = np.radians(np.arange(25) - 12.0)
    readings = LaserReadings(angles, ranges, 8.0)
    assert discontinuities._found(readings, DEFAULT_CONFIG) == [(9, 10), (15, 14)]
