"""Locally weighted regression (equations 5-7) against hand-computed values."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tsrrlca.control.lwr import (
    Combination,
    ContinuousAction,
    Kernel,
    Limits,
    LWROptions,
    Registers,
    RegisterSet,
    clamp,
    combine,
    continuous_action,
    executed,
    kernel_weights,
)
from tsrrlca.control.triangulation import Method, TriangulationOptions
from tsrrlca.relational.rstate import (
    Distance,
    Element,
    Go,
    Orientation,
    RAction,
    RActionKey,
    RState,
    Turn,
)
from tsrrlca.relational.trace_db import Register
from tsrrlca.sim.world import SimConfig
from tsrrlca.vocabulary import Place

# --- kernel, combination, limits -------------------------------------------------------------


def test_gaussian_kernel_hand_values() -> None:
    w = kernel_weights([0.0, 0.5, 1.0, 2.0, -1.0, math.inf, math.nan])
    # exp(-0) = 1, exp(-0.25), exp(-1), exp(-4); |d| is used; inf and NaN weigh nothing.
    expected = [1.0, 0.7788007830714049, 0.36787944117144233, 0.01831563888873418]
    assert w == pytest.approx([*expected, 0.36787944117144233, 0.0, 0.0])
    assert kernel_weights([1.0], bandwidth=2.0) == pytest.approx([0.7788007830714049])


def test_tricube_kernel_hand_values() -> None:
    w = kernel_weights([0.0, 0.5, 1.0, 2.0, math.inf], Kernel.TRICUBE)
    # (1 - 0.5^3)^3 = 0.875^3 = 0.669921875; zero from d = h on.
    assert w == pytest.approx([1.0, 0.669921875, 0.0, 0.0, 0.0])
    assert kernel_weights([1.0], "tricube", bandwidth=2.0) == pytest.approx([0.669921875])


DISCRETE = (0.5, 45.0)
VALUES = np.array([[0.4, 30.0], [0.6, 10.0]])
WEIGHTS = np.array([1.0, math.exp(-1.0)])  # registers at d = 0 and d = 1 m


def test_prior_combination_hand_values() -> None:
    # (w0 * 0.5 + 1 * 0.4 + e^-1 * 0.6) / (w0 + 1 + e^-1) with w0 = 1:
    # (0.9 + 0.22072766) / 2.36787944 = 0.47330436; turns (75 + 3.67879441) / 2.36787944.
    speed, turn = combine(DISCRETE, VALUES, WEIGHTS, Combination.PRIOR, prior_weight=1.0)
    assert speed == pytest.approx(0.47330436, abs=1e-8)
    assert turn == pytest.approx(33.22753390, abs=1e-8)
    # w0 = 3: (1.5 + 0.62072766) / 4.36787944.
    speed, _ = combine(DISCRETE, VALUES, WEIGHTS, Combination.PRIOR, prior_weight=3.0)
    assert speed == pytest.approx(2.12072766 / 4.36787944, abs=1e-8)


def test_paper_sum_hand_values() -> None:
    # 0.5 + 0.4 + 0.6 e^-1 and 45 + 30 + 10 e^-1: equations 6-7, not normalised.
    speed, turn = combine(DISCRETE, VALUES, WEIGHTS, Combination.PAPER)
    assert speed == pytest.approx(1.12072766, abs=1e-8)
    assert turn == pytest.approx(78.67879441, abs=1e-8)


def test_combination_without_weights() -> None:
    nothing = np.zeros((0, 2))
    for combination in Combination:
        assert combine(DISCRETE, nothing, np.zeros(0), combination).tolist() == [0.5, 45.0]
    zero = np.zeros(2)
    assert combine(DISCRETE, VALUES, zero, prior_weight=0.0).tolist() == [0.5, 45.0]
    # No prior: the weighted mean of the registers alone.
    speed, turn = combine(DISCRETE, VALUES, np.array([1.0, 1.0]), prior_weight=0.0)
    assert (speed, turn) == pytest.approx((0.5, 20.0))


def test_limits_from_the_simulator() -> None:
    limits = Limits.from_sim()
    assert (limits.max_speed, limits.max_turn_deg) == pytest.approx((0.7, 150.0))
    slower = Limits.from_sim(SimConfig(max_speed=0.5, max_turn_rate=math.radians(100.0)))
    assert (slower.max_speed, slower.max_turn_deg) == pytest.approx((0.5, 50.0))
    with pytest.raises(ValueError, match="max_speed"):
        Limits(-1.0, 10.0)


def test_clamp() -> None:
    limits = Limits(0.7, 150.0)
    assert clamp(1.12, 78.7, limits) == (0.7, 78.7, True)
    assert clamp(-0.9, -200.0, limits) == (-0.7, -150.0, True)
    assert clamp(0.3, -20.0, limits) == (0.3, -20.0, False)


def test_executed_values_of_a_discrete_raction() -> None:
    assert executed(RActionKey("front", "slight-left")) == (0.5, 45.0)
    assert executed(("back", "far-right")) == (-0.5, -135.0)
    # An RAction's own odometer numbers are not the discrete action's executed values.
    assert executed(RAction(Go.NIL, 0.03, Turn.RIGHT, -61.0)) == (0.0, -90.0)


finite = st.floats(min_value=-1e3, max_value=1e3)


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.tuples(finite, finite, st.floats(min_value=0.0, max_value=1.0)), max_size=8),
    finite,
    finite,
    st.floats(min_value=0.0, max_value=10.0),
)
def test_prior_combination_is_a_convex_combination(rows, speed, turn, w0) -> None:
    values = np.array([r[:2] for r in rows]).reshape(len(rows), 2)
    weights = np.array([r[2] for r in rows])
    result = combine((speed, turn), values, weights, Combination.PRIOR, w0)
    positive = weights > 0
    pool = values[positive]
    if w0 > 0 or not positive.any():
        pool = np.vstack([[speed, turn], pool])
    assert np.all(result >= pool.min(axis=0) - 1e-9 * (1 + np.abs(pool).max()))
    assert np.all(result <= pool.max(axis=0) + 1e-9 * (1 + np.abs(pool).max()))


# --- continuous_action on constructed geometry -----------------------------------------------

CORNERS = [(3.0, 1.0), (2.0, 3.0), (2.5, -1.5), (5.0, 0.5)]
LABELS = [
    (Orientation.FRONT, Distance.NEAR),
    (Orientation.LEFT_FRONT, Distance.NEAR),
    (Orientation.RIGHT_FRONT, Distance.NEAR),
    (Orientation.FRONT, Distance.FAR),
]


def rstate_at(x: float, y: float, heading_deg: float, place: Place = Place.ROOM) -> RState:
    """The r-state of a robot at (x, y) seeing the four corners (exact numbers)."""
    corners = []
    for (px, py), label in zip(CORNERS, LABELS, strict=True):
        bearing = math.degrees(math.atan2(py - y, px - x)) - heading_deg
        bearing = (bearing + 180.0) % 360.0 - 180.0
        corners.append(Element(*label, bearing, math.hypot(px - x, py - y)))
    return RState(place, (), (), tuple(corners), (), (Orientation.FRONT, Distance.FAR), False)


def register(x, y, heading, go, speed, turn, turn_deg, place=Place.ROOM) -> Register:
    return Register(rstate_at(x, y, heading, place), RAction(go, speed, turn, turn_deg), "t", 0)


ROBOT = rstate_at(0.0, 0.0, 0.0)
CHOSEN = RActionKey("front", "slight-left")  # executed as 0.5 m/s, 45 deg
REGISTERS = [
    register(0.6, 0.0, 5.0, Go.FRONT, 0.45, Turn.SLIGHT_LEFT, 20.0),  # d = 0.6
    register(0.0, 1.0, -10.0, Go.FRONT, 0.55, Turn.SLIGHT_LEFT, 30.0),  # d = 1
    register(0.3, 0.4, 0.0, Go.FRONT, 0.50, Turn.NIL, 0.0),  # d = 0.5, another r-action
    register(0.1, 0.0, 0.0, Go.FRONT, 0.30, Turn.SLIGHT_LEFT, 40.0, Place.CORRIDOR),  # other key
]
W1, W2, W3 = math.exp(-0.36), math.exp(-1.0), math.exp(-0.25)
W0 = 0.25  # the default prior weight of the discrete action


def test_default_prior_weight() -> None:
    assert LWROptions().prior_weight == W0


def test_default_uses_registers_of_the_chosen_raction() -> None:
    action = continuous_action(ROBOT, CHOSEN, REGISTERS)
    assert isinstance(action, ContinuousAction)
    assert action.distances[:2] == pytest.approx([0.6, 1.0], abs=1e-9)
    # Another r-action and another r-state key: left out, not triangulated.
    assert np.isnan(action.distances[2:]).all()
    assert action.weights == pytest.approx([W1, W2, 0.0, 0.0])
    assert action.n_used == 2
    total = W0 + W1 + W2
    assert action.speed == pytest.approx((W0 * 0.5 + W1 * 0.45 + W2 * 0.55) / total)
    turn = (W0 * 45.0 + W1 * 20.0 + W2 * 30.0) / total
    assert action.turn_deg == pytest.approx(turn)
    assert action.turn_rad == pytest.approx(math.radians(turn))
    assert action.discrete == (0.5, 45.0)
    assert not action.clamped


def test_all_registers_of_the_rstate() -> None:
    action = continuous_action(ROBOT, CHOSEN, REGISTERS, LWROptions(registers=Registers.ALL))
    assert action.distances[:3] == pytest.approx([0.6, 1.0, 0.5], abs=1e-9)
    assert np.isnan(action.distances[3])
    assert action.weights == pytest.approx([W1, W2, W3, 0.0])
    assert action.n_used == 3
    total = W0 + W1 + W2 + W3
    speed = (W0 * 0.5 + W1 * 0.45 + W2 * 0.55 + W3 * 0.5) / total
    assert action.speed == pytest.approx(speed)
    assert action.turn_deg == pytest.approx((W0 * 45.0 + W1 * 20.0 + W2 * 30.0) / total)


def test_paper_sum_with_all_registers_is_clamped() -> None:
    options = LWROptions(combination=Combination.PAPER, registers=Registers.ALL)
    action = continuous_action(ROBOT, CHOSEN, REGISTERS, options)
    speed = 0.5 + W1 * 0.45 + W2 * 0.55 + W3 * 0.5  # 1.27 m/s: over the limit
    assert speed > 0.7
    assert action.speed == pytest.approx(0.7)
    assert action.turn_deg == pytest.approx(45.0 + W1 * 20.0 + W2 * 30.0)
    assert action.clamped


def test_paper_preset() -> None:
    options = LWROptions.paper()
    assert options.combination is Combination.PAPER
    assert options.registers is Registers.ALL
    assert options.triangulation.method is Method.PAPER
    action = continuous_action(ROBOT, CHOSEN, REGISTERS, options)
    assert action.n_used == 3
    assert action.speed == pytest.approx(0.7)


def test_tricube_kernel_end_to_end() -> None:
    action = continuous_action(ROBOT, CHOSEN, REGISTERS, LWROptions(kernel=Kernel.TRICUBE))
    w1 = (1.0 - 0.6**3) ** 3  # the register at 1 m is on the kernel's edge: weight 0
    assert action.weights == pytest.approx([w1, 0.0, 0.0, 0.0])
    assert action.speed == pytest.approx((W0 * 0.5 + w1 * 0.45) / (W0 + w1))


def test_many_registers_sum_beyond_the_limits_average_within() -> None:
    same_place = [register(0.0, 0.0, 0.0, Go.FRONT, 0.5, Turn.LEFT, 100.0)] * 20
    chosen = RActionKey("front", "left")  # 0.5 m/s, 90 deg
    paper = continuous_action(ROBOT, chosen, same_place, LWROptions(combination="paper"))
    # 0.5 + 20 * 0.5 = 10.5 m/s and 90 + 20 * 100 = 2090 deg, cut to the limits.
    assert (paper.speed, paper.turn_deg) == pytest.approx((0.7, 150.0))
    assert paper.clamped
    prior = continuous_action(ROBOT, chosen, same_place)
    assert prior.speed == pytest.approx(0.5)
    assert prior.turn_deg == pytest.approx((W0 * 90.0 + 20 * 100.0) / (W0 + 20))
    assert not prior.clamped


def test_no_registers_keep_the_discrete_action() -> None:
    for registers in ([], REGISTERS[3:]):
        action = continuous_action(ROBOT, CHOSEN, registers)
        assert (action.speed, action.turn_deg) == pytest.approx((0.5, 45.0))
        assert action.n_used == 0
        assert action.weights.shape == action.distances.shape == (len(registers),)


def test_registers_that_cannot_be_triangulated_weigh_nothing() -> None:
    blind = Register(
        RState(Place.ROOM, (), (), (), (), (Orientation.FRONT, Distance.FAR), False),
        RAction(Go.FRONT, 0.6, Turn.SLIGHT_LEFT, 10.0),
        "t",
        1,
    )
    action = continuous_action(ROBOT, CHOSEN, [*REGISTERS, blind])
    assert action.distances[-1] == math.inf
    assert action.weights[-1] == 0.0
    assert action.n_used == 2


def test_register_set_gives_the_same_result() -> None:
    prepared = RegisterSet.from_registers(REGISTERS)
    assert len(prepared) == 4
    for options in (LWROptions(), LWROptions(registers="all"), LWROptions.paper()):
        direct = continuous_action(ROBOT, CHOSEN, REGISTERS, options)
        via_set = continuous_action(ROBOT, CHOSEN, prepared, options)
        assert via_set.speed == pytest.approx(direct.speed)
        assert via_set.turn_rad == pytest.approx(direct.turn_rad)
        assert via_set.weights == pytest.approx(direct.weights)
    # A set prepared for other element kinds is rebuilt for the options given.
    walls_only = RegisterSet(REGISTERS, ("walls",))
    assert continuous_action(ROBOT, CHOSEN, walls_only).n_used == 2


def test_registers_of_another_key() -> None:
    # Regressing over the corridor register's key: only it counts (d = 0.1 m).
    corridor = REGISTERS[3].rstate.key
    action = continuous_action(ROBOT, CHOSEN, REGISTERS, key=corridor)
    w = math.exp(-0.01)
    assert action.weights == pytest.approx([0.0, 0.0, 0.0, w])
    assert action.speed == pytest.approx((W0 * 0.5 + w * 0.30) / (W0 + w))


def test_discrete_raction_as_an_raction() -> None:
    observed = RAction(Go.FRONT, 0.41, Turn.SLIGHT_LEFT, 12.5)
    by_raction = continuous_action(ROBOT, observed, REGISTERS)
    by_key = continuous_action(ROBOT, CHOSEN, REGISTERS)
    assert by_raction.speed == by_key.speed
    assert by_raction.discrete == (0.5, 45.0)


def test_paper_triangulation_changes_the_weights() -> None:
    options = LWROptions(triangulation=TriangulationOptions(method=Method.PAPER))
    action = continuous_action(ROBOT, CHOSEN, REGISTERS, options)
    assert action.n_used == 2
    assert not np.allclose(action.distances[:2], [0.6, 1.0], atol=1e-3)


def test_options_are_checked() -> None:
    with pytest.raises(ValueError, match="bandwidth"):
        LWROptions(bandwidth=0.0)
    with pytest.raises(ValueError, match="prior_weight"):
        LWROptions(prior_weight=-1.0)
    with pytest.raises(ValueError):
        LWROptions(kernel="epanechnikov")
    assert LWROptions(registers="all").registers is Registers.ALL
