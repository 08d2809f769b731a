"""Sub-commands that run learned policies: ``run`` (one task) and ``transfer`` (a series).

``tsrrlca run --map FILE --task navigate|follow --policy RUN`` runs one task with a policy
saved by ``tsrrlca learn`` and the trace DB (by default ``RUN/db``, the learner's copy with
the pairs its teacher added), discrete (stage 1) or ``--continuous`` (stage 2), and prints the
outcome (``--json``: ``{"success", "time_s", "path_length_m", "penalty", "hits",
"guidance", ...}``). ``--compare`` runs the discrete policy, the continuous policy and the
demonstrator on the same task with the same sensor noise. ``-o run.png`` draws the paths,
``--save run.json`` writes every step.

``tsrrlca transfer --map FILE --task ... --policy RUN --tasks 10 -o DIR`` runs a series of
tasks drawn from ``--seed``, each with the discrete and then the continuous policy (the
paper's Section 7.2) and the demonstrator for reference, in a copy of the DB (``DIR/db``)
that keeps what the teacher taught from one run to the next; it writes each run and a summary
with the guidance counts of the paper's Table 3. ``--resume`` goes on with an interrupted
transfer (:mod:`tsrrlca.control.transfer_dir`). ``docs/transfer.md`` describes both.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from tsrrlca.arguments import (
    GoalArg,
    StartArg,
    add_map_argument,
    add_min_shared_argument,
    add_safety_argument,
    add_seed_argument,
    add_similar_argument,
    add_stuck_argument,
    add_task_argument,
    nonnegative_int,
    parse_goal,
    parse_start,
    positive_int,
)
from tsrrlca.errors import TsrrlcaError

if TYPE_CHECKING:
    import numpy as np

    from tsrrlca.control.executor import ExecutorOptions, RunResult
    from tsrrlca.control.guidance import Teacher
    from tsrrlca.learning.episodes import Task
    from tsrrlca.learning.policy import Policy
    from tsrrlca.relational.prolog import PrologBridge
    from tsrrlca.relational.trace_db import TraceDB
    from tsrrlca.sim.maps import Map
    from tsrrlca.traces.demonstrator import Demonstrator
    from tsrrlca.traces.recording import TaskSampler

#: Colours of the runs in a picture, by mode.
RUN_COLOURS = {"discrete": "#1f5fbf", "continuous": "#e07b00", "demonstrator": "#2a9d3f"}


def _common_arguments(parser: argparse.ArgumentParser) -> None:
    add_map_argument(parser, help="map file or bundled map name (map1..3, val1, val2)")
    add_task_argument(parser)
    parser.add_argument(
        "--policy", required=True, type=Path, metavar="RUN", help="run directory or policy.json"
    )
    parser.add_argument(
        "--db",
        type=Path,
        help="trace DB directory (default: RUN/db, the learner's copy); taught pairs go into it",
    )
    add_seed_argument(parser, "the task draws and the sensor noise")
    parser.add_argument(
        "--teacher",
        choices=("auto", "prompt", "none"),
        default="auto",
        help="who answers in r-states the DB does not hold: the demonstrator (auto, default), "
        "you at the terminal (prompt), nobody (none: a random r-action)",
    )
    add_similar_argument(parser)
    add_min_shared_argument(parser)
    parser.add_argument(
        "--no-learned",
        dest="learned",
        action="store_false",
        help="treat an r-state the policy met while learning but the DB does not hold as "
        "unknown (default: the policy acts on its own Q-values there)",
    )
    add_stuck_argument(parser)
    add_safety_argument(parser)
    parser.add_argument(
        "--hold-turn",
        type=nonnegative_int,
        default=0,
        metavar="STEPS",
        help="keep a turn on the spot for up to STEPS steps when the next r-state's choice turns "
        "back the other way (default 0: off; docs/ablation.md)",
    )
    parser.add_argument(
        "--lwr-registers",
        choices=("same-raction", "all"),
        default="same-raction",
        help="continuous: regress over the r-state's registers with the chosen r-action "
        "(default) or over all of them, as the paper reads",
    )
    parser.add_argument(
        "--recompute",
        choices=("step", "rstate"),
        default="step",
        help="continuous: recompute the action every step (default) or on a new r-state only",
    )
    parser.add_argument(
        "--max-steps", type=positive_int, help="step limit (default: 3x going straight + 40)"
    )
    parser.add_argument("--json", action="store_true", help="print the outcome as JSON")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``run`` and ``transfer`` to the ``tsrrlca`` command line."""
    run = subparsers.add_parser(
        "run",
        help="run a learned policy on one task (discrete or continuous), with guidance",
        description=(
            "Run a policy saved by tsrrlca learn on one navigation or following task in any "
            "map. In an r-state the trace DB does not hold, the robot asks the teacher and "
            "stores the taught pair in the DB at once. Without --start/--goal the task is "
            "drawn from --seed."
        ),
    )
    _common_arguments(run)
    run.add_argument("--continuous", action="store_true", help="stage 2: LWR continuous actions")
    run.add_argument(
        "--compare",
        action="store_true",
        help="run the discrete policy, the continuous policy and the demonstrator",
    )
    run.add_argument("--start", help="a start name of the map or X,Y[,THETA_DEG] (default: drawn)")
    run.add_argument("--goal", help="navigate: a goal name of the map or X,Y (default: drawn)")
    run.add_argument("-o", "--output", type=Path, help="draw the path(s) to this PNG")
    run.add_argument("--save", type=Path, help="write the run(s), every step, to this JSON")
    run.set_defaults(func=_run)

    transfer = subparsers.add_parser(
        "transfer",
        help="run a policy on a series of tasks of a map, counting guidance (Table 3)",
        description=(
            "Draw --tasks tasks of the map from --seed and run each with the discrete and then "
            "the continuous policy, and the demonstrator for reference, in a copy of the DB "
            "(DIR/db) that keeps what the teacher taught. Writes DIR/runs/*.json and "
            "DIR/summary.json; DIR/progress.json commits each finished run, so --resume goes "
            "on after an interruption with the same results."
        ),
    )
    _common_arguments(transfer)
    transfer.add_argument(
        "--tasks", type=positive_int, default=10, help="tasks (default %(default)s)"
    )
    transfer.add_argument(
        "--modes",
        default="discrete,continuous",
        help="policies to run on each task, in order (default discrete,continuous)",
    )
    transfer.add_argument("-o", "--output", required=True, type=Path, metavar="DIR")
    transfer.add_argument("--plot", action="store_true", help="also draw DIR/paths-MODE.png")
    transfer.add_argument(
        "--resume",
        action="store_true",
        help="go on with the interrupted transfer in DIR (the same options): its finished "
        "runs are kept, the DB is taken back to them",
    )
    transfer.set_defaults(func=_transfer)

    table = subparsers.add_parser(
        "transfer-table",
        help="tabulate saved transfers (guidance as the paper's Table 3, success, length)",
        description=(
            "Read DIR/summary.json of each transfer and print one Markdown row per transfer "
            "and policy: guidance, successes, mean time and path length of the successful "
            "runs, mean penalty and hits."
        ),
    )
    table.add_argument("dirs", nargs="+", type=Path, metavar="DIR", help="transfer directories")
    table.set_defaults(func=_transfer_table)


