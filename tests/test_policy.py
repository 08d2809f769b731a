"""Saved policies: they load back identical, and a bad file is refused naming file and field."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tsrrlca.learning.actions import ALL_RACTIONS
from tsrrlca.learning.policy import (
    POLICY_FORMAT,
    Policy,
    PolicyError,
    load_policy,
    relational_representation,
    save_policy,
)
from tsrrlca.learning.qtable import QTable
from tsrrlca.relational.prolog import bridge
from tsrrlca.relational.rstate import FrameFacts, RActionKey, RStateKey
from tsrrlca.sim.geometry import Pose
from tsrrlca.vocabulary import Landmark, Place

# Q-values whose shortest decimal forms are long: a round trip must keep every bit.
AWKWARD = [0.1 + 0.2, -1e-17, -123.456789012345, 1 / 3, 99.99999999999999, -1.0]


def frame(door_distance: float, goal: tuple[float, float], place: Place) -> FrameFacts:
    """A door (two discontinuities 0.8 m apart) ahead and a wall; the goal point given."""
    landmarks = (
        Landmark(door_distance, -12.0, 1.0, "r"),
        Landmark(door_distance, 12.0, 1.0, "l"),
        Landmark(2.0, 60.0, 2.0, "w"),
    )
    return FrameFacts(landmarks, place, Pose(0.0, 0.0, 0.0), goal, 0.0, 0.0)


@pytest.fixture(scope="module")
def keys() -> list[RStateKey]:
    """Keys of real r-states, as the Prolog predicates give them."""
    prolog = bridge()
    frames = [
        frame(1.2, (5.0, 0.0), Place.ROOM),
        frame(3.0, (0.0, 6.0), Place.CORRIDOR),
        frame(1.2, (0.2, 0.1), Place.DOOR),
    ]
    found = [prolog.rstate(f).key for f in frames]
    assert len(set(found)) == 3
    return found


def relational_policy(keys: list[RStateKey]) -> Policy:
    qtable = QTable(-1.0)
    for i, key in enumerate(keys):
        actions = ALL_RACTIONS[: 2 + 3 * i]
        qtable.add(key, actions)
        for j, action in enumerate(actions):
            qtable.set(key, action, AWKWARD[(i + j) % len(AWKWARD)], updates=i * 10 + j)
    return Policy(
        "tsrrlca",
        "navigate",
        qtable,
        learned_from={"db": "/data/nav.db", "db_registers": 918, "seed": 7, "iterations": 2000},
        parameters={"alpha": 0.1, "gamma": 0.9, "epsilon": 0.1},
        representation=relational_representation(bridge().settings()),
    )


def test_a_relational_policy_loads_back_identical(keys, tmp_path: Path) -> None:
    policy = relational_policy(keys)
    path = save_policy(policy, tmp_path / "policy.json")
    loaded = load_policy(path)
    assert loaded == policy
    assert loaded.qtable == policy.qtable  # values, update counts and the order of actions
    for key in keys:
        assert loaded.choose(key) == policy.choose(key)
        assert list(loaded.qtable.values(key)) == list(policy.qtable.values(key))
    assert load_policy(tmp_path) == policy  # a run directory's policy.json
    data = json.loads(path.read_text())
    assert data["format"] == POLICY_FORMAT and data["version"] == 1
    assert data["learned_from"]["seed"] == 7 and data["method"] == "tsrrlca"
    assert data["representation"]["key_fields"] == list(RStateKey._fields)


def test_a_grid_policy_loads_back_identical(tmp_path: Path) -> None:
    qtable = QTable(-1.0)
    for state in (0, 17, 17_279):
        qtable.add(state, ALL_RACTIONS)
        qtable.set(state, ALL_RACTIONS[state % 8], 5.0 + AWKWARD[state % 6], updates=3)
    policy = Policy("rl", "navigate", qtable, {"seed": 1}, {}, {"columns": 60, "rows": 36})
    loaded = load_policy(save_policy(policy, tmp_path / "rl.json"))
    assert loaded == policy and loaded.state_kind == "grid-cell"
    assert loaded.choose(17) == ALL_RACTIONS[1] and loaded.choose(5) is None


def write(tmp_path: Path, data: object) -> Path:
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    return path


def valid(keys: list[RStateKey]) -> dict:
    return relational_policy(keys).to_json()


@pytest.mark.parametrize(
    ("change", "field", "expected"),
    [
        (lambda d: d.update(format="other"), "format", "'tsrrlca-policy'"),
        (lambda d: d.update(version=2), "version", "1"),
        (lambda d: d.update(method="dqn"), "method", "one of tsrrlca, rrl, rl"),
        (lambda d: d.update(task="dance"), "task", "one of navigate, follow"),
        (lambda d: d.update(state_kind="grid-cell"), "state_kind", "'rstate'"),
        (lambda d: d.pop("learned_from"), "learned_from", "a dict"),
        (lambda d: d.update(q_init="minus one"), "q_init", "a number"),
        (
            lambda d: d["representation"].update(key_fields=["place", "doors"]),
            "representation.key_fields",
            "the r-state key fields",
        ),
        (lambda d: d["states"][1]["state"].pop("doors"), "states[1].state", "the fields"),
        (
            lambda d: d["states"][0]["ractions"][1].__setitem__(0, "fast"),
            "states[0].ractions[1]",
            "an r-action",
        ),
        (
            lambda d: d["states"][0]["ractions"][0].__setitem__(2, "high"),
            "states[0].ractions[0][2]",
            "a finite Q-value",
        ),
        (
            lambda d: d["states"][2]["ractions"][0].__setitem__(3, -1),
            "states[2].ractions[0][3]",
            "an update count",
        ),
        (lambda d: d["states"][2].update(ractions=[]), "states[2].ractions", "at least one"),
        (lambda d: d["states"].append(d["states"][0]), "states[3].state", "each state once"),
        (
            lambda d: d["states"][0]["ractions"].append(d["states"][0]["ractions"][0]),
            "states[0].ractions[2]",
            "each r-action once",
        ),
    ],
)
def test_a_bad_policy_is_refused_naming_file_and_field(keys, tmp_path, change, field, expected):
    data = valid(keys)
    change(data)
    path = write(tmp_path, data)
    with pytest.raises(PolicyError) as error:
        load_policy(path)
    message = str(error.value)
    assert message.startswith(f"{path}: field {field!r}: expected {expected}"), message


def test_unreadable_policies_are_refused(tmp_path: Path) -> None:
    with pytest.raises(PolicyError, match="cannot read the policy"):
        load_policy(tmp_path / "missing.json")
    (tmp_path / "broken.json").write_text('{"format": ')
    with pytest.raises(PolicyError, match=r"broken.json: not JSON \(line 1"):
        load_policy(tmp_path / "broken.json")
    (tmp_path / "list.json").write_text("[]")
    with pytest.raises(PolicyError, match="the policy: expected an object"):
        load_policy(tmp_path / "list.json")
    nan = valid_text_with_nan()
    (tmp_path / "nan.json").write_text(nan)
    with pytest.raises(PolicyError, match="a finite Q-value"):
        load_policy(tmp_path / "nan.json")


def valid_text_with_nan() -> str:
    qtable = QTable(-1.0)
    qtable.add(3, [RActionKey("front", "nil")])
    text = json.dumps(Policy("rl", "navigate", qtable).to_json())
    return text.replace('"nil", -1.0, 0]', '"nil", NaN, 0]')
