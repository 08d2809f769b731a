"""The classical RL baseline: the 25 cm grid with heading sectors, and short learning runs."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from tsrrlca.errors import TsrrlcaError
from tsrrlca.learning.actions import ALL_RACTIONS, command_of
from tsrrlca.learning.curves import read_curves
from tsrrlca.learning.episodes import Rewards, Task
from tsrrlca.learning.rl_grid import Grid, GridEnv, RLConfig, destination, learn_grid
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.mapfile import bundled_map

SHORT = {"iterations": 300, "checkpoint_every": 100, "eval_every": 300, "eval_tasks": 2}


@pytest.fixture(scope="module")
def map1():
    return bundled_map("map1")


def test_map1_is_60_by_36_cells_as_the_paper_counts(map1) -> None:
    grid = Grid.of_map(map1)
    assert (grid.columns, grid.rows, grid.cells) == (60, 36, 2160)
    assert grid.states == 2160 * 8 == 17_280
    assert Grid.of_map(map1, heading_sectors=1).states == 2160


@pytest.mark.parametrize(
    ("x", "y", "degrees", "expected"),
    [
        (0.1, 0.1, 0.0, (0, 0, 0)),
        (0.26, 0.1, 0.0, (1, 0, 0)),
        (0.1, 0.26, 0.0, (0, 1, 0)),
        (14.99, 8.99, 0.0, (59, 35, 0)),
        (15.0, 9.0, 0.0, (59, 35, 0)),  # the far edge belongs to the last cell
        (5.0, 5.0, 22.4, (20, 20, 0)),
        (5.0, 5.0, 22.6, (20, 20, 1)),
        (5.0, 5.0, 90.0, (20, 20, 2)),
        (5.0, 5.0, 180.0, (20, 20, 4)),
        (5.0, 5.0, -45.0, (20, 20, 7)),
        (5.0, 5.0, -157.0, (20, 20, 5)),  # nearer -135 than -180
        (5.0, 5.0, -158.0, (20, 20, 4)),
    ],
)
def test_states_by_hand(map1, x, y, degrees, expected) -> None:
    grid = Grid.of_map(map1)
    state = grid.state(Pose(x, y, math.radians(degrees)))
    assert grid.describe(state) == expected
    column, row, sector = expected
    assert state == (row * 60 + column) * 8 + sector


@given(st.integers(0, 17_279))
def test_a_cells_centre_is_in_that_state(state: int) -> None:
    grid = Grid(60, 36)
    x, y, theta = grid.centre(state)
    assert grid.state(Pose(x, y, theta)) == state


def test_front_moves_one_cell_and_left_two_sectors(map1, rng) -> None:
    grid = Grid.of_map(map1)
    env = GridEnv(map1, rng, grid, rewards=Rewards())
    state = env.reset(Task("navigate", Pose(5.125, 4.625, 0.0), goal=(8.0, 4.5)))
    assert grid.describe(state) == (20, 18, 0)
    state, reward, reached, hit = env.step(ALL_RACTIONS[0])  # front: 25 cm
    assert grid.describe(state) == (21, 18, 0) and (reward, reached, hit) == (0.0, False, False)
    state, *_ = env.step(ALL_RACTIONS[6])  # left: 90 degrees
    assert grid.describe(state) == (21, 18, 2)
    assert command_of(ALL_RACTIONS[6])[1] == pytest.approx(math.pi / 2)


def test_the_default_destination_is_the_maps_first_goal(map1) -> None:
    assert destination(map1, None) == ("crossing", (9.9, 4.5))
    assert destination(map1, "lab") == ("lab", (2.5, 2.6))
    assert destination(map1, "6.0,4.5") == (None, (6.0, 4.5))
    with pytest.raises(TsrrlcaError, match="expected a goal of map1"):
        destination(map1, "the moon")
    with pytest.raises(TsrrlcaError, match="not free space"):
        destination(map1, "4.5,6.0")  # on a wall


def test_rl_learns_navigation_only() -> None:
    with pytest.raises(TsrrlcaError, match="RRL only"):
        RLConfig(task="follow")


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory):
    root = tmp_path_factory.mktemp("rl")
    config = RLConfig(seed=4, **SHORT)
    return learn_grid(config, root / "a"), learn_grid(config, root / "b")


def test_a_short_run_learns_on_the_grid(runs) -> None:
    result = runs[0]
    qtable = result.policy.qtable
    assert all(tuple(qtable.values(s)) == ALL_RACTIONS for s in qtable.states())
    assert all(0 <= s < 17_280 for s in qtable.states())
    updates = sum(sum(qtable.updates(s).values()) for s in qtable.states())
    assert updates == result.counters.iteration == 300
    rows = read_curves(result.run / "curves.csv")
    assert [r["iteration"] for r in rows] == [0, 100, 200, 300]
    assert rows[-1]["success"] is not None
    manifest = json.loads((result.run / "manifest.json").read_text())
    assert manifest["grid"]["states"] == 17_280 and manifest["goal"]["name"] == "crossing"
    heldout = json.loads((result.run / "heldout.json").read_text())["tasks"]
    assert all(h["task"]["goal"] == [9.9, 4.5] for h in heldout)
    assert result.policy.representation["heading_sectors"] == 8


def test_the_same_seed_learns_the_same_grid_qtable(runs) -> None:
    assert runs[0].policy.qtable == runs[1].policy.qtable


def test_a_resumed_grid_run_goes_on(runs, tmp_path: Path) -> None:
    import shutil

    run = tmp_path / "run"
    shutil.copytree(runs[0].run, run)
    more = learn_grid(RLConfig(seed=4, **{**SHORT, "iterations": 400}), run, resume=True)
    assert [r["iteration"] for r in read_curves(run / "curves.csv")] == [0, 100, 200, 300, 400]
    assert more.counters.sessions == 2
    assert np.isfinite(more.counters.wall_time)
