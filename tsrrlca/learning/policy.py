"""The saved policy: a learned Q-table with what it was learned from, as JSON.

A run of ``tsrrlca learn`` writes ``RUN/policy.json`` (at every checkpoint, atomically).
Format ``tsrrlca-policy``, version 1::

    {
      "format": "tsrrlca-policy",
      "version": 1,
      "method": "tsrrlca",                      # tsrrlca | rrl | rl
      "task": "navigate",                       # navigate | follow
      "state_kind": "rstate",                   # rstate (tsrrlca, rrl) | grid-cell (rl)
      "learned_from": {"db": "...", "db_registers": 918, "db_rstates": 246, "map": "map1",
                       "seed": 0, "iterations": 20000, "episodes": 311, ...},
      "parameters": {"alpha": 0.1, "gamma": 0.9, "epsilon": 0.1, "q_init": -1.0, ...},
      "representation": {"key_fields": ["place", "doors", ...], "relational_settings": {...}},
      "states": [
        {"state": {"place": "in-room", "doors": [["front", "close"]], ...},
         "ractions": [["front", "nil", 12.5, 40], ["nil", "left", -0.95, 3]]},
        ...
      ]
    }

Each state lists its r-actions as ``[go, turn, Q, updates]`` in the order the learner offered
them (which is how the greedy choice breaks ties). An r-state is its key
(:class:`~tsrrlca.relational.rstate.RStateKey`, written field by field); a grid cell is its
index (``representation`` then holds the grid). Numbers are written as Python's shortest
round-trip text, so a policy loads back identical.

:func:`load_policy` checks everything and raises :class:`PolicyError` naming the file and the
field; a policy learned with different r-state key fields than this tsrrlca's is refused.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Hashable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tsrrlca.atomic import atomic_write_json
from tsrrlca.errors import TsrrlcaError
from tsrrlca.learning.actions import raction_key
from tsrrlca.learning.episodes import TASKS
from tsrrlca.learning.qtable import QTable
from tsrrlca.relational.rstate import RActionKey, RStateKey

POLICY_FORMAT = "tsrrlca-policy"
POLICY_VERSION = 1
#: The learners: the paper's TS-RRLCA, RRL (all 8 r-actions) and RL (grid cells).
METHODS = ("tsrrlca", "rrl", "rl")
#: What the states of each method are.
STATE_KINDS = {"tsrrlca": "rstate", "rrl": "rstate", "rl": "grid-cell"}
POLICY_NAME = "policy.json"


class PolicyError(TsrrlcaError):
    """A policy file that cannot be read: names the file, the field and what was expected."""


@dataclass
class Policy:
    """A learned Q-table and its provenance.

    Attributes:
        method: ``tsrrlca``, ``rrl`` or ``rl``.
        task: ``navigate`` or ``follow``.
        qtable: the Q-values (r-state keys or grid cell indices -> r-action -> Q).
        learned_from: DB, map, seed, iterations, episodes, ... (JSON values).
        parameters: the learner's parameters (JSON values).
        representation: r-states: ``key_fields`` and ``relational_settings``; grid cells: the
            grid (cell size, columns, rows, heading sectors, goal).
    """

    method: str
    task: str
    qtable: QTable
    learned_from: dict[str, Any] = field(default_factory=dict)
    parameters: dict[str, Any] = field(default_factory=dict)
    representation: dict[str, Any] = field(default_factory=dict)

    @property
    def state_kind(self) -> str:
        return STATE_KINDS[self.method]

    def choose(self, state: Hashable) -> RActionKey | None:
        """The greedy r-action in ``state``, or None for a state the policy does not hold
        (bootstrapped on the demonstrated r-action when the learner's parameter
        ``min_updates`` says so, :meth:`QTable.best`)."""
        if state not in self.qtable:
            return None
        return self.qtable.best(state, int(self.parameters.get("min_updates", 0)))[0]

    def to_json(self) -> dict[str, Any]:
        states = []
        for state in self.qtable.states():
            values, counts = self.qtable.values(state), self.qtable.updates(state)
            states.append(
                {
                    "state": _state_to_json(state, self.state_kind),
                    "ractions": [[a.go, a.turn, q, counts[a]] for a, q in values.items()],
                }
            )
        return {
            "format": POLICY_FORMAT,
            "version": POLICY_VERSION,
            "method": self.method,
            "task": self.task,
            "state_kind": self.state_kind,
            "q_init": self.qtable.initial,
            "learned_from": self.learned_from,
            "parameters": self.parameters,
            "representation": self.representation,
            "states": states,
        }


def relational_representation(settings: Any) -> dict[str, Any]:
    """The ``representation`` of an r-state policy: the key's fields and the settings of the
    r-state predicates it was learned with (a dataclass such as ``RelationalSettings``)."""
    values = {}
    for name in getattr(settings, "__dataclass_fields__", {}):
        value = getattr(settings, name)
        values[name] = list(value) if isinstance(value, tuple) else value
    return {"key_fields": list(RStateKey._fields), "relational_settings": values}


# ---------------------------------------------------------------------- writing


def save_policy(policy: Policy, path: str | os.PathLike[str]) -> Path:
    """Write ``policy`` to ``path`` (JSON, atomically)."""
    return atomic_write_json(path, policy.to_json(), indent=None)


# ---------------------------------------------------------------------- reading


def policy_path(path: str | os.PathLike[str]) -> Path:
    """``path`` itself, or ``path/policy.json`` for a run directory."""
    path = Path(path)
    return path / POLICY_NAME if path.is_dir() else path


def load_policy(path: str | os.PathLike[str]) -> Policy:
    """Read and check a policy file (or a run directory's ``policy.json``).

    Raises:
        PolicyError: the file is missing, not JSON, or a field is missing or wrong (named).
    """
    path = policy_path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise PolicyError(f"{path}: cannot read the policy ({exc.strerror})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise PolicyError(f"{path}: not JSON (line {exc.lineno}: {exc.msg})") from None
    return policy_from_json(data, str(path))


def policy_from_json(data: Any, where: str) -> Policy:
    """A :class:`Policy` from its JSON form; ``where`` names the source in errors."""
    check = _Checker(where)
    check.kind(data, dict, "", "an object")
    fmt = check.get(data, "format", str)
    if fmt != POLICY_FORMAT:
        check.fail("format", f"{POLICY_FORMAT!r}", repr(fmt))
    version = check.get(data, "version", int)
    if version != POLICY_VERSION:
        check.fail("version", f"{POLICY_VERSION} (this tsrrlca reads version 1)", repr(version))
    method = check.choice(data, "method", METHODS)
    task = check.choice(data, "task", TASKS)
    state_kind = check.get(data, "state_kind", str)
    if state_kind != STATE_KINDS[method]:
        check.fail("state_kind", f"{STATE_KINDS[method]!r} for method {method}", repr(state_kind))
    q_init = check.number(data, "q_init")
    learned_from = check.get(data, "learned_from", dict)
    parameters = check.get(data, "parameters", dict)
    representation = check.get(data, "representation", dict)
    if state_kind == "rstate":
        fields = check.get(representation, "key_fields", list, "representation.key_fields")
        if fields != list(RStateKey._fields):
            check.fail(
                "representation.key_fields",
                f"the r-state key fields of this tsrrlca {list(RStateKey._fields)}",
                f"{fields} (the policy was learned with another r-state key)",
            )
    qtable = QTable(q_init)
    states = check.get(data, "states", list)
    for i, item in enumerate(states):
        at = f"states[{i}]"
        check.kind(item, dict, at, "an object")
        if "state" not in item:
            check.fail(f"{at}.state", "a state", "nothing")
        state = _state_from_json(item["state"], state_kind, check, f"{at}.state")
        if state in qtable:
            check.fail(f"{at}.state", "each state once", "a state listed twice")
        ractions = check.get(item, "ractions", list, f"{at}.ractions")
        if not ractions:
            check.fail(f"{at}.ractions", "at least one r-action", "[]")
        for j, entry in enumerate(ractions):
            where_j = f"{at}.ractions[{j}]"
            if not (isinstance(entry, list) and len(entry) == 4):
                check.fail(where_j, "[go, turn, Q, updates]", repr(entry))
            go, turn, q, n = entry
            if not (isinstance(go, str) and isinstance(turn, str)):
                check.fail(where_j, "go and turn as strings", f"{go!r}, {turn!r}")
            try:
                action = raction_key(go, turn)
            except ValueError as exc:
                check.fail(where_j, "an r-action", str(exc))
            if isinstance(q, bool) or not isinstance(q, (int, float)) or not math.isfinite(q):
                check.fail(f"{where_j}[2]", "a finite Q-value", repr(q))
            if isinstance(n, bool) or not isinstance(n, int) or n < 0:
                check.fail(f"{where_j}[3]", "an update count >= 0", repr(n))
            if state in qtable and action in qtable.values(state):
                check.fail(where_j, "each r-action once per state", f"{action} twice")
            qtable.set(state, action, float(q), n)
    return Policy(method, task, qtable, learned_from, parameters, representation)


def _state_to_json(state: Hashable, kind: str) -> Any:
    if kind == "grid-cell":
        return int(state)  # type: ignore[call-overload]
    assert isinstance(state, RStateKey)
    return {name: _plain(value) for name, value in state._asdict().items()}


def _plain(value: Any) -> Any:
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    return value


def _tupled(value: Any) -> Any:
    if isinstance(value, list):
        return tuple(_tupled(v) for v in value)
    return value


def _state_from_json(value: Any, kind: str, check: _Checker, at: str) -> Hashable:
    if kind == "grid-cell":
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            check.fail(at, "a grid cell index >= 0", repr(value))
        return value
    check.kind(value, dict, at, "an r-state key (an object)")
    if sorted(value) != sorted(RStateKey._fields):
        check.fail(at, f"the fields {list(RStateKey._fields)}", f"{sorted(value)}")
    parts = {}
    for name in RStateKey._fields:
        part = value[name]
        if isinstance(part, list):
            part = _tupled(part)
        elif not isinstance(part, (str, bool)):
            check.fail(f"{at}.{name}", "a string, a boolean or a list", repr(part))
        parts[name] = part
    return RStateKey(**parts)


class _Checker:
    """Field checks that raise PolicyError naming the source and the field."""

    def __init__(self, where: str) -> None:
        self.where = where

    def fail(self, name: str, expected: str, got: str) -> None:
        field_text = f"field {name!r}" if name else "the policy"
        raise PolicyError(f"{self.where}: {field_text}: expected {expected}, got {got}")

    def kind(self, value: Any, kind: type, name: str, text: str) -> None:
        if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
            self.fail(name, text, type(value).__name__)

    def get(self, data: dict[str, Any], key: str, kind: type, name: str | None = None) -> Any:
        name = name or key
        if key not in data:
            self.fail(name, f"a {kind.__name__}", "nothing (missing)")
        self.kind(data[key], kind, name, f"a {kind.__name__}")
        return data[key]

    def choice(self, data: dict[str, Any], key: str, options: tuple[str, ...]) -> str:
        value = self.get(data, key, str)
        if value not in options:
            self.fail(key, f"one of {', '.join(options)}", repr(value))
        return value

    def number(self, data: dict[str, Any], key: str) -> float:
        if key not in data:
            self.fail(key, "a number", "nothing (missing)")
        value = data[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(key, "a number", repr(value))
        if not math.isfinite(value):
            self.fail(key, "a finite number", repr(value))
        return float(value)
