"""Prolog and the plain-Python reference agree on random frames; keys ignore landmark order.

Angles, distances and lengths are drawn from continuous ranges mixed with the exact class
boundaries (22.5 degrees, 1.5 m, ...), where an off-by-one in a comparison would show. Frames
carry wall segments, some ending near a discontinuity (within and beyond the 0.15 m a wall may
end from a door's jamb), so that the doors' wall check is exercised. The reference computes the
doors by the equivalent characterization of the Prolog fold (docs/relational.md, Doors), so the
agreement also checks the two formulations against each other.
"""

from __future__ import annotations

import dataclasses
import math

from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from tsrrlca.relational import reference
from tsrrlca.relational.prolog import bridge, frame_to_prolog
from tsrrlca.relational.rstate import FrameFacts, Orientation, RelationalSettings
from tsrrlca.sim.geometry import Pose
from tsrrlca.vocabulary import Landmark, LandmarkKind, Place

ANGLE_EDGES = [0.0, 22.5, -22.5, 67.5, -67.5, 112.5, -112.5, 157.5, -157.5, 180.0, -180.0]
DISTANCE_EDGES = [0.0, 0.3, 1.5, 4.0]
LENGTH_EDGES = [0.0, 0.149, 0.15, 1.5, 4.0]
TURN_EDGES = [0.0, 5.0, -5.0, 45.0, -45.0, 135.0, -135.0]
SPEED_EDGES = [0.0, 0.1, -0.1]
ROUNDING = [0.125, -0.125, 1.005, 2.675, -0.005]  # halfway cases of round to 2 decimals


def mixed(low: float, high: float, edges: list[float]) -> st.SearchStrategy[float]:
    return st.one_of(
        st.floats(low, high, allow_nan=False, allow_infinity=False),
        st.sampled_from(edges),
        st.sampled_from(ROUNDING),
    )


landmarks = st.builds(
    Landmark,
    distance=mixed(0.0, 8.0, DISTANCE_EDGES).map(abs),
    angle_deg=mixed(-180.0, 180.0, ANGLE_EDGES),
    attribute=mixed(0.0, 6.0, LENGTH_EDGES).map(abs),
    kind=st.sampled_from(list(LandmarkKind)),
)
# Discontinuities close together, so that many pairs are doors of a valid width.
door_edges = st.builds(
    Landmark,
    distance=st.floats(0.5, 3.0),
    angle_deg=st.floats(-90.0, 90.0),
    attribute=st.floats(0.1, 5.0),
    kind=st.sampled_from([LandmarkKind.RIGHT_DISCONTINUITY, LandmarkKind.LEFT_DISCONTINUITY]),
)
coordinates = st.floats(-20.0, 20.0, allow_nan=False)
plain_frames = st.builds(
    FrameFacts,
    landmarks=st.lists(st.one_of(landmarks, door_edges), max_size=25).map(tuple),
    place=st.sampled_from(list(Place)),
    robot=st.builds(Pose, coordinates, coordinates, st.floats(-math.pi, math.pi)),
    goal=st.one_of(
        st.tuples(coordinates, coordinates),
        st.tuples(st.just(0.5), st.just(0.0)),  # exactly the goal radius from a robot at 0
    ),
    speed=mixed(-0.7, 0.7, SPEED_EDGES),
    turn_deg=mixed(-150.0, 150.0, TURN_EDGES),
)
DISCONTINUITIES = (LandmarkKind.RIGHT_DISCONTINUITY, LandmarkKind.LEFT_DISCONTINUITY)


@st.composite
def frames(draw: st.DrawFn) -> FrameFacts:
    """A random frame with up to 6 wall segments, most of them ending near a discontinuity."""
    facts = draw(plain_frames)
    edges = [m for m in facts.landmarks if m.kind in DISCONTINUITIES]
    walls = []
    for _ in range(draw(st.integers(0, 6))):
        if edges and draw(st.integers(0, 3)) > 0:
            mark = draw(st.sampled_from(edges))
            a = math.radians(mark.angle_deg)
            offset = st.floats(-0.2, 0.2)
            x = mark.distance * math.cos(a) + draw(offset)
            y = mark.distance * math.sin(a) + draw(offset)
        else:
            x, y = draw(st.floats(-5.0, 5.0)), draw(st.floats(-5.0, 5.0))
        heading = math.radians(draw(st.floats(-180.0, 180.0)))
        length = draw(st.floats(0.0, 3.0))
        ends = (x, y, x + length * math.cos(heading), y + length * math.sin(heading))
        walls.append(ends if draw(st.booleans()) else (*ends[2:], *ends[:2]))
    return dataclasses.replace(facts, wall_segments=tuple(walls))


