"""The compiled wall search gives OpenCV's Hough lines and the numpy search's walls exactly.

``tsrrlca.perception.wall_kernels.hough_lines`` reproduces ``cv2.HoughLinesPointSet`` (the
float32 table, the rounding, the local maxima and their order), and
``walls.find_wall_segments`` (the compiled walk plus numpy's arithmetic on each wall's points)
gives the walls of ``walls.search_walls`` (the same steps in numpy) to the last bit.
"""

from __future__ import annotations

import importlib
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tsrrlca.perception import wall_kernels
from tsrrlca.perception.config import DEFAULT_CONFIG, PerceptionConfig
from tsrrlca.perception.readings import LaserReadings, laser_readings
from tsrrlca.perception.sampling import random_free_poses
from tsrrlca.sim.mapfile import load_map, resolve_map_path
from tsrrlca.sim.sensors import read_scan

walls = importlib.import_module("tsrrlca.perception.walls")


def compiled_lines(points: np.ndarray, config: PerceptionConfig, max_rho: float) -> np.ndarray:
    sines, cosines, _ = wall_kernels.trig_table(
        config.hough_rho_step, 0.0, math.pi, config.hough_theta_step_rad
    )
    return wall_kernels.hough_lines(
        points,
        np.ones(len(points)),
        config.hough_candidates,
        config.wall_min_points,
        -max_rho,
        max_rho,
        config.hough_rho_step,
        0.0,
        config.hough_theta_step_rad,
        sines,
        cosines,
    )[0]


def wall_numbers(segments) -> list:
    return [(w.start.tolist(), w.end.tolist(), w.indices.tolist()) for w in segments]


def test_trig_table_has_opencv_angle_count():
    # 0 to pi by 2 degrees: 90 angles, the last one (pi itself) left out as OpenCV does
    sines, cosines, count = wall_kernels.trig_table(0.08, 0.0, math.pi, math.radians(2.0))
    assert count == 90 and len(sines) == len(cosines) == 90
    assert float(cosines[0]) == np.float32(1.0 / np.float32(0.08))
    assert float(sines[0]) == 0.0


@settings(max_examples=60, deadline=None)
@given(
    count=st.integers(min_value=4, max_value=200),
    seed=st.integers(min_value=0, max_value=2**32 - 1),
    line_share=st.floats(min_value=0.0, max_value=1.0),
)
def test_hough_lines_are_opencvs(count, seed, line_share):
    """Random points within the laser's 8 m, part of them on a noisy line (many ties in the
    votes)."""
    rng = np.random.default_rng(seed)
    radius, bearing = 8.0 * np.sqrt(rng.uniform(size=count)), rng.uniform(-np.pi, np.pi, count)
    points = np.stack([radius * np.cos(bearing), radius * np.sin(bearing)], axis=1)
    on_line = rng.uniform(size=count) < line_share
    t = rng.uniform(-4.0, 4.0, size=count)
    points[on_line, 0] = 1.5 + 0.01 * rng.normal(size=on_line.sum())
    points[on_line, 1] = t[on_line]
    expected = walls._hough(points, DEFAULT_CONFIG, 9.0)
    got = compiled_lines(points, DEFAULT_CONFIG, 9.0)
    assert got.shape == expected.shape
    assert got.tolist() == expected.tolist()


def test_hough_lines_are_opencvs_on_scans():
    world = load_map(resolve_map_path("map2"))
    rng = np.random.default_rng(11)
    for pose in random_free_poses(world, 40, rng):
        readings = laser_readings(read_scan(pose, world.segments, rng=rng))
        points = readings.points()[readings.echo]
        expected = walls._hough(points, DEFAULT_CONFIG, readings.max_range + 1.0)
        got = compiled_lines(points, DEFAULT_CONFIG, readings.max_range + 1.0)
        assert got.tolist() == expected.tolist()


def test_compiled_search_gives_the_numpy_searchs_walls():
    for name in ("map1", "map3", "maps/validation/val1.yaml"):
        world = load_map(resolve_map_path(name))
        rng = np.random.default_rng(5)
        for pose in random_free_poses(world, 30, rng):
            readings = laser_readings(read_scan(pose, world.segments, rng=rng))
            assert wall_numbers(walls.find_wall_segments(readings)) == wall_numbers(
                walls.search_walls(readings)
            )


def test_a_square_room_gives_its_three_walls_ahead():
    """Hand-made truth: a 4 x 4 m room centred on the robot, one beam a degree from -89 to 89
    degrees: the wall ahead (x = 2 m, nearest point straight ahead, about 4 m seen) and the two
    side walls (y = -2 and 2 m), whose nearest seen points are the first and last beams' (at
    -89 and 89 degrees, 2 / sin(89 deg) m away), seen up to about the corners."""
    angles = np.radians(np.arange(-89.0, 90.0, 1.0))
    ranges = np.minimum(2.0 / np.abs(np.cos(angles)), 2.0 / np.abs(np.sin(angles) + 1e-300))
    readings = LaserReadings(angles, ranges, 8.0)
    found = walls.find_wall_segments(readings)
    marks = sorted((w.landmark() for w in found), key=lambda m: m.angle_deg)
    side = 2.0 / math.sin(math.radians(89.0))
    assert [round(m.angle_deg, 6) for m in marks] == [-89.0, 0.0, 89.0]
    assert [m.distance for m in marks] == pytest.approx([side, 2.0, side], abs=1e-6)
    assert 3.8 < marks[1].attribute <= 4.0
    assert all(1.8 < m.attribute <= 2.0 for m in (marks[0], marks[2]))
    assert wall_numbers(found) == wall_numbers(walls.search_walls(readings))


def test_fewer_echoes_than_a_wall_needs_give_no_walls():
    angles = np.radians([-10.0, 0.0, 10.0])
    assert walls.find_wall_segments(LaserReadings(angles, np.array([1.0, 1.0, 1.0]), 8.0)) == ()
    assert walls.find_wall_segments(LaserReadings(angles, np.full(3, 8.0), 8.0)) == ()
