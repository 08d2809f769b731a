"""``tsrrlca evaluate RUN``: a finished run measured again on its held-out tasks.

With unknown r-states answered at random it must give exactly the run's own last evaluation
(same tasks, same noise, same draws); with the teacher or the most similar r-state answering,
only the unknown steps change hands, and the run's DB is left as it was.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tsrrlca.cli import main
from tsrrlca.errors import TsrrlcaError
from tsrrlca.learning.cloning import clone_traces
from tsrrlca.learning.curves import read_curves
from tsrrlca.learning.rl_grid import RLConfig, learn_grid
from tsrrlca.learning.rq_learning import RQConfig, learn
from tsrrlca.learning.run_evaluation import evaluate_run
from tsrrlca.sim.mapfile import bundled_map
from tsrrlca.traces.recording import record_traces

SHORT = {"iterations": 150, "checkpoint_every": 150, "eval_every": 150, "eval_tasks": 2}


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("evaluate")
    record_traces(bundled_map("map1"), "navigate", 2, 5, root / "traces")
    clone_traces(root / "traces", root / "db")
    learn(RQConfig(seed=4, **SHORT), root / "run", root / "db")
    return root / "run"


def journal_bytes(run: Path) -> bytes:
    return (run / "db" / "trace_db.journal").read_bytes()


def test_random_answers_repeat_the_runs_last_evaluation(run: Path) -> None:
    last = read_curves(run / "curves.csv")[-1]
    result = evaluate_run(str(run), "random")
    assert result["success"] == pytest.approx(last["success"])
    assert result["hits_per_task"] == pytest.approx(last["hits_per_task"])
    assert result["unknown_fraction"] == pytest.approx(last["unknown_fraction"])
    assert result["steps"] == last["eval_steps"]
    assert result["answered_fraction"] == 0.0
    assert [t["step_limit"] for t in result["per_task"]] == [
        t["step_limit"] for t in json.loads((run / "heldout.json").read_text())["tasks"]
    ]


@pytest.mark.parametrize("unknown", ["teacher", "similar"])
def test_answers_take_only_unknown_steps_and_store_nothing(run: Path, unknown: str) -> None:
    before = journal_bytes(run)
    result = evaluate_run(str(run), unknown)
    assert journal_bytes(run) == before
    for task in result["per_task"]:
        assert 0 <= task["answered_steps"] <= task["unknown_steps"] <= task["steps"]
        assert task["steps"] <= task["step_limit"]
    assert result["answered_fraction"] <= result["unknown_fraction"]
    if unknown == "teacher":  # the demonstrator plans from anywhere on Map 1
        assert result["answered_fraction"] > 0


def test_the_layer_is_the_runs_own_unless_another_is_given(run: Path, tmp_path: Path) -> None:
    # A run learned on the steering layer is measured on it by default (its own last
    # evaluation again); the run learned without one is measured on it when asked.
    steered = tmp_path / "steered"
    learn(RQConfig(seed=4, safety="steer", **SHORT), steered, run.parent / "db")
    last = read_curves(steered / "curves.csv")[-1]
    own = evaluate_run(str(steered), "random")
    assert own["safety"] == "steer"
    assert own["success"] == pytest.approx(last["success"])
    assert own["hits_per_task"] == pytest.approx(last["hits_per_task"])
    assert own["steps"] == last["eval_steps"]
    assert evaluate_run(str(run), "random")["safety"] == "off"
    assert evaluate_run(str(run), "random", safety="steer")["safety"] == "steer"
    with pytest.raises(TsrrlcaError, match="--safety: expected off, slow or steer"):
        evaluate_run(str(run), "random", safety="bumper")


def test_the_command_prints_json(run: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["evaluate", str(run), "--unknown", "teacher", "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["unknown"] == "teacher" and printed["tasks"] == 2
    assert main(["evaluate", str(run)]) == 0
    assert "held-out tasks" in capsys.readouterr().out


def test_not_a_run(tmp_path: Path) -> None:
    with pytest.raises(TsrrlcaError, match="not a learning run"):
        evaluate_run(str(tmp_path), "random")


def test_a_grid_run_is_refused(tmp_path: Path) -> None:
    learn_grid(
        RLConfig(iterations=20, checkpoint_every=20, eval_every=20, eval_tasks=1), tmp_path / "rl"
    )
    with pytest.raises(TsrrlcaError, match=r"'config.method': expected tsrrlca or rrl"):
        evaluate_run(str(tmp_path / "rl"), "random")