# ------------------------------------------------------------------------------ parsing


def load_map_arg(spec: str) -> Map:
    """The map of ``--map`` (a file or a bundled name)."""
    from tsrrlca.sim.mapfile import load_map, resolve_map_path

    return load_map(resolve_map_path(spec))


def make_task(
    sampler: TaskSampler,
    kind: str,
    rng: np.random.Generator,
    start: StartArg | None = None,
    goal: GoalArg | None = None,
) -> Task:
    """The task to run: the given ends, the rest drawn with the map's ``sampler`` from
    ``rng``. A start without a heading faces the goal (or the target's first waypoint)."""
    from tsrrlca.learning.episodes import Task
    from tsrrlca.sim.geometry import Pose

    def start_pose(towards: tuple[float, float]) -> Pose:
        assert start is not None
        theta = start.theta
        if theta is None:
            theta = math.atan2(towards[1] - start.y, towards[0] - start.x)
        return Pose(start.x, start.y, theta)

    given_start = None if start is None else Pose(start.x, start.y, start.theta or 0.0)
    if kind == "navigate":
        goal_xy = None if goal is None else (goal.x, goal.y)
        if given_start is not None and goal_xy is not None:
            return Task("navigate", start_pose(goal_xy), goal=goal_xy)
        nav = sampler.navigation(rng, start=given_start, goal=goal_xy)
        goal_xy = (float(nav.goal[0]), float(nav.goal[1]))
        pose = nav.start if given_start is None else start_pose(goal_xy)
        return Task("navigate", pose, goal=goal_xy)
    if goal is not None:
        raise TsrrlcaError(
            "--goal: a following task has no goal point (the target's path is drawn)"
        )
    fol = sampler.following(rng, start=given_start)
    pose = fol.start
    if start is not None:
        first = fol.target_path[0]
        pose = start_pose((float(first[0]), float(first[1])))
    return Task("follow", pose, target_path=fol.target_path, target_speed=fol.target_speed)


