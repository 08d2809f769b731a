"""``tsrrlca evaluate RUN``: a learned relational policy on its run's held-out tasks.

``tsrrlca learn`` measures the greedy policy as it learns, with a random r-action in every
r-state the policy does not hold (``docs/learning.md``). This command measures a finished run
again, on the same held-out tasks with the same sensor noise, and lets a reader see how much of
its failure comes from r-states it never met. ``--unknown`` says what the robot does there:

* ``random`` (the default): one of the 8 r-actions at random, as ``learn`` does. The success
  equals the last evaluation in ``RUN/curves.csv``.
* ``similar``: the best r-action of the most similar r-state the run's DB holds (same place,
  goal position and goal reached, most shared landmark descriptions: ``prolog/similar.pl``),
  at random when there is none with at least ``--min-shared`` shared descriptions.
* ``teacher``: the automatic teacher's r-action (the demonstrator at the robot's pose),
  as the paper's robot asks its user. Nothing is stored: the run's DB is not changed.

What the policy does in the r-states it holds is the same in all three. ``--safety`` runs the
greedy policy through a safety layer (:mod:`tsrrlca.control.safety`) other than the one it
learned with (the run's own by default): the project's set-up runs its policies on the
steering layer, and ``--safety steer`` measures stage 1's policy as it is run there.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Hashable
from dataclasses import replace
from typing import Any

from tsrrlca.arguments import add_safety_argument, nonnegative_int, positive_int
from tsrrlca.errors import TsrrlcaError

#: What the robot does in an r-state the policy does not hold.
UNKNOWN_CHOICES = ("random", "similar", "teacher")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``evaluate`` to the ``tsrrlca`` command line."""
    parser = subparsers.add_parser(
        "evaluate",
        help="greedy success of a learned relational policy on its run's held-out tasks",
        description=(
            "Run the greedy policy of RUN (tsrrlca or rrl) on the run's held-out tasks with the "
            "evaluation's sensor noise. --unknown says what it does in an r-state it does not "
            "hold: a random r-action (as tsrrlca learn measures), the most similar known "
            "r-state's, or the automatic teacher's."
        ),
    )
    parser.add_argument("run", metavar="RUN", help="learning run directory")
    parser.add_argument("--unknown", choices=UNKNOWN_CHOICES, default="random")
    parser.add_argument(
        "--min-shared",
        type=positive_int,
        default=1,
        help="similar: landmark descriptions a similar r-state must share (default %(default)s)",
    )
    parser.add_argument(
        "--min-updates",
        type=nonnegative_int,
        help="bootstrap the greedy choice on the most demonstrated r-action below this many "
        "updates of another (default: the run's own setting)",
    )
    add_safety_argument(
        parser, default=None, under="the greedy policy (the run's own: learned with)"
    )
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.set_defaults(func=_evaluate)


