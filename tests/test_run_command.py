"""``tsrrlca run`` and ``tsrrlca transfer`` on Map 3 with short tasks: JSON outcome, pictures,
saved runs, taught pairs in the DB, clear errors for bad points and names."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tsrrlca.cli import main
from tsrrlca.control.transfer_dir import run_from_json
from tsrrlca.learning.policy import Policy, relational_representation, save_policy
from tsrrlca.learning.qtable import QTable
from tsrrlca.relational.prolog import bridge
from tsrrlca.relational.trace_db import TraceDB
from tsrrlca.seeding import fresh_generator

#: Down Map 3's hallway, 2 m.
HALLWAY = ["--start", "4.05,6.5,-90", "--goal", "4.05,4.5"]


@pytest.fixture(autouse=True)
def no_db_left_open():
    yield
    bridge().query_once("trace_db:trace_db_close")


def policy_file(path: Path, task: str) -> Path:
    """A saved policy that holds no r-state: every choice comes from the DB or the teacher."""
    representation = relational_representation(bridge().settings())
    return save_policy(Policy("tsrrlca", task, QTable(), representation=representation), path)


@pytest.fixture
def setup(tmp_path) -> dict[str, Path]:
    db = tmp_path / "db"
    TraceDB(db).close()
    return {
        "db": db,
        "navigate": policy_file(tmp_path / "nav.json", "navigate"),
        "follow": policy_file(tmp_path / "follow.json", "follow"),
    }


def run_args(setup: dict[str, Path], task: str = "navigate") -> list[str]:
    return [
        "run",
        "--map",
        "map3",
        "--task",
        task,
        "--policy",
        str(setup[task]),
        "--db",
        str(setup["db"]),
    ]


def db_size(path: Path) -> int:
    with TraceDB(path) as db:
        return len(db)


def test_run_prints_the_outcome_and_stores_what_was_taught(setup, capsys) -> None:
    assert main([*run_args(setup), *HALLWAY, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"success", "time_s", "path_length_m", "penalty", "hits", "guidance"} <= set(out)
    assert out["success"] is True
    assert out["path_length_m"] >= 2.0 - 0.5  # within 0.5 m of a goal 2 m away
    assert out["time_s"] == 0.5 * out["steps"]
    assert out["guidance"] >= 1  # the DB was empty: the teacher drove
    assert db_size(setup["db"]) == out["guidance"]
    # The same task again: the DB now knows where the robot goes.
    assert main([*run_args(setup), *HALLWAY, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["guidance"] < out["guidance"]


def test_compare_draws_and_saves_three_runs(setup, tmp_path, capsys) -> None:
    picture, saved = tmp_path / "run.png", tmp_path / "run.json"
    args = [*run_args(setup), *HALLWAY, "--compare", "-o", str(picture), "--save", str(saved)]
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "discrete" in text and "continuous" in text and "demonstrator" in text
    assert picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    runs = json.loads(saved.read_text())
    assert set(runs) == {"discrete", "continuous", "demonstrator"}
    for mode, run in runs.items():
        assert run["format"] == "tsrrlca-run" and run["mode"] == mode
        assert run["task"]["goal"] == [4.05, 4.5]


def test_a_task_is_drawn_from_the_seed(setup, tmp_path, capsys) -> None:
    def drawn(seed: int, name: str) -> dict:
        saved = tmp_path / name
        args = [*run_args(setup), "--seed", str(seed), "--teacher", "none", "--max-steps", "3"]
        assert main([*args, "--save", str(saved), "--json"]) == 0
        capsys.readouterr()
        return json.loads(saved.read_text())

    a, b, c = drawn(4, "a.json"), drawn(4, "b.json"), drawn(5, "c.json")
    assert a["task"] == b["task"]
    assert a["steps"]["pose"] == b["steps"]["pose"]
    assert a["steps"]["discrete"] == b["steps"]["discrete"]
    assert a["task"] != c["task"]
    assert a["summary"]["unknown_steps"] == 3 and a["summary"]["guidance"] == 0
    assert a["info"]["command"][:2] == ["tsrrlca", "run"] and "--seed" in a["info"]["command"]


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--start", "nowhere"], "--start nowhere: not a start of map 'map3'"),
        (["--start", "2.0,1.85"], "inside obstacle 'coffee_table'"),
        (["--start", "9,1,0"], "is outside the map"),
        (["--start", "a,1"], "'a' is not a number"),
        (["--goal", "0.1,0.1"], "not free: 0.10 m from the nearest wall"),
        (["--goal", "attic"], "--goal attic: not a goal of map 'map3'"),
    ],
)
def test_bad_points_and_names(setup, capsys, extra: list[str], message: str) -> None:
    assert main([*run_args(setup), *extra]) == 1
    assert message in capsys.readouterr().err


def test_following_has_no_goal_and_policies_keep_their_task(setup, capsys) -> None:
    assert main([*run_args(setup, "follow"), "--goal", "sofa"]) == 1
    assert "a following task has no goal point" in capsys.readouterr().err
    args = run_args(setup)
    args[args.index(str(setup["navigate"]))] = str(setup["follow"])
    assert main(args) == 1
    assert "learned for the follow task, not navigate" in capsys.readouterr().err


def test_a_missing_db_is_named(setup, tmp_path, capsys) -> None:
    args = run_args(setup)
    args[args.index(str(setup["db"]))] = str(tmp_path / "nothing")
    assert main(args) == 1
    assert "no trace DB there" in capsys.readouterr().err


def test_transfer_counts_guidance_in_a_copy_of_the_db(setup, tmp_path, capsys) -> None:
    out = tmp_path / "transfer"
    args = [
        "transfer",
        "--map",
        "map3",
        "--task",
        "navigate",
        "--policy",
        str(setup["navigate"]),
        "--db",
        str(setup["db"]),
        "--tasks",
        "2",
        "--modes",
        "discrete",
        "--max-steps",
        "12",
        "--plot",
        "-o",
        str(out),
    ]
    assert main([*args, "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary == json.loads((out / "summary.json").read_text())
    assert set(summary["modes"]) == {"discrete", "demonstrator"}
    discrete = summary["modes"]["discrete"]
    assert summary["guidance"] == discrete["guidance"] == sum(discrete["guidance_per_task"])
    assert discrete["runs"] == 2
    assert sorted(p.name for p in (out / "runs").iterdir()) == [
        "00-demonstrator.json",
        "00-discrete.json",
        "01-demonstrator.json",
        "01-discrete.json",
    ]
    for mode in ("discrete", "demonstrator"):
        assert (out / f"paths-{mode}.png").read_bytes()[:4] == b"\x89PNG"
    assert db_size(setup["db"]) == 0  # the given DB is left as it was
    assert db_size(out / "db") == summary["guidance"]
    assert main(args) == 1
    assert "holds a transfer already" in capsys.readouterr().err
    # A finished transfer resumed: nothing runs again; the same summary is written again.
    assert main([*args, "--resume", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == summary
    assert db_size(out / "db") == summary["guidance"]
    for saved in (out / "runs").iterdir():  # a saved run reads back as the same run
        data = json.loads(saved.read_text())
        assert run_from_json(data, saved).to_json() == data
    assert main(["transfer-table", str(out)]) == 0
    table = capsys.readouterr().out.splitlines()
    assert table[0].startswith("| map | task | similar | recompute | mode | guidance")
    row = next(line for line in table if "| discrete |" in line)
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[:6] == ["map3", "navigate", "off", "", "discrete", str(summary["guidance"])]
    assert cells[7] == f"{discrete['success']}/2"


def transfer_args(setup: dict[str, Path], out: Path, *extra: str) -> list[str]:
    return [
        "transfer", "--map", "map3", "--task", "navigate", "--policy", str(setup["navigate"]),
        "--db", str(setup["db"]), "--tasks", "1", "--modes", "discrete", "--max-steps", "3",
        "-o", str(out), *extra,
    ]  # fmt: skip


def test_a_transfer_resumes_only_with_its_own_settings(setup, tmp_path, capsys) -> None:
    out = tmp_path / "transfer"
    assert main(transfer_args(setup, tmp_path / "nothing", "--resume")) == 1
    assert "holds no transfer to resume (no progress.json)" in capsys.readouterr().err
    assert main(transfer_args(setup, out)) == 0
    capsys.readouterr()
    assert main(transfer_args(setup, out, "--resume", "--seed", "5")) == 1
    err = capsys.readouterr().err
    assert f"{out / 'progress.json'}: field 'settings.seed'" in err
    assert "started with 0, this command gives 5" in err
    setup["navigate"].write_text(setup["navigate"].read_text().replace("}", " }", 1))
    assert main(transfer_args(setup, out, "--resume")) == 1
    err = capsys.readouterr().err
    assert "field 'settings.policy_sha256'" in err and "(the file changed since)" in err


DAMAGED_PROGRESS = [
    (lambda p: "{", "cannot read the transfer's progress"),
    (lambda p: {**p, "format": "x"}, "field 'format': expected 'tsrrlca-transfer-progress'"),
    (
        lambda p: {**p, "done": p["done"][::-1]},
        "field 'done[0]': expected task 0 with mode discrete",
    ),
    (
        lambda p: {**p, "db": {"registers": -1, "next_frame": 0}},
        "field 'db.registers': expected a count of 0 or more, got -1",
    ),
]


@pytest.mark.parametrize(("edit", "message"), DAMAGED_PROGRESS)
def test_a_damaged_progress_file_is_named(setup, tmp_path, capsys, edit, message) -> None:
    out = tmp_path / "transfer"
    assert main(transfer_args(setup, out)) == 0
    progress = out / "progress.json"
    edited = edit(json.loads(progress.read_text()))
    progress.write_text(edited if isinstance(edited, str) else json.dumps(edited))
    capsys.readouterr()
    assert main(transfer_args(setup, out, "--resume")) == 1
    err = capsys.readouterr().err
    assert str(progress) in err and message in err


def test_every_mode_of_a_task_gets_the_same_noise() -> None:
    import numpy as np

    seed = np.random.SeedSequence(7).spawn(3)[1]
    first = fresh_generator(seed).spawn(2)[0].random(4)  # a run spawns its noise
    assert np.array_equal(fresh_generator(seed).spawn(2)[0].random(4), first)


def test_a_resume_copies_the_db_again_only_if_its_source_is_unchanged(setup, tmp_path, capsys):
    """Killed before the DB's copy was committed, a resume copies it again; a source DB that
    changed meanwhile is refused, one that changes after the commit does not matter."""
    from tsrrlca.relational.rstate import FrameFacts
    from tsrrlca.sim.geometry import Pose
    from tsrrlca.vocabulary import Landmark, Place

    out = tmp_path / "transfer"
    assert main(transfer_args(setup, out)) == 0
    progress = out / "progress.json"
    started = json.loads(progress.read_text())
    progress.write_text(json.dumps({**started, "db": None, "done": []}))  # as before the copy
    capsys.readouterr()
    assert main(transfer_args(setup, out, "--resume")) == 0  # copied again, run again
    assert db_size(out / "db") == json.loads((out / "summary.json").read_text())["guidance"]
    facts = FrameFacts(
        (Landmark(1.0, 10.0, 2.0, "w"),), Place.ROOM, Pose(0.0, 0.0, 0.0), (5.0, 0.0), 0.5, 0.0
    )
    with TraceDB(setup["db"]) as db:
        db.record([(facts, "demo", 0)])
    assert main(transfer_args(setup, out, "--resume")) == 0  # its copy is committed
    progress.write_text(json.dumps({**started, "db": None, "done": []}))
    capsys.readouterr()
    assert main(transfer_args(setup, out, "--resume")) == 1
    assert "its journal changed since this transfer started" in capsys.readouterr().err