def open_policy_and_db(policy_arg: Path, db_arg: Path | None, task: str) -> tuple[Policy, Path]:
    """The policy of ``--policy`` and the DB directory (``--db`` or ``RUN/db``).

    Raises:
        TsrrlcaError: no such policy or DB, or a policy for another task.
    """
    from tsrrlca.learning.policy import load_policy

    policy = load_policy(policy_arg)
    if policy.task != task:
        raise TsrrlcaError(f"--policy {policy_arg}: learned for the {policy.task} task, not {task}")
    if db_arg is None:
        run_dir = policy_arg if policy_arg.is_dir() else policy_arg.parent
        db_arg = run_dir / "db"
        if not is_trace_db(db_arg):
            raise TsrrlcaError(
                f"--db: not given, and {db_arg} holds no trace DB; pass the DB the policy "
                "was learned with"
            )
    elif not is_trace_db(db_arg):
        raise TsrrlcaError(
            f"--db {db_arg}: no trace DB there (no trace_db.journal or key_elements.json)"
        )
    return policy, db_arg


def is_trace_db(path: Path) -> bool:
    """Whether ``path`` is a trace DB directory (made by TraceDB, possibly still empty)."""
    from tsrrlca.relational.trace_db import JOURNAL_NAME, KEY_NAME

    return path.is_dir() and ((path / JOURNAL_NAME).is_file() or (path / KEY_NAME).is_file())


def make_teacher(name: str, demonstrator: Demonstrator, prolog: PrologBridge) -> Teacher | None:
    """The teacher of ``--teacher`` (the automatic one plans with ``demonstrator``)."""
    from tsrrlca.control.guidance import AutomaticTeacher, PromptTeacher

    if name == "auto":
        return AutomaticTeacher(demonstrator, prolog)
    if name == "prompt":
        return PromptTeacher()
    return None


def executor_options(args: argparse.Namespace, continuous: bool) -> ExecutorOptions:
    from tsrrlca.control.executor import ExecutorOptions
    from tsrrlca.control.lwr import LWROptions
    from tsrrlca.control.stuck import StuckRule

    return ExecutorOptions(
        continuous=continuous,
        recompute=args.recompute,
        similar=args.similar,
        min_shared=args.min_shared,
        learned=args.learned,
        stuck=StuckRule() if args.stuck else None,
        safety=args.safety,
        hold_turn=args.hold_turn,
        lwr=LWROptions(registers=args.lwr_registers),
    )


def run_seeds(seed: int) -> tuple[np.random.Generator, np.random.SeedSequence]:
    """The generator of task draws and the seed sequence of every run's noise, from ``seed``."""
    import numpy as np

    tasks, runs = np.random.SeedSequence(seed).spawn(2)
    return np.random.default_rng(tasks), runs


def run_modes(
    demonstrator: Demonstrator,
    task: Task,
    policy: Policy,
    db_path: Path,
    modes: Sequence[str],
    args: argparse.Namespace,
    noise: np.random.SeedSequence,
    info: dict[str, Any],
    *,
    on_result: Callable[[RunResult, TraceDB], None] | None = None,
) -> list[RunResult]:
    """Run ``task`` in each of ``modes`` (``discrete``, ``continuous``, ``demonstrator``), in
    order, each with a generator made afresh from ``noise`` (the same sensor noise), all
    sharing the DB at ``db_path`` (opened here); ``demonstrator`` plans on the map.
    ``on_result`` is called after each run with it and the DB, still open."""
    from tsrrlca.control.executor import PolicyExecutor, demonstrator_run
    from tsrrlca.relational.trace_db import TraceDB, keyed_as_db
    from tsrrlca.seeding import fresh_generator

    map = demonstrator.map
    prolog = keyed_as_db(db_path)  # a reproduction's DB may key otherwise than the default
    results = []
    with TraceDB(db_path, prolog) as db:
        teacher = make_teacher(args.teacher, demonstrator, prolog)
        for mode in modes:
            rng = fresh_generator(noise)
            if mode == "demonstrator":
                options = executor_options(args, False)
                result = demonstrator_run(
                    map, task, rng, options=options, demonstrator=demonstrator
                )
            else:
                executor = PolicyExecutor(
                    map,
                    policy,
                    db,
                    prolog=prolog,
                    teacher=teacher,
                    options=executor_options(args, mode == "continuous"),
                )
                result = executor.run(task, rng, max_steps=args.max_steps, info=info)
            results.append(result)
            if on_result is not None:
                on_result(result, db)
    return results


