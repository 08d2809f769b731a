"""Sub-commands of the relational layer: ``rstate``, ``count-rstates`` and ``console``.

``rstate --map FILE --robot X,Y,THETA_DEG --goal X,Y`` reads the simulated sensors at one pose,
perceives landmarks and place and prints the r-state and r-action as in the paper's Table 2
(``--json`` for JSON). ``count-rstates --map FILE --poses N --seed S`` counts the distinct
r-states over random poses. ``console [--db DIR] [--policy FILE]`` starts an SWI-Prolog
toplevel with the r-state predicates, the trace DB and a policy loaded.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from tsrrlca import PROLOG_DIR
from tsrrlca.arguments import add_map_argument, add_seed_argument, parse_goal, positive_int
from tsrrlca.errors import TsrrlcaError
from tsrrlca.sim.commands import ROBOT_METAVAR, robot_pose

if TYPE_CHECKING:
    from tsrrlca.arguments import GoalArg
    from tsrrlca.sim.maps import Map


def goal_point(text: str, map: Map) -> GoalArg:
    """``--goal``: a goal of ``map`` by name or ``X,Y`` (m) where the robot fits
    (:data:`~tsrrlca.sim.maps.ROBOT_RADIUS` from every wall and obstacle).

    Raises:
        TsrrlcaError: not a goal name nor two finite numbers, or not free space.
    """
    from tsrrlca.sim.maps import ROBOT_RADIUS

    return parse_goal(text, map, ROBOT_RADIUS)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``rstate``, ``count-rstates`` and ``console`` to the ``tsrrlca`` command line."""
    rstate = subparsers.add_parser(
        "rstate",
        help="print the r-state and r-action of one robot pose (Table 2 notation or JSON)",
        description=(
            "Read the simulated laser and sonars at a pose, perceive natural landmarks and the "
            "place, and print the landmarks, the r-state and the r-action as in the paper's "
            "Tables 1 and 2. Write negative values as --robot=-1,2,90."
        ),
    )
    add_map_argument(rstate)
    rstate.add_argument(
        "--robot",
        required=True,
        metavar=ROBOT_METAVAR,
        help="robot pose: a start of the map, or metres and a heading in degrees "
        "counter-clockwise from +x",
    )
    rstate.add_argument(
        "--goal", required=True, metavar="NAME|X,Y", help="goal: a goal of the map or X,Y (m)"
    )
    rstate.add_argument("--speed", type=float, default=0.0, help="odometer speed, m/s (default 0)")
    rstate.add_argument(
        "--turn", type=float, default=0.0, help="odometer heading change, degrees (default 0)"
    )
    add_seed_argument(rstate, "the sensor noise", default=None, unset="noise-free sensors")
    rstate.add_argument("--json", action="store_true", help="print JSON instead")
    rstate.set_defaults(func=_rstate)

    count = subparsers.add_parser(
        "count-rstates",
        help="count the distinct r-states over random poses of a map",
        description=(
            "Draw N poses uniformly over the map's free space (headings uniform), read the "
            "sensors with noise, perceive, and count distinct r-states (same key)."
        ),
    )
    add_map_argument(count, required=False)
    count.add_argument(
        "--traces",
        type=Path,
        action="append",
        metavar="TRACE_DIR",
        help="instead of a map: the frames, r-states and pairs of these traces (recorded or "
        "imported by tsrrlca import-log), cloned into a temporary DB; repeat",
    )
    count.add_argument("--poses", type=positive_int, default=5000, help="poses (default 5000)")
    add_seed_argument(count, "the poses and the sensor noise")
    count.add_argument(
        "--goal",
        metavar="NAME|X,Y",
        help="goal: a goal of the map or X,Y (m); default: the map's first goal by name",
    )
    count.add_argument("--json", action="store_true", help="print JSON instead")
    count.set_defaults(func=_count_rstates)

    console = subparsers.add_parser(
        "console",
        help="an SWI-Prolog toplevel with the r-state predicates and the trace DB loaded",
        description=(
            "Start SWI-Prolog's toplevel with every predicate of prolog/ loaded, the trace DB "
            "in DIR open and a policy file consulted. End with halt. or end of input."
        ),
    )
    console.add_argument("--db", type=Path, help="trace DB directory to open")
    console.add_argument("--policy", type=Path, help="policy file (Prolog) to consult")
    console.set_defaults(func=_console)


