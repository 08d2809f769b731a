"""Run measures: the proximity bands of the paper, clearances in the box room worked out by hand,
path length, smoothness."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from tsrrlca.control.metrics import (
    centre_clearance,
    path_length,
    proximity_penalty,
    run_metrics,
    smoothness,
    surface_clearance,
)


@pytest.mark.parametrize(
    ("distance", "value"),
    [
        (0.0, -100.0),
        (0.1, -100.0),
        (0.3, -100.0),  # a band's edge belongs to the nearer band
        (0.3001, -3.0),
        (1.0, -3.0),
        (1.0001, -1.0),
        (2.0, -1.0),
        (2.0001, 0.0),
        (7.5, 0.0),
        (-0.05, -100.0),  # overlapping a wall is as close as it gets
    ],
)
def test_paper_bands(distance: float, value: float) -> None:
    assert float(proximity_penalty(distance)) == value


@given(st.floats(0.0, 10.0), st.floats(0.0, 10.0))
def test_penalty_never_grows_with_closeness(a: float, b: float) -> None:
    near, far = sorted((a, b))
    assert proximity_penalty(near) <= proximity_penalty(far)


def test_clearances_in_the_box(box_map) -> None:
    # Walls on x = 0, x = 6, y = 0, y = 4: the nearest wall is the smallest of x, 6 - x, y, 4 - y.
    centres = np.array([[1.0, 1.0], [3.0, 2.0], [0.5, 2.0], [5.8, 3.9]])
    np.testing.assert_allclose(centre_clearance(box_map, centres), [1.0, 2.0, 0.5, 0.1])
    np.testing.assert_allclose(surface_clearance(box_map, centres), [0.75, 1.75, 0.25, 0.0])


def test_surface_and_centre_penalties_differ_near_walls(box_map) -> None:
    # 0.5 m from the wall: the disc's edge is 0.25 m away (very close, -100); the centre is
    # 0.5 m away (close, -3).
    point = np.array([[0.5, 2.0]])
    assert float(proximity_penalty(surface_clearance(box_map, point))[0]) == -100.0
    assert float(proximity_penalty(centre_clearance(box_map, point))[0]) == -3.0


def test_path_length_of_a_3_4_5_triangle() -> None:
    assert path_length(np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 4.0], [0.0, 0.0]])) == 12.0
    assert path_length(np.array([[1.0, 2.0]])) == 0.0


def test_smoothness_by_hand() -> None:
    speeds = np.array([0.5, 0.5, 0.0, 0.5])
    turns = np.radians([45.0, -45.0, -45.0, 0.0])
    s = smoothness(speeds, turns)
    assert s.turn_change_deg == pytest.approx((90.0 + 0.0 + 45.0) / 3)
    assert s.speed_change == pytest.approx((0.0 + 0.5 + 0.5) / 3)
    assert s.mean_abs_turn_deg == pytest.approx(135.0 / 4)
    assert s.total_turn_deg == pytest.approx(135.0)
    steady = smoothness(np.full(5, 0.4), np.full(5, math.radians(10.0)))
    assert steady.turn_change_deg == pytest.approx(0.0)


def test_run_metrics_of_a_straight_run(box_map) -> None:
    # Along y = 2 from x = 1 to x = 3 in 4 steps of 0.5 m: surface gaps 0.75, 1.25, 1.75, 1.75,
    # 1.75 m (the side walls are 1.75 m away), so -3, -1, -1, -1, -1.
    xs = np.linspace(1.0, 3.0, 5)
    poses = np.stack([xs, np.full(5, 2.0), np.zeros(5)], axis=1)
    hits = np.array([False, True, False, False])
    m = run_metrics(box_map, poses, np.full(4, 1.0), np.zeros(4), hits)
    assert m.path_length_m == pytest.approx(2.0)
    assert m.time_s == 2.0
    assert m.steps == 4
    assert m.penalty == -7.0
    assert m.penalty_per_step == pytest.approx(-7.0 / 5)
    # from the centre: 1.0, 1.5, 2.0, 2.0, 2.0 m -> -3, -1, -1, -1, -1
    assert m.penalty_centre == -7.0
    assert m.min_clearance_m == pytest.approx(0.75)
    assert m.hits == 1
    assert m.to_json()["smoothness"]["turn_change_deg"] == 0.0
