"""Sub-commands of stage 1: ``learn``, ``plot-curves`` and ``export-policy``.

``learn --db DB --task navigate|follow --method tsrrlca|rrl|rl --iterations N --seed S -o RUN``
runs rQ-learning (TS-RRLCA, RRL) or the grid baseline (RL) in the simulator and writes the run
directory (policy, curves, checkpoint, manifest); ``--resume`` goes on from its checkpoint.
``plot-curves RUN [RUN ...] -o curves.png`` draws the runs' learning curves together and prints
the iterations each needed to reach 90% greedy success. ``export-policy RUN -o policy.pl``
writes a relational policy as readable Prolog rules. ``docs/learning.md`` describes them.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from tsrrlca.arguments import (
    add_goal_relation_argument,
    add_seed_argument,
    add_task_argument,
    nonnegative_int,
    positive_int,
    progress_bar,
)
from tsrrlca.errors import TsrrlcaError


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``learn``, ``plot-curves`` and ``export-policy`` to the ``tsrrlca`` command line."""
    from tsrrlca.learning import HELDOUT_SEED

    learn = subparsers.add_parser(
        "learn",
        help="learn a discrete-action policy: rQ-learning (tsrrlca, rrl) or grid Q-learning (rl)",
        description=(
            "Stage 1 of the method in the simulator. tsrrlca: rQ-learning (Algorithm 2) with the "
            "r-actions the trace DB holds in each r-state; rrl: the same with all 8 r-actions; "
            "rl: Q-learning on 25 cm cells to one destination. Writes RUN/policy.json, "
            "RUN/curves.csv (a row every --checkpoint-every iterations, greedy success on "
            "held-out tasks every --eval-every), RUN/checkpoint.json and RUN/manifest.json."
        ),
    )
    learn.add_argument("--db", type=Path, help="trace DB directory (needed by tsrrlca)")
    add_task_argument(learn, default="navigate")
    learn.add_argument("--method", choices=("tsrrlca", "rrl", "rl"), default="tsrrlca")
    learn.add_argument(
        "--iterations", type=positive_int, default=20_000, help="Q updates (default %(default)s)"
    )
    add_seed_argument(learn, "the run")
    learn.add_argument("-o", "--output", required=True, type=Path, metavar="RUN", help="run dir")
    learn.add_argument(
        "--map", default="map1", help="map file or bundled map (default %(default)s)"
    )
    learn.add_argument(
        "--eval-every",
        type=positive_int,
        default=1000,
        help="iterations between evaluations (default %(default)s)",
    )
    learn.add_argument(
        "--eval-tasks", type=positive_int, default=10, help="held-out tasks (default %(default)s)"
    )
    learn.add_argument(
        "--eval-seed",
        type=nonnegative_int,
        default=HELDOUT_SEED,
        help="seed of the held-out tasks (default %(default)s)",
    )
    learn.add_argument(
        "--eval-unknown",
        choices=("random", "similar"),
        default="random",
        help="the evaluation, an r-state the policy does not hold: a random r-action (default) "
        "or, tsrrlca, the best of the most similar r-state of the run's DB",
    )
    add_goal_relation_argument(learn, note="; the DB must be cloned with the same")
    learn.add_argument(
        "--min-updates",
        type=nonnegative_int,
        default=0,
        help="tsrrlca, the greedy policy: another r-action replaces an r-state's most "
        "demonstrated one only after this many updates (baseline bootstrapping); 0 (default): "
        "plain greedy",
    )
    learn.add_argument(
        "--progress-reward",
        type=float,
        default=0.0,
        metavar="R",
        help="reward per metre gained towards the end of the task in a step (navigation: along "
        "the route on the map; following: towards the target); 0, the paper's rewards, is the "
        "default",
    )
    learn.add_argument(
        "--step-reward",
        type=float,
        default=0.0,
        metavar="R",
        help="reward of a step that neither reaches the task nor hits (the paper: 0, the "
        "default; the project's set-up: -1)",
    )
    learn.add_argument(
        "--checkpoint-every",
        type=positive_int,
        default=1000,
        help="iterations between curve rows and checkpoints (default %(default)s)",
    )
    learn.add_argument(
        "--unknown",
        choices=("teacher", "all", "similar"),
        default="teacher",
        help="tsrrlca, an r-state the DB does not hold: ask the teacher (default), offer all 8, "
        "or offer the r-actions of the most similar r-state of the DB (the teacher where none is)",
    )
    learn.add_argument(
        "--standstill",
        action="store_true",
        help="tsrrlca: also offer the demonstrated (nil, nil) r-action (standing still)",
    )
    learn.add_argument(
        "--goal",
        help="rl: the single destination, a goal name of the map or X,Y (default: "
        "the map's first goal by name)",
    )
    learn.add_argument(
        "--heading-sectors",
        type=positive_int,
        default=8,
        help="rl: heading sectors per cell (default %(default)s; 1 = cells only, the paper's "
        "2,160 states)",
    )
    learn.add_argument("--resume", action="store_true", help="go on from RUN's checkpoint")
    learn.add_argument("--json", action="store_true", help="print the result as JSON")
    learn.add_argument("--quiet", action="store_true", help="no progress bar")
    learn.set_defaults(func=_learn)

    plot = subparsers.add_parser(
        "plot-curves",
        help="draw the learning curves of runs together; print iterations to 90%% success",
        description=(
            "Accumulated Q-values and greedy success against iterations, one line per method "
            "and task (mean and min-max band over the seeds given)."
        ),
    )
    plot.add_argument("runs", nargs="+", type=Path, metavar="RUN", help="run directories")
    plot.add_argument("-o", "--output", required=True, type=Path, help="picture to write (.png)")
    plot.add_argument("--title", help="picture title")
    plot.add_argument(
        "--xscale",
        choices=("linear", "symlog"),
        default="linear",
        help="iterations axis; symlog spreads runs of very different lengths",
    )
    plot.add_argument("--json", action="store_true", help="print the table as JSON")
    plot.set_defaults(func=_plot_curves)

    export = subparsers.add_parser(
        "export-policy",
        help="write a learned relational policy as readable Prolog rules",
        description=(
            "One rule per r-state: the chosen r-action and its Q-value in the head, the "
            "r-state in the paper's words in the body, grouped by place. The file loads in "
            "tsrrlca console --policy FILE."
        ),
    )
    export.add_argument("run", type=Path, metavar="RUN", help="run directory or policy.json")
    export.add_argument("-o", "--output", required=True, type=Path, help="Prolog file to write")
    export.add_argument("--module", help="Prolog module name (default: from the file name)")
    export.set_defaults(func=_export_policy)


