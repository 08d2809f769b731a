"""rQ-learning in the simulator: short runs on a tiny trace DB (two demonstrations on Map 1).

The runs check what can be checked from outside the loop: the r-actions offered are the DB's
(TS-RRLCA) or all 8 (RRL), every iteration is one Q update, unknown r-states are counted and
the teacher's pairs land in the run's DB, the same seed gives the same Q-table, a resumed run
goes on from its checkpoint, and the tasks' goal tests and rewards are the paper's.
"""

from __future__ import annotations

import json
import math
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from tsrrlca.cli import main
from tsrrlca.errors import TsrrlcaError
from tsrrlca.learning.actions import ALL_RACTIONS, STANDSTILL
from tsrrlca.learning.cloning import clone_traces
from tsrrlca.learning.curves import read_curves
from tsrrlca.learning.episodes import RelationalEnv, Rewards, Task, TaskWorld, step_limit
from tsrrlca.learning.policy import load_policy
from tsrrlca.learning.rq_learning import LearnResult, RQConfig, learn
from tsrrlca.relational.prolog import bridge
from tsrrlca.relational.trace_db import TraceDB
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.mapfile import bundled_map
from tsrrlca.traces.recording import record_traces

SHORT = {"iterations": 100, "checkpoint_every": 50, "eval_every": 100, "eval_tasks": 1}


@pytest.fixture(scope="module")
def map1():
    return bundled_map("map1")


@pytest.fixture(scope="module")
def tiny_db(tmp_path_factory: pytest.TempPathFactory, map1) -> Path:
    """Two navigation demonstrations on Map 1, cloned into a trace DB."""
    root = tmp_path_factory.mktemp("tiny")
    record_traces(map1, "navigate", 2, 5, root / "traces")
    clone_traces(root / "traces", root / "db")
    return root / "db"


def db_ractions(db: Path) -> dict:
    with TraceDB(db) as opened:
        return {key: opened.ractions(key) for key in opened.rstate_keys()}


@pytest.fixture(scope="module")
def run_a_episodes() -> dict[int, int]:
    """The episodes ``run_a`` had begun after each iteration, as its progress reports them."""
    return {}


@pytest.fixture(scope="module")
def run_a(
    tmp_path_factory: pytest.TempPathFactory, tiny_db: Path, run_a_episodes: dict[int, int]
) -> LearnResult:
    def seen(iteration: int, _total: int, status: dict) -> None:
        run_a_episodes[iteration] = status["episodes"]

    return learn(
        RQConfig(seed=3, **SHORT), tmp_path_factory.mktemp("a") / "run", tiny_db, progress=seen
    )


@pytest.fixture(scope="module")
def run_b(tmp_path_factory: pytest.TempPathFactory, tiny_db: Path) -> LearnResult:
    return learn(RQConfig(seed=3, **SHORT), tmp_path_factory.mktemp("b") / "run", tiny_db)


def test_a_run_writes_its_policy_curves_checkpoint_and_manifest(run_a, tiny_db) -> None:
    run = run_a.run
    rows = read_curves(run / "curves.csv")
    assert [r["iteration"] for r in rows] == [0, 50, 100]
    assert rows[0]["success"] is not None  # iteration 0: the DB's own choices, evaluated
    assert rows[1]["success"] is None and rows[-1]["success"] is not None
    assert all(r["pairs"] >= r["states"] >= 1 for r in rows)
    manifest = json.loads((run / "manifest.json").read_text())
    assert manifest["config"]["seed"] == 3 and manifest["config"]["method"] == "tsrrlca"
    assert manifest["db"]["path"] == str(tiny_db.resolve())
    with TraceDB(tiny_db) as db:
        assert manifest["db"]["registers"] == len(db)
    assert manifest["created"]["git_revision"]
    assert manifest["result"]["iterations"] == 100
    assert set(manifest["timings"]) >= {"simulation", "perception_and_prolog", "evaluation"}
    policy = load_policy(run)
    assert policy.qtable == run_a.policy.qtable
    assert policy.learned_from["iterations"] == 100 and policy.learned_from["seed"] == 3


