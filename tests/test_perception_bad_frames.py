"""Bad frames give a defined percept, never an exception (rules in tsrrlca.perception.readings)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tsrrlca.perception import laser_readings, perceive, sonar_readings
from tsrrlca.sim.sensors import LaserConfig, Scan
from tsrrlca.vocabulary import LandmarkKind, Place

SONAR_ANGLES = np.radians([-170.0, -150.0, 150.0, 170.0])
ANGLES = LaserConfig().angles

reading = st.one_of(
    st.floats(min_value=-5.0, max_value=12.0, allow_nan=False),
    st.sampled_from([math.nan, math.inf, -math.inf, 8.0, 0.0, -0.0]),
)


def scan_of(ranges, sonar=(6.0, 6.0, 6.0, 6.0), angles=None, max_range=8.0) -> Scan:
    ranges = np.asarray(ranges, dtype=float)
    if angles is None:
        angles = ANGLES[: len(ranges)]
    return Scan(
        np.asarray(angles, dtype=float),
        ranges,
        max_range,
        SONAR_ANGLES,
        np.asarray(sonar, dtype=float),
        6.0,
    )


def assert_well_formed(percept) -> None:
    assert isinstance(percept.place, Place)
    for m in percept.landmarks:
        assert math.isfinite(m.distance) and m.distance >= 0.0
        assert math.isfinite(m.angle_deg) and -180.0 <= m.angle_deg <= 180.0
        assert math.isfinite(m.attribute)
    order = [m.kind for m in percept.landmarks]
    groups = [
        {LandmarkKind.RIGHT_DISCONTINUITY, LandmarkKind.LEFT_DISCONTINUITY},
        {LandmarkKind.WALL},
        {LandmarkKind.CORNER},
        {LandmarkKind.OBSTACLE},
    ]
    rank = [next(i for i, g in enumerate(groups) if k in g) for k in order]
    assert rank == sorted(rank), "landmarks must come in Table 1's order of kinds"


@settings(max_examples=60, deadline=None)
@given(
    ranges=st.lists(reading, min_size=0, max_size=181),
    sonar=st.lists(reading, min_size=0, max_size=6),
)
def test_any_readings_give_a_percept(ranges, sonar):
    angles = ANGLES[: len(ranges)]
    scan = Scan(
        angles,
        np.array(ranges, dtype=float),
        8.0,
        SONAR_ANGLES[: len(sonar)],
        np.array(sonar, dtype=float),
        6.0,
    )
    assert_well_formed(perceive(scan))


@settings(max_examples=40, deadline=None)
@given(
    ranges=st.lists(st.floats(min_value=0.05, max_value=8.0), min_size=181, max_size=181),
    spoil=st.lists(
        st.tuples(st.integers(0, 180), st.sampled_from([math.nan, -1.0, math.inf])), max_size=30
    ),
    max_range=st.sampled_from([8.0, math.nan, -3.0, 0.0, math.inf]),
)
def test_spoiled_readings_and_bad_max_range(ranges, spoil, max_range):
    values = np.array(ranges)
    for i, v in spoil:
        values[i] = v
    assert_well_formed(perceive(scan_of(values, max_range=max_range)))


@settings(max_examples=30, deadline=None)
@given(angles=st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=0, max_size=40))
def test_unsorted_or_bad_angles(angles):
    ranges = np.full(len(angles), 2.0)
    assert_well_formed(perceive(scan_of(ranges, angles=np.array(angles, dtype=float))))


def test_readings_rules():
    scan = scan_of([1.0, math.nan, -0.5, math.inf, 9.5, 0.0, -math.inf])
    laser = laser_readings(scan)
    # NaN, negative and -inf dropped; +inf and 9.5 become the max range; 0 kept
    assert laser.ranges.tolist() == [1.0, 8.0, 8.0, 0.0]
    assert laser.angles.tolist() == pytest.approx(ANGLES[[0, 3, 4, 5]].tolist())
    assert laser.echo.tolist() == [True, False, False, True]


def test_bad_max_range_falls_back():
    laser = laser_readings(scan_of([1.0, 20.0], max_range=math.nan))
    assert laser.max_range == 8.0
    assert laser.ranges.tolist() == [1.0, 8.0]
    sonar = sonar_readings(
        Scan(
            ANGLES[:1],
            np.ones(1),
            8.0,
            SONAR_ANGLES,
            np.array([1.0, math.inf, math.nan, 7.0]),
            -1.0,
        )
    )
    assert sonar.max_range == 6.0
    assert sonar.ranges.tolist() == [1.0, 6.0, 6.0]


def test_unequal_lengths_are_cut_to_the_shorter():
    scan = Scan(ANGLES[:10], np.full(5, 2.0), 8.0, SONAR_ANGLES, np.full(2, 1.0), 6.0)
    assert len(laser_readings(scan)) == 5
    assert len(sonar_readings(scan).ranges) == 2


def test_all_max_range_sees_no_laser_landmarks():
    percept = perceive(scan_of(np.full(181, 8.0)))
    assert percept.landmarks == ()
    assert percept.doors == ()


def test_empty_scan():
    scan = Scan(np.zeros(0), np.zeros(0), 8.0, np.zeros(0), np.zeros(0), 6.0)
    percept = perceive(scan)
    assert percept.landmarks == ()
    assert isinstance(percept.place, Place)


def test_sonar_echo_at_max_range_is_no_obstacle():
    percept = perceive(scan_of(np.full(181, 8.0), sonar=[6.0, 2.0, math.inf, -1.0]))
    assert [m.as_tuple() for m in percept.landmarks] == [(2.0, -150.0, 0.0, "o")]
