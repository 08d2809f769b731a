"""Sub-commands for maps: ``tsrrlca check-map`` and ``tsrrlca show-map``.

``check-map FILE`` loads and validates a map file and prints a one-line summary (exit 0) or the
first problem found (exit 1). ``show-map FILE -o OUT.png`` draws the map; with
``--robot X,Y,THETA_DEG`` it also draws a robot there with its noise-free laser and sonar rays.
``FILE`` may also be the name of a bundled map (``map1``, ``map2``, ``map3``).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from tsrrlca.errors import TsrrlcaError
from tsrrlca.sim.geometry import Pose


def parse_robot_pose(text: str) -> Pose:
    """``"X,Y,THETA_DEG"`` (metres, metres, degrees) as a :class:`Pose` (radians).

    Raises:
        argparse.ArgumentTypeError: not three comma-separated finite numbers.
    """
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(
            f"expected X,Y,THETA_DEG (three comma-separated numbers), got {text!r}"
        )
    values = []
    for name, part in zip(("X", "Y", "THETA_DEG"), parts, strict=True):
        try:
            value = float(part)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{name} in {text!r}: expected a number, got {part!r}"
            ) from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{name} in {text!r}: expected a finite number")
        values.append(value)
    x, y, theta_deg = values
    return Pose(x, y, math.radians(theta_deg))


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``check-map`` and ``show-map`` to the ``tsrrlca`` command line."""
    check = subparsers.add_parser(
        "check-map",
        help="validate a map file",
        description="Load and validate a map file; print a one-line summary or the problem.",
    )
    check.add_argument("file", help="map file (YAML), or a bundled map name: map1, map2, map3")
    check.set_defaults(func=_check_map)

    show = subparsers.add_parser(
        "show-map",
        help="draw a map (and optionally a robot with its laser and sonar rays) to a PNG",
        description=(
            "Draw a map with its place regions, doors, obstacles, goals and start poses. "
            "With --robot, also draw a robot and its noise-free laser (181 beams) and sonar rays. "
            "Write negative values as --robot=-1,2,90."
        ),
    )
    show.add_argument("file", help="map file (YAML), or a bundled map name: map1, map2, map3")
    show.add_argument("-o", "--output", required=True, type=Path, help="picture to write (.png)")
    show.add_argument(
        "--robot",
        type=parse_robot_pose,
        metavar="X,Y,THETA_DEG",
        help="robot pose: position in metres, heading in degrees (counter-clockwise from +x)",
    )
    show.add_argument("--dpi", type=int, default=120, help="picture resolution (default 120)")
    show.set_defaults(func=_show_map)


def _check_map(args: argparse.Namespace) -> int:
    from tsrrlca.sim.mapfile import load_map, resolve_map_path, summary

    path = resolve_map_path(args.file)
    print(f"{path}: {summary(load_map(path))}")
    return 0


def _show_map(args: argparse.Namespace) -> int:
    from tsrrlca.sim.draw import save_map_picture
    from tsrrlca.sim.mapfile import load_map, resolve_map_path
    from tsrrlca.sim.maps import ROBOT_RADIUS

    world = load_map(resolve_map_path(args.file))
    if args.dpi < 20 or args.dpi > 600:
        raise TsrrlcaError(f"--dpi: expected 20..600, got {args.dpi}")
    pose = args.robot
    if pose is not None and not world.is_free(pose.x, pose.y, clearance=ROBOT_RADIUS):
        raise TsrrlcaError(
            f"--robot {pose.x:g},{pose.y:g},{math.degrees(pose.theta):g}: ({pose.x:g}, {pose.y:g}) "
            f"is not free space of {world.name} ({world.width:g} x {world.height:g} m) with "
            f"{ROBOT_RADIUS} m clearance (the robot radius)"
        )
    if args.output.suffix.lower() != ".png":
        raise TsrrlcaError(f"-o {args.output}: expected a .png file name")
    save_map_picture(world, args.output, robot=pose, dpi=args.dpi)
    print(f"wrote {args.output}")
    return 0
