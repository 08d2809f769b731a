"""Sub-commands for real robots: ``import-log`` (a laser log becomes a trace) and ``agree``.

``tsrrlca import-log FILE -o TRACE_DIR`` reads a CARMEN log or a ROS bag
(:func:`tsrrlca.perception.logs.read_log`) and writes ``TRACE_DIR/NAME.npz``, a navigation trace
of the drive (:mod:`tsrrlca.traces.real_logs`: one frame per scan, the odometry between scans as
the demonstrated motion, a hindsight goal), atomically: on any error nothing is written.
``tsrrlca clone`` and ``tsrrlca count-rstates --traces`` take it like a recorded trace.

``tsrrlca agree --policy RUN --traces TRACE_DIR`` runs learned policies offline over the frames
of imported drives and measures how they agree with the driver
(:mod:`tsrrlca.control.agreement`); ``--flat FILE`` measures the flat baseline the same way.
``docs/real-logs.md`` describes both.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

from tsrrlca.arguments import add_min_shared_argument, add_safety_argument
from tsrrlca.errors import TsrrlcaError


def _sonar(text: str) -> tuple[str, float]:
    """``TOPIC:ANGLE_DEG``: a sonar's topic and its axis (degrees, robot frame, left positive)."""
    topic, colon, angle = text.rpartition(":")
    try:
        value = float(angle)
    except ValueError:
        value = math.nan
    if not colon or not topic or not math.isfinite(value) or abs(value) > 360.0:
        raise argparse.ArgumentTypeError(
            f"expected TOPIC:ANGLE_DEG (a sensor_msgs/Range topic and its axis in degrees, "
            f"left positive), got {text!r}"
        )
    return topic, math.radians(value)


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, got {text!r}")
    return value


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``import-log`` and ``agree`` to the ``tsrrlca`` command line."""
    imp = subparsers.add_parser(
        "import-log",
        help="a real robot's laser log (CARMEN, ROS 1 or ROS 2 bag) as a navigation trace",
        description=(
            "Read a CARMEN log (FLASER/ROBOTLASER1 lines) or a ROS bag (ROS 1 .bag, ROS 2 "
            "directory, .mcap or .db3: sensor_msgs/LaserScan, nav_msgs/Odometry, optional "
            "sensor_msgs/Range sonars) and write one trace file: one frame per scan, the laser "
            "as it is, the odometry between scans as the demonstrated motion, and as each "
            "frame's goal the robot's own position ahead on its path (hindsight). Nothing is "
            "written when the log cannot be read."
        ),
    )
    imp.add_argument("log", type=Path, metavar="FILE", help="CARMEN log (.log, .log.gz) or bag")
    imp.add_argument("-o", "--output", required=True, type=Path, metavar="TRACE_DIR")
    imp.add_argument("--name", help="trace file name without .npz (default: the log's name)")
    imp.add_argument(
        "--goal",
        default="hindsight:2.5m",
        help="each frame's goal: hindsight:SECONDS (hindsight:10s), hindsight:METRES "
        "(hindsight:2.5m, the default: the route relation's lookahead) along the path, or end "
        "(the drive's last position)",
    )
    imp.add_argument("--scan-topic", help="bag: the sensor_msgs/LaserScan topic (default: the one)")
    imp.add_argument(
        "--odom-topic", help="bag: the nav_msgs/Odometry topic (default: the one there is)"
    )
    imp.add_argument(
        "--sonar",
        action="append",
        type=_sonar,
        default=[],
        metavar="TOPIC:ANGLE_DEG",
        help="bag: a sensor_msgs/Range sonar and its axis (degrees, left positive); repeat",
    )
    imp.add_argument(
        "--scan-period",
        type=_seconds,
        help="seconds between scans, for a log without time stamps (its stamps are not read)",
    )
    imp.add_argument("--json", action="store_true", help="print the summary as JSON")
    imp.set_defaults(func=_import_log)

    agree = subparsers.add_parser(
        "agree",
        help="offline: the r-actions and speeds a learned policy gives on a real drive's frames "
        "beside the driver's",
        description=(
            "Run learned navigation policies over the frames of imported drives (tsrrlca "
            "import-log) without moving anything, and compare frame by frame the r-action each "
            "would take with the driver's (same go, turn within one class) and its continuous "
            "action with the driver's speed and turn rate: agreement, confusion table, mean "
            "absolute errors, share of frames in r-states the policy never met."
        ),
    )
    agree.add_argument(
        "--policy",
        action="append",
        type=Path,
        default=[],
        metavar="RUN",
        help="learning run directory or policy.json (repeat for several seeds)",
    )
    agree.add_argument(
        "--traces",
        required=True,
        action="append",
        type=Path,
        metavar="TRACE_DIR",
        help="imported traces: a directory or trace files (repeat)",
    )
    agree.add_argument("--db", type=Path, help="the policy's trace DB (default: RUN/db)")
    agree.add_argument("--flat", type=Path, metavar="FILE", help="a flat baseline (.npz) too")
    agree.add_argument(
        "--unknown",
        choices=("similar", "none"),
        default="similar",
        help="in an r-state never met: act as the most similar known one (default), or none",
    )
    add_min_shared_argument(agree)
    add_safety_argument(agree, under="the policy's continuous action")
    agree.add_argument(
        "--straight",
        action="store_true",
        help="measure going straight ahead at 0.5 m/s in every frame too (the yardstick)",
    )
    agree.add_argument(
        "-o",
        "--output",
        type=Path,
        metavar="PNG",
        help="draw each drive's path, every frame coloured by whether the first policy (or the "
        "flat baseline, without --policy) agrees with the driver",
    )
    agree.add_argument(
        "--markdown", action="store_true", help="print the measures as a Markdown table"
    )
    agree.add_argument("--json", action="store_true", help="print the measures as JSON")
    agree.set_defaults(func=_agree)


# ------------------------------------------------------------------------------ import-log


def _import_log(args: argparse.Namespace) -> int:
    from tsrrlca.perception.logs import read_log
    from tsrrlca.traces.format import TRACE_SUFFIX, write_trace
    from tsrrlca.traces.real_logs import GoalSpec, drive_trace, log_name

    goal = GoalSpec.parse(args.goal)
    log = read_log(
        args.log,
        scan_topic=args.scan_topic,
        odom_topic=args.odom_topic,
        sonars=tuple(args.sonar),
    )
    trace = drive_trace(log, goal, scan_period=args.scan_period, command=args.argv)
    name = args.name or log_name(args.log)
    if not name or "/" in name or name.startswith("."):
        raise TsrrlcaError(f"--name {name!r}: expected a file name without a directory")
    path = write_trace(trace, args.output / f"{name}{TRACE_SUFFIX}")
    summary = import_summary(trace, path)
    if args.json:
        print(json.dumps(summary, indent=1))
    else:
        print(summary_text(summary))
    return 0


def import_summary(trace: Any, path: Path) -> dict[str, Any]:
    """What ``import-log`` says about the trace it wrote (JSON values)."""
    header = trace.header
    laser, sonar = header.sensors.laser, header.sensors.sonar
    return {
        "trace": str(path),
        "log": header.demonstrator["file"],
        "format": header.demonstrator["format"],
        "frames": len(trace),
        "duration_s": header.outcome["duration"],
        "path_length_m": header.outcome["path_length"],
        "laser": {
            "beams": laser.beams,
            "fov_deg": math.degrees(laser.fov),
            "max_range_m": laser.max_range,
            "offset_deg": math.degrees(header.demonstrator["laser"]["offset"]),
        },
        "sonars": len(sonar.angles_deg),
        "goal": header.task_spec["goal"],
        "clipped_motion_frames": header.outcome["clipped_motion_frames"],
    }


def summary_text(summary: dict[str, Any]) -> str:
    """The summary as ``import-log`` prints it."""
    laser = summary["laser"]
    lines = [
        f"imported {summary['log']} ({summary['format']}) into {summary['trace']}",
        f"  frames        {summary['frames']:,} over {summary['duration_s']:.1f} s, "
        f"{summary['path_length_m']:.1f} m of path",
        f"  laser         {laser['beams']} beams over {laser['fov_deg']:.2f} deg to "
        f"{laser['max_range_m']:g} m (read as the 8 m laser), centre "
        f"{laser['offset_deg']:+.2f} deg",
        f"  sonars        {summary['sonars']}",
        f"  goal          {summary['goal']}",
    ]
    if summary["clipped_motion_frames"]:
        lines.append(
            f"  clipped       {summary['clipped_motion_frames']} frame(s) moved faster than a "
            "trace holds"
        )
    return "\n".join(lines)


# ------------------------------------------------------------------------------ agree


def _agree(args: argparse.Namespace) -> int:
    from tsrrlca.control.agreement import Agreement, confusion_table
    from tsrrlca.learning.cloning import load_traces

    if not args.policy and args.flat is None and not args.straight:
        raise TsrrlcaError("agree: give --policy RUN (one or more), --flat FILE or --straight")
    if args.db is not None and len(args.policy) != 1:
        raise TsrrlcaError("--db: only with exactly one --policy")
    traces = load_traces(args.traces)
    if any(t.header.task != "navigate" for t in traces):
        raise TsrrlcaError("--traces: expected navigation traces (tsrrlca import-log writes them)")
    period = traces[0].header.sensors.control_period
    measured = agreement_choices(args, traces)
    results: list[Agreement] = [Agreement.of(str(run), c, period) for run, c in measured]
    if args.flat is not None:
        from tsrrlca.control.agreement import flat_choices
        from tsrrlca.learning.flat_bc import FlatPolicy
        from tsrrlca.relational.prolog import bridge

        settings = bridge().settings()
        flat = FlatPolicy.load(args.flat)
        choices = flat_choices(traces, flat, settings.go_nil_band, settings.turn_nil_band)
        results.append(Agreement.of(f"flat {args.flat}", choices, period))
        measured.append((args.flat, choices))
    if args.straight:
        from tsrrlca.control.agreement import straight_choices
        from tsrrlca.relational.prolog import bridge

        settings = bridge().settings()
        choices = straight_choices(traces, 0.5, settings.go_nil_band, settings.turn_nil_band)
        results.append(Agreement.of("straight ahead", choices, period))
        measured.append((Path("straight ahead"), choices))
    if args.output is not None:
        from tsrrlca.control.agreement import draw_agreement

        run, choices = measured[0]
        title = f"{Path(run).name}: its r-action beside the driver's"
        draw_agreement(traces, choices, args.output, title=title)
    if args.markdown:
        from tsrrlca.control.agreement import MARKDOWN_HEADER, markdown_row

        print(MARKDOWN_HEADER)
        for result in results:
            print(markdown_row(result))
        return 0
    if args.json:
        print(json.dumps([r.to_json() for r in results], indent=1))
        return 0
    print(f"{sum(len(t) for t in traces):,} frames of {len(traces)} drive(s)")
    for result in results:
        print(agreement_text(result))
        print(confusion_table(result, "go"))
        print(confusion_table(result, "turn"))
    return 0


def agreement_choices(args: argparse.Namespace, traces: list[Any]) -> list[tuple[Path, list]]:
    """Each policy of ``--policy`` with its choices over the frames of ``traces``."""
    from tsrrlca.control.agreement import observe_traces, policy_choices
    from tsrrlca.control.run_commands import open_policy_and_db
    from tsrrlca.relational.trace_db import TraceDB, keyed_as_db

    observed: dict[tuple[str, ...], list] = {}
    out = []
    for run in args.policy:
        policy, db_path = open_policy_and_db(run, args.db, "navigate")
        prolog = keyed_as_db(db_path)  # a reproduction's DB may key otherwise
        key = prolog.key_elements
        if key not in observed:
            observed[key] = observe_traces(traces, prolog)
        with TraceDB(db_path, prolog) as db:
            out.append(
                (
                    run,
                    policy_choices(
                        observed[key],
                        policy,
                        db,
                        prolog,
                        similar=args.unknown == "similar",
                        min_shared=args.min_shared,
                        safety=args.safety,
                    ),
                )
            )
    return out


def agreement_text(result: Any) -> str:
    from tsrrlca.control.agreement import percent

    def pct(value: float | None) -> str:
        return percent(value, 1)

    return (
        f"{result.name}: {result.frames} frames; agreement {pct(result.share(result.agree))} "
        f"(exact {pct(result.share(result.exact))}, same go {pct(result.share(result.same_go))}); "
        f"speed MAE {result.speed_mae:.3f} m/s, turn-rate MAE {result.turn_rate_mae:.1f} deg/s; "
        f"{pct(result.share(result.unknown))} in r-states never met, "
        f"{pct(result.share(result.no_choice))} with no choice"
    )


# ------------------------------------------------------------------------------ count-rstates


def trace_pair_counts(
    paths: list[Path], key_elements: tuple[str, ...] | None = None, goal_relation: str = "far"
) -> dict[str, dict[str, int]]:
    """Frames, distinct r-states and distinct r-state/r-action pairs of each trace of ``paths``
    (by file name) and of all together (``"all"``: the union), each trace cloned into a
    temporary DB of its own (a DB holds one sensor set-up, and drives of real robots differ)
    with the r-state key of ``key_elements`` (default: the predicates' own) and the goal
    relation ``goal_relation`` (a real drive's goal is its own under any)."""
    import tempfile

    from tsrrlca.learning.cloning import clone_traces, load_traces
    from tsrrlca.relational.prolog import bridge
    from tsrrlca.relational.trace_db import TraceDB

    traces = load_traces(paths)
    prolog = bridge() if key_elements is None else bridge().keyed(key_elements)
    per: dict[str, dict[str, set]] = {}
    union: dict[str, set] = {"frames": set(), "rstates": set(), "pairs": set()}
    for n, trace in enumerate(traces):
        name = trace.source.stem if trace.source is not None else f"trace {n}"
        seen: dict[str, set] = {"frames": set(), "rstates": set(), "pairs": set()}
        with (
            tempfile.TemporaryDirectory(prefix="tsrrlca-count-") as tmp,
            TraceDB(Path(tmp) / "db", prolog) as db,
        ):
            clone_traces([trace], db, prolog, goal_relation=goal_relation)
            for key in db.rstate_keys():
                for register in db.registers(key):
                    seen["frames"].add((n, register.frame))
                    seen["rstates"].add(key)
                    seen["pairs"].add((key, register.raction.key))
        per[name] = seen
        for part, values in seen.items():
            union[part] |= values
    per["all"] = union
    return {name: {k: len(v) for k, v in sets.items()} for name, sets in per.items()}


def count_trace_rstates(paths: list[Path], map_arg: str | None, as_json: bool) -> int:
    """``count-rstates --traces``: the counts of :func:`trace_pair_counts` under the r-state
    key and goal relation of the paper's set-up and of the reproduction's (``tsrrlca``), per
    trace and in all."""
    from tsrrlca.experiments.reproduce import SETUPS

    if map_arg is not None:
        raise TsrrlcaError("count-rstates: give --map or --traces, not both")
    keys = {setup: tuple(SETUPS[setup]["key_elements"]) for setup in ("paper", "tsrrlca")}
    relations = {setup: str(SETUPS[setup]["goal_relation"]) for setup in keys}
    counts = {setup: trace_pair_counts(paths, key, relations[setup]) for setup, key in keys.items()}
    if as_json:
        document = {
            setup: {
                "key_elements": list(keys[setup]),
                "goal_relation": relations[setup],
                "traces": counts[setup],
            }
            for setup in keys
        }
        print(json.dumps(document, indent=1))
        return 0
    for setup, per in counts.items():
        print(
            f"the {setup} set-up: r-state key {', '.join(keys[setup])}; goal relation "
            f"{relations[setup]}"
        )
        for name, c in sorted(per.items(), key=lambda item: (item[0] == "all", item[0])):
            print(
                f"  {name:<28} {c['frames']:>6,} frames  {c['rstates']:>5,} r-states  "
                f"{c['pairs']:>5,} pairs"
            )
    return 0
