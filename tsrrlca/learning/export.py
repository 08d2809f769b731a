"""A learned relational policy as a Prolog file a person can read.

``tsrrlca export-policy RUN -o policy.pl`` writes one rule per r-state of the policy::

    % (front, nil) Q 41.72, 230 updates; (front, slight-left) Q 12.31, 18 updates
    policy(go(front), turn(nil), 41.72) :-
        place('in-corridor'),
        doors_detected([[left, close]]),
        goal_position([front, far]),
        goal_reached(false).

The body is the r-state's description in the paper's words (its key, rstate_key/2, without
the element predicates the key leaves out under the policy's settings), the head the r-action
the policy chooses there with its Q-value, the comment every r-action offered there. Rules are
grouped by place (in-room, in-door, in-corridor, in-intersection), each group headed by how
many r-states it has and what is chosen in them, and ordered within by the goal's position.
The rule text comes from Prolog (``prolog/policy_export.pl``, portray_clause/1).

The file is a module with a pldoc header that says what the policy was learned from. It
needs the r-state predicates loaded (``tsrrlca console --policy FILE`` loads them) and
exports:

* ``policy(?Go, ?Turn, -Q)``: the rules themselves; called, their bodies describe the current
  frame (``set_frame/1``), so it gives the r-action for the frame's r-state;
* ``policy_for_key(+Key, -Go, -Turn, -Q)``: the rule whose body is the description of an
  r-state key (``rstate_key/2``), found by comparing the stored rule bodies.

Only r-state policies (TS-RRLCA, RRL) can be written this way; grid-cell policies (RL) have no
r-states.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tsrrlca.atomic import atomic_write_text
from tsrrlca.errors import TsrrlcaError
from tsrrlca.learning.actions import action_label
from tsrrlca.learning.policy import Policy
from tsrrlca.relational.prolog import PrologBridge, key_to_prolog
from tsrrlca.relational.rstate import Distance, Orientation, RStateKey, key_kinds
from tsrrlca.vocabulary import Place

#: Decimals of the Q-values written.
Q_DECIMALS = 3
#: The element predicates of an r-state and the setting names of the kinds.
ELEMENT_PREDICATES = {
    "doors": "doors_detected",
    "walls": "walls_detected",
    "corners": "corners_detected",
    "obstacles": "obstacles_detected",
}
PLACE_ORDER = [p.value for p in (Place.ROOM, Place.DOOR, Place.CORRIDOR, Place.INTERSECTION)]
_ORIENTATION_ORDER = {o.value: i for i, o in enumerate(Orientation)}
_DISTANCE_ORDER = {d.value: i for i, d in enumerate(Distance)}
METHOD_NAMES = {"tsrrlca": "TS-RRLCA", "rrl": "RRL", "rl": "RL"}
TASK_NAMES = {"navigate": "navigation", "follow": "following"}


@dataclass(frozen=True)
class ExportSummary:
    """What :func:`export_policy` wrote."""

    path: Path
    module: str
    rules: int
    per_place: dict[str, int]
    omitted: tuple[str, ...]


def module_name(path: str | os.PathLike[str]) -> str:
    """A Prolog module name from a file name: lower case letters, digits and ``_``,
    starting with a letter (``nav-seed0.pl`` -> ``nav_seed0``)."""
    stem = re.sub(r"[^a-z0-9_]", "_", Path(path).stem.lower()).strip("_")
    return stem if stem[:1].isalpha() else f"policy_{stem}" if stem else "policy"


def omitted_predicates(policy: Policy) -> tuple[str, ...]:
    """The element predicates that the policy's r-state keys leave out (from the
    ``key_elements`` setting it was learned with; none when it does not say)."""
    settings = policy.representation.get("relational_settings", {})
    kept = settings.get("key_elements")
    if kept is None:
        return ()
    kinds = key_kinds(tuple(kept))
    return tuple(p for kind, p in ELEMENT_PREDICATES.items() if kind not in kinds)


def rule_order(key: RStateKey) -> tuple[Any, ...]:
    """Place (the paper's order), then the goal's orientation and distance, then the rest."""
    place = PLACE_ORDER.index(key.place) if key.place in PLACE_ORDER else len(PLACE_ORDER)
    orientation, distance = key.goal_position
    return (
        place,
        key.place,
        _ORIENTATION_ORDER.get(orientation, 99),
        _DISTANCE_ORDER.get(distance, 99),
        repr(tuple(key)),
    )


def export_policy(
    policy: Policy,
    path: str | os.PathLike[str],
    bridge: PrologBridge,
    *,
    module: str | None = None,
    source: str | None = None,
) -> ExportSummary:
    """Write ``policy`` to ``path`` as Prolog rules (module docstring); ``module`` names the
    Prolog module (default: from the file name), ``source`` says where the policy came from.

    Raises:
        TsrrlcaError: a grid-cell policy, an empty policy, or a bad module name.
    """
    if policy.state_kind != "rstate":
        raise TsrrlcaError(
            f"export-policy: a {METHOD_NAMES[policy.method]} policy's states are grid cells, "
            "not r-states; only TS-RRLCA and RRL policies are written as rules"
        )
    path = Path(path)
    module = module or module_name(path)
    if not re.fullmatch(r"[a-z][a-zA-Z0-9_]*", module):
        raise TsrrlcaError(f"--module {module!r}: expected a Prolog atom like policy_nav")
    keys = sorted(policy.qtable.states(), key=rule_order)  # type: ignore[arg-type]
    if not keys:
        raise TsrrlcaError("export-policy: the policy holds no r-states")
    omitted = omitted_predicates(policy)
    items = []
    for key in keys:
        action, q = policy.qtable.best(key)
        items.append((key_to_prolog(key), action.go, action.turn, round(q, Q_DECIMALS)))
    answer = bridge.query_once(
        "policy_export:policy_rules_text(Items, Omit, Texts, Predicates)",
        {"Items": items, "Omit": list(omitted)},
    )
    texts, predicates = answer["Texts"], [str(p) for p in answer["Predicates"]]

    per_place: dict[str, list[RStateKey]] = {}
    for key in keys:
        per_place.setdefault(key.place, []).append(key)
    lines = [_header(policy, module, len(keys), per_place, omitted, source)]
    lines.append(_preamble(module, predicates, omitted))
    index = 0
    for place, place_keys in per_place.items():
        lines.append(_place_heading(policy, place, place_keys))
        for key in place_keys:
            lines.append(_offered_comment(policy, key))
            lines.append(texts[index].rstrip("\n") + "\n")
            index += 1
    atomic_write_text(path, "\n".join(lines))
    counts = {place: len(k) for place, k in per_place.items()}
    return ExportSummary(path, module, len(keys), counts, omitted)


def _offered_comment(policy: Policy, key: RStateKey) -> str:
    values, updates = policy.qtable.values(key), policy.qtable.updates(key)
    parts = []
    for action, q in values.items():
        n = updates[action]
        tried = f"{n} update{'s' if n != 1 else ''}" if n else "never tried"
        parts.append(f"{action_label(action)} Q {q:.{Q_DECIMALS}f}, {tried}")
    return "% " + "; ".join(parts)


def _place_heading(policy: Policy, place: str, keys: list[RStateKey]) -> str:
    chosen: dict[str, int] = {}
    for key in keys:
        label = action_label(policy.qtable.best(key)[0])
        chosen[label] = chosen.get(label, 0) + 1
    ranked = sorted(chosen.items(), key=lambda kv: (-kv[1], kv[0]))
    summary = _wrapped("chosen: ", [f"{label} in {n}" for label, n in ranked], width=92)
    rule = "% " + "-" * 76
    plural = "s" if len(keys) != 1 else ""
    lines = [rule, f"% {place}: {len(keys)} r-state{plural}", *(f"%   {s}" for s in summary), rule]
    return "\n".join(lines) + "\n"


def _wrapped(first: str, items: list[str], width: int) -> list[str]:
    """``first`` and the comma-separated items in lines of at most ``width`` characters,
    never breaking an item; lines after the first indented by four spaces."""
    lines, line = [], first
    for i, item in enumerate(items):
        text = item + ("," if i < len(items) - 1 else "")
        if line.strip() and len(line) + len(text) + 1 > width and line != first:
            lines.append(line.rstrip())
            line = "    "
        line += ("" if line in (first, "    ") else " ") + text
    lines.append(line.rstrip())
    return lines


def _header(
    policy: Policy,
    module: str,
    rules: int,
    per_place: dict[str, list[RStateKey]],
    omitted: tuple[str, ...],
    source: str | None,
) -> str:
    origin = policy.learned_from
    params = policy.parameters
    method = METHOD_NAMES.get(policy.method, policy.method)
    task = TASK_NAMES.get(policy.task, policy.task)
    lines = [
        f"/** <module> A {task} policy learned by {method} on {origin.get('map', '?')} "
        f"(seed {origin.get('seed', '?')})",
        "",
        f"Learned by rQ-learning (Algorithm 2 of Zaragoza & Morales, 2010) in "
        f"{origin.get('iterations', '?')} iterations ({origin.get('episodes', '?')} episodes)",
        f"with alpha {params.get('alpha')}, gamma {params.get('gamma')}, epsilon "
        f"{params.get('epsilon')} and Q initialised to {policy.qtable.initial}.",
    ]
    if policy.method == "tsrrlca":
        lines.append(
            f"The r-actions offered in an r-state were those of the trace DB {origin.get('db')}"
        )
        lines.append(
            f"({origin.get('db_registers')} registers, {origin.get('db_rstates')} r-states), "
            f"plus {origin.get('guidance_registers', 0)} pairs the teacher gave in r-states the "
            "DB did not hold."
        )
    else:
        lines.append("All 8 r-actions were offered in every r-state (RRL).")
    if source:
        lines.append(f"Written from {source}.")
    places = ", ".join(f"{place} {len(keys)}" for place, keys in per_place.items())
    lines += [
        "",
        f"{rules} rules, one per r-state ({places}). Each rule reads",
        "",
        "    policy(go(Go), turn(Turn), Q) :- <the r-state, in the paper's words>.",
        "",
        "The head is the r-action the policy chooses in the r-state and its Q-value; the",
        "comment above a rule lists every r-action offered there with its Q-value and how",
        "often it was updated.  Rules are grouped by place and ordered by the goal's position.",
    ]
    if omitted:
        lines += [
            "The descriptions leave out " + ", ".join(f"{p}/1" for p in omitted) + ": with the",
            "settings the policy was learned with they are not part of the r-state key.",
        ]
    lines += [
        "",
        "Load it with the r-state predicates (`tsrrlca console --policy FILE`), then",
        "",
        "```",
        "?- set_frame(Frame), policy(Go, Turn, Q).        % the r-action for a frame",
        "?- rstate(S), rstate_key(S, Key), policy_for_key(Key, Go, Turn, Q).",
        "```",
        "*/",
        "",
    ]
    return "\n".join(lines)


def _preamble(module: str, predicates: list[str], omitted: tuple[str, ...]) -> str:
    omitted_facts = "\n".join(f"omitted_predicate({p})." for p in omitted) or (
        "omitted_predicate(_) :-\n    fail."
    )
    descriptions = "\n".join(f"{p}(Value) :-\n    frame_part({p}(Value))." for p in predicates)
    return f""":- module({module},
          [ policy/3,                   % ?Go, ?Turn, -Q
            policy_for_key/4            % +Key, -Go, -Turn, -Q
          ]).
:- use_module(library(apply), [exclude/3]).

%!  policy(?Go, ?Turn, -Q) is nondet.
%
%   The rules of the policy, below.  Called, the descriptions in their bodies are those of
%   the current frame (set_frame/1), so the first answer is the r-action the policy
%   chooses in the frame's r-state; it fails in an r-state the policy does not hold.

%!  policy_for_key(+Key, -Go, -Turn, -Q) is semidet.
%
%   Go and Turn are the r-action the policy chooses in the r-state with key Key (as
%   rstate_key/2 gives it) and Q its Q-value.  Fails in an r-state the policy does not
%   hold.

policy_for_key(Key, Go, Turn, Q) :-
    conjuncts(Key, Parts0),
    exclude(omitted, Parts0, Parts),
    conjunction(Parts, Description),
    clause(policy(Go, Turn, Q), Body),
    Body == Description,
    !.

omitted(Part) :-
    functor(Part, Name, _),
    omitted_predicate(Name).

{omitted_facts}

conjuncts((A, B), [A|Parts]) :-
    !,
    conjuncts(B, Parts).
conjuncts(A, [A]).

conjunction([A], A) :-
    !.
conjunction([A|Parts], (A, Rest)) :-
    conjunction(Parts, Rest).

% The predicates of the descriptions: each is true when the r-state key of the current
% frame has that description.

{descriptions}

frame_part(Part) :-
    rstate:rstate(RState),
    rstate:rstate_key(RState, Key),
    conjuncts(Key, Parts),
    memberchk(Part, Parts).

"""
