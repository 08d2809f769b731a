"""Sub-commands for demonstrations: ``record``, ``teleop``, ``trace-info`` and ``plot-traces``.

``record`` writes a set of training traces driven by the human-like demonstrator;
``teleop`` lets a person drive and records the trace; ``trace-info`` validates trace files and
prints their headers; ``plot-traces`` draws the true paths of traces over their map.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import TYPE_CHECKING

from tsrrlca.arguments import (
    add_map_argument,
    add_seed_argument,
    add_task_argument,
    add_trace_paths_argument,
    parse_goal,
    parse_start,
    positive_int,
    progress_bar,
)
from tsrrlca.errors import TsrrlcaError
from tsrrlca.sim.geometry import Pose

if TYPE_CHECKING:
    from tsrrlca.sim.maps import Map
    from tsrrlca.traces.recording import Attempt


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``record``, ``teleop``, ``trace-info`` and ``plot-traces`` to ``tsrrlca``."""
    rec = subparsers.add_parser(
        "record",
        help="record training traces with the human-like demonstrator",
        description=(
            "Record --traces demonstrations of a task on a map with the human-like demonstrator "
            "(planned routes, pure-pursuit driving, per-trace variation), one .npz per trace. "
            "Draws that collide or fail are not written; the next draw is tried. The set is "
            "deterministic given --seed."
        ),
    )
    add_map_argument(rec)
    add_task_argument(rec)
    rec.add_argument(
        "--traces", type=positive_int, default=20, help="how many traces (default %(default)s)"
    )
    add_seed_argument(rec)
    rec.add_argument("-o", "--output", required=True, type=Path, help="directory to write to")
    rec.add_argument(
        "--force", action="store_true", help="replace traces of this task already in the directory"
    )
    rec.add_argument("--plot", type=Path, help="also draw the traces into this PNG")
    rec.set_defaults(func=_record)

    tele = subparsers.add_parser(
        "teleop",
        help="drive the robot yourself (arrow keys or joystick) and record the trace",
        description=(
            "Open a window with the map and drive the robot with the arrow keys (Shift turns "
            "faster, Space stops) or a joystick. Esc or Q (or closing the window) saves the trace "
            "and quits; so does reaching the goal, and Ctrl-C saves what was recorded. Needs "
            "pygame-ce. Write negative coordinates as --start=-1,2,90."
        ),
    )
    add_map_argument(tele)
    add_task_argument(tele)
    tele.add_argument("--goal", metavar="NAME|X,Y", help="navigation goal: a map goal or x,y (m)")
    tele.add_argument(
        "--start", metavar="NAME|X,Y,THETA_DEG", help="start: a map start or x,y (m),heading (deg)"
    )
    add_seed_argument(tele, "the sensor noise and the drawn tasks")
    tele.add_argument("-o", "--output", required=True, type=Path, help="trace file to write (.npz)")
    tele.set_defaults(func=_teleop)

    info = subparsers.add_parser(
        "trace-info",
        help="validate trace files and print their headers",
        description="Read and validate trace files (or directories of them) and summarise them.",
    )
    add_trace_paths_argument(info)
    info.add_argument("--json", action="store_true", help="print the full headers as JSON")
    info.set_defaults(func=_trace_info)

    plot = subparsers.add_parser(
        "plot-traces",
        help="draw the paths of traces over their map (PNG)",
        description="Draw the true robot paths of trace files (or directories) over the map.",
    )
    add_trace_paths_argument(plot)
    add_map_argument(
        plot, required=False, help="map file or bundled name (default: the traces' map)"
    )
    plot.add_argument("-o", "--output", required=True, type=Path, help="picture to write (.png)")
    plot.add_argument("--title", help="picture title")
    plot.set_defaults(func=_plot_traces)


# --------------------------------------------------------------------------- shared parsing


def _load_map(spec: str) -> tuple[Map, Path]:
    from tsrrlca.sim.mapfile import load_map, resolve_map_path

    path = resolve_map_path(spec)
    return load_map(path), path


def _display_path(path: Path) -> str:
    """``path`` relative to the folder of the bundled data when it lies inside it
    (``maps/map1.yaml``: stable across checkouts and installs)."""
    from tsrrlca import DATA_ROOT

    resolved = path.resolve()
    try:
        return str(resolved.relative_to(DATA_ROOT))
    except ValueError:
        return str(resolved)


def _collect(paths: list[Path]) -> list[Path]:
    from tsrrlca.traces.format import trace_files

    files: list[Path] = []
    for path in paths:
        files.extend(trace_files(path) if path.is_dir() else [path])
    if not files:
        raise TsrrlcaError(f"no trace files in {', '.join(map(str, paths))}")
    return files


# --------------------------------------------------------------------------- record


