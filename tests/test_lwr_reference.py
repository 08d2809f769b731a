"""The continuous decision returns what it returned before it was made faster.

``tests/data/lwr-reference.json`` holds :func:`continuous_action`'s figures on the fixed inputs
of ``tests/lwr_cases.py`` (every option set, 0 to 1,000 registers, noisy measurements,
partial correspondence, hidden and unusable elements) as the implementation at revision 2ab6bb5
computed them; the decision must agree to 1e-12 (m/s, rad, m) with the same registers used.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from lwr_cases import CHOSEN, SIZES, option_sets, registers, robots, summary

from tsrrlca.control.lwr import RegisterSet, continuous_action
from tsrrlca.relational.rstate import RActionKey

REFERENCE = json.loads(
    (Path(__file__).parent / "data" / "lwr-reference.json").read_text(encoding="utf-8")
)["cases"]
TOLERANCE = 1e-12


def _close(got: float, expected: float | str) -> bool:
    expected = float(expected)
    if math.isnan(expected) or math.isinf(expected):
        return got == expected or (math.isnan(got) and math.isnan(expected))
    return abs(got - expected) <= TOLERANCE * max(1.0, abs(expected))


def test_the_reference_covers_every_size_and_option_set() -> None:
    assert {c["registers"] for c in REFERENCE} == set(SIZES)
    assert {c["options"] for c in REFERENCE} == set(option_sets())
    assert sum(c["n_used"] > 0 for c in REFERENCE) > 100


@pytest.mark.parametrize("n", SIZES)
def test_decisions_agree_with_the_reference(n: int) -> None:
    regs = registers(n)
    options = option_sets()
    deciders = robots()
    prepared = {}
    cases = [c for c in REFERENCE if c["registers"] == n]
    assert cases
    for case in cases:
        opts = options[case["options"]]
        if case["options"] not in prepared:
            prepared[case["options"]] = RegisterSet.from_registers(regs, opts)
        action = continuous_action(deciders[case["robot"]], CHOSEN, prepared[case["options"]], opts)
        where = f"{n} registers, {case['options']}, robot {case['robot']}"
        assert _close(action.speed, case["speed"]), where
        assert _close(action.turn_rad, case["turn_rad"]), where
        assert action.n_used == case["n_used"], where
        assert action.clamped == case["clamped"], where
        got = summary(action.distances, action.weights)
        for field in ("finite", "inf", "nan"):
            assert got[field] == case[field], (where, field)
        for field in ("distance_sum", "distance_moment", "weight_sum", "weight_moment"):
            assert _close(got[field], case[field]), (where, field)
        for field in ("distances", "weights"):
            if field in case:
                assert len(got[field]) == len(case[field])
                assert all(
                    _close(float(g), e) for g, e in zip(got[field], case[field], strict=True)
                ), (where, field)


def test_a_kept_register_set_decides_as_a_fresh_one() -> None:
    """The element table keeps each mask's registers for the next call; alternating masks
    (two r-actions, all registers) give what a set built for that call gives."""
    regs = registers(60)
    kept = RegisterSet.from_registers(regs)
    other = RActionKey("front", "nil")
    for robot in robots() * 2:
        for chosen in (CHOSEN, other):
            fresh = continuous_action(robot, chosen, RegisterSet.from_registers(regs))
            again = continuous_action(robot, chosen, kept)
            assert again.speed == fresh.speed and again.turn_rad == fresh.turn_rad
            assert summary(again.distances, again.weights) == summary(
                fresh.distances, fresh.weights
            )