# ------------------------------------------------------------------------------ run


def _run(args: argparse.Namespace) -> int:
    from tsrrlca.atomic import atomic_write_json
    from tsrrlca.control.executor import save_run
    from tsrrlca.sim.world import SimConfig
    from tsrrlca.traces.demonstrator import Demonstrator
    from tsrrlca.traces.recording import TaskSampler

    map = load_map_arg(args.map)
    policy, db_path = open_policy_and_db(args.policy, args.db, args.task)
    config = SimConfig()
    start = goal = None
    if args.start is not None:
        start = parse_start(args.start, map, config.robot_radius + config.wall_radius)
    if args.goal is not None:
        goal = parse_goal(args.goal, map, config.robot_radius)
    demonstrator = Demonstrator(map, sim_config=config)
    sampler = TaskSampler(map, demonstrator.planner())
    task_rng, noise = run_seeds(args.seed)
    task = make_task(sampler, args.task, task_rng, start, goal)
    if args.compare:
        modes = ["discrete", "continuous", "demonstrator"]
    else:
        modes = ["continuous" if args.continuous else "discrete"]
    info = {
        "policy_file": str(args.policy),
        "db": str(db_path),
        "seed": args.seed,
        "command": getattr(args, "argv", ["tsrrlca", *sys.argv[1:]]),
    }
    results = run_modes(demonstrator, task, policy, db_path, modes, args, noise, info)
    if args.save is not None:
        if len(results) == 1:
            save_run(results[0], args.save)
        else:
            atomic_write_json(args.save, {r.mode: r.to_json() for r in results}, indent=None)
    if args.output is not None:
        draw_runs(map, results, args.output)
    if args.json:
        summaries = [r.summary() for r in results]
        print(
            json.dumps(
                summaries[0]
                if len(summaries) == 1
                else {r.mode: s for r, s in zip(results, summaries, strict=True)},
                indent=1,
            )
        )
    else:
        print(task_text(map, task))
        for r in results:
            print(result_text(r))
        if args.output is not None:
            print(f"picture: {args.output}")
    return 0


def task_text(map: Map, task: Task) -> str:
    """One line naming the task."""
    start = (
        f"({task.start.x:.2f}, {task.start.y:.2f}) heading {math.degrees(task.start.theta):.0f} deg"
    )
    if task.kind == "navigate":
        assert task.goal is not None
        return f"{map.name}: navigate from {start} to ({task.goal[0]:.2f}, {task.goal[1]:.2f})"
    end = task.end
    return (
        f"{map.name}: follow from {start} a target driving {task.path_length():.1f} m at "
        f"{task.target_speed:.2f} m/s to ({end[0]:.2f}, {end[1]:.2f})"
    )


def result_text(result: RunResult) -> str:
    """One line with a run's outcome."""
    s = result.summary()
    if s["success"]:
        outcome = "reached"
    elif s["steps"] >= s["step_limit"]:
        outcome = "failed (step limit)"
    else:
        outcome = "failed (stopped)"
    text = (
        f"  {result.mode:<12} {outcome:<20} {s['time_s']:6.1f} s {s['path_length_m']:6.2f} m  "
        f"penalty {s['penalty']:7.0f}  hits {s['hits']:3d}"
    )
    if result.mode != "demonstrator":
        text += f"  guidance {s['guidance']:2d}"
        if s["similar_steps"]:
            text += f"  similar steps {s['similar_steps']}"
        if s["unknown_steps"]:
            text += f"  unknown steps {s['unknown_steps']}"
    return text


# ------------------------------------------------------------------------------ pictures


