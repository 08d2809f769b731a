"""The place over the last frames (tsrrlca.perception.place_filter), on sequences worked out by
hand, and its properties."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from tsrrlca.perception.place_filter import PlaceFilter, smooth_places
from tsrrlca.vocabulary import Place

R, D, C, X = Place.ROOM, Place.DOOR, Place.CORRIDOR, Place.INTERSECTION


def test_a_single_odd_frame_is_voted_away():
    assert smooth_places([C, C, R, C, C], window=3) == [C, C, C, C, C]


def test_a_change_of_place_takes_effect_when_it_ties():
    # window 3: [C], [C C], [C C R] -> C, [C R R] -> R (2 to 1), [R R R] -> R
    assert smooth_places([C, C, R, R, R], window=3) == [C, C, C, R, R]
    # window 4: [C C R R] is a tie, the place seen last wins
    assert smooth_places([C, C, R, R], window=4) == [C, C, C, R]


def test_doors_pass_through_and_do_not_vote():
    places = [R, R, D, D, C, C, C]
    # window 5 at the first C: [R R D D C] votes R 2, C 1 (the doors do not vote)
    assert smooth_places(places, window=5) == [R, R, D, D, R, C, C]
    # voting on doors too: [R R D] is R; [R R D D] and [R R D D C] ties of R and D, D seen
    # last; [R D D C C] a tie of D and C, C seen last
    assert smooth_places(places, window=5, passthrough=()) == [R, R, R, D, D, C, C]


def test_only_doors_so_far_is_a_door():
    assert smooth_places([D, D, C], window=3) == [D, D, C]


def test_window_one_is_the_frame_itself():
    places = [R, C, X, D, R, C]
    assert smooth_places(places, window=1) == places


def test_reset_forgets_the_frames():
    f = PlaceFilter(window=3)
    assert [f.update(p) for p in (C, C, C)] == [C, C, C]
    f.reset()
    assert f.update(R) == R


def test_place_names_are_read():
    # [R C] is a tie, C seen last; [R C R] is R
    assert smooth_places(["in-room", "in-corridor", "in-room"], window=3) == [R, C, R]


@pytest.mark.parametrize("window", [0, -1, 2.5, True, "3"])
def test_bad_window_is_named(window):
    with pytest.raises(ValueError, match="window"):
        PlaceFilter(window)


@given(st.lists(st.sampled_from(list(Place)), max_size=40), st.integers(1, 9))
def test_filtered_places_come_from_the_window(places, window):
    smoothed = smooth_places(places, window)
    assert len(smoothed) == len(places)
    for i, p in enumerate(smoothed):
        recent = places[max(0, i - window + 1) : i + 1]
        assert p in recent
        if places[i] == D:
            assert p == D
        else:
            votes = [q for q in recent if q != D]
            assert votes.count(p) == max(votes.count(q) for q in votes)
