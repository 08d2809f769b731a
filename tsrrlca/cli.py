"""The ``tsrrlca`` command line: one sub-command per job, each defined in its own module.

Every module listed in :data:`COMMAND_MODULES` exposes ``register(subparsers)``, which adds its
sub-command(s) and sets ``func`` on the parser to a function ``(args) -> int`` (the exit code).
Modules are imported only when the command line is parsed, and a :class:`TsrrlcaError` becomes a
one-line message on standard error and exit code 1.

Building the parser imports every command module, so ``tsrrlca --help`` costs what their
module-level imports cost: a command module imports plotting, vision, physics, learning and
Prolog (matplotlib, cv2, pymunk, sklearn, janus) inside the function that runs its command.
"""

from __future__ import annotations

import argparse
import importlib
import math
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING, NamedTuple

from tsrrlca import __version__
from tsrrlca.errors import TsrrlcaError
from tsrrlca.limits import clipped, shown

#: Longest error message the command line prints (characters).
MESSAGE_CHARACTERS = 2_000

if TYPE_CHECKING:
    from tsrrlca.sim.maps import Map

#: Modules that define sub-commands, in the order ``tsrrlca --help`` lists them.
COMMAND_MODULES = (
    "tsrrlca.sim.commands",
    "tsrrlca.perception.commands",
    "tsrrlca.relational.commands",
    "tsrrlca.traces.commands",
    "tsrrlca.traces.real_log_commands",
    "tsrrlca.learning.commands",
    "tsrrlca.learning.learn_commands",
    "tsrrlca.learning.evaluate_commands",
    "tsrrlca.control.run_commands",
    "tsrrlca.demo",
    "tsrrlca.experiments.commands",
    "tsrrlca.experiments.report",
)


# ------------------------------------------------------------------ argument helpers
# Shared by the command modules. The argparse types raise ArgumentTypeError, which argparse
# prints after the option's name ("argument --tasks: expected a positive integer, got 0").
# The map-aware parsers run after parsing (they need the map) and raise TsrrlcaError with the
# option and its value in front.


def _int_at_least(text: str, minimum: int, expected: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}") from None
    if value < minimum:
        raise argparse.ArgumentTypeError(f"expected {expected}, got {value}")
    return value


def positive_int(text: str) -> int:
    """An argparse type: a whole number >= 1 (``20_000`` is accepted)."""
    return _int_at_least(text, 1, "a positive integer")


def nonnegative_int(text: str) -> int:
    """An argparse type: a whole number >= 0 (counts that may be zero, and seeds)."""
    return _int_at_least(text, 0, "an integer >= 0")


def add_seed_argument(
    parser: argparse.ArgumentParser,
    of: str = "every random draw",
    default: int | None = 0,
    *,
    unset: str = "no seed",
) -> None:
    """Add ``--seed`` (an integer >= 0, as numpy's generators need) to ``parser``, its help
    saying what it is the seed ``of``. With ``default=None`` the option may be left out, and
    ``unset`` tells the help what happens then (``"noise-free sensors"``)."""
    if default is None:
        text = f"seed of {of} (default: {unset})"
    else:
        text = f"seed of {of} (default %(default)s)"
    parser.add_argument("--seed", type=nonnegative_int, default=default, help=text)


def finite_numbers(option: str, text: str, parts: Sequence[str]) -> list[float]:
    """The comma-separated ``parts`` of ``option``'s value ``text`` as finite floats.

    Raises:
        TsrrlcaError: a part is not a number, or not finite.
    """
    values = []
    for part in parts:
        try:
            value = float(part)
        except ValueError:
            raise TsrrlcaError(f"{option} {text}: {part.strip()!r} is not a number") from None
        if not math.isfinite(value):
            raise TsrrlcaError(f"{option} {text}: expected finite numbers, got {part.strip()!r}")
        values.append(value)
    return values


def check_free(map: Map, x: float, y: float, clearance: float, option: str, text: str) -> None:
    """Raise TsrrlcaError unless the robot fits at ``(x, y)`` in ``map`` (``clearance`` m
    from every wall and obstacle, inside a labelled region), saying what is wrong."""
    import numpy as np

    where = f"{option} {text}: point ({x:.2f}, {y:.2f}) in map {map.name!r}"
    if not (0.0 <= x <= map.width and 0.0 <= y <= map.height):
        raise TsrrlcaError(f"{where} is outside the map (0..{map.width:g} x 0..{map.height:g} m)")
    point = np.array([[x, y]])
    for obstacle in map.obstacles:
        if obstacle.contains(point)[0]:
            raise TsrrlcaError(f"{where} is inside obstacle {obstacle.name!r}")
    if map.place_at(x, y) is None:
        raise TsrrlcaError(f"{where} is outside every region of the map (not free space)")
    gap = float(map.clearance(point)[0])
    if gap < clearance:
        raise TsrrlcaError(
            f"{where} is not free: {gap:.2f} m from the nearest wall or obstacle, "
            f"expected at least {clearance:.2f} m"
        )


