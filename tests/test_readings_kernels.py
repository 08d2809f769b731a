"""The compiled cleaning of readings gives what the numpy rules give (``readings._clean``, the
8 m cap, the sort), on random readings full of NaN, infinities and negative ranges."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from tsrrlca.perception import readings
from tsrrlca.perception.config import DEFAULT_CONFIG
from tsrrlca.sim.sensors import Scan

NUMBERS = st.one_of(
    st.floats(min_value=-1.0, max_value=90.0),
    st.sampled_from([np.nan, np.inf, -np.inf, 0.0, -0.0, 8.0, 80.0]),
)


def numpy_rules(angles, ranges, max_range, fallback, cap):
    a, r, top = readings._clean(angles, ranges, max_range, fallback)
    if top > cap:
        top = cap
        r = np.minimum(r, top)
    return a, r, top, bool((a[1:] >= a[:-1]).all())


@settings(max_examples=200, deadline=None)
@given(
    angles=st.lists(NUMBERS, max_size=40),
    ranges=st.lists(NUMBERS, max_size=40),
    max_range=st.sampled_from([8.0, 81.9, 4.0, 0.0, -1.0, np.nan, np.inf]),
)
def test_compiled_rules_are_the_numpy_rules(angles, ranges, max_range):
    for fallback, cap in ((8.0, DEFAULT_CONFIG.laser_range), (6.0, np.inf)):
        got = readings._usable(angles, ranges, max_range, fallback, cap)
        expected = numpy_rules(angles, ranges, max_range, fallback, cap)
        assert got[0].tobytes() == expected[0].tobytes()
        assert got[1].tobytes() == expected[1].tobytes()
        assert got[2:] == expected[2:]


def test_a_real_laser_reads_as_the_papers():
    """Hand-made truth: an 80 m SICK reading is beyond the paper's 8 m (it saw nothing), an
    inf reads as the max range, NaN and negative readings are dropped, unsorted beams sorted."""
    scan = Scan(
        laser_angles=np.array([0.2, 0.1, 0.0, -0.1, 0.3]),
        laser_ranges=np.array([80.0, np.inf, 2.5, np.nan, -1.0]),
        laser_max_range=81.91,
        sonar_angles=np.zeros(0),
        sonar_ranges=np.zeros(0),
        sonar_max_range=6.0,
    )
    laser = readings.laser_readings(scan)
    assert laser.angles.tolist() == [0.0, 0.1, 0.2]
    assert laser.ranges.tolist() == [2.5, 8.0, 8.0]
    assert laser.max_range == 8.0
    assert laser.echo.tolist() == [True, False, False]
