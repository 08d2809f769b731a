"""A finished learning run measured again: its greedy policy on its held-out tasks.

``tsrrlca learn`` measures the greedy policy as it learns, with a random r-action in every
r-state the policy does not hold (``docs/learning.md``). :func:`evaluate_run` measures a
finished run again, on the same held-out tasks with the same sensor noise; ``unknown`` says
what the robot does in an r-state the policy does not hold (``random``, as ``learn`` does;
``similar``, the most similar r-state of the run's DB; ``teacher``, the automatic teacher's
r-action, nothing stored) and ``safety`` the layer its r-actions go through. ``tsrrlca
evaluate`` (:mod:`tsrrlca.learning.evaluate_commands`) is its command line.
"""

from __future__ import annotations

from collections.abc import Hashable
from typing import Any

from tsrrlca.errors import TsrrlcaError

#: What the robot does in an r-state the policy does not hold.
UNKNOWN_CHOICES = ("random", "similar", "teacher")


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
    ``safety`` (default: the layer of the run's own held-out evaluations) is the layer the
    policy's r-actions go through.

    Its r-states are keyed on the policy's r-state key (the one it was learned with).

    Raises:
        TsrrlcaError: not a relational run, or one whose recorded r-state key is none.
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
    from tsrrlca.relational.rstate import RActionKey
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
    if learned_key:  # a reproduction's set-up may have learned it with another key
        try:
            prolog = prolog.keyed(learned_key)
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
    if safety is None:  # the layer of the run's own evaluations
        safety = config.get("eval_safety") or config.get("safety", "off")
    layer = str(safety)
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
