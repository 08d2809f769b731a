"""The command line's shared argument helpers (tsrrlca.arguments), checked in the 6 x 4 m box
room (distances by hand), and the parser's refusal of bad numbers before any command runs."""

from __future__ import annotations

import argparse
import ast
import math
import re
import subprocess
import sys

import pytest

from tsrrlca.arguments import (
    GOAL_RELATIONS,
    SAFETY_LAYERS,
    TASKS,
    GoalArg,
    StartArg,
    add_seed_argument,
    check_free,
    finite_numbers,
    nonnegative_int,
    parse_goal,
    parse_start,
    positive_int,
)
from tsrrlca.cli import COMMAND_MODULES, build_parser, main
from tsrrlca.errors import TsrrlcaError

#: The robot's radius (m): the clearance the commands ask of a goal.
RADIUS = 0.25


@pytest.mark.parametrize(("text", "value"), [("1", 1), ("20000", 20000), ("20_000", 20000)])
def test_positive_int_reads_whole_numbers(text: str, value: int) -> None:
    assert positive_int(text) == value


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("0", "expected a positive integer, got 0"),
        ("-3", "expected a positive integer, got -3"),
        ("2.5", "expected a positive integer, got '2.5'"),
        ("many", "expected a positive integer, got 'many'"),
    ],
)
def test_positive_int_says_what_it_expected(text: str, message: str) -> None:
    with pytest.raises(argparse.ArgumentTypeError, match=message):
        positive_int(text)


def test_nonnegative_int_takes_zero_and_refuses_negatives() -> None:
    assert nonnegative_int("0") == 0 and nonnegative_int("2010") == 2010
    with pytest.raises(argparse.ArgumentTypeError, match="expected an integer >= 0, got -1"):
        nonnegative_int("-1")


def test_seed_argument() -> None:
    parser = argparse.ArgumentParser(prog="p")
    add_seed_argument(parser, "the sensor noise", default=7)
    assert parser.parse_args([]).seed == 7 and parser.parse_args(["--seed", "0"]).seed == 0
    assert "seed of the sensor noise (default 7)" in " ".join(parser.format_help().split())


def test_finite_numbers_name_the_option_and_the_bad_part() -> None:
    assert finite_numbers("--goal", "1, 2.5", ["1", " 2.5"]) == [1.0, 2.5]
    with pytest.raises(TsrrlcaError, match=r"--goal a,1: 'a' is not a number"):
        finite_numbers("--goal", "a,1", ["a", "1"])
    with pytest.raises(TsrrlcaError, match=r"--goal 1,inf: expected finite numbers, got 'inf'"):
        finite_numbers("--goal", "1,inf", ["1", "inf"])


def test_start_by_name_or_coordinates(box_map) -> None:
    assert parse_start("home", box_map, RADIUS) == StartArg(1.0, 1.0, 0.0, "home")
    assert parse_start("2,3", box_map, RADIUS) == StartArg(2.0, 3.0, None, None)
    x, y, theta, name = parse_start("2,3,90", box_map, RADIUS)
    assert (x, y, name) == (2.0, 3.0, None) and theta == pytest.approx(math.pi / 2)
    with pytest.raises(TsrrlcaError, match=r"not a start of map 'box' \(starts: home\)"):
        parse_start("2,3", box_map, RADIUS, heading_required=True)
    with pytest.raises(TsrrlcaError, match=r"and not X,Y\[,THETA_DEG\]"):
        parse_start("attic", box_map, RADIUS)


def test_goal_by_name_or_coordinates(box_map) -> None:
    assert parse_goal("far corner", box_map, RADIUS) == GoalArg(5.0, 3.0, "far corner")
    assert parse_goal("3,2", box_map, RADIUS) == GoalArg(3.0, 2.0, None)
    with pytest.raises(TsrrlcaError, match=r"--goal 1,2,3: not a goal of map 'box'"):
        parse_goal("1,2,3", box_map, RADIUS)


