"""The classical RL baseline of the paper (Section 7.1): Q-learning on 25 cm cells of the map.

The paper divides Map 1 (15 x 9 m) into 25 cm cells, 2,160 states, with 8 actions each
(17,280 pairs) for a single destination: *front* / *back* (25 cm forward or back) and turns of
-45, -90, -135, +45, +90 and +135 degrees. Here:

* **The actions** are the 8 r-actions of RRL (:data:`~tsrrlca.learning.actions.ALL_RACTIONS`)
  executed in the same simulated world, so that hits are the simulator's: ``go front`` at
  0.5 m/s for one 0.5 s control step is exactly the paper's 25 cm, and the turns are the same.
* **The state** is the robot's cell (from its pose: the grid learner, like the paper's, uses
  the robot's position) *and its heading sector* (8 sectors of 45 degrees centred on 0, 45, ...,
  315 degrees): with cells alone the six turning actions would never change the state and
  ``front`` would lead to a different cell depending on a heading the learner cannot see.
  So Map 1 has 2,160 cells x 8 headings = 17,280 states and 138,240 pairs;
  ``heading_sectors=1`` gives the paper's literal 2,160 states.
* **One destination**: a goal point of the map (``goal``, by default the map's first goal by
  name: on Map 1 ``crossing``, the corridors' intersection, which every room reaches), and
  start poses drawn with :class:`~tsrrlca.traces.recording.TaskSampler` for that goal.

The learning is rQ-learning's Q-learning (:func:`~tsrrlca.learning.rq_learning.q_learning`)
over cell states with the 8 actions offered in each; parameters, rewards (+100 within 0.5 m of
the goal, -20 on a hit, 0 otherwise), checkpoints, curves and held-out evaluation (other start
poses for the same goal) are those of every learner's run (:mod:`tsrrlca.learning.harness`).
The Q-table holds a state once it has been visited (its 8 actions at -1), as RRL's does.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from tsrrlca.errors import TsrrlcaError
from tsrrlca.learning.actions import ALL_RACTIONS
from tsrrlca.learning.episodes import TaskWorld
from tsrrlca.learning.evaluation import Evaluation, evaluate
from tsrrlca.learning.harness import LearnerConfig, LearningRun, LearnResult, Progress
from tsrrlca.learning.rq_learning import q_learning
from tsrrlca.relational.rstate import RActionKey
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.mapfile import load_map, resolve_map_path
from tsrrlca.sim.maps import Map
from tsrrlca.sim.tasks import Rewards
from tsrrlca.traces.route import GoalView


@dataclass(frozen=True)
class Grid:
    """Square cells over a map and heading sectors; a state is one integer.

    ``state = (row * columns + column) * heading_sectors + sector`` with ``column = floor(x /
    cell_size)``, ``row = floor(y / cell_size)`` (clipped to the map) and ``sector`` the
    nearest multiple of ``360 / heading_sectors`` degrees to the heading.
    """

    columns: int
    rows: int
    cell_size: float = 0.25
    heading_sectors: int = 8

    @classmethod
    def of_map(cls, map: Map, cell_size: float = 0.25, heading_sectors: int = 8) -> Grid:
        """The grid covering ``map`` (Map 1: 60 x 36 cells)."""
        if cell_size <= 0.0 or heading_sectors < 1:
            raise TsrrlcaError(
                f"grid: expected cell_size > 0 and heading_sectors >= 1, got {cell_size} and "
                f"{heading_sectors}"
            )
        columns = math.ceil(map.width / cell_size - 1e-9)
        rows = math.ceil(map.height / cell_size - 1e-9)
        return cls(columns, rows, cell_size, heading_sectors)

    @property
    def cells(self) -> int:
        return self.columns * self.rows

    @property
    def states(self) -> int:
        return self.cells * self.heading_sectors

    def state(self, pose: Pose) -> int:
        """The state of a robot at ``pose``."""
        column = min(max(math.floor(pose.x / self.cell_size), 0), self.columns - 1)
        row = min(max(math.floor(pose.y / self.cell_size), 0), self.rows - 1)
        width = 2.0 * math.pi / self.heading_sectors
        sector = round(pose.theta / width) % self.heading_sectors
        return (row * self.columns + column) * self.heading_sectors + sector

    def describe(self, state: int) -> tuple[int, int, int]:
        """``(column, row, sector)`` of a state."""
        cell, sector = divmod(int(state), self.heading_sectors)
        row, column = divmod(cell, self.columns)
        return column, row, sector

    def centre(self, state: int) -> tuple[float, float, float]:
        """The centre of the state's cell (m) and the sector's heading (rad)."""
        column, row, sector = self.describe(state)
        return (
            (column + 0.5) * self.cell_size,
            (row + 0.5) * self.cell_size,
            sector * 2.0 * math.pi / self.heading_sectors,
        )

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


class GridEnv(TaskWorld):
    """The simulator with the grid state: :meth:`reset` and :meth:`step` return cell states."""

    def __init__(
        self,
        map: Map,
        rng: np.random.Generator,
        grid: Grid,
        *,
        rewards: Rewards,
        goal_view: GoalView | None = None,
    ):
        super().__init__(map, rng, rewards=rewards, goal_view=goal_view)
        self.grid = grid

    def reset(self, task: Any) -> int:  # type: ignore[override]
        super().reset(task)
        return self.grid.state(self.pose)

    def step(self, action: RActionKey) -> tuple[int, float, bool, bool]:
        reward, reached, hit = self.execute(action)
        return self.grid.state(self.pose), reward, reached, hit


#: The settings, in the order this learner's runs write them.
_SAVED_ORDER = (
    "iterations seed map goal cell_size heading_sectors alpha gamma epsilon q_init"
    " goal_reward hit_reward step_reward progress_reward goal_tolerance"
    " episode_factor checkpoint_every eval_every eval_tasks eval_seed method task"
)


@dataclass(frozen=True)
class RLConfig(LearnerConfig):
    """Everything a grid Q-learning run depends on (saved in the run's manifest): the settings
    of every learner (:class:`~tsrrlca.learning.harness.LearnerConfig`) and these."""

    method: str = "rl"
    """always rl"""
    task: str = "navigate"
    """always navigate: the paper's RL policy goes to a single destination"""
    iterations: int = 100_000
    """Q updates to make (one per control step)"""
    goal: str | None = None
    """the single destination: a goal name of the map or "x,y"; default its first by name"""
    cell_size: float = 0.25
    """cell side (m; the paper: 25 cm)"""
    heading_sectors: int = 8
    """heading sectors per cell (1: cells only, the paper's 2,160 states)"""

    SAVED_ORDER: ClassVar[tuple[str, ...]] = tuple(_SAVED_ORDER.split())

    def __post_init__(self) -> None:
        if self.method != "rl":
            raise TsrrlcaError(f"RLConfig.method: expected rl, got {self.method!r}")
        if self.task != "navigate":
            raise TsrrlcaError(
                "--task: the RL baseline learns navigation to one destination (the paper "
                f"compares following with RRL only), got {self.task!r}"
            )
        super().__post_init__()


def destination(map: Map, goal: str | None) -> tuple[str | None, tuple[float, float]]:
    """The goal's name (None for a point) and position: a goal of ``map`` by name, ``"x,y"``,
    or (None) the map's first goal by name.

    Raises:
        TsrrlcaError: no such goal, or a point outside the map's free space.
    """
    if goal is None:
        if not map.goals:
            raise TsrrlcaError(f"--goal: map {map.name} names no goals; give --goal X,Y")
        goal = sorted(map.goals)[0]
    if goal in map.goals:
        x, y = map.goals[goal]
        return goal, (float(x), float(y))
    try:
        x, y = (float(v) for v in goal.split(","))
    except ValueError:
        raise TsrrlcaError(
            f"--goal {goal!r}: expected a goal of {map.name} ({', '.join(sorted(map.goals))}) "
            f"or X,Y in metres"
        ) from None
    if not map.is_free(x, y, clearance=0.3):
        raise TsrrlcaError(f"--goal {goal!r}: ({x}, {y}) is not free space of {map.name}")
    return None, (x, y)


def learn_grid(
    config: RLConfig,
    run: str | Path,
    *,
    command: list[str] | None = None,
    resume: bool = False,
    progress: Progress | None = None,
) -> LearnResult:
    """Run grid Q-learning with ``config`` into run directory ``run`` (see
    :func:`tsrrlca.learning.rq_learning.learn` for the files and ``resume``)."""
    building = load_map(resolve_map_path(config.map))
    goal_name, goal = destination(building, config.goal)
    grid = Grid.of_map(building, config.cell_size, config.heading_sectors)
    learning = LearningRun(
        config,
        run,
        kind="grid-q-learning",
        command=command,
        resume=resume,
        progress=progress,
        goal=goal,
    )
    if not resume:
        learning.manifest.update(
            db={"path": None},
            grid={**grid.to_json(), "states": grid.states, "pairs": grid.states * 8},
            goal={"name": goal_name, "point": list(goal)},
            heldout=learning.heldout_record(),
        )
    learning.write_manifest()
    view = GoalView(planner=learning.demonstrator.planner())  # the route's cost, for progress
    rewards = config.rewards()
    env = GridEnv(learning.map, learning.generators["noise"], grid, rewards=rewards, goal_view=view)
    representation = {**grid.to_json(), "goal": list(goal), "goal_name": goal_name}

    def held_out(noise: np.random.Generator, draws: np.random.Generator) -> Evaluation:
        eval_env = GridEnv(learning.map, noise, grid, rewards=rewards, goal_view=view)
        return evaluate(eval_env, learning.heldout, learning.qtable, draws)

    learning.use(env, policy=lambda: learning.policy(representation, db=None), evaluation=held_out)
    q_learning(learning, env, lambda state: learning.qtable.add(state, ALL_RACTIONS))
    return learning.finish()
