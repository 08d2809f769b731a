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
greedy policy through a safety layer (:mod:`tsrrlca.traces.safety`) other than the one it
learned with (the run's own by default): the project's set-up runs its policies on the
steering layer, and ``--safety steer`` measures stage 1's policy as it is run there.
"""

from __future__ import annotations

import argparse
import json

from tsrrlca.arguments import add_safety_argument, nonnegative_int, positive_int
from tsrrlca.learning.run_evaluation import UNKNOWN_CHOICES, evaluate_run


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
