"""The relational sub-commands: ``console`` fed on standard input, ``rstate``, ``count-rstates``."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tsrrlca.cli import main
from tsrrlca.relational.commands import console_command
from tsrrlca.relational.rstate import FrameFacts
from tsrrlca.relational.trace_db import TraceDB
from tsrrlca.sim.geometry import Pose
from tsrrlca.vocabulary import Landmark, Place


def tsrrlca(*args: str, stdin: str | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "tsrrlca.cli", *args],
        input=stdin,
        capture_output=True,
        text=True,
        timeout=120,
    )


def facts(distance: float, turn_deg: float, place: Place = Place.ROOM) -> FrameFacts:
    wall = Landmark(distance, 10.0, 2.0, "w")
    return FrameFacts((wall,), place, Pose(0.0, 0.0, 0.0), (5.0, 0.0), 0.5, turn_deg)


@pytest.fixture
def filled_db(tmp_path: Path) -> Path:
    """Four registers: one r-state demonstrated with two r-actions, another with one."""
    path = tmp_path / "db"
    with TraceDB(path) as db:
        db.record(
            [
                (facts(1.0, 0.0), "nav01", 0),
                (facts(1.1, -30.0), "nav01", 1),
                (facts(1.2, 0.0), "nav02", 0),
                (facts(3.0, 0.0, Place.CORRIDOR), "nav02", 1),
            ]
        )
    return path


def test_console_answers_queries_on_the_db(filled_db: Path, tmp_path: Path) -> None:
    policy = tmp_path / "policy.pl"
    policy.write_text("best_action('in-room', go(front)).\n")
    queries = "\n".join(
        [
            "trace_db_size(N).",
            "aggregate_all(count, (trace_db_rstate(K), trace_db_ractions(K, [_, _|_])), N).",
            "aggregate_all(count, trace_db_register((place('in-corridor'), _), _, _, _, _), N).",
            "best_action('in-room', A).",
            "orientation(22.33, front).",
        ]
    )
    result = tsrrlca("console", "--db", str(filled_db), "--policy", str(policy), stdin=queries)
    assert result.returncode == 0, result.stderr
    out = result.stdout
    assert f"trace DB {filled_db}: 4 registers" in out
    assert "policy" in out and "consulted" in out
    answers = [line for line in out.splitlines() if line.strip()]
    assert "N = 4." in answers
    assert answers.count("N = 1.") == 2  # one r-state with two r-actions; one corridor frame
    assert "A = go(front)." in answers
    assert "true." in answers


def test_console_without_db() -> None:
    result = tsrrlca("console", stdin="orientation(22.33, O).\n")
    assert result.returncode == 0, result.stderr
    assert "no trace DB" in result.stdout
    assert "O = front." in result.stdout


def test_console_command_line(tmp_path: Path) -> None:
    argv = console_command(tmp_path / "db", None)
    assert argv[argv.index("--") + 1 :] == ["--db", str(tmp_path / "db")]
    assert any(a.endswith("tsrrlca.pl") for a in argv)


def test_console_rejects_a_missing_policy(tmp_path: Path) -> None:
    result = tsrrlca("console", "--policy", str(tmp_path / "nope.pl"))
    assert result.returncode == 1
    assert "no such file" in result.stderr


@pytest.mark.parametrize(
    ("robot", "goal", "fragment"),
    [
        ("1,4.5", "13,6", "--robot 1,4.5: not a start of map 'map1'"),
        ("1,4.5,east", "13,6", "--robot 1,4.5,east: 'east' is not a number"),
        ("1,4.5,0", "1,2,3", "--goal 1,2,3: not a goal of map 'map1' (goals: crossing,"),
        ("1,4.5,0", "13,inf", "--goal 13,inf: expected finite numbers, got 'inf'"),
        ("1,4.5,0", "16,6", "--goal 16,6: point (16.00, 6.00) in map 'map1' is outside the map"),
    ],
)
def test_rstate_command_names_the_bad_option(robot: str, goal: str, fragment: str, capsys) -> None:
    assert main(["rstate", "--map", "map1", "--robot", robot, "--goal", goal]) == 1
    assert fragment in capsys.readouterr().err


def test_rstate_command_takes_start_and_goal_names() -> None:
    # map1's start west_corridor is (1.0, 4.5) heading 0; its goal meeting_room is (13, 6).
    result = tsrrlca(
        "rstate", "--map", "map1", "--robot", "west_corridor", "--goal", "meeting_room", "--json"
    )
    assert result.returncode == 0, result.stderr
    document = json.loads(result.stdout)
    assert document["robot"] == [1.0, 4.5, 0.0]
    assert document["goal"] == [13.0, 6.0]


def test_rstate_command_prints_table_2_notation() -> None:
    result = tsrrlca("rstate", "--map", "map1", "--robot", "1.0,4.5,0", "--goal", "13,6")
    assert result.returncode == 0, result.stderr
    out = result.stdout
    assert "landmarks (Table 1)" in out
    assert "place(in-corridor)," in out or "place(in-intersection)," in out
    assert "goal_position([" in out
    assert "go(nil, 0.00)," in out and "turn(nil, 0.00)." in out


def test_rstate_command_json_is_the_bridge_rstate() -> None:
    result = tsrrlca("rstate", "--map", "map1", "--robot", "1.0,4.5,0", "--goal", "13,6", "--json")
    assert result.returncode == 0, result.stderr
    document = json.loads(result.stdout)
    assert document["rstate"]["goal_reached"] is False
    assert document["rstate"]["goal_position"][0] in ("front", "left-front")
    assert document["key"]["place"] == document["rstate"]["place"]
    assert document["raction"] == {"go": ["nil", 0.0], "turn": ["nil", 0.0]}


def test_rstate_command_refuses_a_pose_in_a_wall() -> None:
    result = tsrrlca("rstate", "--map", "map1", "--robot", "0.0,0.0,0", "--goal", "13,6")
    assert result.returncode == 1
    assert (
        "--robot 0.0,0.0,0: point (0.00, 0.00) in map 'map1' is not free: 0.00 m" in result.stderr
    )


def test_count_rstates() -> None:
    result = tsrrlca("count-rstates", "--map", "map1", "--poses", "30", "--seed", "3", "--json")
    assert result.returncode == 0, result.stderr
    document = json.loads(result.stdout)
    assert document["poses"] == 30
    assert 1 <= document["distinct_rstates_without_goal"] <= document["distinct_rstates"] <= 30
    assert sum(document["poses_per_place"].values()) == 30
    assert sum(document["distinct_rstates_per_place"].values()) == document["distinct_rstates"]