class StartArg(NamedTuple):
    """A ``--start`` value: position (m), heading (rad; None when not given) and the name of
    the map's start (None when given as coordinates)."""

    x: float
    y: float
    theta: float | None
    name: str | None


class GoalArg(NamedTuple):
    """A ``--goal`` value: position (m) and the name of the map's goal (None for coordinates)."""

    x: float
    y: float
    name: str | None


def parse_start(
    text: str,
    map: Map,
    clearance: float,
    *,
    heading_required: bool = False,
    option: str = "--start",
) -> StartArg:
    """``NAME`` (a start of ``map``) or ``X,Y[,THETA_DEG]`` (m, m, degrees; the heading only
    ``X,Y,THETA_DEG`` when ``heading_required``). Coordinates must be free with ``clearance``
    (m); the map's own starts are checked when the map is loaded.

    Raises:
        TsrrlcaError: not a start name, not numbers, or not free space.
    """
    if text in map.starts:
        pose = map.starts[text]
        return StartArg(pose.x, pose.y, pose.theta, text)
    form = "X,Y,THETA_DEG" if heading_required else "X,Y[,THETA_DEG]"
    parts = text.split(",")
    if len(parts) not in ((3,) if heading_required else (2, 3)):
        names = ", ".join(sorted(map.starts)) or "none"
        raise TsrrlcaError(
            f"{option} {text}: not a start of map {map.name!r} (starts: {names}) and not {form}"
        )
    values = finite_numbers(option, text, parts)
    check_free(map, values[0], values[1], clearance, option, text)
    theta = math.radians(values[2]) if len(values) == 3 else None
    return StartArg(values[0], values[1], theta, None)


def parse_goal(text: str, map: Map, clearance: float, *, option: str = "--goal") -> GoalArg:
    """``NAME`` (a goal of ``map``) or ``X,Y`` (m), coordinates free with ``clearance`` (m).

    Raises:
        TsrrlcaError: not a goal name, not numbers, or not free space.
    """
    if text in map.goals:
        x, y = map.goals[text]
        return GoalArg(float(x), float(y), text)
    parts = text.split(",")
    if len(parts) != 2:
        names = ", ".join(sorted(map.goals)) or "none"
        raise TsrrlcaError(
            f"{option} {text}: not a goal of map {map.name!r} (goals: {names}) and not X,Y"
        )
    x, y = finite_numbers(option, text, parts)
    check_free(map, x, y, clearance, option, text)
    return GoalArg(x, y, None)


# ------------------------------------------------------------------ the command line


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="tsrrlca",
        description="Relational reinforcement learning with continuous actions for a mobile robot.",
    )
    parser.add_argument("--version", action="version", version=f"tsrrlca {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line ``argv``; the exit code. No traceback reaches the user: a
    :class:`TsrrlcaError` is its one-line message (exit 1), anything else a one-line
    internal error naming the exception (exit 2)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    for number, arg in enumerate(argv, start=1):
        try:
            arg.encode("utf-8")
        except UnicodeEncodeError:
            print(
                f"tsrrlca: argument {number} ({shown(arg)}): not valid UTF-8; file names "
                "given to tsrrlca must be UTF-8 (the trace DB and Prolog hold them as text)",
                file=sys.stderr,
            )
            return 2
    args = build_parser().parse_args(argv)
    args.argv = ["tsrrlca", *argv]  # the command line, for the records a command writes
    try:
        return int(args.func(args) or 0)
    except TsrrlcaError as exc:
        print(f"tsrrlca {args.command}: {clipped(str(exc), MESSAGE_CHARACTERS)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"tsrrlca {args.command}: interrupted", file=sys.stderr)
        return 130
    except MemoryError:
        print(f"tsrrlca {args.command}: out of memory", file=sys.stderr)
        return 2
    except RecursionError:
        print(f"tsrrlca {args.command}: internal error: nesting too deep", file=sys.stderr)
        return 2
    except Exception as exc:  # the last line of defence: a bug, reported in one line
        print(
            f"tsrrlca {args.command}: internal error: {type(exc).__name__}: "
            f"{clipped(str(exc), 300)} (a bug in tsrrlca; please report it)",
            file=sys.stderr,
        )
        return 2


if __name__ == "__main__":
    sys.exit(main())
