"""The paper's worked example: the 15 landmarks of Table 1 give the r-state of Table 2.

Table 2 is reproduced with its three inconsistencies corrected as ``docs/relational.md``
decides: the stated orientation ranges make the corner at 31.68 degrees ``left-front`` and the
one at 22.33 degrees ``front`` (the paper labels them the other way round), and a turn of 92
degrees to the right is -92 degrees (counter-clockwise positive), still ``right``.
"""

from __future__ import annotations

import json
import math
import re

import pytest

from tsrrlca.relational import reference
from tsrrlca.relational.prolog import bridge
from tsrrlca.relational.reference import TABLE_1, table_1_frame
from tsrrlca.relational.rstate import (
    ELEMENT_KINDS,
    Distance,
    Element,
    Go,
    Orientation,
    RAction,
    RState,
    Turn,
    WallElement,
    WallLength,
)
from tsrrlca.vocabulary import Landmark, Place

F, LF, RF, B, LB, RB = (
    Orientation.FRONT,
    Orientation.LEFT_FRONT,
    Orientation.RIGHT_FRONT,
    Orientation.BACK,
    Orientation.LEFT_BACK,
    Orientation.RIGHT_BACK,
)
CLOSE, NEAR, FAR = Distance.CLOSE, Distance.NEAR, Distance.FAR
SMALL, MEDIUM = WallLength.SMALL, WallLength.MEDIUM

# Table 2, corrected (see the module docstring).
TABLE_2 = RState(
    place=Place.ROOM,
    doors=(Element(F, CLOSE, -12.57, 1.27),),
    walls=(
        WallElement(RF, CLOSE, MEDIUM, -35.7, 0.87),
        WallElement(F, FAR, SMALL, -8.55, 4.62),
        WallElement(F, NEAR, MEDIUM, -6.54, 2.91),
        WallElement(LF, NEAR, SMALL, 23.63, 1.73),
        WallElement(LF, NEAR, MEDIUM, 53.80, 2.13),
    ),
    corners=(
        Element(F, FAR, -14.58, 5.79),
        Element(LF, NEAR, 31.68, 2.30),  # the paper: front
        Element(F, NEAR, 22.33, 1.68),  # the paper: left-front
    ),
    obstacles=(
        Element(B, NEAR, -170.00, 1.87),
        Element(RB, NEAR, -150.00, 1.63),
        Element(B, CLOSE, 170.00, 1.22),
        Element(LB, CLOSE, 150.00, 1.43),
    ),
    goal_position=(RF, FAR),
    goal_reached=False,
)
TABLE_2_RACTION = RAction(Go.NIL, 0.0, Turn.RIGHT, -92.0)  # the paper: turn(right, 92)

#: Table 2 as the paper prints it, in the notation of ``RState.notation()``: the corners at
#: 31.68 and 22.33 degrees labelled ``front`` and ``left-front``, and ``turn(right, 92)``.
PAPER_TABLE_2_TEXT = """\
place(in-room),
doors_detected([[front, close, -12.57, 1.27]]),
walls_detected([[right-front, close, medium, -35.70, 0.87], [front, far, small, -8.55, 4.62], \
[front, near, medium, -6.54, 2.91], [left-front, near, small, 23.63, 1.73], \
[left-front, near, medium, 53.80, 2.13]]),
corners_detected([[front, far, -14.58, 5.79], [front, near, 31.68, 2.30], \
[left-front, near, 22.33, 1.68]]),
obstacles_detected([[back, near, -170.00, 1.87], [right-back, near, -150.00, 1.63], \
[back, close, 170.00, 1.22], [left-back, close, 150.00, 1.43]]),
goal_position([right-front, far]),
goal_reached(false).
go(nil, 0.00),
turn(right, 92.00)."""

#: Table 2 corrected, in the notation of ``RState.notation()``: the paper's text with the two
#: corner labels each the sector the stated ranges give its angle (see the module docstring).
TABLE_2_TEXT = (
    PAPER_TABLE_2_TEXT.split("\ngo(")[0]
    .replace("[front, near, 31.68, 2.30]", "[left-front, near, 31.68, 2.30]")
    .replace("[left-front, near, 22.33, 1.68]", "[front, near, 22.33, 1.68]")
)


def test_prolog_gives_table_2() -> None:
    rstate, raction = bridge().rstate_raction(table_1_frame())
    assert rstate == TABLE_2
    assert raction == TABLE_2_RACTION


def test_reference_gives_table_2() -> None:
    assert reference.rstate(table_1_frame()) == TABLE_2
    assert reference.raction(table_1_frame()) == TABLE_2_RACTION