def test_points_must_be_free(make_box_map, make_square) -> None:
    table = make_square("table", 2.0, 1.0, 3.0, 2.0)
    room = make_box_map(table)
    with pytest.raises(TsrrlcaError, match=r"point \(7.00, 1.00\) in map 'box' is outside the map"):
        parse_goal("7,1", room, RADIUS)
    with pytest.raises(TsrrlcaError, match="is inside obstacle 'table'"):
        parse_start("2.5,1.5", room, RADIUS)
    # 0.10 m from the left wall (x = 0); 0.30 m below the table's lower edge (y = 1).
    with pytest.raises(TsrrlcaError, match=r"not free: 0\.10 m from the nearest wall or obstacle"):
        parse_goal("0.1,3", room, RADIUS)
    with pytest.raises(TsrrlcaError, match=r"0\.30 m from the nearest .*expected at least 0\.35 m"):
        check_free(room, 2.5, 0.7, 0.35, "--start", "2.5,0.7")
    check_free(room, 2.5, 0.7, 0.3 - 1e-9, "--start", "2.5,0.7")


BAD_ARGUMENTS = {
    "--seed": ["perceive", "--map", "map1", "--robot", "5,4.5,90", "--seed", "-1"],
    "--tasks": ["transfer", "--map", "map1", "--task", "navigate", "--policy", "p", "-o", "out",
                "--tasks", "0"],
    "--iterations": ["learn", "--iterations", "ten", "-o", "run"],
}  # fmt: skip


@pytest.mark.parametrize("option", sorted(BAD_ARGUMENTS))
def test_the_parser_refuses_bad_counts_and_seeds(option: str, capsys) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(BAD_ARGUMENTS[option])
    assert exit_info.value.code == 2
    assert f"argument {option}: expected " in capsys.readouterr().err


def test_a_seed_left_out_is_said_in_the_help() -> None:
    parser = argparse.ArgumentParser(prog="p")
    add_seed_argument(parser, "the sensor noise", default=None, unset="noise-free sensors")
    assert parser.parse_args([]).seed is None and parser.parse_args(["--seed", "3"]).seed == 3
    assert "seed of the sensor noise (default: noise-free sensors)" in " ".join(
        parser.format_help().split()
    )


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("5,4.5", "expected X,Y,THETA_DEG (three comma-separated numbers), got '5,4.5'"),
        ("5,four,90", "--robot 5,four,90: 'four' is not a number"),
        ("5,4.5,inf", "--robot 5,4.5,inf: expected finite numbers, got 'inf'"),
    ],
)
def test_perceive_refuses_a_malformed_robot_pose(value: str, message: str, capsys) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["perceive", "--map", "map1", "--robot", value])
    assert exit_info.value.code == 2
    assert f"argument --robot: {message}" in capsys.readouterr().err


def sub_parsers() -> dict[str, argparse.ArgumentParser]:
    """Every sub-command's parser, by name, and the top-level one as ``tsrrlca``."""
    parser = build_parser()
    (commands,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return {"tsrrlca": parser, **commands.choices}


def test_every_help_string_is_safe_for_argparse() -> None:
    """argparse formats help with ``%``: a bare ``%`` garbles ``--help`` or fails it."""
    parsers = sub_parsers()
    assert {"learn", "plot-curves", "run", "record", "train-place"} <= set(parsers)
    for name, parser in parsers.items():
        listed = [c for a in parser._actions for c in getattr(a, "_choices_actions", [])]
        for action in [*parser._actions, *listed]:
            rest = re.sub(r"%\([a-z_]+\)[sdr]|%%", "", action.help or "")
            assert "%" not in rest, f"{name} {action.dest}: bare % in help {action.help!r}"


@pytest.mark.parametrize("command", sorted(set(sub_parsers()) - {"tsrrlca"}))
def test_every_command_has_help(command: str, capsys) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main([command, "--help"])
    assert exit_info.value.code == 0
    text = capsys.readouterr().out
    assert text.startswith(f"usage: tsrrlca {command}") and "option_strings" not in text


def test_the_command_list_prints_percent_signs(capsys) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["--help"])
    assert exit_info.value.code == 0
    text = capsys.readouterr().out
    assert "print iterations to 90% success" in " ".join(text.split())
    assert "option_strings" not in text


def seeded_commands() -> list[str]:
    return sorted(
        name
        for name, parser in sub_parsers().items()
        if any("--seed" in action.option_strings for action in parser._actions)
    )


