"""Sub-commands for maps: ``tsrrlca check-map`` and ``tsrrlca show-map``.

``check-map FILE`` loads and validates a map file and prints a one-line summary (exit 0) or the
first problem found (exit 1). ``show-map FILE -o OUT.png`` draws the map; with
``--robot X,Y,THETA_DEG`` (or the name of one of the map's starts) it also draws a robot there
with its noise-free laser and sonar rays. ``FILE`` may also be the name of a bundled map
(``map1``, ``map2``, ``map3``).

Building the parser imports nothing beyond the standard library and :mod:`tsrrlca.arguments`; the
map, drawing and geometry modules are imported when a command runs.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import TYPE_CHECKING

from tsrrlca.arguments import finite_numbers, parse_start
from tsrrlca.errors import TsrrlcaError

if TYPE_CHECKING:
    from tsrrlca.sim.geometry import Pose
    from tsrrlca.sim.maps import Map

#: The forms ``--robot`` takes, as its help shows them.
ROBOT_METAVAR = "NAME|X,Y,THETA_DEG"


def parse_robot_pose(text: str) -> Pose:
    """An argparse type: ``"X,Y,THETA_DEG"`` (metres, metres, degrees) as a :class:`Pose`
    (radians), checked before any map is loaded.

    Raises:
        argparse.ArgumentTypeError: not three comma-separated finite numbers.
    """
    from tsrrlca.sim.geometry import Pose

    parts = text.split(",")
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(
            f"expected X,Y,THETA_DEG (three comma-separated numbers), got {text!r}"
        )
    try:
        x, y, theta_deg = finite_numbers("--robot", text, parts)
    except TsrrlcaError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return Pose(x, y, math.radians(theta_deg))


def robot_pose(text: str, map: Map, option: str = "--robot") -> Pose:
    """``option``'s value: a start of ``map`` by name, or ``X,Y,THETA_DEG`` (m, m, degrees) where
    the robot fits (:data:`~tsrrlca.sim.maps.ROBOT_RADIUS` from every wall and obstacle).

    Raises:
        TsrrlcaError: not a start name nor three finite numbers, or not free space.
    """
    from tsrrlca.sim.geometry import Pose
    from tsrrlca.sim.maps import ROBOT_RADIUS

    start = parse_start(text, map, ROBOT_RADIUS, heading_required=True, option=option)
    assert start.theta is not None  # heading_required: a name has a heading, X,Y alone is refused
    return Pose(start.x, start.y, start.theta)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``check-map`` and ``show-map`` to the ``tsrrlca`` command line."""
    check = subparsers.add_parser(
        "check-map",
        help="validate a map file",
        description="Load and validate a map file; print a one-line summary or the problem.",
    )
    check.add_argument(
        "file", help="map file (YAML), or a bundled map name: map1, map2, map3, val1, val2"
    )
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
    show.add_argument(
        "file", help="map file (YAML), or a bundled map name: map1, map2, map3, val1, val2"
    )
    show.add_argument("-o", "--output", required=True, type=Path, help="picture to write (.png)")
    show.add_argument(
        "--robot",
        metavar=ROBOT_METAVAR,
        help="robot pose: a start of the map, or a position in metres and a heading in degrees "
        "(counter-clockwise from +x)",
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

    world = load_map(resolve_map_path(args.file))
    if args.dpi < 20 or args.dpi > 600:
        raise TsrrlcaError(f"--dpi: expected 20..600, got {args.dpi}")
    pose = None if args.robot is None else robot_pose(args.robot, world)
    if args.output.suffix.lower() != ".png":
        raise TsrrlcaError(f"-o {args.output}: expected a .png file name")
    save_map_picture(world, args.output, robot=pose, dpi=args.dpi)
    print(f"wrote {args.output}")
    return 0