def draw_runs(
    map: Map, results: Sequence[RunResult], output: str | Path, *, title: str | None = None
) -> Path:
    """Draw the true paths of ``results`` over ``map`` into the PNG ``output``: one colour per
    mode, the start, the goal (or the target's path), hits (x) and guidance requests (o)."""
    from dataclasses import replace

    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    from tsrrlca.sim.draw import draw_map, legend_below

    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    width_in = min(14.0, 0.55 * map.width + 3.0)
    height_in = width_in * (map.height + 0.6) / (map.width + 0.6) + 1.4
    fig = Figure(figsize=(width_in, height_in))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    draw_map(ax, replace(map, goals={}, starts={}), names=False)
    handles = []
    palette = ["#1f5fbf", "#e07b00", "#2a9d3f", "#8e3fbf", "#bf1f4a", "#5a5a5a"]
    task = results[0].task
    # One task (a comparison): its ends once, in black; several tasks: each in its run's colour.
    one_task = all(r.task.to_json() == task.to_json() for r in results)
    for i, r in enumerate(results):
        colour = RUN_COLOURS.get(r.mode, palette[i % len(palette)])
        if not one_task:
            colour = palette[i % len(palette)]
        xy = r.poses[:, :2]
        ax.plot(xy[:, 0], xy[:, 1], color=colour, linewidth=1.6, zorder=6)
        hit_steps = [k + 1 for k, h in enumerate(r.hits) if h]
        if hit_steps:
            ax.plot(xy[hit_steps, 0], xy[hit_steps, 1], "x", color="black", markersize=4,
                    zorder=7)  # fmt: skip
        asked = [g.step for g in r.guidance if g.action is not None]
        if asked:
            ax.plot(xy[asked, 0], xy[asked, 1], "o", markerfacecolor="none", color=colour,
                    markersize=5, zorder=7)  # fmt: skip
        if not one_task or i == 0:
            _draw_task_ends(ax, r, "black" if one_task else colour)
        s = r.summary()
        label = (
            f"{r.mode}: {'reached' if s['success'] else 'failed'}, {s['path_length_m']:.1f} m, "
            f"{s['time_s']:.0f} s, penalty {s['penalty']:.0f}"
        )
        if r.mode != "demonstrator":
            label += f", guidance {s['guidance']}"
        handles.append(Line2D([], [], color=colour, linewidth=1.6, label=label))
    if task.kind == "navigate":
        handles.append(Line2D([], [], color="black", marker="*", linestyle="none",
                              markersize=10, label="goal"))  # fmt: skip
    else:
        handles.append(Line2D([], [], color="black", linestyle="--", label="target's path"))
    handles += [
        Line2D([], [], color="black", marker="o", linestyle="none", markersize=5, label="start"),
        Line2D([], [], color="black", marker="x", linestyle="none", markersize=5, label="hit"),
        Line2D([], [], color="#444444", marker="o", markerfacecolor="none", linestyle="none",
               markersize=5, label="guidance asked"),
    ]  # fmt: skip
    legend_below(ax, handles)
    ax.set_title(title or f"{map.name}: {task.kind}", fontsize=9)
    fig.tight_layout()
    fig.savefig(output, dpi=110)
    return output


def _draw_task_ends(ax: Any, run: RunResult, colour: str) -> None:
    """The start (dot) and the goal (star) or the target's path (dashed) of ``run``'s task."""
    task = run.task
    ax.plot(task.start.x, task.start.y, "o", color=colour, markersize=5, zorder=8)
    if task.kind == "navigate":
        assert task.goal is not None
        ax.plot(task.goal[0], task.goal[1], "*", color=colour, markersize=12,
                markeredgecolor="white", zorder=8)  # fmt: skip
    elif run.target is not None:
        ax.plot(run.target[:, 0], run.target[:, 1], color=colour, linestyle="--",
                linewidth=1.0, alpha=0.8, zorder=5)  # fmt: skip


# ------------------------------------------------------------------------------ transfer