def _load(spec: str):
    from tsrrlca.sim.mapfile import load_map, resolve_map_path

    return load_map(resolve_map_path(spec))


def _rstate(args: argparse.Namespace) -> int:
    import numpy as np

    from tsrrlca.perception import perceive
    from tsrrlca.relational.prolog import bridge
    from tsrrlca.relational.rstate import FrameFacts
    from tsrrlca.sim.sensors import read_scan

    world = _load(args.map)
    pose = robot_pose(args.robot, world)
    goal = goal_point(args.goal, world)
    rng = None if args.seed is None else np.random.default_rng(args.seed)
    scan = read_scan(pose, world.segments, rng=rng)
    percept = perceive(scan)
    facts = FrameFacts(
        percept.landmarks,
        percept.place,
        pose,
        (goal.x, goal.y),
        args.speed,
        args.turn,
        percept.wall_ends(),
    )
    rstate, raction = bridge().rstate_raction(facts)
    if args.json:
        document = {
            "map": world.name,
            "robot": [pose.x, pose.y, math.degrees(pose.theta)],
            "goal": [goal.x, goal.y],
            "landmarks": [list(m.as_tuple()) for m in percept.landmarks],
            "rstate": rstate.to_json(),
            "raction": raction.to_json(),
            "key": rstate.key._asdict(),
        }
        print(json.dumps(document, indent=2))
        return 0
    print(
        f"{world.name}, robot at ({pose.x:g}, {pose.y:g}) heading "
        f"{math.degrees(pose.theta):g} deg, goal ({goal.x:g}, {goal.y:g})"
    )
    print("landmarks (Table 1):")
    print("   N      DL   thetaL       A  T")
    for n, m in enumerate(percept.landmarks, start=1):
        print(f"{n:4d}  {m.distance:6.2f} {m.angle_deg:8.2f}  {m.attribute:6.2f}  {m.kind.value}")
    print("r-state:")
    print(rstate.notation())
    print("r-action:")
    print(raction.notation())
    return 0


def _count_rstates(args: argparse.Namespace) -> int:
    import numpy as np

    from tsrrlca.perception.sampling import random_free_poses
    from tsrrlca.relational.count import count_rstates

    if args.traces:
        from tsrrlca.traces.real_log_commands import count_trace_rstates

        return count_trace_rstates(args.traces, args.map, args.json)
    if args.map is None:
        raise TsrrlcaError("count-rstates: give --map (or --traces)")
    world = _load(args.map)
    if args.goal is None and not world.goals:
        raise TsrrlcaError(f"--goal: map {world.name} names no goals; give --goal X,Y")
    given = goal_point(args.goal if args.goal is not None else sorted(world.goals)[0], world)
    goal = (given.x, given.y)
    rng = np.random.default_rng(args.seed)
    poses = random_free_poses(world, args.poses, rng)
    result = count_rstates(world, poses, goal, rng)
    if args.json:
        print(json.dumps({**result.to_json(), "seed": args.seed}, indent=2))
        return 0
    print(
        f"{world.name}: {result.distinct} distinct r-states over {result.poses} random poses "
        f"(seed {args.seed}, goal ({goal[0]:g}, {goal[1]:g})); "
        f"{result.distinct_without_goal} without the goal predicates; "
        f"{result.distinct_descriptions} distinct full descriptions (every element kind)"
    )
    for place, n in result.distinct_per_place.items():
        print(f"  {place}: {n} r-states from {result.poses_per_place.get(place, 0)} poses")
    return 0


def console_command(db: Path | None, policy: Path | None) -> list[str]:
    """The ``swipl`` command line that ``tsrrlca console`` runs."""
    from tsrrlca.relational.prolog import find_swipl

    argv = [
        str(find_swipl().swipl),
        "-q",
        "-g",
        "console:console_start",
        str(PROLOG_DIR / "tsrrlca.pl"),
        str(PROLOG_DIR / "console.pl"),
        "--",
    ]
    if db is not None:
        argv += ["--db", str(db)]
    if policy is not None:
        if not policy.is_file():
            raise TsrrlcaError(f"--policy {policy}: no such file")
        argv += ["--policy", str(policy.resolve())]
    return argv


def _console(args: argparse.Namespace) -> int:
    argv = console_command(args.db, args.policy)
    sys.stdout.flush()
    sys.stderr.flush()
    os.execv(argv[0], argv)
    return 0  # not reached: execv replaces this process
