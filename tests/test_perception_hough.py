"""The compiled Hough transform counts its votes in 16 bits below 2**15 points and in 32 bits
from there: both give OpenCV's lines (``cv2.HoughLinesPointSet``)."""

from __future__ import annotations

import importlib
import math

import numpy as np
import pytest

from tsrrlca.perception import wall_kernels
from tsrrlca.perception.config import DEFAULT_CONFIG

walls = importlib.import_module("tsrrlca.perception.walls")


@pytest.mark.parametrize("count", [2**15 - 1, 2**15 + 500])
def test_hough_lines_are_opencvs_either_side_of_16_bits(count):
    """Points on three walls (so that some cells get thousands of votes, more than any 8-bit
    count could hold) and scattered ones, within the laser's 8 m."""
    rng = np.random.default_rng(count)
    t = rng.uniform(-3.0, 3.0, size=count)
    wall = rng.integers(0, 4, size=count)
    points = np.stack([t, rng.uniform(-7.0, 7.0, size=count)], axis=1)  # wall 3: scattered
    points[wall == 0] = np.stack([2.0 + 0.01 * rng.normal(size=(wall == 0).sum()),
                                  t[wall == 0]], axis=1)  # fmt: skip
    points[wall == 1, 1] = -1.5
    points[wall == 2] = np.stack([t[wall == 2], 0.5 * t[wall == 2] + 1.0], axis=1)
    config = DEFAULT_CONFIG
    sines, cosines, _ = wall_kernels.trig_table(
        config.hough_rho_step, 0.0, math.pi, config.hough_theta_step_rad
    )
    got = wall_kernels.hough_lines(
        points, np.ones(count), config.hough_candidates, config.wall_min_points, -9.0, 9.0,
        config.hough_rho_step, 0.0, config.hough_theta_step_rad, sines, cosines,
    )[0]  # fmt: skip
    expected = walls._hough(points, config, 9.0)
    assert got[0, 0] > count // 5  # the strongest line holds one wall's votes
    assert got.tolist() == expected.tolist()