def test_tsrrlca_offers_the_dbs_ractions_and_counts_unknown_rstates(run_a, tiny_db) -> None:
    demonstrated = db_ractions(tiny_db)
    guided = {
        key: actions
        for key, actions in db_ractions(run_a.run / "db").items()
        if key not in demonstrated
    }
    qtable, counters = run_a.policy.qtable, run_a.counters
    taught = 0
    for key in qtable.states():
        offered = set(qtable.values(key))
        if key in demonstrated and set(demonstrated[key]) - {STANDSTILL}:
            assert offered == set(demonstrated[key]) - {STANDSTILL}
        elif key in guided:
            assert offered == set(guided[key]) and len(offered) == 1
            taught += 1
        else:
            assert offered == set(ALL_RACTIONS)
    assert taught == counters.guidance == len(guided)
    assert counters.unknown_rstates == counters.guidance + counters.all_offered
    assert counters.unknown_rstates > 0  # two traces cannot cover the r-states met


def test_every_iteration_is_one_q_update(run_a) -> None:
    qtable = run_a.policy.qtable
    updates = sum(sum(qtable.updates(s).values()) for s in qtable.states())
    assert updates == run_a.counters.iteration == 100


def test_the_same_seed_learns_the_same_qtable(run_a, run_b) -> None:
    assert run_a.policy.qtable == run_b.policy.qtable

    def untimed(rows: list[dict]) -> list[dict]:
        return [{k: v for k, v in r.items() if k != "wall_time"} for r in rows]

    assert untimed(run_a.rows) == untimed(run_b.rows)


def test_a_resumed_run_goes_on_from_its_checkpoint(run_a, tmp_path: Path) -> None:
    run = tmp_path / "run"
    shutil.copytree(run_a.run, run)
    more = learn(replace(RQConfig(seed=3, **SHORT), iterations=150), run, resume=True)
    rows = read_curves(run / "curves.csv")
    assert [r["iteration"] for r in rows] == [0, 50, 100, 150]
    assert rows[:3] == run_a.rows
    assert more.counters.iteration == 150 and more.counters.sessions == 2
    manifest = json.loads((run / "manifest.json").read_text())
    assert manifest["config"]["iterations"] == 150 and len(manifest["resumed"]) == 1
    assert manifest["result"]["iterations"] == 150
    assert more.counters.episodes > run_a.counters.episodes
    for state in run_a.policy.qtable.states():  # nothing learnt is lost
        assert state in more.policy.qtable
    with pytest.raises(TsrrlcaError, match="alpha"):
        learn(replace(RQConfig(seed=3, **SHORT), iterations=200, alpha=0.2), run, resume=True)


def test_a_run_resumed_where_an_episode_ended_is_the_uninterrupted_run(
    run_a, run_a_episodes, tiny_db, tmp_path
) -> None:
    """The checkpoint holds all the loop carries from one episode to the next (Q-table,
    counters, generator states, the pairs the teacher taught): a run stopped where an episode
    ended and resumed learns what the run that was never stopped (``run_a``) learns, row for
    row. (Stopped inside an episode, the resumed run starts a fresh one there:
    docs/learning.md.)"""
    episodes = run_a_episodes
    ends = [i for i in sorted(episodes) if episodes.get(i + 1, episodes[i]) > episodes[i]]
    assert ends, "no episode of run_a ended before its last iteration"
    stop = ends[0]
    config = RQConfig(seed=3, **SHORT)
    learn(replace(config, iterations=stop), tmp_path / "run", tiny_db)
    resumed = learn(config, tmp_path / "run", resume=True)

    assert resumed.policy.qtable == run_a.policy.qtable
    for counter in ("iteration", "episodes", "reached", "hits", "guidance", "unknown_rstates"):
        assert getattr(resumed.counters, counter) == getattr(run_a.counters, counter), counter

    def after_stop(rows: list[dict]) -> list[dict]:
        return [
            {k: v for k, v in r.items() if k != "wall_time"} for r in rows if r["iteration"] > stop
        ]

    assert after_stop(resumed.rows) == after_stop(run_a.rows) != []
    assert db_ractions(tmp_path / "run" / "db") == db_ractions(run_a.run / "db")


