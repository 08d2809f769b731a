"""The most similar known r-state from Python: hand-made r-states in a tiny trace DB.

The relation itself is tested in Prolog (``prolog/similar.plt``, run by
``tests/test_prolog_plunit.py``); here the bridge's side: the r-state crosses over, the key
comes back, no match gives None.
"""

from __future__ import annotations

import pytest
from hand_rstates import FRONT, point, rstate, wall

from tsrrlca.relational.prolog import bridge
from tsrrlca.relational.rstate import Distance, Orientation, RState, WallLength
from tsrrlca.relational.similar import most_similar, similarity
from tsrrlca.relational.trace_db import Register, TraceDB
from tsrrlca.vocabulary import Place

Ori, D = Orientation, Distance


#: The robot's r-state: a door ahead, a long wall on the left, a corner, something behind.
QUERY = rstate(
    doors=(point(Ori.FRONT, D.CLOSE),),
    walls=(wall(Ori.LEFT, D.CLOSE, WallLength.LARGE),),
    corners=(point(Ori.LEFT_FRONT, D.NEAR),),
    obstacles=(point(Ori.BACK, D.CLOSE, 170.0),),
)
#: Shares the wall and the corner (2); another door.
TWO = rstate(
    doors=(point(Ori.LEFT, D.NEAR),),
    walls=(wall(Ori.LEFT, D.CLOSE, WallLength.LARGE),),
    corners=(point(Ori.LEFT_FRONT, D.NEAR, 40.0),),
)
#: Shares the door, the wall and the obstacle (3).
THREE = rstate(
    doors=(point(Ori.FRONT, D.CLOSE, 5.0),),
    walls=(wall(Ori.LEFT, D.CLOSE, WallLength.LARGE),),
    obstacles=(point(Ori.BACK, D.CLOSE, -170.0),),
)
#: Shares everything, but in a corridor.
CORRIDOR = rstate(
    place=Place.CORRIDOR,
    doors=QUERY.doors,
    walls=QUERY.walls,
    corners=QUERY.corners,
    obstacles=QUERY.obstacles,
)


@pytest.fixture
def db(tmp_path):
    with TraceDB(tmp_path / "db") as opened:
        opened.add(
            [
                Register(TWO, FRONT, "t", 0),
                Register(CORRIDOR, FRONT, "t", 1),
                Register(THREE, FRONT, "t", 2),
            ]
        )
        yield opened


def test_most_shared_descriptions_win(db) -> None:
    found = most_similar(QUERY)
    assert found is not None
    assert found.key == THREE.key
    assert found.shared == 3


def test_place_must_match(db) -> None:
    # Only the corridor register shares all four descriptions; its place differs.
    corridor_query = rstate(place=Place.CORRIDOR, doors=(point(Ori.RIGHT, D.FAR),))
    found = most_similar(corridor_query, min_shared=0)
    assert found is not None and found.key == CORRIDOR.key
    assert most_similar(rstate(place=Place.INTERSECTION), min_shared=0) is None


def test_goal_must_match(db) -> None:
    elsewhere = rstate(doors=QUERY.doors, walls=QUERY.walls, goal=(Ori.LEFT, D.FAR))
    assert most_similar(elsewhere, min_shared=0) is None


def test_min_shared(db) -> None:
    assert most_similar(QUERY, min_shared=3) is not None
    assert most_similar(QUERY, min_shared=4) is None
    with pytest.raises(ValueError, match="min_shared"):
        most_similar(QUERY, min_shared=-1)


def test_similarity_counts() -> None:
    # QUERY has 4 descriptions, TWO 3; they share the wall and the corner.
    assert similarity(QUERY, TWO) == (2, 3)
    assert similarity(QUERY, QUERY) == (4, 0)
    assert similarity(QUERY, CORRIDOR) is None


def test_no_db_open_finds_nothing() -> None:
    bridge().query_once("trace_db:trace_db_close")
    assert most_similar(QUERY, min_shared=0) is None


@pytest.mark.parametrize("held", [TWO, THREE])
def test_an_rstate_the_db_holds_is_its_own_most_similar(db, held: RState) -> None:
    # generalization answers a known r-state as the table does: with the r-state itself,
    # every one of its descriptions shared
    found = most_similar(held)
    assert found is not None and found.key == held.key
    assert found.shared == similarity(held, held)[0]
    assert db.ractions(found.key) == db.ractions(held.key)