relational_settings = st.builds(
    RelationalSettings,
    turn_nil_band=st.sampled_from([0.0, 2.5, 5.0, 10.0]),
    go_nil_band=st.sampled_from([0.0, 0.1, 0.2]),
    door_min_width=st.sampled_from([0.0, 0.5]),
    door_max_width=st.sampled_from([1.4, 1.6, 3.0, 100.0]),
    goal_reached_radius=st.sampled_from([0.5, 1.0]),
)

CHECKS = settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])


# An r and an l at the same bearing (0.0 and -0.0): the sweep meets the l first in both.
SAME_BEARING = FrameFacts(
    (
        Landmark(0.0, 0.0, 0.0, LandmarkKind.RIGHT_DISCONTINUITY),
        Landmark(1.0, -0.0, 1.0, LandmarkKind.RIGHT_DISCONTINUITY),
        Landmark(0.0, 0.0, 0.0, LandmarkKind.LEFT_DISCONTINUITY),
    ),
    Place.ROOM,
    Pose(0.0, 0.0, 0.0),
    (0.5, 0.0),
)


@CHECKS
@given(frames())
@example(SAME_BEARING)
def test_prolog_and_reference_agree(facts: FrameFacts) -> None:
    rstate, raction = bridge().rstate_raction(facts)
    assert rstate == reference.rstate(facts)
    assert raction == reference.raction(facts)


@settings(max_examples=60, deadline=None)
@given(frames(), relational_settings)
def test_they_agree_under_other_settings(facts: FrameFacts, chosen: RelationalSettings) -> None:
    prolog = bridge()
    default = prolog.settings()
    prolog.configure(chosen)
    try:
        assert prolog.settings() == chosen
        rstate, raction = prolog.rstate_raction(facts)
    finally:
        prolog.configure(default)
    assert rstate == reference.rstate(facts, chosen)
    assert raction == reference.raction(facts, chosen)


@CHECKS
@given(frames())
def test_python_key_is_prologs_key(facts: FrameFacts) -> None:
    rstate = bridge().rstate(facts)
    assert bridge().rstate_key(rstate) == rstate.key


ORIENTATION_NAMES = [o.value for o in Orientation]
#: Key specifications: a kind, kind@distance, or kind@distance:orientation+...
key_specs = st.builds(
    lambda kind, limit, named: (
        kind if limit is None else f"{kind}@{limit}" + (f":{'+'.join(named)}" if named else "")
    ),
    st.sampled_from(["doors", "walls", "corners", "obstacles"]),
    st.sampled_from([None, "hit", "close", "near", "far"]),
    st.lists(st.sampled_from(ORIENTATION_NAMES), max_size=3, unique=True),
)


@settings(max_examples=150, deadline=None)
@given(frames(), st.lists(key_specs, min_size=1, max_size=4))
def test_python_key_is_prologs_key_on_any_specification(facts: FrameFacts, specs) -> None:
    """Keys with orientations too: the Python key (``RState.key``) is Prolog's, and an
    element is in it iff some specification keeps its kind at its distance class or nearer
    and in its orientation (or any)."""
    kinds = tuple(specs)
    rstate = dataclasses.replace(bridge().rstate(facts), key_elements=kinds)
    key = bridge().rstate_key(rstate, kinds)
    assert key == rstate.key
    order = ["hit", "close", "near", "far"]
    for kind in ("doors", "walls", "corners", "obstacles"):
        expected = []
        for element in getattr(rstate, kind):
            for spec in specs:
                name, _, rest = spec.partition("@")
                limit, _, named = (rest or "far").partition(":")
                if (
                    name == kind
                    and order.index(element.distance.value) <= order.index(limit)
                    and (not named or element.orientation.value in named.split("+"))
                ):
                    expected.append(element.nominal)
                    break
        assert getattr(key, kind) == tuple(sorted(expected))