def _record(args: argparse.Namespace) -> int:
    from tsrrlca.traces.format import TRACE_SUFFIX
    from tsrrlca.traces.recording import record_traces, summary_json

    map_, map_path = _load_map(args.map)
    out = args.output
    existing = sorted(out.glob(f"{args.task}-*{TRACE_SUFFIX}")) if out.is_dir() else []
    if existing and not args.force:
        raise TsrrlcaError(
            f"{out} already holds {len(existing)} {args.task} trace(s); use --force to replace them"
        )
    for old in existing:
        old.unlink()
    command = ["tsrrlca", "record", "--map", args.map, "--task", args.task]
    command += ["--traces", str(args.traces), "--seed", str(args.seed), "-o", str(out)]
    bar_columns = ("[bold]{task.description}", "{task.fields[note]}")
    with progress_bar(*bar_columns, remaining=False, disable=False) as progress:
        bar = progress.add_task(f"{args.task} on {map_.name}", total=args.traces, note="")
        failed = 0

        def on_attempt(attempt: Attempt, written: int) -> None:
            nonlocal failed
            if attempt.file is None:
                failed += 1
                progress.console.print(f"draw {attempt.draw}: not written ({attempt.error})")
            note = f"draw {attempt.draw}" + (f", {failed} failed" if failed else "")
            progress.update(bar, completed=written, note=note)

        summary = record_traces(
            map_,
            args.task,
            args.traces,
            args.seed,
            out,
            map_file=_display_path(map_path),
            command=command,
            on_attempt=on_attempt,
        )
    report = out / f"{args.task}-record.json"
    report.write_text(json.dumps(summary_json(summary), indent=1) + "\n")
    print(
        f"wrote {len(summary.files)} {args.task} traces to {out}: {summary.frames} frames, "
        f"{summary.simulated_time:.1f} s simulated, {summary.wall_time:.1f} s to record; "
        f"{len(summary.failures)} failed draw(s) not written"
    )
    for attempt in summary.failures:
        print(f"  draw {attempt.draw}: {attempt.error}")
    print(f"summary: {report}")
    if args.plot is not None:
        from tsrrlca.traces.format import read_trace
        from tsrrlca.traces.plot import plot_traces

        traces = [read_trace(p) for p in summary.files]
        plot_traces(map_, traces, args.plot)
        print(f"picture: {args.plot}")
    return 0


# --------------------------------------------------------------------------- teleop


def _teleop(args: argparse.Namespace) -> int:
    from tsrrlca.sim.maps import ROBOT_RADIUS
    from tsrrlca.traces.demonstrator import Demonstrator
    from tsrrlca.traces.format import file_sha256
    from tsrrlca.traces.recording import TaskSampler, draw_generators
    from tsrrlca.traces.teleop import TeleopTask, run_teleop

    map_, map_path = _load_map(args.map)
    rng, _ = draw_generators(args.seed, args.task, 0)
    sampler = TaskSampler(map_, Demonstrator(map_).planner())
    start = start_name = None
    if args.start is not None:
        given = parse_start(args.start, map_, ROBOT_RADIUS + 0.03, heading_required=True)
        assert given.theta is not None
        start, start_name = Pose(given.x, given.y, given.theta), given.name
    if args.task == "navigate":
        goal = goal_name = None
        if args.goal is not None:
            given_goal = parse_goal(args.goal, map_, ROBOT_RADIUS)
            goal, goal_name = (given_goal.x, given_goal.y), given_goal.name
        drawn = sampler.navigation(rng, start=start, goal=goal)
        task = TeleopTask(
            "navigate",
            drawn.start,
            goal=drawn.goal,
            goal_name=goal_name or drawn.goal_name,
            start_name=start_name or drawn.start_name,
        )
    else:
        if args.goal is not None:
            raise TsrrlcaError("--goal: only for --task navigate (following has a moving target)")
        drawn = sampler.following(rng, start=start)
        task = TeleopTask(
            "follow",
            drawn.start,
            start_name=start_name,
            target_path=drawn.target_path,
            target_speed=drawn.target_speed,
        )
    result = run_teleop(
        map_,
        task,
        args.output,
        seed=args.seed,
        map_file=_display_path(map_path),
        map_sha256=file_sha256(map_path),
        command_line=_teleop_command_line(args),
    )
    if result.path is None:
        print("no frame recorded; nothing written")
        return 130 if result.finished_by == "interrupt" else 0
    assert result.trace is not None
    outcome = result.trace.header.outcome
    print(
        f"wrote {result.path}: {len(result.trace)} frames, {outcome['duration']:.1f} s, "
        f"{outcome['collisions']} collision step(s), ended by {result.finished_by}"
    )
    return 130 if result.finished_by == "interrupt" else 0


def _teleop_command_line(args: argparse.Namespace) -> list[str]:
    """The ``tsrrlca teleop`` command that repeats this drive's task."""
    line = ["tsrrlca", "teleop", "--map", args.map, "--task", args.task]
    if args.goal is not None:
        line += ["--goal", args.goal]
    if args.start is not None:
        line.append(f"--start={args.start}")
    return [*line, "--seed", str(args.seed), "-o", str(args.output)]


# --------------------------------------------------------------------------- trace-info


def _trace_info(args: argparse.Namespace) -> int:
    from tsrrlca.traces.format import read_trace

    for path in _collect(args.paths):
        trace = read_trace(path)
        h = trace.header
        if args.json:
            print(json.dumps({"file": str(path), **h.to_json()}, indent=1))
            continue
        hits = int(trace.truth.hits.sum())
        duration = float(trace.time[-1] + h.sensors.control_period) if len(trace) else 0.0
        print(
            f"{path}: {h.task} on {h.map_name}, {len(trace)} frames, {duration:.1f} s, "
            f"{h.sensors.laser.beams} laser beams, {len(h.sensors.sonar.angles_deg)} sonars, "
            f"{hits} hit frame(s), by {h.demonstrator.get('kind', '?')}, seed {h.seed}, "
            f"format v{h.version}"
        )
    return 0


# --------------------------------------------------------------------------- plot-traces


def _plot_traces(args: argparse.Namespace) -> int:
    from tsrrlca.traces.format import read_trace
    from tsrrlca.traces.plot import plot_traces

    if args.output.suffix.lower() != ".png":
        raise TsrrlcaError(f"-o {args.output}: expected a .png file name")
    traces = [read_trace(p) for p in _collect(args.paths)]
    names = sorted({t.header.map_name for t in traces})
    if args.map is None and len(names) != 1:
        raise TsrrlcaError(f"the traces come from several maps ({', '.join(names)}); pass --map")
    map_, _ = _load_map(args.map or names[0])
    plot_traces(map_, traces, args.output, title=args.title)
    print(f"wrote {args.output}")
    return 0