def _command_line(args: argparse.Namespace) -> list[str]:
    """The ``tsrrlca learn`` command line that repeats this run, every option spelled out."""
    argv = ["tsrrlca", "learn"]
    if args.db is not None:
        argv += ["--db", str(args.db)]
    argv += ["--task", args.task, "--method", args.method, "--iterations", str(args.iterations)]
    argv += ["--seed", str(args.seed), "-o", str(args.output), "--map", args.map]
    argv += ["--eval-every", str(args.eval_every), "--eval-tasks", str(args.eval_tasks)]
    argv += ["--eval-seed", str(args.eval_seed)]
    argv += ["--checkpoint-every", str(args.checkpoint_every)]
    if args.method == "tsrrlca":
        argv += ["--unknown", args.unknown] + (["--standstill"] if args.standstill else [])
        argv += ["--eval-unknown", args.eval_unknown, "--min-updates", str(args.min_updates)]
    if args.method != "rl":
        argv += ["--goal-relation", args.goal_relation]
    argv += ["--progress-reward", repr(args.progress_reward)]
    argv += ["--step-reward", repr(args.step_reward)]
    if args.method == "rl":
        if args.goal is not None:
            argv += ["--goal", args.goal]
        argv += ["--heading-sectors", str(args.heading_sectors)]
    return argv


