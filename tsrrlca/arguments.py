"""What the command modules share on the command line: argument types, the options several
commands take, the parsers of ``--start`` / ``--goal`` values that need the map, and the
progress bar of the long commands (:func:`progress_bar`).

The argparse types raise ArgumentTypeError, which argparse prints after the option's name
("argument --tasks: expected a positive integer, got 0"). The map-aware parsers run after
parsing (they need the map) and raise TsrrlcaError with the option and its value in front.

Building a parser with these imports nothing beyond the standard library: the choices of
``--task``, ``--goal-relation`` and ``--safety`` are written here and checked against
:data:`tsrrlca.sim.tasks.TASKS`, :class:`tsrrlca.traces.route.GoalRelation` and
:class:`tsrrlca.traces.safety.Safety` by ``tests/test_cli.py``.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

from tsrrlca.errors import TsrrlcaError

if TYPE_CHECKING:
    from rich.progress import Progress

    from tsrrlca.sim.maps import Map

#: ``--task``: the paper's two tasks (:data:`tsrrlca.sim.tasks.TASKS`).
TASKS = ("navigate", "follow")
#: ``--goal-relation``: what a navigating robot's ``goal_position`` relates to (GoalRelation).
GOAL_RELATIONS = ("far", "route", "trail")
#: ``--safety``: the safety layer under a policy (Safety).
SAFETY_LAYERS = ("off", "slow", "steer")
#: The end of a help text whose option defaults to the set-up's (``reproduce``).
SETUP_DEFAULT = "default: the set-up's"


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


# ------------------------------------------------------------------ options of several commands


def add_map_argument(
    parser: argparse.ArgumentParser,
    *,
    required: bool = True,
    help: str = "map file (YAML) or bundled map name",
) -> None:
    """Add ``--map``: a map file or the name of a bundled map (``map1``), resolved by
    :func:`tsrrlca.sim.mapfile.resolve_map_path` when the command runs."""
    parser.add_argument("--map", required=required, help=help)


def add_trace_paths_argument(
    parser: argparse.ArgumentParser,
    *,
    metavar: str | None = None,
    help: str = "trace files or directories",
) -> None:
    """Add the positional ``paths`` (one or more): trace files and directories of them, as
    :func:`tsrrlca.traces.format.trace_files` lists a directory."""
    parser.add_argument("paths", nargs="+", type=Path, metavar=metavar, help=help)


def add_task_argument(parser: argparse.ArgumentParser, default: str | None = None) -> None:
    """Add ``--task navigate|follow``, required unless it has a ``default``."""
    if default is None:
        parser.add_argument("--task", required=True, choices=TASKS)
    else:
        parser.add_argument("--task", choices=TASKS, default=default)


def add_goal_relation_argument(
    parser: argparse.ArgumentParser, default: str | None = "far", *, note: str = ""
) -> None:
    """Add ``--goal-relation far|route|trail``; ``default=None`` leaves it to the set-up
    (``reproduce``); ``note`` ends the help (what else must agree)."""
    default_text = SETUP_DEFAULT if default is None else f"default {default}"
    parser.add_argument(
        "--goal-relation",
        choices=GOAL_RELATIONS,
        default=default,
        help="the goal the r-states relate to: navigation, the task's goal (far, the paper's) "
        "or the next sub-goal in sight on the route planned on the map (route); trail: route, "
        "and following relates to the latest point of the target's trail in sight "
        f"({default_text}){note}",
    )


def add_safety_argument(
    parser: argparse.ArgumentParser, default: str | None = "off", *, under: str = "the policy"
) -> None:
    """Add ``--safety off|slow|steer``, the layer ``under`` a policy; ``default=None`` leaves
    it to the set-up."""
    default_text = SETUP_DEFAULT if default is None else f"default {default}: the command as given"
    parser.add_argument(
        "--safety",
        choices=SAFETY_LAYERS,
        default=default,
        help=f"a safety layer under {under}, reading the laser: slow the forward speed, or "
        "steer round what the step would touch (the project's set-up; docs/ablation.md) "
        f"({default_text})",
    )


def add_similar_argument(parser: argparse.ArgumentParser, *, setup: bool = False) -> None:
    """Add ``--similar`` (a flag); with ``setup`` it is None unless given (the set-up's)."""
    where = ": in the held-out evaluations and before asking for guidance" if setup else ""
    parser.add_argument(
        "--similar",
        action="store_true",
        default=None if setup else False,
        help="in an unknown r-state, first act as the most similar known r-state"
        f"{where}" + (f" ({SETUP_DEFAULT})" if setup else ""),
    )


def add_min_shared_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--min-shared`` (an integer >= 0, default 1): the landmark descriptions an r-state
    must share with an unknown one to count as the most similar."""
    parser.add_argument(
        "--min-shared",
        type=nonnegative_int,
        default=1,
        help="landmark descriptions a similar r-state must share (default %(default)s)",
    )


def add_stuck_argument(parser: argparse.ArgumentParser, *, setup: bool = False) -> None:
    """Add ``--stuck`` (a flag); with ``setup`` it is None unless given (the set-up's)."""
    parser.add_argument(
        "--stuck",
        action="store_true",
        default=None if setup else False,
        help="also ask the teacher when a run makes no progress (a cycle of r-states, no gain "
        "towards the goal, repeated hits) and let it drive for 2 s"
        + (f" ({SETUP_DEFAULT})" if setup else ""),
    )


def progress_bar(
    label: str = "[bold]{task.description}",
    *notes: str,
    percent: bool = False,
    remaining: bool = True,
    disable: bool | None = None,
) -> Progress:
    """A long command's progress bar on standard error (rich, imported here when called):
    ``label``, the bar, done of total, the ``notes`` columns (text or ``{task.fields[...]}``),
    the percentage if ``percent``, the time elapsed and, if ``remaining``, the time left.
    ``disable`` None: shown only when standard error is a terminal."""
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        ProgressColumn,
        TaskProgressColumn,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    console = Console(stderr=True)
    columns: list[ProgressColumn] = [TextColumn(label), BarColumn(), MofNCompleteColumn()]
    columns += [TextColumn(note) for note in notes]
    columns += [TaskProgressColumn()] if percent else []
    columns += [TimeElapsedColumn()] + ([TimeRemainingColumn()] if remaining else [])
    return Progress(
        *columns,
        console=console,
        disable=not console.is_terminal if disable is None else disable,
        transient=False,
    )
