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

Parameters, rewards (+100 within 0.5 m of the goal, -20 on a hit, 0 otherwise), checkpoints,
curves and held-out evaluation (other start poses for the same goal) are those of
:mod:`tsrrlca.learning.rq_learning`. The Q-table holds a state once it has been visited
(its 8 actions at -1), as RRL's does.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from tsrrlca.errors import TsrrlcaError
from tsrrlca.learning.actions import ALL_RACTIONS
from tsrrlca.learning.curves import CURVE_FIELDS, RunDir, check_resumable, read_curves
from tsrrlca.learning.episodes import Rewards, TaskWorld, rewards_of, step_limit
from tsrrlca.learning.evaluation import HELDOUT_SEED, HeldOutTask, evaluate, heldout_tasks
from tsrrlca.learning.policy import Policy, policy_from_json
from tsrrlca.learning.qtable import QTable
from tsrrlca.learning.rq_learning import (
    Counters,
    LearnResult,
    Progress,
    check_schedule,
    draw_training_task,
    generator_states,
    progress_status,
    restore_generators,
    run_creation,
    saved_counters,
    timings,
)
from tsrrlca.relational.rstate import RActionKey
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.mapfile import load_map, resolve_map_path
from tsrrlca.sim.maps import Map
from tsrrlca.traces.demonstrator import Demonstrator
from tsrrlca.traces.format import creation_info, file_sha256
from tsrrlca.traces.recording import TaskSampler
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