def _transfer(args: argparse.Namespace) -> int:
    from tsrrlca.atomic import atomic_write_json
    from tsrrlca.control.guidance import guidance_trace
    from tsrrlca.control.transfer_dir import SUMMARY_NAME, TransferDir
    from tsrrlca.relational.trace_db import keyed_as_db
    from tsrrlca.sim.mapfile import resolve_map_path
    from tsrrlca.traces.demonstrator import Demonstrator
    from tsrrlca.traces.recording import TaskSampler

    map = load_map_arg(args.map)
    policy, db_path = open_policy_and_db(args.policy, args.db, args.task)
    modes = [m.strip() for m in args.modes.split(",") if m.strip()]
    for mode in modes:
        if mode not in ("discrete", "continuous"):
            raise TsrrlcaError(f"--modes {args.modes}: expected discrete and/or continuous")
    all_modes = [*modes, "demonstrator"]
    out: Path = args.output
    directory = TransferDir(
        out,
        transfer_settings(args, resolve_map_path(args.map), db_path, modes),
        [(i, mode) for i in range(args.tasks) for mode in all_modes],
        guidance_trace(args.teacher, args.task, map.name),
    )
    directory.open(getattr(args, "argv", ["tsrrlca", *sys.argv[1:]]), resume=args.resume)
    # a reproduction's DB may key otherwise than the default
    directory.prepare_db(db_path, keyed_as_db(db_path))
    if args.resume:
        note = f"transfer {out}: {directory.finished()} of {len(directory.plan)} runs finished"
        if directory.removed:
            note += f"; {directory.removed} pairs taught after them taken out of {directory.db}"
        print(note, file=sys.stderr)
    demonstrator = Demonstrator(map)
    sampler = TaskSampler(map, demonstrator.planner())
    task_rng, noise = run_seeds(args.seed)
    tasks = [make_task(sampler, args.task, task_rng) for _ in range(args.tasks)]
    noises = noise.spawn(len(tasks))
    info = {
        "policy_file": str(args.policy),
        "db_source": str(db_path),
        "db": str(directory.db),
        "seed": args.seed,
        "command": directory.command,
    }
    all_results: list[list[RunResult]] = []
    for i, (task, task_noise) in enumerate(zip(tasks, noises, strict=True)):
        finished = max(0, min(len(all_modes), directory.finished() - i * len(all_modes)))
        results = [directory.load(i, mode) for mode in all_modes[:finished]]
        if finished < len(all_modes):
            results += run_modes(
                demonstrator,
                task,
                policy,
                directory.db,
                all_modes[finished:],
                args,
                task_noise,
                {**info, "task_index": i},
                on_result=lambda result, db, i=i: directory.commit(i, result, db),
            )
        all_results.append(results)
        if not args.json:
            print(f"task {i}: {task_text(map, task)}")
            for r in results:
                print(result_text(r))
    summary = transfer_summary(all_results, all_modes)
    summary.update(
        map=map.name,
        task=args.task,
        tasks=len(tasks),
        policy=str(args.policy),
        db_source=str(db_path),
        teacher=args.teacher,
        similar=args.similar,
        min_shared=args.min_shared,
        recompute=args.recompute,
        seed=args.seed,
        command=directory.command,
    )
    atomic_write_json(out / SUMMARY_NAME, summary)
    if args.plot:
        for k, mode in enumerate(all_modes):
            draw_runs(map, [rs[k] for rs in all_results], out / f"paths-{mode}.png",
                      title=f"{map.name}: {args.task}, {mode}, {len(tasks)} tasks")  # fmt: skip
    if args.json:
        print(json.dumps(summary, indent=1))
    else:
        print(summary_text(summary))
    return 0


def transfer_settings(
    args: argparse.Namespace, map_path: Path, db_path: Path, modes: Sequence[str]
) -> dict[str, Any]:
    """What a transfer's runs depend on (a resume must give the same): the map, the policy
    and the DB by the hashes of their files, and the options."""
    from tsrrlca.control.transfer_dir import journal_sha256
    from tsrrlca.learning.policy import policy_path
    from tsrrlca.traces.format import file_sha256

    return {
        "map_sha256": file_sha256(map_path),
        "task": args.task,
        "tasks": args.tasks,
        "modes": list(modes),
        "seed": args.seed,
        "policy_sha256": file_sha256(policy_path(args.policy)),
        "db_journal_sha256": journal_sha256(db_path),
        "teacher": args.teacher,
        "similar": args.similar,
        "min_shared": args.min_shared,
        "learned": args.learned,
        "stuck": args.stuck,
        "safety": args.safety,
        **({"hold_turn": args.hold_turn} if args.hold_turn else {}),  # older transfers resume
        **({"lwr_registers": args.lwr_registers} if args.lwr_registers != "same-raction" else {}),
        "recompute": args.recompute,
        "max_steps": args.max_steps,
    }