def test_a_new_run_does_not_overwrite_one(run_a, tiny_db) -> None:
    with pytest.raises(TsrrlcaError, match="already holds a run"):
        learn(RQConfig(seed=3, **SHORT), run_a.run, tiny_db)


def test_tsrrlca_needs_a_db(tmp_path: Path) -> None:
    with pytest.raises(TsrrlcaError, match="--db"):
        learn(RQConfig(**SHORT), tmp_path / "run")
    with pytest.raises(TsrrlcaError, match="no trace DB"):
        learn(RQConfig(**SHORT), tmp_path / "run2", tmp_path)


def test_a_db_cloned_with_other_settings_is_refused(tiny_db: Path, tmp_path: Path) -> None:
    """Walls in the key as well: every r-state that saw a wall now has another key."""
    prolog = bridge().keyed(("doors", "walls"))
    with pytest.raises(TsrrlcaError, match="r-state keys"):
        learn(RQConfig(**SHORT), tmp_path / "run", tiny_db, bridge=prolog)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"method": "rl"}, "--method"),
        ({"alpha": 1.5}, "--alpha"),
        ({"eval_every": 75}, "multiple of --checkpoint-every"),
        ({"iterations": 0}, "--iterations"),
        ({"unknown": "ask"}, "--unknown"),
        ({"task": "dance"}, "--task"),
        ({"eval_unknown": "ask"}, "--eval-unknown"),
        ({"eval_unknown": "similar", "method": "rrl"}, "--eval-unknown"),
    ],
)
def test_bad_settings_are_refused(change: dict, message: str) -> None:
    with pytest.raises(TsrrlcaError, match=message):
        RQConfig(**{**SHORT, **change})


def test_the_evaluation_can_answer_unknown_rstates_by_the_most_similar(
    tiny_db: Path, tmp_path: Path
) -> None:
    """With eval_unknown=similar the learner's evaluations answer unknown r-states from the
    run's DB: the last one is what ``tsrrlca evaluate --unknown similar`` measures afterwards,
    and it differs from the random answers' only in the unknown steps."""
    from tsrrlca.learning.evaluate_commands import evaluate_run

    config = RQConfig(seed=3, eval_unknown="similar", **SHORT)
    result = learn(config, tmp_path / "run", tiny_db)
    last = read_curves(result.run / "curves.csv")[-1]
    again = evaluate_run(str(result.run), "similar")
    assert again["success"] == pytest.approx(last["success"])
    assert again["unknown_fraction"] == pytest.approx(last["unknown_fraction"])
    assert again["steps"] == last["eval_steps"]
    assert again["answered_fraction"] > 0  # some unknown r-state had a similar known one
    manifest = json.loads((result.run / "manifest.json").read_text())
    assert manifest["config"]["eval_unknown"] == "similar"


def test_rrl_offers_all_eight_ractions_everywhere(tmp_path: Path) -> None:
    result = learn(RQConfig(method="rrl", seed=1, **SHORT), tmp_path / "rrl")
    qtable = result.policy.qtable
    assert len(qtable) > 1
    assert all(tuple(qtable.values(s)) == ALL_RACTIONS for s in qtable.states())
    assert result.counters.unknown_rstates == 0 and result.counters.guidance == 0


def test_following_runs_with_the_moving_target(tmp_path: Path) -> None:
    config = RQConfig(method="rrl", task="follow", seed=2, **{**SHORT, "iterations": 100})
    result = learn(config, tmp_path / "follow")
    heldout = json.loads((result.run / "heldout.json").read_text())["tasks"]
    assert heldout[0]["task"]["kind"] == "follow" and heldout[0]["task"]["target_path"]
    assert result.counters.iteration == 100 and result.counters.episodes >= 1


