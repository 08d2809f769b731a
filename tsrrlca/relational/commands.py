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

from tsrrlca import PROLOG_DIR
from tsrrlca.cli import positive_int
from tsrrlca.errors import TsrrlcaError
from tsrrlca.sim.commands import parse_robot_pose


def parse_point(text: str) -> tuple[float, float]:
    """``"X,Y"`` (metres) as a tuple.

    Raises:
        argparse.ArgumentTypeError: not two comma-separated finite numbers.
    """
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(
            f"expected X,Y (two comma-separated numbers), got {text!r}"
        )
    values = []
    for name, part in zip(("X", "Y"), parts, strict=True):
        try:
            value = float(part)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{name} in {text!r}: expected a number, got {part!r}"
            ) from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{name} in {text!r}: expected a finite number")
        values.append(value)
    return values[0], values[1]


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
    rstate.add_argument("--map", required=True, help="map file (YAML) or bundled map name")
    rstate.add_argument(
        "--robot",
        required=True,
        type=parse_robot_pose,
        metavar="X,Y,THETA_DEG",
        help="robot pose: metres, and heading in degrees counter-clockwise from +x",
    )
    rstate.add_argument("--goal", required=True, type=parse_point, metavar="X,Y", help="goal (m)")
    rstate.add_argument("--speed", type=float, default=0.0, help="odometer speed, m/s (default 0)")
    rstate.add_argument(
        "--turn", type=float, default=0.0, help="odometer heading change, degrees (default 0)"
    )
    rstate.add_argument(
        "--seed", type=int, default=None, help="add sensor noise drawn with this seed"
    )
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
    count.add_argument("--map", required=True, help="map file (YAML) or bundled map name")
    count.add_argument("--poses", type=positive_int, default=5000, help="poses (default 5000)")
    count.add_argument("--seed", type=int, default=0, help="seed of poses and noise (default 0)")
    count.add_argument(
        "--goal",
        type=parse_point,
        metavar="X,Y",
        help="goal (m); default: the map's first goal by name",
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
    from tsrrlca.sim.maps import ROBOT_RADIUS
    from tsrrlca.sim.sensors import read_scan

    world = _load(args.map)
    pose = args.robot
    if not world.is_free(pose.x, pose.y, clearance=ROBOT_RADIUS):
        raise TsrrlcaError(
            f"--robot: ({pose.x:g}, {pose.y:g}) is not free space of {world.name} with "
            f"{ROBOT_RADIUS} m clearance (the robot radius)"
        )
    rng = None if args.seed is None else np.random.default_rng(args.seed)
    scan = read_scan(pose, world.segments, rng=rng)
    percept = perceive(scan)
    facts = FrameFacts(
        percept.landmarks,
        percept.place,
        pose,
        args.goal,
        args.speed,
        args.turn,
        percept.wall_ends(),
    )
    rstate, raction = bridge().rstate_raction(facts)
    if args.json:
        document = {
            "map": world.name,
            "robot": [pose.x, pose.y, math.degrees(pose.theta)],
            "goal": list(args.goal),
            "landmarks": [list(m.as_tuple()) for m in percept.landmarks],
            "rstate": rstate.to_json(),
            "raction": raction.to_json(),
            "key": rstate.key._asdict(),
        }
        print(json.dumps(document, indent=2))
        return 0
    print(
        f"{world.name}, robot at ({pose.x:g}, {pose.y:g}) heading "
        f"{math.degrees(pose.theta):g} deg, goal ({args.goal[0]:g}, {args.goal[1]:g})"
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

    world = _load(args.map)
    goal = args.goal
    if goal is None:
        if not world.goals:
            raise TsrrlcaError(f"--goal: map {world.name} names no goals; give --goal X,Y")
        goal = world.goals[sorted(world.goals)[0]]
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