def test_goal_is_right_front_and_far_by_hand() -> None:
    bearing, metres = reference.goal_polar(table_1_frame())
    assert bearing == pytest.approx(-math.degrees(math.atan2(3.0, 5.0)))
    assert metres == pytest.approx(math.sqrt(34.0))


def _elements(line: str) -> list[list[str]]:
    """The ``[a, b, ...]`` elements of one notation line, each as its fields."""
    return [item.split(", ") for item in re.findall(r"\[([^\[\]]*)\]", line)]


def test_corrections_are_the_only_departures_from_the_paper() -> None:
    """What the Prolog predicates give for Table 1, against Table 2 as printed: the same but
    for the two corner labels, each the sector the stated ranges give its angle, and the sign
    of the turn (docs/relational.md, "Where the paper contradicts itself")."""
    prolog = bridge()
    rstate, raction = prolog.rstate_raction(table_1_frame())
    ours = f"{rstate.notation()}\n{raction.notation()}".splitlines()
    paper = PAPER_TABLE_2_TEXT.splitlines()
    differing = [i for i, (a, b) in enumerate(zip(paper, ours, strict=True)) if a != b]
    assert [ours[i].split("(")[0] for i in differing] == ["corners_detected", "turn"]

    corners, paper_corners = _elements(ours[differing[0]]), _elements(paper[differing[0]])
    moved = [j for j, (a, b) in enumerate(zip(paper_corners, corners, strict=True)) if a != b]
    assert moved == [1, 2]
    for j in moved:
        orientation, *rest = corners[j]
        assert rest == paper_corners[j][1:]  # only the label departs
        sector = prolog.query_once("discretization:orientation(A, O)", {"A": float(rest[1])})
        assert orientation == sector["O"] == reference.orientation(float(rest[1])).value

    # The paper's right turn of 92 degrees: right is defined on negative angles only.
    assert ours[differing[1]] == "turn(right, -92.00)."
    for angle, turn in ((92.0, Turn.LEFT), (-92.0, Turn.RIGHT)):
        assert prolog.query_once("discretization:turn_description(A, T)", {"A": angle})["T"] == turn
        assert reference.turn_description(angle) == turn


def test_notation_is_table_2() -> None:
    rstate, raction = bridge().rstate_raction(table_1_frame())
    assert rstate.notation() == TABLE_2_TEXT
    assert raction.notation() == "go(nil, 0.00),\nturn(right, -92.00)."


def test_json_round_trip() -> None:
    rstate, raction = bridge().rstate_raction(table_1_frame())
    document = json.loads(json.dumps({"rstate": rstate.to_json(), "raction": raction.to_json()}))
    assert document["rstate"]["doors_detected"] == [["front", "close", -12.57, 1.27]]
    assert document["rstate"]["goal_reached"] is False
    assert document["raction"] == {"go": ["nil", 0.0], "turn": ["right", -92.0]}


def test_key_of_table_2() -> None:
    rstate = bridge().rstate_raction(table_1_frame())[0]
    # By default the doors are the only elements in the key ...
    assert rstate.key == (
        "in-room",
        (("front", "close"),),
        (),
        (),
        (),
        ("right-front", "far"),
        False,
    )
    assert rstate.key == bridge().rstate_key(TABLE_2)
    # ... while the description keeps every element's nominal values.
    key = rstate.description
    assert key.walls == (
        ("front", "far", "small"),
        ("front", "near", "medium"),
        ("left-front", "near", "medium"),
        ("left-front", "near", "small"),
        ("right-front", "close", "medium"),
    )
    assert key.corners == (("front", "far"), ("front", "near"), ("left-front", "near"))
    assert key.doors == rstate.key.doors


def test_key_with_every_element_kind() -> None:
    prolog = bridge().keyed(ELEMENT_KINDS)
    rstate = prolog.rstate(table_1_frame())
    assert rstate.key == rstate.description
    assert prolog.rstate_key(rstate) == rstate.description
    assert len(rstate.key.obstacles) == 4
    assert bridge().rstate(table_1_frame()).key.walls == ()


def test_landmark_order_does_not_change_the_key() -> None:
    shuffled = table_1_frame(landmarks=tuple(Landmark(*row) for row in reversed(TABLE_1)))
    forward = bridge().rstate(table_1_frame())
    backward = bridge().rstate(shuffled)
    assert forward != backward  # the element lists come in landmark order ...
    assert forward.key == backward.key  # ... but it is the same r-state
    assert forward.canonical() == backward.canonical()
