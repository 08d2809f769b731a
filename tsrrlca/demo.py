"""``tsrrlca demo``: the simulated robot driving on the three bundled maps.

For each bundled map the demonstrator drives one navigation and one following task drawn from the
seed; the traces are written as files and drawn from those files, beside a picture of the map with
the robot at its first pose and the laser and sonar rays it reads there.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from tsrrlca.arguments import add_seed_argument


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "demo",
        help="drive the robot on the bundled maps and draw what it sees",
        description=__doc__.splitlines()[0],
    )
    parser.add_argument("-o", "--output", type=Path, required=True, help="output directory")
    add_seed_argument(parser, "the drawn tasks", default=2010)
    parser.set_defaults(func=run_demo)


def run_demo(args: argparse.Namespace) -> int:
    import numpy as np
    from rich.console import Console
    from rich.table import Table

    from tsrrlca.sim.draw import save_map_picture
    from tsrrlca.sim.geometry import Pose
    from tsrrlca.sim.mapfile import bundled_maps, load_map, resolve_map_path
    from tsrrlca.traces.format import read_trace
    from tsrrlca.traces.plot import plot_traces
    from tsrrlca.traces.recording import record_traces

    console = Console(stderr=True)
    table = Table(title="demonstrations on the bundled maps")
    for column in ("map", "task", "frames", "simulated s", "path m", "picture"):
        table.add_column(column)
    for name in bundled_maps():
        path = resolve_map_path(name)
        world = load_map(path)
        out = args.output / world.name
        traces = []
        for task in ("navigate", "follow"):
            with console.status(f"{world.name}: demonstrating {task}"):
                summary = record_traces(world, task, 1, args.seed, out, map_file=path)
            trace = read_trace(summary.files[0])
            traces.append(trace)
            poses = trace.truth.poses
            length = float(np.linalg.norm(np.diff(poses[:, :2], axis=0), axis=1).sum())
            picture = plot_traces(
                world, [trace], out / f"{task}.png", title=f"{world.name}: {task}"
            )
            table.add_row(
                world.name,
                task,
                str(len(trace)),
                f"{summary.simulated_time:.1f}",
                f"{length:.1f}",
                str(picture.relative_to(args.output)),
            )
        first = traces[0]
        sensors = save_map_picture(world, out / "sensors.png", robot=Pose(*first.truth.poses[0]))
        table.add_row(
            world.name, "sensors at the start", "", "", "", str(sensors.relative_to(args.output))
        )
    Console().print(table)
    print(f"wrote traces and pictures under {args.output}")
    return 0
