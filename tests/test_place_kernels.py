"""The compiled free distance of the place features gives the numbers of the numpy code it
replaced (the strip of laser points along each direction), to the last bit."""

from __future__ import annotations

import importlib
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from tsrrlca.perception import place_kernels
from tsrrlca.perception.place import STRIP_HALF_WIDTH, default_classifier, free_distances
from tsrrlca.perception.readings import SonarReadings
from tsrrlca.perception.walls import WallSegment

place = importlib.import_module("tsrrlca.perception.place")


def numpy_strip(points: np.ndarray, directions: np.ndarray) -> list[float]:
    """The numpy code :func:`place_kernels.strip_nearest` replaced."""
    c, s = directions[:, 0], directions[:, 1]
    along = points[:, :1] * c + points[:, 1:] * s
    across = points[:, 1:] * c - points[:, :1] * s
    inside = np.where((along > 0.0) & (np.abs(across) <= STRIP_HALF_WIDTH), along, np.inf)
    return inside.min(axis=0, initial=np.inf).tolist()


@settings(max_examples=200, deadline=None)
@given(
    count=st.integers(min_value=0, max_value=400),
    seed=st.integers(min_value=0, max_value=2**32 - 1),
    ways=st.integers(min_value=1, max_value=4),
)
def test_strip_nearest_is_the_numpy_strip(count, seed, ways):
    rng = np.random.default_rng(seed)
    points = rng.uniform(-8.0, 8.0, size=(count, 2))
    points[: count // 3, 1] = rng.choice([-0.3, 0.3, 0.0], size=count // 3)  # on the edges
    angles = rng.uniform(-math.pi / 2, math.pi / 2, size=ways)
    angles[0] = 0.0
    directions = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    got = place_kernels.strip_nearest(points, directions, STRIP_HALF_WIDTH).tolist()
    assert got == numpy_strip(points, directions)


def test_free_distance_ahead_is_the_nearest_point_in_the_strip():
    """Hand-worked: ahead (0 rad), the points 0.2 m and 0.35 m to the side at 3 m and 2 m:
    only the first is in the 0.3 m strip; to the left (pi/2) nothing: the max range; behind
    with no sonar: None."""
    points = np.array([[3.0, 0.2], [2.0, 0.35], [-1.0, 0.0]])
    ahead, left, behind = free_distances([0.0, math.pi / 2, math.pi], points, 8.0, None)
    assert (ahead, left, behind) == (3.0, 8.0, None)


@settings(max_examples=200, deadline=None)
@given(
    centres=st.integers(min_value=1, max_value=200),
    seed=st.integers(min_value=0, max_value=2**32 - 1),
    ties=st.booleans(),
)
def test_nearest_centre_is_numpys_argmin(centres, seed, ties):
    """7 features (the clusters model's), centres anywhere; with ``ties`` every centre is one
    of three, so equal distances are common and the first must win."""
    rng = np.random.default_rng(seed)
    table = rng.normal(size=(centres, 7)) * rng.uniform(0.1, 3.0)
    if ties:
        table = table[rng.integers(0, min(3, centres), size=centres)]
    mean, scale = rng.normal(size=7), rng.uniform(0.05, 2.0, size=7)
    for features in rng.normal(size=(20, 7)) * 2.0:
        expected = int(np.argmin(((table - (features - mean) / scale) ** 2).sum(axis=1)))
        assert place_kernels.nearest_centre(features, mean, scale, table) == expected


def test_the_committed_clusters_classify_as_numpy_does():
    classifier = default_classifier()
    rng = np.random.default_rng(3)
    for features in classifier.mean + rng.normal(size=(300, 7)) * classifier.scale * 1.5:
        z = (features - classifier.mean) / classifier.scale
        expected = classifier.places[int(np.argmin(((classifier.centres - z) ** 2).sum(axis=1)))]
        assert classifier.classify_features(features) == expected


def random_walls(rng: np.random.Generator, count: int) -> list:
    """Walls of a few directions (many parallel, some collinear, some of equal length), at
    offsets near the lines' thresholds, as the place features meet them."""
    segments = []
    for _ in range(count):
        angle = rng.choice([0.0, 0.5 * math.pi, 0.3, 0.3 + math.radians(9.9)]) + rng.normal(
            0.0, 0.02
        )
        u = np.array([math.cos(angle), math.sin(angle)])
        normal = np.array([-u[1], u[0]])
        offset = rng.choice([-1.0, 1.0]) * rng.choice([0.5, 1.2, 1.35, 2.0]) + rng.normal(0, 0.1)
        start = rng.uniform(-4.0, 2.0)
        length = rng.choice([0.2, 0.3, 1.0, 2.5, rng.uniform(0.1, 6.0)])
        a = normal * offset + u * start
        segments.append(WallSegment(a, a + u * length, np.arange(4)))
    return segments


@settings(max_examples=300, deadline=None)
@given(
    count=st.integers(min_value=0, max_value=9),
    seed=st.integers(min_value=0, max_value=2**32 - 1),
    sonars=st.integers(min_value=-1, max_value=4),
)
def test_line_features_are_the_python_line_features(count, seed, sonars):
    """The compiled lines, axis, walled pairs and corridor width against the Python functions
    of ``place``, equal to the last bit (``sonars`` -1: no sonar at all)."""
    rng = np.random.default_rng(seed)
    segments = random_walls(rng, count)
    sonar = None
    if sonars >= 0:
        angles = np.radians([-170.0, -150.0, 150.0, 170.0][:sonars])
        sonar = SonarReadings(angles, rng.uniform(0.2, 6.5, size=sonars).clip(max=6.0), 6.0)
    lines = place.wall_lines(segments)
    expected = (
        place.building_axis(lines),
        place.walled_pair(lines, partner_length=place.LONG_LINE),
        place.walled_pair(lines),
        place.corridor_width(lines, sonar),
    )
    assert place._line_features(segments, sonar) == expected
