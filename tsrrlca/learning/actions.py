"""The r-actions a learner may choose in an r-state, and how a chosen r-action is executed.

Three sets of actions, one per method of the paper's Section 7.1:

* **TS-RRLCA** offers in each r-state the r-actions the trace DB holds for it
  (:class:`DemonstratedActions`, read with :meth:`TraceDB.ractions`): behavioural cloning
  restricts the choice to what the user did there. An r-state the DB does not hold is
  handled by the learner (:mod:`tsrrlca.learning.rq_learning`): it asks the automatic teacher
  and stores the answer here and in the DB, or offers all r-actions.
* **RRL** offers the paper's 8 r-actions in every r-state (:class:`AllActions`).
* **RL** chooses among the same 8 actions in grid cells (:mod:`tsrrlca.learning.rl_grid`).

The paper's 8 r-actions (Section 7.1) are *front, back, slight-right, right, far-right,
slight-left, left, far-left*. As (go, turn) pairs of Section 4 they are :data:`ALL_RACTIONS`:
front and back move without turning, the six turns turn on the spot::

    (front, nil)  (back, nil)
    (nil, slight-right)  (nil, right)  (nil, far-right)
    (nil, slight-left)   (nil, left)   (nil, far-left)

A demonstrated r-action can combine both, e.g. ``(front, slight-left)``, or be ``(nil, nil)``
(:data:`STANDSTILL`, standing still; the learner leaves it out unless asked). Every r-action
is executed as Section 5.1 says (:func:`command_of`): go front / nil / back at 0.5 / 0 / -0.5
m/s, and turn -45 / -90 / -135 / +45 / +90 / +135 / 0 degrees over one 0.5 s control step.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Mapping

from tsrrlca.relational.rstate import Go, RActionKey, RStateKey, Turn
from tsrrlca.relational.trace_db import TraceDB

#: The paper's 8 r-actions (Section 7.1), in the order the paper lists them.
ALL_RACTIONS: tuple[RActionKey, ...] = (
    RActionKey(Go.FRONT.value, Turn.NIL.value),
    RActionKey(Go.BACK.value, Turn.NIL.value),
    RActionKey(Go.NIL.value, Turn.SLIGHT_RIGHT.value),
    RActionKey(Go.NIL.value, Turn.RIGHT.value),
    RActionKey(Go.NIL.value, Turn.FAR_RIGHT.value),
    RActionKey(Go.NIL.value, Turn.SLIGHT_LEFT.value),
    RActionKey(Go.NIL.value, Turn.LEFT.value),
    RActionKey(Go.NIL.value, Turn.FAR_LEFT.value),
)

#: Standing still: ``go nil, turn nil``, executed as doing nothing for a control step.
STANDSTILL = RActionKey(Go.NIL.value, Turn.NIL.value)

#: The paper's names of the 8 r-actions, in the order of :data:`ALL_RACTIONS`.
RACTION_NAMES: dict[RActionKey, str] = dict(
    zip(
        ALL_RACTIONS,
        ("front", "back", "slight-right", "right", "far-right", "slight-left", "left", "far-left"),
        strict=True,
    )
)

_GO_ORDER = {g.value: i for i, g in enumerate(Go)}
_TURN_ORDER = {t.value: i for i, t in enumerate((Turn.NIL, *[t for t in Turn if t != Turn.NIL]))}


def raction_key(go: str, turn: str) -> RActionKey:
    """The r-action ``(go, turn)``; ValueError when either is not one of the paper's values."""
    if go not in _GO_ORDER:
        raise ValueError(f"go: expected one of {', '.join(_GO_ORDER)}, got {go!r}")
    if turn not in _TURN_ORDER:
        raise ValueError(f"turn: expected one of {', '.join(_TURN_ORDER)}, got {turn!r}")
    return RActionKey(go, turn)


def command_of(action: RActionKey) -> tuple[float, float]:
    """``(speed m/s, turn rad)`` that executes ``action`` for one control step (Section 5.1)."""
    return Go(action.go).speed, math.radians(Turn(action.turn).degrees)


def canonical_order(action: RActionKey) -> tuple[int, int]:
    """A fixed order of all (go, turn) pairs: go front, nil, back; turn nil, then as
    :class:`~tsrrlca.relational.rstate.Turn` lists them. Used to break ties the same way
    every time."""
    return _GO_ORDER[action.go], _TURN_ORDER[action.turn]


def demonstrated_order(counts: Mapping[RActionKey, int]) -> tuple[RActionKey, ...]:
    """The r-actions of ``counts`` (r-action -> registers), most demonstrated first, ties in
    :func:`canonical_order`: the order in which a greedy choice breaks ties."""
    return tuple(sorted(counts, key=lambda a: (-counts[a], canonical_order(a))))


def action_label(action: RActionKey) -> str:
    """``"(front, slight-left)"``: an r-action as the paper writes a (go, turn) pair."""
    return f"({action.go}, {action.turn})"


class AllActions:
    """RRL: the 8 r-actions of :data:`ALL_RACTIONS` in every r-state."""

    kind = "all"

    def offered(self, key: RStateKey) -> tuple[RActionKey, ...]:
        """The r-actions offered in the r-state ``key``: always all 8."""
        return ALL_RACTIONS


class DemonstratedActions:
    """TS-RRLCA: in each r-state, the r-actions the trace DB holds for it.

    The DB's r-actions are read once, when this is built (:meth:`from_db`), and kept in
    memory, most demonstrated first (:func:`demonstrated_order`); :meth:`add` records an
    r-state met later (guided by the teacher, or given all r-actions) so that the next visit
    finds it.

    Args:
        offered: r-state key -> the r-actions offered there, in tie-breaking order.
    """

    kind = "demonstrated"

    def __init__(self, offered: Mapping[RStateKey, Iterable[RActionKey]] | None = None) -> None:
        self._offered: dict[RStateKey, tuple[RActionKey, ...]] = {
            key: tuple(actions) for key, actions in (offered or {}).items()
        }

    @classmethod
    def from_db(cls, db: TraceDB, exclude: Iterable[RActionKey] = ()) -> DemonstratedActions:
        """The r-actions of every r-state in ``db`` (one DB look-up per r-state), without
        those in ``exclude``; an r-state left with none is not offered at all."""
        left_out = set(exclude)
        offered = {}
        for key in db.rstate_keys():
            counts = {a: n for a, n in db.ractions(key).items() if a not in left_out}
            if counts:
                offered[key] = demonstrated_order(counts)
        return cls(offered)

    def offered(self, key: RStateKey) -> tuple[RActionKey, ...] | None:
        """The r-actions demonstrated in the r-state ``key``, or None for an r-state the DB
        does not hold."""
        return self._offered.get(key)

    def add(self, key: RStateKey, actions: Iterable[RActionKey]) -> tuple[RActionKey, ...]:
        """Offer ``actions`` in the r-state ``key`` from now on (after those it had)."""
        known = self._offered.get(key, ())
        merged = known + tuple(a for a in actions if a not in known)
        self._offered[key] = merged
        return merged

    def __iter__(self) -> Iterator[RStateKey]:
        """The r-states with offered r-actions, in the order they were added."""
        return iter(self._offered)

    def pairs(self) -> int:
        """How many r-state/r-action pairs are offered in all."""
        return sum(len(a) for a in self._offered.values())

    def __len__(self) -> int:
        return len(self._offered)