def test_the_seeded_commands_are_found() -> None:
    assert {"demo", "reproduce", "rstate", "count-rstates", "record", "run"} <= set(
        seeded_commands()
    )


@pytest.mark.parametrize("command", seeded_commands())
def test_every_seed_is_refused_below_zero_when_parsing(command: str, capsys) -> None:
    """numpy's generators take no negative seed: argparse says so before a command runs."""
    parser = sub_parsers()[command]
    with pytest.raises(SystemExit) as exit_info:
        parser.parse_args(["--seed", "-1"])
    assert exit_info.value.code == 2
    assert "argument --seed: expected an integer >= 0, got -1" in capsys.readouterr().err


#: Packages that take a noticeable time to import; building the parser must not need them.
HEAVY_PACKAGES = ("matplotlib", "cv2", "pymunk", "sklearn", "janus_swi", "numba")


def heavy_modules_loaded(setup: str) -> list[str]:
    """The modules of :data:`HEAVY_PACKAGES` a fresh interpreter holds after running ``setup``."""
    probe = (
        f"{setup}\nimport sys\nprint(sorted(m for m in sys.modules "
        f"if m.split('.')[0] in {set(HEAVY_PACKAGES)!r}))"
    )
    result = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, timeout=120, check=True
    )
    return ast.literal_eval(result.stdout)


def test_building_the_parser_loads_no_heavy_package() -> None:
    """The command modules import plotting, vision, physics, learning and Prolog inside the
    functions that run a command, so ``tsrrlca --help`` starts quickly."""
    setup = "from tsrrlca.cli import build_parser\nbuild_parser()"
    assert heavy_modules_loaded(setup) == []


def test_the_probe_sees_a_heavy_package() -> None:
    assert "matplotlib.figure" in heavy_modules_loaded("import tsrrlca.sim.draw")


def test_the_shared_choices_are_the_enums_they_name() -> None:
    from tsrrlca.sim.tasks import TASKS as SIM_TASKS
    from tsrrlca.traces.route import GoalRelation
    from tsrrlca.traces.safety import Safety

    assert TASKS == SIM_TASKS
    assert tuple(g.value for g in GoalRelation) == GOAL_RELATIONS
    assert tuple(s.value for s in Safety) == SAFETY_LAYERS


@pytest.mark.parametrize(
    ("command", "option", "default"),
    [
        ("clone", "--goal-relation", "far"),
        ("learn", "--goal-relation", "far"),
        ("reproduce", "--goal-relation", None),
        ("run", "--safety", "off"),
        ("transfer", "--safety", "off"),
        ("reproduce", "--safety", None),
        ("run", "--similar", False),
        ("reproduce", "--similar", None),
        ("run", "--stuck", False),
        ("reproduce", "--stuck", None),
    ],
)
def test_an_option_several_commands_take_is_the_same_option(command, option, default) -> None:
    """One definition (tsrrlca.arguments): the same choices everywhere; ``reproduce`` leaves
    the default to its set-up (None) and says so."""
    (action,) = [a for a in sub_parsers()[command]._actions if option in a.option_strings]
    assert action.default == default
    if option in ("--goal-relation", "--safety"):
        assert action.choices == (GOAL_RELATIONS if option == "--goal-relation" else SAFETY_LAYERS)
    assert ("the set-up's" in action.help) == (default is None)


def test_no_command_module_imports_the_command_line() -> None:
    """cli.py imports the command modules; they take their helpers from tsrrlca.arguments."""
    import importlib.util

    for name in COMMAND_MODULES:
        spec = importlib.util.find_spec(name)
        assert spec is not None and spec.origin is not None
        with open(spec.origin, encoding="utf-8") as source:
            tree = ast.parse(source.read())
        imported = {
            node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)
        } | {alias.name for node in ast.walk(tree) if isinstance(node, ast.Import)
             for alias in node.names}  # fmt: skip
        assert "tsrrlca.cli" not in imported, name


def test_reproduce_help_names_each_set_ups_key() -> None:
    from tsrrlca.experiments.reproduce import SETUPS

    (action,) = [a for a in sub_parsers()["reproduce"]._actions if a.dest == "key_elements"]
    for setup in SETUPS.values():
        assert ",".join(setup["key_elements"]) in action.help