def transfer_summary(
    results: Sequence[Sequence[RunResult]], modes: Sequence[str]
) -> dict[str, Any]:
    """Per mode: success rate, means of time, path length, penalty and hits, guidance and
    similar steps; and the guidance of all policy runs together (the paper's Table 3)."""
    import numpy as np

    per_mode: dict[str, Any] = {}
    for k, mode in enumerate(modes):
        runs = [rs[k] for rs in results]
        done = [r for r in runs if r.success]

        def mean(values: list[float]) -> float | None:
            return float(np.mean(values)) if values else None

        per_mode[mode] = {
            "runs": len(runs),
            "success": sum(r.success for r in runs),
            "success_rate": sum(r.success for r in runs) / len(runs) if runs else 0.0,
            "guidance": sum(r.guidance_count for r in runs),
            "guidance_per_task": [r.guidance_count for r in runs],
            "similar_steps": sum(r.similar_steps for r in runs),
            "unknown_steps": sum(r.unknown_steps for r in runs),
            "steps": sum(r.steps for r in runs),
            "hits": sum(r.metrics.hits for r in runs),
            "penalty_mean": mean([r.metrics.penalty for r in runs]),
            "penalty_per_step_mean": mean([r.metrics.penalty_per_step for r in runs]),
            "time_s_mean_successful": mean([r.metrics.time_s for r in done]),
            "path_length_m_mean_successful": mean([r.metrics.path_length_m for r in done]),
            "turn_change_deg_mean": mean([r.metrics.smoothness.turn_change_deg for r in runs]),
        }
    policy_modes = [m for m in modes if m != "demonstrator"]
    return {
        "guidance": sum(per_mode[m]["guidance"] for m in policy_modes),
        "modes": per_mode,
    }


def summary_text(summary: dict[str, Any]) -> str:
    """The summary as ``tsrrlca transfer`` prints it."""
    lines = [
        f"{summary['map']}, {summary['task']}: {summary['tasks']} tasks; guidance asked "
        f"{summary['guidance']} times in all (teacher {summary['teacher']}, similar "
        f"{'on' if summary['similar'] else 'off'})",
        f"  {'mode':<12} {'success':>8} {'guidance':>9} {'similar':>8} {'time s':>7} "
        f"{'length m':>9} {'penalty':>8} {'hits':>5}",
    ]
    for mode, m in summary["modes"].items():

        def num(value: float | None, digits: int) -> str:
            return "-" if value is None else f"{value:.{digits}f}"

        lines.append(
            f"  {mode:<12} {m['success']:>4}/{m['runs']:<3} {m['guidance']:>9} "
            f"{m['similar_steps']:>8} {num(m['time_s_mean_successful'], 1):>7} "
            f"{num(m['path_length_m_mean_successful'], 2):>9} {num(m['penalty_mean'], 0):>8} "
            f"{m['hits']:>5}"
        )
    return "\n".join(lines)


def _transfer_table(args: argparse.Namespace) -> int:
    rows = []
    for directory in args.dirs:
        path = directory / "summary.json"
        try:
            summary = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as exc:
            raise TsrrlcaError(f"{path}: cannot read the transfer summary ({exc})") from None
        rows.append(summary)
    print(markdown_table(rows))
    return 0


def markdown_table(summaries: Sequence[dict[str, Any]]) -> str:
    """One Markdown row per transfer and mode (see ``tsrrlca transfer-table``)."""

    def num(value: float | None, digits: int) -> str:
        return "-" if value is None else f"{value:.{digits}f}"

    lines = [
        "| map | task | similar | recompute | mode | guidance | similar steps | success | "
        "time s | length m | penalty | hits |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for s in summaries:
        similar = f"min {s['min_shared']}" if s["similar"] else "off"
        for mode, m in s["modes"].items():
            policy = mode != "demonstrator"
            guidance = str(m["guidance"]) if policy else ""
            similar_steps = str(m["similar_steps"]) if policy else ""
            recompute = s.get("recompute", "step") if mode == "continuous" else ""
            lines.append(
                f"| {s['map']} | {s['task']} | {similar} | {recompute} | {mode} | {guidance} | "
                f"{similar_steps} | {m['success']}/{m['runs']} | "
                f"{num(m['time_s_mean_successful'], 1)} | "
                f"{num(m['path_length_m_mean_successful'], 2)} | {num(m['penalty_mean'], 0)} | "
                f"{m['hits']} |"
            )
    return "\n".join(lines)