@CHECKS
@given(frames(), st.randoms(use_true_random=False))
def test_key_ignores_landmark_order(facts: FrameFacts, random) -> None:
    shuffled = list(facts.landmarks)
    random.shuffle(shuffled)
    walls = list(facts.wall_segments)
    random.shuffle(walls)
    again = FrameFacts(
        tuple(shuffled), facts.place, facts.robot, facts.goal, wall_segments=tuple(walls)
    )
    first, second = bridge().rstate(facts), bridge().rstate(again)
    assert first.key == second.key
    assert first.canonical() == second.canonical()
    assert first.doors == second.doors  # listed by the sweep, not by the frame's order


@CHECKS
@given(frames())
def test_counts_are_kept(facts: FrameFacts) -> None:
    rstate = bridge().rstate(facts)
    walls = [m for m in facts.landmarks if m.kind == LandmarkKind.WALL and m.attribute >= 0.15]
    corners = [m for m in facts.landmarks if m.kind == LandmarkKind.CORNER]
    obstacles = [m for m in facts.landmarks if m.kind == LandmarkKind.OBSTACLE]
    description = rstate.description
    assert len(description.walls) == len(walls)
    assert len(description.corners) == len(corners)
    assert len(description.obstacles) == len(obstacles)
    assert len(rstate.key.doors) == len(rstate.doors)
    rights = sum(m.kind == LandmarkKind.RIGHT_DISCONTINUITY for m in facts.landmarks)
    lefts = sum(m.kind == LandmarkKind.LEFT_DISCONTINUITY for m in facts.landmarks)
    assert len(rstate.doors) <= min(rights, lefts)


DOOR_PAIRS = (
    "tsrrlca_bridge:py_frame(PyFrame, _Frame), frame_facts:set_frame(_Frame), "
    "findall(_R-_L, rstate:door(discontinuity(r, _R, _, _), discontinuity(l, _L, _, _)), Pairs)"
)


@CHECKS
@given(frames())
def test_each_discontinuity_in_one_door_at_most(facts: FrameFacts) -> None:
    answer = bridge().query_once(DOOR_PAIRS, {"PyFrame": frame_to_prolog(facts)})
    found = reference.door_pairs(facts.landmarks, facts.wall_segments)
    assert sorted(tuple(pair) for pair in answer["Pairs"]) == sorted(found)
    rights = [right for right, _ in found]
    lefts = [left for _, left in found]
    assert len(set(rights)) == len(rights)
    assert len(set(lefts)) == len(lefts)
    for right, left in found:
        right_mark, left_mark = facts.landmarks[right - 1], facts.landmarks[left - 1]
        assert right_mark.kind == LandmarkKind.RIGHT_DISCONTINUITY
        assert left_mark.kind == LandmarkKind.LEFT_DISCONTINUITY
        assert right_mark.angle_deg <= left_mark.angle_deg
        assert reference.plausible_door(right_mark, left_mark, facts.wall_segments)


@CHECKS
@given(st.floats(-1.0e4, 1.0e4, allow_nan=False))
def test_rounding_is_within_half_a_hundredth(value: float) -> None:
    rounded = reference.round_value(value)
    assert abs(rounded - value) <= 0.005 + 1e-9 * max(1.0, abs(value))
    assert rounded == round(rounded, 2)


def test_a_specification_with_an_unknown_orientation_is_refused() -> None:
    import pytest

    from tsrrlca.relational.rstate import check_key_elements, key_element_rule

    assert key_element_rule("walls@close:front+left-front") == (
        "walls",
        "close",
        frozenset({"front", "left-front"}),
    )
    assert key_element_rule("doors") == ("doors", "far", None)
    for bad in ("walls@close:ahead", "walls@close:", "walls:front", "walls@hit@close"):
        with pytest.raises(ValueError, match="kind@distance:orientation"):
            check_key_elements(["doors", bad])
