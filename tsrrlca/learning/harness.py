"""The run around a tabular learner: what rQ-learning and the grid baseline share.

A learner (:mod:`tsrrlca.learning.rq_learning`, :mod:`tsrrlca.learning.rl_grid`) writes its
algorithm; a :class:`LearningRun` does the rest, the same way for both:

* **settings**: :class:`LearnerConfig`, the fields every learner has (iterations, seed, map,
  the Q-learning parameters, the rewards, the episode length, the schedule of checkpoints and
  evaluations, the held-out tasks), checked once;
* **seeding**: three generators spawned from the seed, ``tasks`` (the training tasks),
  ``policy`` (the epsilon-greedy choices and ties) and ``noise`` (the simulator's);
* **the run directory** (:class:`~tsrrlca.learning.curves.RunDir`): a new run draws and writes
  its held-out tasks and starts an empty Q-table; a resumed one reads the Q-table, the
  counters, the generators' states, the curve rows and the held-out tasks back from its last
  checkpoint, after checking that the settings are the run's;
* **the episodes** (:meth:`LearningRun.episodes`): training tasks drawn away from the held-out
  ones until the iterations are spent, a checkpoint before the first (iteration 0: the policy
  before any learning) and after the last;
* **every iteration** (:meth:`LearningRun.stepped`): the counts, a checkpoint every
  ``checkpoint_every`` iterations and the progress callback;
* **a checkpoint**: a curve row (accumulated Q, and every ``eval_every`` iterations the greedy
  success on the held-out tasks), the policy and ``checkpoint.json``, each written atomically;
* **the run's record** (:meth:`LearningRun.finish`): the manifest's result and timings.

Everything a run draws comes from its generators, so a run is deterministic given its seed; a
resumed run starts a fresh episode where the checkpoint was taken.
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from tsrrlca import PROLOG_DIR
from tsrrlca.errors import TsrrlcaError
from tsrrlca.learning import HELDOUT_SEED
from tsrrlca.learning.curves import (
    CURVE_FIELDS,
    RunDir,
    check_resumable,
    final_success,
    iterations_to,
    read_curves,
)
from tsrrlca.learning.episodes import Task, TaskWorld, draw_task
from tsrrlca.learning.evaluation import HELDOUT_RADIUS, Evaluation, HeldOutTask, heldout_tasks
from tsrrlca.learning.policy import Policy, policy_from_json
from tsrrlca.learning.qtable import QTable
from tsrrlca.sim.mapfile import load_map, resolve_map_path
from tsrrlca.sim.tasks import Rewards
from tsrrlca.traces.demonstrator import Demonstrator
from tsrrlca.traces.format import creation_info, file_sha256
from tsrrlca.traces.recording import TaskSampler

#: ``progress(iteration, total, status)``: called after every iteration.
Progress = Callable[[int, int, dict[str, Any]], None]
#: ``evaluation(noise, draws)``: the greedy policy on the held-out tasks, in an environment on
#: the generator ``noise``, drawing the actions of unknown states from ``draws``.
HeldOutEvaluation = Callable[[np.random.Generator, np.random.Generator], Evaluation]


@dataclass(frozen=True)
class LearnerConfig:
    """The settings every learner's run depends on (saved in the run's manifest)."""

    method: str = ""
    """the learner: tsrrlca, rrl or rl"""
    task: str = "navigate"
    """navigate (to a goal point) or follow (a moving target)"""
    iterations: int = 20_000
    """Q updates to make (one per control step)"""
    seed: int = 0
    """seed of the training tasks, the exploration and the simulator's noise"""
    map: str = "map1"
    """map file or bundled map name (the paper trains on Map 1)"""
    alpha: float = 0.1
    """learning rate (the paper: 0.1)"""
    gamma: float = 0.9
    """discount (the paper: 0.9)"""
    epsilon: float = 0.1
    """exploration of the epsilon-greedy choice (the paper: 0.1)"""
    q_init: float = -1.0
    """initial Q-value of every pair (the paper: -1)"""
    goal_reward: float = 100.0
    """reward on reaching the task (the paper: +100)"""
    hit_reward: float = -20.0
    """reward on a step with a hit (the paper: -20)"""
    step_reward: float = 0.0
    """reward on any other step (the paper: 0)"""
    progress_reward: float = 0.0
    """reward per metre gained towards the end of the task in a step (navigation: along the
    route on the map; following: towards the target); 0: the paper's rewards"""
    goal_tolerance: float = 0.5
    """navigate: within this distance of the goal (m); follow: gap to the target (m)"""
    episode_factor: float = 2.0
    """a learning episode lasts at most this many times the steps of going straight"""
    checkpoint_every: int = 1000
    """iterations between curve rows and checkpoints (the paper: 1,000)"""
    eval_every: int = 1000
    """iterations between greedy evaluations (a multiple of checkpoint_every)"""
    eval_tasks: int = 10
    """held-out tasks per evaluation"""
    eval_seed: int = HELDOUT_SEED
    """seed of the held-out tasks (the same for every method and seed)"""

    #: The fields in the order a run writes them (its manifest's ``config``, its policy's
    #: ``parameters``): each learner's own, as its runs have always been written.
    SAVED_ORDER: ClassVar[tuple[str, ...]] = ()
    #: Settings that runs saved before they existed were learnt with.
    EARLIER: ClassVar[dict[str, Any]] = {"progress_reward": 0.0}

    def __post_init__(self) -> None:
        check_schedule(self.iterations, self.checkpoint_every, self.eval_every, self.eval_tasks)
        for name in ("alpha", "gamma", "epsilon"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise TsrrlcaError(f"--{name}: expected a number in [0, 1], got {value}")

    def rewards(self) -> Rewards:
        """The rewards and the goal tolerance of the run's episodes."""
        return Rewards(
            self.goal_reward,
            self.hit_reward,
            self.step_reward,
            self.goal_tolerance,
            self.progress_reward,
        )

    def to_json(self) -> dict[str, Any]:
        """The settings, by name, in :attr:`SAVED_ORDER`."""
        return {name: getattr(self, name) for name in self.SAVED_ORDER}

    def saved_settings(self, saved: dict[str, Any]) -> dict[str, Any]:
        """A run's saved ``config`` with the settings it predates at the values it was
        learnt with (:attr:`EARLIER`)."""
        return {**self.EARLIER, **saved}


def check_schedule(iterations: int, checkpoint_every: int, eval_every: int, tasks: int) -> None:
    """Raise TsrrlcaError unless the counts are positive and evaluations fall on checkpoints."""
    for name, value in (
        ("iterations", iterations),
        ("checkpoint-every", checkpoint_every),
        ("eval-every", eval_every),
        ("eval-tasks", tasks),
    ):
        if value < 1:
            raise TsrrlcaError(f"--{name}: expected a positive integer, got {value}")
    if eval_every % checkpoint_every:
        raise TsrrlcaError(
            f"--eval-every {eval_every}: expected a multiple of --checkpoint-every "
            f"{checkpoint_every} (evaluations are made at checkpoints)"
        )


@dataclass
class Counters:
    """What a run has done so far."""

    iteration: int = 0
    episodes: int = 0
    reached: int = 0
    hits: int = 0
    unknown_rstates: int = 0
    guidance: int = 0
    guidance_failed: int = 0
    teacher_standstill: int = 0
    similar_offered: int = 0
    all_offered: int = 0
    wall_time: float = 0.0
    simulation_time: float = 0.0
    relational_time: float = 0.0
    evaluation_time: float = 0.0
    sessions: int = 1


@dataclass
class LearnResult:
    """The outcome of a run."""

    run: Path
    policy: Policy
    rows: list[dict[str, Any]]
    counters: Counters

    @property
    def iterations_to_90(self) -> int | None:
        return iterations_to(self.rows, 0.9)

    def to_json(self) -> dict[str, Any]:
        c = self.counters
        return {
            "run": str(self.run),
            "method": self.policy.method,
            "task": self.policy.task,
            "seed": self.policy.learned_from.get("seed"),
            "iterations": c.iteration,
            "episodes": c.episodes,
            "episodes_reached": c.reached,
            "iterations_to_90": self.iterations_to_90,
            "final_success": final_success(self.rows),
            "states": len(self.policy.qtable),
            "pairs": self.policy.qtable.pairs(),
            "unknown_rstates": c.unknown_rstates,
            "guidance": c.guidance,
            "guidance_failed": c.guidance_failed,
            "teacher_standstill": c.teacher_standstill,
            "similar_offered": c.similar_offered,
            "all_offered": c.all_offered,
            "wall_time": c.wall_time,
            "iterations_per_second": c.iteration / c.wall_time if c.wall_time else None,
        }


class LearningRun:
    """One learner's run in directory ``run``, new or resumed (module docstring).

    After construction the run has its map (:attr:`map`), generators (:attr:`generators`),
    demonstrator and task sampler, Q-table (:attr:`qtable`), held-out tasks (:attr:`heldout`),
    counters, curve rows and manifest: read back from the last checkpoint when ``resume``;
    otherwise new, the held-out tasks drawn (for the navigation goal ``goal`` if given) and
    written, and the manifest begun with ``kind``, the settings, the creation and the map, for
    the learner to go on. The learner then hands over its environment, its policy and its
    evaluation (:meth:`use`), runs its algorithm over :meth:`episodes`, calling
    :meth:`stepped` after each update, and ends with :meth:`finish`.

    Raises:
        TsrrlcaError: a new run into a directory that holds a run, resuming where there is no
            checkpoint or with other settings than the run's, an unreadable map.
    """

    def __init__(
        self,
        config: LearnerConfig,
        run: str | Path,
        *,
        kind: str,
        command: list[str] | None = None,
        resume: bool = False,
        progress: Progress | None = None,
        goal: tuple[float, float] | None = None,
    ) -> None:
        self.config = config
        self.files = RunDir(run)
        self.files.prepare(resume)
        self.map_path = resolve_map_path(config.map)
        self.map = load_map(self.map_path)
        self.goal = goal
        self.progress = progress
        tasks, policy, noise = np.random.SeedSequence(config.seed).spawn(3)
        self.generators = {
            "tasks": np.random.default_rng(tasks),  # training tasks
            "policy": np.random.default_rng(policy),  # epsilon-greedy choices and ties
            "noise": np.random.default_rng(noise),  # the simulator's (its sensors)
        }
        self.demonstrator = Demonstrator(self.map)
        self.sampler = TaskSampler(self.map, self.demonstrator.planner())
        self.counters = Counters()
        self.rows: list[dict[str, Any]] = []
        files = self.files
        if resume:
            saved = files.read_json(files.checkpoint)
            self.manifest = files.read_json(files.manifest)
            saved_config = config.saved_settings(self.manifest["config"])
            check_resumable(saved_config, config.to_json(), files.path)
            self.manifest["config"] = config.to_json()
            self.manifest.setdefault("resumed", []).append(run_creation(command))
            self.qtable = policy_from_json(saved["policy"], str(files.checkpoint)).qtable
            self.counters = saved_counters(saved["counters"])
            self.counters.sessions += 1
            for name, generator in self.generators.items():
                generator.bit_generator.state = saved["generators"][name]
            self.rows = [
                r for r in read_curves(files.curves) if r["iteration"] <= self.counters.iteration
            ]
            held = files.read_json(files.heldout)["tasks"]
            self.heldout = [HeldOutTask.from_json(t) for t in held]
        else:
            self.qtable = QTable(config.q_init)
            self.heldout = heldout_tasks(
                self.map,
                config.task,
                config.eval_tasks,
                config.eval_seed,
                goal=goal,
                demonstrator=self.demonstrator,
            )
            files.write_json(files.heldout, {"tasks": [h.to_json() for h in self.heldout]})
            self.manifest = {
                "kind": kind,
                "config": config.to_json(),
                "created": run_creation(command),
                "map": {
                    "name": self.map.name,
                    "file": str(self.map_path),
                    "sha256": file_sha256(self.map_path),
                },
            }
        self._env: TaskWorld | None = None
        self._policy: Callable[[], Policy] | None = None
        self._evaluation: HeldOutEvaluation | None = None
        self._counted: tuple[str, ...] = ()

    def heldout_record(self) -> dict[str, Any]:
        """The manifest's ``heldout``: the seed, the number and the file of the tasks."""
        return {
            "seed": self.config.eval_seed,
            "tasks": len(self.heldout),
            "file": self.files.heldout.name,
        }

    def write_manifest(self) -> None:
        self.files.write_json(self.files.manifest, self.manifest)

    def policy(self, representation: dict[str, Any], **source: Any) -> Policy:
        """The current greedy policy of the Q-table, learnt from ``source`` (the policy's
        ``learned_from`` begins with it; the map, seed, counts and revision follow) with the
        run's settings as its ``parameters``."""
        config, counters = self.config, self.counters
        learned_from = {
            **source,
            "map": self.map.name,
            "map_sha256": self.manifest["map"]["sha256"],
            "seed": config.seed,
            "iterations": counters.iteration,
            "episodes": counters.episodes,
            "git_revision": self.manifest["created"].get("git_revision"),
        }
        parameters = {
            k: v for k, v in config.to_json().items() if k not in ("method", "task", "seed")
        }
        return Policy(
            config.method, config.task, self.qtable, learned_from, parameters, representation
        )

    def use(
        self,
        env: TaskWorld,
        *,
        policy: Callable[[], Policy],
        evaluation: HeldOutEvaluation,
        counted: tuple[str, ...] = (),
    ) -> None:
        """What the checkpoints take from the learner: the training environment (its time in
        the simulator and in perception), the current policy, the held-out evaluation, and
        the :class:`Counters` fields the curve rows carry (``counted``)."""
        self._env, self._policy, self._evaluation, self._counted = env, policy, evaluation, counted

    def episodes(self) -> Iterator[Task]:
        """The training tasks, each counted as an episode, until the iterations are spent;
        a checkpoint before the first (a new run) and after the last (unless one was just
        taken)."""
        counters, rows = self.counters, self.rows
        self._base = (counters.wall_time, counters.simulation_time, counters.relational_time)
        self._started = time.perf_counter()
        if not rows:  # iteration 0: the policy before any learning (TS-RRLCA: the DB's)
            self.checkpoint()
        while counters.iteration < self.config.iterations:
            task = draw_training_task(
                self.sampler, self.config.task, self.generators["tasks"], self.heldout, self.goal
            )
            counters.episodes += 1
            yield task
        if not rows or rows[-1]["iteration"] != counters.iteration:
            self.checkpoint()

    def stepped(self, reached: bool, hit: bool) -> bool:
        """Count an iteration (one Q update) whose step ``reached`` the task or ``hit``;
        checkpoint when due; report progress. True when the episode ends: the task is
        reached or the iterations are spent."""
        counters, config = self.counters, self.config
        counters.iteration += 1
        counters.hits += int(hit)
        counters.reached += int(reached)
        if counters.iteration % config.checkpoint_every == 0:
            self.checkpoint()
        if self.progress is not None:
            status = {
                "episodes": counters.episodes,
                "reached": counters.reached,
                "guidance": counters.guidance,
                "success": final_success(self.rows),
            }
            self.progress(counters.iteration, config.iterations, status)
        return reached or counters.iteration >= config.iterations

    def checkpoint(self) -> None:
        """A curve row (with an evaluation when due); policy and checkpoint, atomically."""
        env, make_policy, evaluation = self._env, self._policy, self._evaluation
        assert env is not None and make_policy is not None and evaluation is not None, "use()"
        counters, config, qtable = self.counters, self.config, self.qtable
        base_wall, base_sim, base_rel = self._base
        counters.simulation_time = base_sim + env.simulation_time
        counters.relational_time = base_rel + env.relational_time
        row: dict[str, Any] = dict.fromkeys(CURVE_FIELDS)
        row.update(
            {
                "iteration": counters.iteration,
                "episodes": counters.episodes,
                "accumulated_q": qtable.accumulated(),
                "mean_q": qtable.accumulated() / max(qtable.pairs(), 1),
                "pairs": qtable.pairs(),
                "states": len(qtable),
                **{name: getattr(counters, name) for name in self._counted},
            }
        )
        if counters.iteration % config.eval_every == 0 or counters.iteration >= config.iterations:
            t0 = time.perf_counter()
            noise, draws = np.random.default_rng(config.eval_seed).spawn(2)
            row.update(evaluation(noise, draws).curve_values())
            counters.evaluation_time += time.perf_counter() - t0
        counters.wall_time = base_wall + time.perf_counter() - self._started
        row["wall_time"] = counters.wall_time
        self.rows.append(row)
        generators = {name: g.bit_generator.state for name, g in self.generators.items()}
        state = {"counters": asdict(counters), "generators": generators}
        self.files.save(self.rows, make_policy(), state)

    def finish(self) -> LearnResult:
        """The run's record: the manifest's end, result and timings, written; the result."""
        assert self._policy is not None, "use()"
        result = LearnResult(self.files.path, self._policy(), self.rows, self.counters)
        self.manifest["finished"] = creation_info()["utc"]
        self.manifest["result"] = result.to_json()
        self.manifest["timings"] = timings(self.counters)
        self.write_manifest()
        return result


def saved_counters(data: dict[str, Any]) -> Counters:
    """The counters of a checkpoint (fields this version does not have are dropped: earlier
    checkpoints carried an always empty ``extra``)."""
    return Counters(**{k: v for k, v in data.items() if k in Counters.__dataclass_fields__})


def draw_training_task(
    sampler: TaskSampler,
    kind: str,
    rng: np.random.Generator,
    heldout: list[HeldOutTask],
    goal: tuple[float, float] | None = None,
    attempts: int = 100,
) -> Task:
    """A training task that is not near any held-out task (:data:`HELDOUT_RADIUS`)."""
    for _ in range(attempts):
        task = draw_task(sampler, kind, rng, goal=goal)
        if not any(task.near(h.task, HELDOUT_RADIUS) for h in heldout):
            return task
    raise TsrrlcaError(f"no {kind} training task away from the held-out tasks in {attempts} draws")


def timings(counters: Counters) -> dict[str, float | None]:
    """Where the run's time went (s), and iterations per second."""
    learning = (
        counters.wall_time
        - counters.simulation_time
        - counters.relational_time
        - counters.evaluation_time
    )
    return {
        "wall": counters.wall_time,
        "simulation": counters.simulation_time,
        "perception_and_prolog": counters.relational_time,
        "evaluation": counters.evaluation_time,
        "learning_and_bookkeeping": learning,
        "iterations_per_second": (
            counters.iteration / (counters.wall_time - counters.evaluation_time)
            if counters.wall_time > counters.evaluation_time
            else None
        ),
    }


def source_digest() -> str:
    """SHA-256 over the package's Python and Prolog sources (paths and contents): tells
    whether two runs ran the same code even when the checkout had uncommitted changes. The
    paths are named as in the checkout (``tsrrlca/...``, ``prolog/...``), installed or not."""
    from tsrrlca import PACKAGE_DIR

    digest = hashlib.sha256()
    sources = sorted(PACKAGE_DIR.rglob("*.py"))
    files = [(f"tsrrlca/{p.relative_to(PACKAGE_DIR)}", p) for p in sources]
    files += [(f"prolog/{p.name}", p) for p in sorted(PROLOG_DIR.glob("*.pl"))]
    for name, path in files:
        digest.update(name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def run_creation(command: list[str] | None) -> dict[str, Any]:
    """The manifest's ``created``: time, version, git revision, command, source digest."""
    return {**creation_info(command), "source_sha256": source_digest()}
