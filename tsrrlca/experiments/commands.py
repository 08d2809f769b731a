"""``tsrrlca reproduce``: the paper's evaluation in one command (see :mod:`.reproduce`)."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from tsrrlca.arguments import (
    add_goal_relation_argument,
    add_safety_argument,
    add_seed_argument,
    add_similar_argument,
    add_stuck_argument,
    positive_int,
    progress_bar,
)
from tsrrlca.errors import TsrrlcaError


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "reproduce",
        help="the paper's evaluation end to end: traces, cloning, learning, experiments, report",
        description=(
            "Record the demonstrations on Map 1, clone them, learn TS-RRLCA, RRL and RL, run the "
            "navigation and following tasks on Maps 1-3 with the discrete and the continuous "
            "policy (guidance by the demonstrator as automatic teacher) and the flat baseline, "
            "and write DIR/results.json, DIR/report.md and DIR/report.html. Stages already done "
            "in DIR are not redone."
        ),
    )
    parser.add_argument("-o", "--output", type=Path, required=True, help="output directory DIR")
    parser.add_argument(
        "--quick",
        action="store_true",
        help="a small version of every stage (about 40 s on 2 idle cores)",
    )
    parser.add_argument("--seeds", type=positive_int, help="learning seeds (default: 3; quick: 1)")
    add_seed_argument(parser, "every stage; learning runs use SEED, SEED+1, ...", default=2010)
    parser.add_argument(
        "--workers",
        type=positive_int,
        default=max(1, len(os.sched_getaffinity(0))),
        help="worker processes (default: the usable cores)",
    )
    parser.add_argument(
        "--ray",
        metavar="ADDRESS",
        help="run the jobs on Ray: auto (the cluster of `ray start`), HOST:PORT, or local "
        "(a one-machine Ray for this run); needs the extra tsrrlca[ray]",
    )
    parser.add_argument(
        "--key-elements",
        type=_key_elements,
        metavar="LIST",
        help="the r-state key: comma-separated kinds or kind@distance (default: the "
        "set-up's, doors@close,walls@hit,obstacles@hit; the paper's: "
        "doors,walls@hit,obstacles@hit)",
    )
    parser.add_argument(
        "--setup",
        choices=("tsrrlca", "paper"),
        default="tsrrlca",
        help="tsrrlca (default): this project's method, chosen on Map 1's held-out tasks and "
        "validation buildings (docs/ablation.md); paper: the paper's method as written",
    )
    parser.add_argument(
        "--paper",
        dest="setup",
        action="store_const",
        const="paper",
        help="the paper's set-up: the same as --setup paper",
    )
    parser.add_argument(
        "--with-paper",
        action="store_true",
        help="also run the paper's set-up into DIR/paper (same size and seeds) and put it "
        "beside this one in the report",
    )
    add_similar_argument(parser, setup=True)
    add_goal_relation_argument(parser, None)
    add_stuck_argument(parser, setup=True)
    add_safety_argument(parser, None, under="the policies in the experiments")
    parser.set_defaults(func=_reproduce)


def _key_elements(text: str) -> tuple[str, ...]:
    from tsrrlca.relational.rstate import check_key_elements

    try:
        return check_key_elements(tuple(t.strip() for t in text.split(",") if t.strip()))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _reproduce(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from tsrrlca.experiments.reproduce import ReproduceConfig, reproduce

    if args.output.exists() and not args.output.is_dir():
        raise TsrrlcaError(f"-o {args.output}: not a directory")
    config = ReproduceConfig(
        size="quick" if args.quick else "default",
        seed=args.seed,
        seeds=args.seeds,
        workers=args.workers,
        key_elements=args.key_elements,
        similar=args.similar,
        setup=args.setup,
        goal_relation=args.goal_relation,
        stuck=args.stuck,
        safety=args.safety,
    )
    tasks: dict[str, int] = {}
    with progress_bar("{task.description:<24}", remaining=False) as progress:
        console = progress.console

        def status(stage: str, done: int, total: int) -> None:
            if stage not in tasks:
                tasks[stage] = progress.add_task(stage, total=total)
                if not console.is_terminal:
                    print(f"reproduce: {stage} ...", file=sys.stderr, flush=True)
            progress.update(tasks[stage], completed=done, total=total)

        if args.with_paper and config.setup != "paper":
            # first, so that this set-up's report finds it beside (DIR/paper)
            reproduce(
                args.output / "paper",
                replace(config, setup="paper"),
                ray_address=args.ray,
                command=args.argv,
                status=lambda stage, done, total: status(f"paper: {stage}", done, total),
            )
        result = reproduce(
            args.output,
            config,
            ray_address=args.ray,
            command=args.argv,
            status=status,
        )
    claims = result.results.get("claims", {})
    for name, claim in claims.items():
        verdict = {True: "held", False: "did not hold", None: "undecided"}[claim.get("held")]
        print(f"{name}: {verdict} — {claim.get('ours', '')}")
    print(f"wrote {args.output / 'results.json'}")
    if result.report is not None:
        for path in result.report:
            print(f"wrote {path}")
    print(f"in {result.manifest['wall_time_s']:.0f} s")
    return 0
