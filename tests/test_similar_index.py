"""The most similar r-state from the description index against the scan of every shape.

``similar:most_similar_rstate/4`` answers from an index of the DB's shapes by description;
``similar:most_similar_rstate_scan/4`` visits every shape of the context, as the relation is
defined (``prolog/similar.pl``).  On random DBs drawn from a small vocabulary (so that shapes
repeat, tie and share in every way) and random queries, both must give the same key and count,
while registers are added, removed and another DB is opened.
"""

from __future__ import annotations

import numpy as np
from hand_rstates import FRONT, point, rstate, wall

from tsrrlca.relational.prolog import bridge, key_from_prolog, rstate_to_prolog
from tsrrlca.relational.rstate import Distance, Element, Orientation, RState
from tsrrlca.relational.similar import most_similar
from tsrrlca.relational.trace_db import Register, TraceDB
from tsrrlca.vocabulary import Place

ORIENTATIONS = list(Orientation)[:3]
DISTANCES = list(Distance)[:2]
SCAN = (
    "similar:py_rstate(PyRState, _RState),"
    "( similar:most_similar_rstate_scan(_RState, Min, _Key, _Shared)"
    " -> tsrrlca_bridge:key_py(_Key, _PyKey), Answer = _PyKey-_Shared"
    " ; Answer = none )"
)


def _points(rng: np.random.Generator, most: int) -> tuple[Element, ...]:
    return tuple(
        point(ORIENTATIONS[rng.integers(3)], DISTANCES[rng.integers(2)], rng.uniform(-90, 90))
        for _ in range(rng.integers(0, most + 1))
    )


def random_rstate(rng: np.random.Generator) -> RState:
    walls = tuple(
        wall(ORIENTATIONS[rng.integers(3)], DISTANCES[rng.integers(2)], angle=rng.uniform(-90, 90))
        for _ in range(rng.integers(0, 3))
    )
    return rstate(
        (Place.ROOM, Place.CORRIDOR)[rng.integers(2)],
        _points(rng, 2),
        walls,
        _points(rng, 2),
        _points(rng, 1),
        (Orientation.FRONT, DISTANCES[rng.integers(2)]),
    )


def _scan(rstate: RState, min_shared: int):
    answer = bridge().query_once(SCAN, {"PyRState": rstate_to_prolog(rstate), "Min": min_shared})[
        "Answer"
    ]
    if answer == "none":
        return None
    key, shared = answer
    return key_from_prolog(key), int(shared)


def _agree(rng: np.random.Generator, queries: int) -> int:
    found = 0
    for _ in range(queries):
        query = random_rstate(rng)
        min_shared = int(rng.integers(0, 4))
        indexed = most_similar(query, min_shared=min_shared)
        expected = _scan(query, min_shared)
        got = None if indexed is None else (indexed.key, indexed.shared)
        assert got == expected, (query, min_shared)
        found += got is not None
    return found


def test_the_index_answers_as_the_scan(tmp_path) -> None:
    rng = np.random.default_rng(15)
    with TraceDB(tmp_path / "a") as db:
        db.add([Register(random_rstate(rng), FRONT, f"t{k % 7}", k) for k in range(150)])
        assert _agree(rng, 120) > 60
        # registers added after the index was made: new shapes join it
        db.add([Register(random_rstate(rng), FRONT, "late", k) for k in range(60)])
        assert _agree(rng, 80) > 40
        # a removal may take shapes away or change their first register
        db.remove_trace("t0")
        db.remove_trace("t3")
        assert _agree(rng, 80) > 40
    with TraceDB(tmp_path / "b") as other:
        other.add([Register(random_rstate(rng), FRONT, "b", k) for k in range(40)])
        assert _agree(rng, 60) > 20
    assert _agree(rng, 5) == 0  # no DB open