@dataclass(frozen=True)
class RLConfig:
    """Everything a grid Q-learning run depends on (saved in the run's manifest)."""

    iterations: int = 100_000
    """Q updates to make (one per control step)"""
    seed: int = 0
    """seed of the start poses, the exploration and the simulator's noise"""
    map: str = "map1"
    """map file or bundled map name"""
    goal: str | None = None
    """the single destination: a goal name of the map or "x,y"; default its first by name"""
    cell_size: float = 0.25
    """cell side (m; the paper: 25 cm)"""
    heading_sectors: int = 8
    """heading sectors per cell (1: cells only, the paper's 2,160 states)"""
    alpha: float = 0.1
    """learning rate (the paper: 0.1)"""
    gamma: float = 0.9
    """discount (the paper: 0.9)"""
    epsilon: float = 0.1
    """exploration (the paper: 0.1)"""
    q_init: float = -1.0
    """initial Q-value (the paper: -1)"""
    goal_reward: float = 100.0
    """reward within goal_tolerance of the goal (the paper: +100)"""
    hit_reward: float = -20.0
    """reward on a step with a hit (the paper: -20)"""
    step_reward: float = 0.0
    """reward on any other step"""
    progress_reward: float = 0.0
    """reward per metre of route gained towards the destination in a step (0: the paper's)"""
    goal_tolerance: float = 0.5
    """the goal is reached within this distance (m)"""
    episode_factor: float = 2.0
    """an episode lasts at most this many times the steps of going straight"""
    checkpoint_every: int = 1000
    """iterations between curve rows and checkpoints"""
    eval_every: int = 1000
    """iterations between greedy evaluations (a multiple of checkpoint_every)"""
    eval_tasks: int = 10
    """held-out start poses per evaluation"""
    eval_seed: int = HELDOUT_SEED
    """seed of the held-out start poses"""
    method: str = "rl"
    """always rl"""
    task: str = "navigate"
    """always navigate: the paper's RL policy goes to a single destination"""

    def __post_init__(self) -> None:
        if self.method != "rl":
            raise TsrrlcaError(f"RLConfig.method: expected rl, got {self.method!r}")
        if self.task != "navigate":
            raise TsrrlcaError(
                "--task: the RL baseline learns navigation to one destination (the paper "
                f"compares following with RRL only), got {self.task!r}"
            )
        check_schedule(self.iterations, self.checkpoint_every, self.eval_every, self.eval_tasks)

    def rewards(self) -> Rewards:
        return rewards_of(self)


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
    files = RunDir(run)
    files.prepare(resume)
    map_path = resolve_map_path(config.map)
    building = load_map(map_path)
    goal_name, goal = destination(building, config.goal)
    grid = Grid.of_map(building, config.cell_size, config.heading_sectors)

    # ------------------------------------------------------------------ seeding
    task_seq, policy_seq, noise_seq = np.random.SeedSequence(config.seed).spawn(3)
    generators = {
        "tasks": np.random.default_rng(task_seq),  # start poses
        "policy": np.random.default_rng(policy_seq),  # epsilon-greedy choices and ties
        "noise": np.random.default_rng(noise_seq),  # the world's generator (no sensors read)
    }

    # ------------------------------------------------------------------ set-up
    demonstrator = Demonstrator(building)
    sampler = TaskSampler(building, demonstrator.planner())
    counters = Counters()
    if resume:
        saved = files.read_json(files.checkpoint)
        manifest = files.read_json(files.manifest)
        check_resumable({"progress_reward": 0.0, **manifest["config"]}, asdict(config), files.path)
        manifest["config"] = asdict(config)
        manifest.setdefault("resumed", []).append(run_creation(command))
        qtable = policy_from_json(saved["policy"], str(files.checkpoint)).qtable
        counters = saved_counters(saved["counters"])
        counters.sessions += 1
        restore_generators(generators, saved["generators"])
        rows = [r for r in read_curves(files.curves) if r["iteration"] <= counters.iteration]
        heldout = [HeldOutTask.from_json(t) for t in files.read_json(files.heldout)["tasks"]]
    else:
        qtable = QTable(config.q_init)
        rows = []
        heldout = heldout_tasks(
            building,
            "navigate",
            config.eval_tasks,
            config.eval_seed,
            goal=goal,
            demonstrator=demonstrator,
        )
        files.write_json(files.heldout, {"tasks": [h.to_json() for h in heldout]})
        manifest = {
            "kind": "grid-q-learning",
            "config": asdict(config),
            "created": run_creation(command),
            "map": {"name": building.name, "file": str(map_path), "sha256": file_sha256(map_path)},
            "db": {"path": None},
            "grid": {**grid.to_json(), "states": grid.states, "pairs": grid.states * 8},
            "goal": {"name": goal_name, "point": list(goal)},
            "heldout": {
                "seed": config.eval_seed,
                "tasks": len(heldout),
                "file": files.heldout.name,
            },
        }
    files.write_json(files.manifest, manifest)
    view = GoalView(planner=demonstrator.planner())  # the route's cost, for the progress reward
    env = GridEnv(building, generators["noise"], grid, rewards=config.rewards(), goal_view=view)
    representation = {**grid.to_json(), "goal": list(goal), "goal_name": goal_name}

    def make_policy() -> Policy:
        learned_from = {
            "db": None,
            "map": building.name,
            "map_sha256": manifest["map"]["sha256"],
            "seed": config.seed,
            "iterations": counters.iteration,
            "episodes": counters.episodes,
            "git_revision": manifest["created"].get("git_revision"),
        }
        parameters = {
            k: v for k, v in asdict(config).items() if k not in ("method", "task", "seed")
        }
        return Policy("rl", "navigate", qtable, learned_from, parameters, representation)

    def checkpoint(started: float) -> None:
        counters.simulation_time = base_sim + env.simulation_time
        row: dict[str, Any] = dict.fromkeys(CURVE_FIELDS)
        row.update(
            {
                "iteration": counters.iteration,
                "episodes": counters.episodes,
                "accumulated_q": qtable.accumulated(),
                "mean_q": qtable.accumulated() / max(qtable.pairs(), 1),
                "pairs": qtable.pairs(),
                "states": len(qtable),
            }
        )
        if counters.iteration % config.eval_every == 0 or counters.iteration >= config.iterations:
            t0 = time.perf_counter()
            noise, draws = np.random.default_rng(config.eval_seed).spawn(2)
            result = evaluate(
                GridEnv(building, noise, grid, rewards=config.rewards(), goal_view=view),
                heldout,
                qtable,
                draws,
            )
            counters.evaluation_time += time.perf_counter() - t0
            row.update(result.curve_values())
        counters.wall_time = base_wall + time.perf_counter() - started
        row["wall_time"] = counters.wall_time
        rows.append(row)
        policy = make_policy()
        files.save(
            rows,
            policy,
            {"counters": asdict(counters), "generators": generator_states(generators)},
        )

    # ------------------------------------------------------------------ Q-learning
    base_wall, base_sim = counters.wall_time, counters.simulation_time
    started = time.perf_counter()
    if not rows:  # iteration 0: the policy before any learning (TS-RRLCA: the DB's)
        checkpoint(started)
    while counters.iteration < config.iterations:
        task = draw_training_task(sampler, "navigate", generators["tasks"], heldout, goal=goal)
        counters.episodes += 1
        state = env.reset(task)
        qtable.add(state, ALL_RACTIONS)
        for _ in range(step_limit(task, config.episode_factor)):
            action = qtable.epsilon_greedy(state, config.epsilon, generators["policy"])
            next_state, reward, reached, hit = env.step(action)
            if reached:
                target = reward
            else:
                qtable.add(next_state, ALL_RACTIONS)
                target = reward + config.gamma * qtable.max_value(next_state)
            qtable.update(state, action, target, config.alpha)
            counters.iteration += 1
            counters.hits += int(hit)
            counters.reached += int(reached)
            if counters.iteration % config.checkpoint_every == 0:
                checkpoint(started)
            if progress is not None:
                progress(counters.iteration, config.iterations, progress_status(counters, rows))
            if reached or counters.iteration >= config.iterations:
                break
            state = next_state
    if not rows or rows[-1]["iteration"] != counters.iteration:
        checkpoint(started)

    # ------------------------------------------------------------------ the run's record
    policy = make_policy()
    result = LearnResult(files.path, policy, rows, counters)
    manifest["finished"] = creation_info()["utc"]
    manifest["result"] = result.to_json()
    manifest["timings"] = timings(counters)
    files.write_json(files.manifest, manifest)
    return result
