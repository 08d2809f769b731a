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


# The door memory. A made-up walk from a corridor through a door into a room, a frame every
# 0.25 m: the door line at 1.0 m along the walk, its in-door region 0.6-1.4 m (0.4 m either side).
# The door is found while a jamb is in view, at 0.75 m and 1.0 m (the door 0.25 m ahead, then
# the robot on the line); at 1.25 m the robot is past the line facing away, no jamb in view, and
# the frame looks like the room.
WALK_ALONG = [0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0]
WALK_OWN = [C, C, C, D, D, R, R, R, R]
WALK_STEPS = [0.0] + [0.25] * 8


def test_the_door_memory_keeps_the_door_until_the_robot_is_beyond_it():
    # window 1: memory 0.4 m keeps 1.25 m (0.25 m since the last door frame) and drops 1.5 m
    # (0.5 m); 1.25 m is in the door region, 1.5 m is not: every frame right
    truth = [C if x < 0.6 else D if x <= 1.4 else R for x in WALK_ALONG]
    got = smooth_places(WALK_OWN, window=1, door_memory=0.4, travelled=WALK_STEPS)
    assert got == [C, C, C, D, D, D, R, R, R] == truth
    # without the memory the frame past the line is lost
    assert smooth_places(WALK_OWN, window=1) == [C, C, C, D, D, R, R, R, R]


def test_the_door_memory_counts_distance_not_frames():
    # the robot stops past the line (three frames 0 m apart) and turns: still in the doorway
    own = [C, D, R, R, R, R, R]
    steps = [0.0, 0.25, 0.25, 0.0, 0.0, 0.1, 0.1]
    # since the door: 0.25, 0.25, 0.25, 0.35, 0.45 m
    got = smooth_places(own, window=1, door_memory=0.4, travelled=steps)
    assert got == [C, D, D, D, D, D, R]


def test_the_door_memory_starts_again_at_each_door_frame():
    own = [D, R, R, D, R, R]
    steps = [0.0, 0.3, 0.3, 0.3, 0.3, 0.3]
    assert smooth_places(own, window=1, door_memory=0.3, travelled=steps) == [D, D, R, D, D, R]


def test_frames_kept_by_the_memory_vote_with_their_own_places():
    # window 3 at 1.5 m: the door frames do not vote, the kept frame at 1.25 m votes R: [D D R]
    # then [D R R]: R; memory 0 keeps nothing beyond the door frames themselves
    got = smooth_places(WALK_OWN, window=3, door_memory=0.4, travelled=WALK_STEPS)
    assert got == [C, C, C, D, D, D, R, R, R]
    got = smooth_places(WALK_OWN, window=3, door_memory=0.0, travelled=WALK_STEPS)
    assert got == [C, C, C, D, D, R, R, R, R]


def test_no_door_seen_no_memory():
    own = [C, C, R, R]
    assert smooth_places(own, 3, door_memory=0.4, travelled=[0.0, 0.2, 0.2, 0.2]) == [C, C, C, R]


def test_reset_forgets_the_door():
    f = PlaceFilter(window=1, door_memory=0.4)
    assert [f.update(p, 0.25) for p in (D, R)] == [D, D]
    f.reset()
    assert f.update(R, 0.0) == R


@pytest.mark.parametrize("memory", [-0.1, float("nan"), float("inf"), True, "0.4"])
def test_bad_door_memory_is_named(memory):
    with pytest.raises(ValueError, match="door_memory"):
        PlaceFilter(3, door_memory=memory)


def test_a_door_memory_needs_the_distance_travelled():
    f = PlaceFilter(window=3, door_memory=0.4)
    with pytest.raises(ValueError, match="travelled"):
        f.update(C)
    with pytest.raises(ValueError, match="travelled"):
        f.update(C, -0.25)
    with pytest.raises(ValueError, match="travelled"):
        smooth_places([C, D], 3, door_memory=0.4, travelled=[0.0])


@given(
    st.lists(st.tuples(st.sampled_from(list(Place)), st.floats(0.0, 1.0)), max_size=40),
    st.integers(1, 9),
    st.floats(0.0, 2.0),
)
def test_the_door_memory_only_adds_doors_after_a_door(frames, window, memory):
    own = [p for p, _ in frames]
    steps = [t for _, t in frames]
    plain = smooth_places(own, window)
    kept = smooth_places(own, window, door_memory=memory, travelled=steps)
    assert len(kept) == len(own)
    for i, (a, b) in enumerate(zip(plain, kept, strict=True)):
        if a != b:
            assert b == D
            last = max(j for j in range(i) if own[j] == D)
            assert sum(steps[last + 1 : i + 1]) <= memory + 1e-9