def evaluate_run(
    run: str,
    unknown: str = "random",
    min_shared: int = 1,
    min_updates: int | None = None,
    safety: str | None = None,
) -> dict[str, Any]:
    """The greedy policy of learning run ``run`` on its held-out tasks (see the module
    docstring); a JSON-ready dict with the evaluation and per-task results. ``min_updates``
    (default: the run's own) bootstraps the greedy choice on the demonstrated r-action;
    ``safety`` (default: the run's own) is the layer the policy's r-actions go through.

    Raises:
        TsrrlcaError: not a relational run, or one learned with another r-state key.
    """
    import numpy as np

    from tsrrlca.learning.actions import STANDSTILL
    from tsrrlca.learning.curves import RunDir
    from tsrrlca.learning.episodes import RelationalEnv, Rewards
    from tsrrlca.learning.evaluation import (
        HeldOutTask,
        UnknownHandler,
        evaluate,
        similar_handler,
    )
    from tsrrlca.learning.policy import load_policy
    from tsrrlca.relational.prolog import bridge
    from tsrrlca.relational.rstate import RActionKey, check_key_elements
    from tsrrlca.relational.trace_db import TraceDB
    from tsrrlca.sim.mapfile import load_map, resolve_map_path
    from tsrrlca.traces.demonstrator import Demonstrator
    from tsrrlca.traces.route import GoalRelation, GoalView

    if unknown not in UNKNOWN_CHOICES:
        raise TsrrlcaError(f"--unknown: expected one of {', '.join(UNKNOWN_CHOICES)}")
    files = RunDir(run)
    if not files.manifest.is_file():
        raise TsrrlcaError(f"{files.path}: not a learning run (no {files.manifest.name})")
    manifest = files.read_json(files.manifest)
    config = manifest.get("config", {})
    if config.get("method") not in ("tsrrlca", "rrl"):
        raise TsrrlcaError(
            f"{files.manifest}: field 'config.method': expected tsrrlca or rrl (a relational "
            f"policy), got {config.get('method')!r}; a grid policy's evaluation is in "
            f"{files.curves.name}"
        )
    policy = load_policy(files.path)
    prolog = bridge()
    learned_key = tuple(
        policy.representation.get("relational_settings", {}).get("key_elements", ())
    )
    if learned_key and learned_key != prolog.key_elements:
        # the policy was learned with another key (a reproduction's set-up): key on it
        try:
            prolog.configure(
                replace(prolog.settings(), key_elements=check_key_elements(learned_key))
            )
        except ValueError as exc:
            raise TsrrlcaError(
                f"{files.path}: field 'representation.relational_settings.key_elements': {exc}"
            ) from None
    heldout = [HeldOutTask.from_json(t) for t in files.read_json(files.heldout)["tasks"]]
    building = load_map(resolve_map_path(str(manifest["map"]["file"])))
    rewards = Rewards(
        goal=config["goal_reward"],
        hit=config["hit_reward"],
        step=config["step_reward"],
        goal_tolerance=config["goal_tolerance"],
    )
    noise, draws = np.random.default_rng(config["eval_seed"]).spawn(2)
    demonstrator = Demonstrator(building)
    relation = GoalRelation.parse(str(config.get("goal_relation", "far")), "run config")
    layer = str(config.get("safety", "off")) if safety is None else safety
    if layer not in ("off", "slow", "steer"):
        raise TsrrlcaError(f"--safety: expected off, slow or steer, got {layer!r}")
    env = RelationalEnv(
        building,
        noise,
        prolog,
        rewards=rewards,
        demonstrator=demonstrator,
        goal_view=GoalView(relation, planner=demonstrator.planner()),
        safety=layer,
    )
    qtable = policy.qtable
    bootstrap = int(config.get("min_updates", 0)) if min_updates is None else min_updates

    def teacher(_state: Hashable) -> RActionKey | None:
        pair = env.teacher_pair()
        if pair is None or pair[1].key == STANDSTILL:
            return None
        return pair[1].key

    handlers: dict[str, UnknownHandler | None] = {
        "random": None,
        "similar": similar_handler(env, qtable, prolog, min_shared, min_updates=bootstrap),
        "teacher": teacher,
    }
    if unknown == "similar":
        if not files.db.is_dir():
            raise TsrrlcaError(
                f"--unknown similar: {files.path} has no trace DB ({files.db.name}/)"
            )
        with TraceDB(files.db, prolog):
            result = evaluate(
                env, heldout, qtable, draws, unknown=handlers[unknown], min_updates=bootstrap
            )
    else:
        result = evaluate(
            env, heldout, qtable, draws, unknown=handlers[unknown], min_updates=bootstrap
        )
    return {
        "run": str(files.path),
        "method": policy.method,
        "task": policy.task,
        "unknown": unknown,
        "min_shared": min_shared if unknown == "similar" else None,
        "min_updates": bootstrap,
        "safety": layer,
        "tasks": len(heldout),
        **result.to_json(),
        "per_task": [
            {
                "reached": t.reached,
                "steps": t.steps,
                "step_limit": h.step_limit,
                "hits": t.hits,
                "unknown_steps": t.unknown_steps,
                "answered_steps": t.answered_steps,
            }
            for t, h in zip(result.tasks, heldout, strict=True)
        ],
    }


def _evaluate(args: argparse.Namespace) -> int:
    result = evaluate_run(args.run, args.unknown, args.min_shared, args.min_updates, args.safety)
    if args.json:
        print(json.dumps(result, indent=1))
        return 0
    print(
        f"{result['method']} {result['task']} {result['run']}: unknown r-states -> "
        f"{result['unknown']}"
    )
    answered = (
        ""
        if result["unknown"] == "random"
        else f" ({result['answered_fraction']:.2f} answered by the {result['unknown']} choice)"
    )
    print(
        f"  success {result['success']:.2f} on {result['tasks']} held-out tasks, "
        f"{result['hits_per_task']:.1f} hits per task, {result['steps']} steps, "
        f"{result['unknown_fraction']:.2f} of them in unknown r-states{answered}"
    )
    return 0