def _learn(args: argparse.Namespace) -> int:
    common = {
        "iterations": args.iterations,
        "seed": args.seed,
        "map": args.map,
        "checkpoint_every": args.checkpoint_every,
        "eval_every": args.eval_every,
        "eval_tasks": args.eval_tasks,
        "eval_seed": args.eval_seed,
        "progress_reward": args.progress_reward,
        "step_reward": args.step_reward,
    }
    if args.method != "rl" and (args.goal is not None or args.heading_sectors != 8):
        raise TsrrlcaError("--goal and --heading-sectors are settings of --method rl")
    if args.method == "rl" and args.eval_unknown != "random":
        raise TsrrlcaError("--eval-unknown similar: the grid baseline (rl) has no r-states")
    disable = args.quiet or not sys.stderr.isatty()
    label = f"[bold]{args.method} {args.task}"
    with progress_bar(label, "{task.fields[note]}", disable=disable) as progress:
        console = progress.console
        bar = progress.add_task("learning", total=args.iterations, note="")

        def on_iteration(done: int, total: int, status: dict[str, Any]) -> None:
            if done % 50 and done != total:
                return
            success = status.get("success")
            note = f"{status['episodes']} episodes, {status['reached']} reached"
            if status.get("guidance"):
                note += f", {status['guidance']} guided"
            if success is not None:
                note += f", greedy success {success:.0%}"
            progress.update(bar, completed=done, note=note)

        if args.method == "rl":
            from tsrrlca.learning.rl_grid import RLConfig, learn_grid

            config = RLConfig(goal=args.goal, heading_sectors=args.heading_sectors, **common)
            result = learn_grid(
                config,
                args.output,
                command=_command_line(args),
                resume=args.resume,
                progress=on_iteration,
            )
        else:
            from tsrrlca.learning.rq_learning import RQConfig, learn

            config = RQConfig(
                method=args.method,
                task=args.task,
                unknown=args.unknown,
                standstill=args.standstill,
                eval_unknown=args.eval_unknown,
                goal_relation=args.goal_relation,
                min_updates=args.min_updates,
                **common,
            )
            result = learn(
                config,
                args.output,
                args.db,
                command=_command_line(args),
                resume=args.resume,
                progress=on_iteration,
                warn=lambda note: console.print(
                    f"tsrrlca learn: warning: {note}", markup=False, highlight=False, soft_wrap=True
                ),
            )
    summary = result.to_json()
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    reached = summary["iterations_to_90"]
    final = summary["final_success"]
    print(
        f"{args.method} {args.task}, seed {args.seed}: {summary['iterations']} iterations, "
        f"{summary['episodes']} episodes ({summary['episodes_reached']} reached), "
        f"{summary['states']} states, {summary['pairs']} pairs"
    )
    if args.method == "tsrrlca":
        print(
            f"  r-states the DB did not hold: {summary['unknown_rstates']} "
            f"(teacher gave {summary['guidance']}, all 8 offered in {summary['all_offered']})"
        )
    print(
        "  greedy success on the held-out tasks: "
        + ("not evaluated" if final is None else f"{final:.0%} at the end")
        + "; 90% "
        + ("not reached" if reached is None else f"first reached at iteration {reached}")
    )
    print(f"  run: {args.output} (policy.json, curves.csv, manifest.json)")
    return 0


def _plot_curves(args: argparse.Namespace) -> int:
    from tsrrlca.learning.curves import plot_curves, read_run, summary_table

    runs = [read_run(r) for r in args.runs]
    plot_curves(runs, args.output, title=args.title, xscale=args.xscale)
    table = summary_table(runs)
    if args.json:
        print(json.dumps({"picture": str(args.output), "methods": table}, indent=2))
        return 0
    print(f"picture: {args.output}")
    print(f"{'method':10} {'task':9} {'seeds':>5} {'iterations':>12} {'to 90% (per seed)':28} mean")
    for row in table:
        per_seed = ", ".join("-" if k is None else str(k) for k in row["iterations_to_threshold"])
        mean = row["mean_iterations_to_threshold"]
        ran = max(row["iterations"]) if row["iterations"] else 0
        mean_text = f"{mean:.0f}" if mean is not None else f"not reached by all in {ran}"
        print(
            f"{row['method']:10} {row['task']:9} {len(row['seeds']):>5} {ran:>12} "
            f"{per_seed:28} {mean_text}"
        )
    return 0


def _export_policy(args: argparse.Namespace) -> int:
    from tsrrlca.learning.export import export_policy
    from tsrrlca.learning.policy import load_policy, policy_path
    from tsrrlca.relational.prolog import bridge

    source = policy_path(args.run)
    policy = load_policy(source)
    summary = export_policy(policy, args.output, bridge(), module=args.module, source=str(source))
    places = ", ".join(f"{p} {n}" for p, n in summary.per_place.items())
    print(f"wrote {summary.rules} rules ({places}) to {summary.path}, module {summary.module}")
    return 0
