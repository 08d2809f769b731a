"""A tabular Q-function over r-states (or grid cells) and r-actions.

``Q[state][action]`` is a float, added when a state is first met with the actions offered there,
each at the initial value (the paper initialises Q to -1). States are any hashable value: an
:class:`~tsrrlca.relational.rstate.RStateKey` for rQ-learning, a cell index for the grid
baseline; actions are :class:`~tsrrlca.relational.rstate.RActionKey`.

The order in which a state's actions were added is the order in which ties are broken by
:meth:`QTable.best` (the learned greedy policy, deterministic); :meth:`QTable.greedy` breaks ties
at random with a passed generator (the behaviour policy while learning). Each pair also counts
its updates, which tells a reader of the policy how much experience a value rests on.
"""

from __future__ import annotations

from collections.abc import Hashable, Iterable, Iterator

import numpy as np

from tsrrlca.relational.rstate import RActionKey


class QTable:
    """Q-values of state/action pairs, with update counts.

    Args:
        initial: the value a pair starts with (the paper: -1).
    """

    def __init__(self, initial: float = -1.0) -> None:
        self.initial = float(initial)
        self._q: dict[Hashable, dict[RActionKey, float]] = {}
        self._n: dict[Hashable, dict[RActionKey, int]] = {}

    # ------------------------------------------------------------------ the table
    def add(self, state: Hashable, actions: Iterable[RActionKey]) -> dict[RActionKey, float]:
        """Make sure ``state`` holds every one of ``actions`` (new ones at :attr:`initial`,
        after those it had); returns the state's values."""
        values = self._q.setdefault(state, {})
        counts = self._n.setdefault(state, {})
        for action in actions:
            if action not in values:
                values[action] = self.initial
                counts[action] = 0
        return values

    def set(self, state: Hashable, action: RActionKey, value: float, updates: int = 0) -> None:
        """Set one pair's value and update count (used when a saved table is read back)."""
        self._q.setdefault(state, {})[action] = float(value)
        self._n.setdefault(state, {})[action] = int(updates)

    def __contains__(self, state: object) -> bool:
        return state in self._q

    def __len__(self) -> int:
        """How many states the table holds."""
        return len(self._q)

    def states(self) -> Iterator[Hashable]:
        """The states, in the order they were added."""
        return iter(self._q)

    def values(self, state: Hashable) -> dict[RActionKey, float]:
        """The Q-values of ``state`` (KeyError for a state the table does not hold)."""
        return self._q[state]

    def updates(self, state: Hashable) -> dict[RActionKey, int]:
        """How many times each pair of ``state`` was updated."""
        return self._n[state]

    def pairs(self) -> int:
        """How many state/action pairs the table holds."""
        return sum(len(v) for v in self._q.values())

    def accumulated(self) -> float:
        """The sum of all Q-values: the paper's "accumulated Q-values" (Figure 7)."""
        return float(sum(sum(v.values()) for v in self._q.values()))

    # ------------------------------------------------------------------ choosing
    def best(self, state: Hashable, min_updates: int = 0) -> tuple[RActionKey, float]:
        """The greedy action of ``state`` and its value; ties go to the action added first.

        With ``min_updates`` > 0 the choice is bootstrapped on the baseline, the action added
        first (TS-RRLCA adds the most demonstrated first): another action replaces it only when
        it has been updated at least ``min_updates`` times and its value is higher. This is
        safe policy improvement with baseline bootstrapping (SPIBB, Laroche, Trichelair and
        Tachet des Combes, ICML 2019) in its simplest, deterministic form: where the learner
        has too few samples to trust an estimate, it keeps the demonstrated behaviour.
        """
        values = self._q[state]
        if min_updates > 0:
            counts = self._n[state]
            first = next(iter(values))
            trusted = [a for a in values if a == first or counts[a] >= min_updates]
            action = max(trusted, key=values.__getitem__)
        else:
            action = max(values, key=values.__getitem__)  # max keeps the first of equal values
        return action, values[action]

    def greedy(self, state: Hashable, rng: np.random.Generator) -> RActionKey:
        """A greedy action of ``state``, ties broken uniformly at random with ``rng``."""
        values = self._q[state]
        top = max(values.values())
        tied = [a for a, q in values.items() if q == top]
        return tied[0] if len(tied) == 1 else tied[int(rng.integers(len(tied)))]

    def epsilon_greedy(
        self, state: Hashable, epsilon: float, rng: np.random.Generator
    ) -> RActionKey:
        """With probability ``epsilon`` an action of ``state`` uniformly at random, else
        :meth:`greedy` (both draws from ``rng``)."""
        if rng.random() < epsilon:
            actions = list(self._q[state])
            return actions[int(rng.integers(len(actions)))]
        return self.greedy(state, rng)

    def max_value(self, state: Hashable) -> float:
        """``max_a Q(state, a)``."""
        return max(self._q[state].values())

    # ------------------------------------------------------------------ learning
    def update(self, state: Hashable, action: RActionKey, target: float, alpha: float) -> float:
        """``Q(s, a) <- Q(s, a) + alpha (target - Q(s, a))``; returns the new value."""
        values = self._q[state]
        value = values[action] + alpha * (target - values[action])
        values[action] = value
        self._n[state][action] += 1
        return value

    def copy(self) -> QTable:
        """An independent copy."""
        other = QTable(self.initial)
        other._q = {s: dict(v) for s, v in self._q.items()}
        other._n = {s: dict(v) for s, v in self._n.items()}
        return other

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, QTable):
            return NotImplemented
        return (
            self.initial == other.initial
            and list(self._q) == list(other._q)
            and all(list(self._q[s].items()) == list(other._q[s].items()) for s in self._q)
            and self._n == other._n
        )

    __hash__ = None  # type: ignore[assignment]  (mutable)