# ------------------------------------------------------------------ tasks and rewards


def test_rewards_are_the_papers() -> None:
    rewards = Rewards()
    assert rewards.of(reached=True, hit=True) == 100.0
    assert rewards.of(reached=False, hit=True) == -20.0
    assert rewards.of(reached=False, hit=False) == 0.0


def test_navigation_is_reached_within_half_a_metre(map1, rng) -> None:
    world = TaskWorld(map1, rng)
    world.reset(Task("navigate", Pose(6.0, 4.5, 0.0), goal=(6.45, 4.5)))
    assert world.reached()
    world.reset(Task("navigate", Pose(6.0, 4.5, 0.0), goal=(6.55, 4.5)))
    assert not world.reached()
    reward, reached, hit = world.execute(ALL_RACTIONS[0])  # front: 25 cm closer
    assert (reward, reached, hit) == (100.0, True, False)


def test_following_is_reached_once_the_target_has_finished_close_by(map1, rng) -> None:
    """The target drives 0.1 m and stops; the robot's centre is 0.95 m behind its end: a gap
    of 0.45 m between the discs, within 0.5 m, but only once the target has finished."""
    path = np.array([[7.0, 4.5], [7.1, 4.5]])
    world = TaskWorld(map1, rng)
    world.reset(Task("follow", Pose(6.15, 4.5, 0.0), target_path=path, target_speed=0.05))
    assert not world.reached()  # close enough, but the target is still on its way
    stand = ALL_RACTIONS[2]  # slight-right on the spot: the centre stays put
    for _ in range(4):
        reward, reached, _hit = world.execute(stand)
    assert world.world.target_finished and reached and reward == 100.0
    far = TaskWorld(map1, rng)
    far.reset(Task("follow", Pose(5.9, 4.5, 0.0), target_path=path, target_speed=0.05))
    for _ in range(4):
        far.execute(stand)
    assert far.world.target_finished and not far.reached()  # gap 0.7 m


def test_step_limits_follow_the_task_length() -> None:
    nav = Task("navigate", Pose(1.0, 1.0, 0.0), goal=(4.0, 5.0))  # Manhattan 7 m: 28 steps
    assert step_limit(nav, factor=2.0, extra=20) == 2 * 28 + 20
    path = np.array([[0.0, 0.0], [3.0, 0.0]])  # 3 m at 0.3 m/s: 20 steps
    fol = Task("follow", Pose(0.0, 0.0, 0.0), target_path=path, target_speed=0.3)
    assert step_limit(fol, factor=2.0, extra=20) == 60


def test_the_teacher_answers_in_the_current_rstate(map1, rng) -> None:
    """In the corridor, facing the goal 4 m straight ahead: the teacher drives forward."""
    env = RelationalEnv(map1, rng, bridge())
    key = env.reset(Task("navigate", Pose(3.0, 4.5, 0.0), goal=(7.0, 4.5)))
    rstate, raction = env.teacher_pair()
    assert rstate.key == key
    assert raction.go.value == "front"
    assert abs(raction.turn_deg) < 10.0
    assert raction.speed == pytest.approx(0.25, abs=0.01)  # accelerating from rest, 0.5 m/s^2


def test_learn_on_the_command_line_prints_json(tiny_db: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "cli"
    code = main(
        [
            "learn", "--db", str(tiny_db), "--task", "navigate", "--method", "tsrrlca",
            "--iterations", "100", "--seed", "0", "-o", str(out), "--json",
            "--eval-every", "100", "--checkpoint-every", "100", "--eval-tasks", "1", "--quiet",
        ]
    )  # fmt: skip
    assert code == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["iterations"] == 100 and "iterations_to_90" in printed
    assert printed["iterations_to_90"] in (None, 0, 100)
    assert 0.0 <= printed["final_success"] <= 1.0
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["created"]["command"][:2] == ["tsrrlca", "learn"]
    assert "--db" in manifest["created"]["command"]
    assert math.isfinite(manifest["result"]["wall_time"])
