"""Landmarks check their numbers at construction, whatever path they take through it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tsrrlca.vocabulary import Landmark, LandmarkKind


def test_plain_floats_are_kept_as_they_are():
    mark = Landmark(1.5, -12.25, 0.0, LandmarkKind.WALL)
    assert mark.as_tuple() == (1.5, -12.25, 0.0, "w")


@pytest.mark.parametrize(
    "numbers",
    [(1, 2, 3), (np.float64(1.0), np.float64(2.0), np.float64(3.0)), (True, 2.0, 3.0)],
)
def test_other_numbers_become_python_floats(numbers):
    mark = Landmark(*numbers, kind="c")
    assert mark.kind is LandmarkKind.CORNER
    assert [type(v) for v in (mark.distance, mark.angle_deg, mark.attribute)] == [float] * 3
    assert (mark.distance, mark.angle_deg, mark.attribute) == tuple(float(v) for v in numbers)


@pytest.mark.parametrize(
    ("numbers", "field"),
    [
        ((math.nan, 0.0, 0.0), "distance"),
        ((1.0, math.nan, 0.0), "angle_deg"),
        ((1.0, 0.0, math.nan), "attribute"),
        ((np.float64("nan"), 0.0, 0.0), "distance"),
        (("1.0", 0.0, 0.0), "distance"),
        ((1.0, None, 0.0), "angle_deg"),
    ],
)
def test_nan_and_non_numbers_are_refused_naming_the_field(numbers, field):
    with pytest.raises(ValueError, match=rf"Landmark\.{field}: expected a finite number"):
        Landmark(*numbers, kind=LandmarkKind.OBSTACLE)


@pytest.mark.parametrize("distance", [-1e-12, -3.0, -math.inf])
def test_a_negative_distance_is_refused(distance):
    with pytest.raises(ValueError, match=r"Landmark\.distance: expected >= 0 m"):
        Landmark(distance, 0.0, 0.0, LandmarkKind.OBSTACLE)


def test_an_unknown_kind_is_refused():
    with pytest.raises(ValueError):
        Landmark(1.0, 0.0, 0.0, "x")
