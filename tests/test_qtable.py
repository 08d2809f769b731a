"""The Q-table and the r-action sets: initial values, the update rule by hand, tie-breaking,
exploration, the paper's 8 r-actions and how an r-action is executed in the simulator."""

from __future__ import annotations

import math
from collections import Counter

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from tsrrlca.learning.actions import (
    ALL_RACTIONS,
    RACTION_NAMES,
    STANDSTILL,
    AllActions,
    DemonstratedActions,
    command_of,
    demonstrated_order,
    raction_key,
)
from tsrrlca.learning.qtable import QTable
from tsrrlca.relational.rstate import RActionKey
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.world import World

FRONT = RActionKey("front", "nil")
LEFT = RActionKey("nil", "left")
RIGHT = RActionKey("nil", "right")
FRONT_LEFT = RActionKey("front", "slight-left")


def test_states_start_at_the_initial_value_in_the_order_offered() -> None:
    q = QTable(-1.0)
    q.add("s", [LEFT, FRONT])
    assert list(q.values("s").items()) == [(LEFT, -1.0), (FRONT, -1.0)]
    q.update("s", FRONT, 10.0, 0.5)
    q.add("s", [FRONT, RIGHT])  # existing values are kept, new actions appended
    assert list(q.values("s").items()) == [(LEFT, -1.0), (FRONT, 4.5), (RIGHT, -1.0)]
    assert q.pairs() == 3 and len(q) == 1 and "s" in q and "t" not in q


def test_the_update_is_the_paper_rule_worked_by_hand() -> None:
    # Q(s,a) = -1, reward 0, max Q(s') = -1: -1 + 0.1 * (0 + 0.9 * -1 - (-1)) = -0.99.
    q = QTable(-1.0)
    q.add("s", [FRONT])
    q.add("t", [FRONT, LEFT])
    target = 0.0 + 0.9 * q.max_value("t")
    assert q.update("s", FRONT, target, 0.1) == pytest.approx(-0.99, abs=1e-15)
    # A hit: -0.99 + 0.1 * (-20 + 0.9 * -1 + 0.99) = -0.99 - 1.991 = -2.981.
    assert q.update("s", FRONT, -20.0 + 0.9 * -1.0, 0.1) == pytest.approx(-2.981, abs=1e-12)
    # Reaching the goal: no bootstrap, -1 + 0.1 * (100 + 1) = 9.1.
    assert q.update("t", LEFT, 100.0, 0.1) == pytest.approx(9.1, abs=1e-12)
    assert q.updates("s") == {FRONT: 2}
    assert q.updates("t") == {FRONT: 0, LEFT: 1}
    assert q.accumulated() == pytest.approx(-2.981 - 1.0 + 9.1)


@given(
    st.floats(-100, 100),
    st.floats(-200, 200),
    st.floats(0.0, 1.0),
)
def test_an_update_moves_the_value_towards_the_target(value: float, target: float, alpha: float):
    q = QTable(value)
    q.add("s", [FRONT])
    new = q.update("s", FRONT, target, alpha)
    assert min(value, target) - 1e-9 <= new <= max(value, target) + 1e-9
    assert abs(target - new) == pytest.approx((1 - alpha) * abs(target - value), abs=1e-9)


def test_best_breaks_ties_by_the_order_offered_and_greedy_at_random() -> None:
    q = QTable(-1.0)
    q.add("s", [LEFT, FRONT, RIGHT])
    assert q.best("s") == (LEFT, -1.0)
    q.set("s", RIGHT, 3.0)
    q.set("s", FRONT, 3.0)
    assert q.best("s") == (FRONT, 3.0)
    rng = np.random.default_rng(1)
    picks = Counter(q.greedy("s", rng) for _ in range(400))
    assert set(picks) == {FRONT, RIGHT}  # only the tied maxima, both of them
    assert 150 < picks[FRONT] < 250


def test_epsilon_greedy_explores_uniformly_and_exploits_otherwise() -> None:
    q = QTable(0.0)
    q.add("s", ALL_RACTIONS)
    q.set("s", LEFT, 5.0)
    rng = np.random.default_rng(2)
    assert all(q.epsilon_greedy("s", 0.0, rng) == LEFT for _ in range(50))
    explored = Counter(q.epsilon_greedy("s", 1.0, rng) for _ in range(8000))
    assert set(explored) == set(ALL_RACTIONS)
    assert all(800 < n < 1200 for n in explored.values())
    mixed = Counter(q.epsilon_greedy("s", 0.1, rng) for _ in range(10_000))
    # greedy 90% of the time, plus its share (1/8) of the 10% exploration
    assert mixed[LEFT] / 10_000 == pytest.approx(0.9 + 0.1 / 8, abs=0.015)


