"""The known r-state most similar to an unknown one (``prolog/similar.pl``), from Python.

A policy moved to a new building meets r-states its trace DB does not hold. Before asking for
guidance, the robot can act as in the most similar r-state the DB does hold: one with the same
place, goal position and goal_reached, sharing the most nominal landmark descriptions (doors,
walls, corners, obstacles) with the robot's r-state, at least ``min_shared`` of them. The match
is written in Prolog over the DB's index of distinct nominal descriptions
(``similar:most_similar_rstate/4`` on ``trace_db:trace_db_shapes/2``); this module sends the
r-state across in one call (``similar:py_most_similar/3``) and reads the key back.

>>> found = most_similar(rstate, min_shared=2)      # doctest: +SKIP
>>> found.key, found.shared                         # doctest: +SKIP
(RStateKey(place='in-room', doors=(('front', 'close'),), ...), 5)
"""

from __future__ import annotations

from dataclasses import dataclass

from tsrrlca.relational.prolog import (
    PrologBridge,
    bridge,
    key_from_prolog,
    rstate_to_prolog,
)
from tsrrlca.relational.rstate import RState, RStateKey


@dataclass(frozen=True, slots=True)
class SimilarRState:
    """A known r-state found for an unknown one.

    Attributes:
        key: the known r-state's key (the DB and the policy are indexed on it).
        shared: landmark descriptions the two r-states share.
    """

    key: RStateKey
    shared: int


def most_similar(
    rstate: RState, *, min_shared: int = 1, prolog: PrologBridge | None = None
) -> SimilarRState | None:
    """The r-state of the open trace DB most similar to ``rstate`` (see the module
    docstring), or None when no register has the same place and goal and at least
    ``min_shared`` shared descriptions.

    Raises:
        ValueError: ``min_shared`` is negative.
    """
    if min_shared < 0:
        raise ValueError(f"min_shared: expected an integer >= 0, got {min_shared!r}")
    prolog = prolog or bridge()
    answer = prolog.call(
        "py_most_similar", rstate_to_prolog(rstate), int(min_shared), module="similar"
    )
    if answer == "none":
        return None
    key, shared = answer
    return SimilarRState(key_from_prolog(key), int(shared))


def similarity(
    a: RState, b: RState, *, prolog: PrologBridge | None = None
) -> tuple[int, int] | None:
    """``(shared, unshared)`` landmark descriptions of two r-states with the same place and
    goal (``similar:rstate_similarity/4``), or None when place or goal differ."""
    prolog = prolog or bridge()
    answer = prolog.call(
        "py_similarity", rstate_to_prolog(a), rstate_to_prolog(b), module="similar"
    )
    if answer == "none":
        return None
    shared, unshared = answer
    return int(shared), int(unshared)
