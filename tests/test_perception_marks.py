"""The detectors' landmarks made without Landmark's checks are the Landmarks those checks
would have made: equal, with the same hash, fields and types."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from tsrrlca.perception.marks import landmark
from tsrrlca.vocabulary import Landmark, LandmarkKind

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)


@given(
    distance=st.floats(min_value=0.0, max_value=1e6),
    angle=finite,
    attribute=finite,
    kind=st.sampled_from(list(LandmarkKind)),
)
def test_landmark_is_the_checked_landmark(distance, angle, attribute, kind):
    made, checked = (
        landmark(distance, angle, attribute, kind),
        Landmark(distance, angle, attribute, kind),
    )
    assert made == checked and hash(made) == hash(checked)
    assert made.as_tuple() == checked.as_tuple()
    assert type(made.distance) is float and type(made.kind) is LandmarkKind
