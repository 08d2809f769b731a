"""The ``clone`` sub-command: behavioural cloning of a set of traces into a trace DB.

``tsrrlca clone DIR -o DB`` runs every frame of every trace in ``DIR`` through perception and
the Prolog predicates and stores the r-state/r-action pairs in the trace DB ``DB``; it prints
how many frames, distinct r-states and distinct pairs the DB holds, and the reduction against
r-states x 8 r-actions (``--json`` for JSON). ``docs/cloning.md`` describes it.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from tsrrlca.arguments import add_goal_relation_argument, add_trace_paths_argument, progress_bar

if TYPE_CHECKING:
    from tsrrlca.learning.cloning import CloneSummary


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``clone`` to the ``tsrrlca`` command line."""
    clone = subparsers.add_parser(
        "clone",
        help="behavioural cloning: store the r-state/r-action pair of every trace frame in a DB",
        description=(
            "Algorithm 1 of the paper: turn every frame of every trace into natural landmarks "
            "and a place, then into an r-state and r-action through the Prolog predicates, and "
            "store the pairs in a trace DB. Traces already in the DB are skipped and a clone "
            "that was interrupted is completed, so re-running the command finishes the job. A "
            "DB holding other traces is refused unless --append is given."
        ),
    )
    add_trace_paths_argument(clone, metavar="DIR", help="directory of traces (or trace files)")
    clone.add_argument("-o", "--output", required=True, type=Path, metavar="DB", help="trace DB")
    clone.add_argument(
        "--append", action="store_true", help="add to a DB that already holds other traces"
    )
    add_goal_relation_argument(clone, note="; the route is planned on each trace's map")
    clone.add_argument(
        "--mixed-sensors",
        action="store_true",
        help="allow traces of different sensor set-ups in one DB (e.g. a real robot's drives "
        "beside simulated demonstrations), with a warning",
    )
    clone.add_argument("--json", action="store_true", help="print the summary as JSON")
    clone.add_argument("--quiet", action="store_true", help="no progress bar")
    clone.set_defaults(func=_clone)


def _clone(args: argparse.Namespace) -> int:
    from tsrrlca.learning.cloning import clone_traces, load_traces

    traces = load_traces(args.paths)
    disable = args.quiet or not sys.stderr.isatty()
    with progress_bar(
        "[bold]{task.description}", "frames", percent=True, disable=disable
    ) as progress:
        bar = progress.add_task("cloning", total=None)

        def on_frame(done: int, total: int, trace: str) -> None:
            progress.update(bar, completed=done, total=total, description=trace)

        summary = clone_traces(
            traces,
            args.output,
            progress=on_frame,
            append=args.append,
            goal_relation=args.goal_relation,
            mixed_sensors=args.mixed_sensors,
        )
        progress.update(bar, description="cloned")
    for warning in summary.warnings:
        print(f"tsrrlca clone: warning: {warning}", file=sys.stderr)
    if args.json:
        print(json.dumps(summary.to_json(), indent=1))
    else:
        print(summary_text(summary, args.paths))
    return 0


def summary_text(summary: CloneSummary, sources: list[Path]) -> str:
    """The summary as ``tsrrlca clone`` prints it."""
    where = ", ".join(map(str, sources))
    run = (
        f"cloned {len(summary.added)} trace(s) from {where} into {summary.db}: "
        f"{summary.frames_added:,} frames in {summary.seconds:.1f} s "
        f"({summary.frames_per_second:,.0f} frames/s)"
    )
    if summary.skipped:
        run += f"; {len(summary.skipped)} trace(s) already in the DB"
    if summary.repaired:
        run += f"; {len(summary.repaired)} interrupted trace(s) cloned again"
    return "\n".join(
        [
            run,
            f"trace DB {summary.db}: {summary.traces} trace(s)",
            f"  frames (registers)       {summary.frames:,}",
            f"  r-states                 {summary.rstates:,}",
            f"  r-state/r-action pairs   {summary.pairs:,} "
            f"of {summary.possible_pairs:,} (r-states x 8)",
            f"  reduction                {summary.reduction:.1%}  (paper: around 75%)",
        ]
    )