def test_copy_and_equality() -> None:
    q = QTable(-1.0)
    q.add("s", [FRONT, LEFT])
    other = q.copy()
    assert other == q
    other.update("s", FRONT, 1.0, 0.1)
    assert other != q
    reordered = QTable(-1.0)
    reordered.add("s", [LEFT, FRONT])
    assert reordered != q  # the order of the actions is part of the table (tie-breaking)


# ------------------------------------------------------------------ the r-action sets


def test_the_eight_ractions_of_the_paper() -> None:
    assert len(set(ALL_RACTIONS)) == 8
    assert [RACTION_NAMES[a] for a in ALL_RACTIONS] == [
        "front",
        "back",
        "slight-right",
        "right",
        "far-right",
        "slight-left",
        "left",
        "far-left",
    ]
    assert STANDSTILL not in ALL_RACTIONS
    assert AllActions().offered(object()) == ALL_RACTIONS  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("go", "turn", "speed", "degrees"),
    [
        ("front", "nil", 0.5, 0.0),
        ("back", "nil", -0.5, 0.0),
        ("nil", "slight-right", 0.0, -45.0),
        ("nil", "right", 0.0, -90.0),
        ("nil", "far-right", 0.0, -135.0),
        ("nil", "slight-left", 0.0, 45.0),
        ("nil", "left", 0.0, 90.0),
        ("nil", "far-left", 0.0, 135.0),
        ("front", "slight-left", 0.5, 45.0),
    ],
)
def test_ractions_execute_as_section_5_1_says(go, turn, speed, degrees) -> None:
    got_speed, got_turn = command_of(raction_key(go, turn))
    assert got_speed == speed
    assert got_turn == pytest.approx(math.radians(degrees))


def test_executed_ractions_move_the_simulated_robot_as_the_paper_counts(box_map, rng) -> None:
    """front: 25 cm in one step (the grid's cell); left: a quarter turn."""
    world = World(box_map, rng=rng)
    world.reset(Pose(2.0, 2.0, 0.0))
    world.step(*command_of(FRONT))
    assert world.pose.x == pytest.approx(2.25, abs=0.02)
    assert world.pose.y == pytest.approx(2.0, abs=0.005)
    world.step(*command_of(LEFT))
    assert world.pose.theta == pytest.approx(math.pi / 2, abs=math.radians(2))
    assert math.hypot(world.pose.x - 2.25, world.pose.y - 2.0) < 0.03


def test_raction_key_names_what_is_wrong() -> None:
    with pytest.raises(ValueError, match="go: expected one of front, nil, back, got 'fast'"):
        raction_key("fast", "nil")
    with pytest.raises(ValueError, match="turn: expected"):
        raction_key("front", "up")


def test_demonstrated_actions_most_demonstrated_first_then_a_fixed_order() -> None:
    counts = {LEFT: 2, FRONT_LEFT: 5, FRONT: 2, STANDSTILL: 1}
    assert demonstrated_order(counts) == (FRONT_LEFT, FRONT, LEFT, STANDSTILL)
    offered = DemonstratedActions({"s": demonstrated_order(counts)})
    assert offered.offered("s") == (FRONT_LEFT, FRONT, LEFT, STANDSTILL)
    assert offered.offered("unknown") is None
    assert offered.add("t", [RIGHT]) == (RIGHT,)
    assert offered.add("t", [RIGHT, FRONT]) == (RIGHT, FRONT)
    assert list(offered) == ["s", "t"] and len(offered) == 2 and offered.pairs() == 6


def test_baseline_bootstrapping_keeps_the_demonstrated_choice_until_trusted() -> None:
    demonstrated, other = RActionKey("front", "nil"), RActionKey("nil", "left")
    table = QTable()
    table.add("s", [demonstrated, other])  # the most demonstrated first
    table.set("s", demonstrated, -1.0, updates=3)
    table.set("s", other, 5.0, updates=9)
    assert table.best("s")[0] == other  # plain greedy: the higher value
    assert table.best("s", min_updates=10)[0] == demonstrated  # 9 updates: not trusted yet
    assert table.best("s", min_updates=9)[0] == other
    table.set("s", other, -2.0, updates=50)
    assert table.best("s", min_updates=10)[0] == demonstrated  # trusted, but worse
