"""Greedy success of a learned policy on held-out tasks.

The held-out tasks (:func:`heldout_tasks`) are fixed: drawn with the recorder's
:class:`~tsrrlca.traces.recording.TaskSampler` from their own seed (the same for every method
and every learning seed, so all curves are measured on the same tasks), and kept only when the
demonstrator (nominal style, no wobble or pauses) completes them without a hit. Each task's step
limit is twice the demonstrator's steps. Learners do not train on them: a training draw whose
start and end both lie within :data:`HELDOUT_RADIUS` of a held-out task's is drawn again.

:func:`evaluate` runs the greedy policy on every task: in a state the Q-table holds, the action
:meth:`QTable.best` chooses (ties to the action offered first: the most demonstrated); in a
state it does not hold, the policy knows nothing and one of the 8 r-actions is drawn uniformly
(such steps are counted). An ``unknown`` handler may answer there instead (the most similar
known r-state, or the automatic teacher: :mod:`tsrrlca.learning.evaluate_commands`); the steps
it answers are counted apart. A task succeeds when it is reached within its step limit; hits are
counted but do not fail a task. The sensor noise of an evaluation comes from a generator made
afresh from the evaluation seed, so every checkpoint sees the same noise.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from tsrrlca.errors import TsrrlcaError
from tsrrlca.learning import HELDOUT_SEED
from tsrrlca.learning.actions import ALL_RACTIONS
from tsrrlca.learning.episodes import TASKS, Task
from tsrrlca.learning.qtable import QTable
from tsrrlca.relational.rstate import RActionKey
from tsrrlca.seeding import generator_pair
from tsrrlca.sim.maps import Map
from tsrrlca.sim.world import SimConfig, World
from tsrrlca.traces.demonstrator import Demonstrator, HumanStyle, PlanningError
from tsrrlca.traces.recording import TaskSampler

if TYPE_CHECKING:
    from tsrrlca.learning.episodes import RelationalEnv
    from tsrrlca.relational.prolog import PrologBridge

#: A training task this close (m) to a held-out one at both ends is not used for training.
HELDOUT_RADIUS = 1.0
#: The spawn key of the held-out tasks' generators (apart from every learning stream).
HELDOUT_STREAM = 7
#: A held-out task's step limit is this many times the demonstrator's steps.
STEP_LIMIT_FACTOR = 2.0


@dataclass(frozen=True)
class HeldOutTask:
    """A task, the demonstrator's steps on it and the step limit of an evaluation."""

    task: Task
    demonstrator_steps: int
    step_limit: int

    def to_json(self) -> dict[str, Any]:
        return {
            "task": self.task.to_json(),
            "demonstrator_steps": self.demonstrator_steps,
            "step_limit": self.step_limit,
        }

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> HeldOutTask:
        return cls(
            Task.from_json(data["task"]), int(data["demonstrator_steps"]), int(data["step_limit"])
        )


def heldout_generators(seed: int, kind: str) -> tuple[np.random.Generator, np.random.Generator]:
    """The generators of the held-out tasks of ``kind``: tasks, and the demonstrator's noise."""
    return generator_pair(seed, (HELDOUT_STREAM, TASKS.index(kind)))


def heldout_tasks(
    map: Map,
    kind: str,
    count: int,
    seed: int = HELDOUT_SEED,
    *,
    goal: tuple[float, float] | None = None,
    sim_config: SimConfig | None = None,
    demonstrator: Demonstrator | None = None,
    attempts: int = 200,
) -> list[HeldOutTask]:
    """``count`` tasks of ``kind`` that the demonstrator completes without a hit, with their
    step limits; ``goal`` fixes the navigation goal (the grid baseline's single destination).
    Pass ``demonstrator`` to reuse its planners.

    Raises:
        TsrrlcaError: fewer than ``count`` such tasks in ``attempts`` draws.
    """
    if count < 1:
        raise TsrrlcaError(f"--eval-tasks: expected at least 1, got {count}")
    config = sim_config or SimConfig()
    demonstrator = demonstrator or Demonstrator(map, sim_config=config)
    sampler = TaskSampler(map, demonstrator.planner())
    rng, noise = heldout_generators(seed, kind)
    style = HumanStyle.nominal()
    found: list[HeldOutTask] = []
    for _ in range(attempts):
        if len(found) == count:
            break
        world = World(map, rng=noise, config=config)
        try:
            if kind == "navigate":
                nav = sampler.navigation(rng, goal=goal)
                task = Task("navigate", nav.start, goal=(float(nav.goal[0]), float(nav.goal[1])))
                demo = demonstrator.navigate(world, nav.start, nav.goal, style, noise)
            else:
                fol = sampler.following(rng)
                task = Task(
                    "follow", fol.start, target_path=fol.target_path, target_speed=fol.target_speed
                )
                demo = demonstrator.follow(
                    world, fol.start, fol.trail, fol.target_path, fol.target_speed, style, noise
                )
        except PlanningError:
            continue
        if not demo.succeeded:
            continue
        steps = int(demo.outcome["frames"])
        found.append(HeldOutTask(task, steps, int(np.ceil(STEP_LIMIT_FACTOR * steps))))
    if len(found) < count:
        raise TsrrlcaError(
            f"map {map.name!r}: only {len(found)} of {count} held-out {kind} tasks found that "
            f"the demonstrator completes, in {attempts} draws"
        )
    return found


class EpisodeEnv(Protocol):
    """What :func:`evaluate` drives: reset to a task, then discrete steps."""

    def reset(self, task: Task) -> Hashable: ...

    def step(self, action: RActionKey) -> tuple[Hashable, float, bool, bool]: ...


@dataclass
class TaskResult:
    """One held-out task under the greedy policy."""

    reached: bool
    steps: int
    hits: int
    unknown_steps: int
    reward: float
    answered_steps: int = 0
    """Unknown steps the ``unknown`` handler answered (the others drew at random)."""


@dataclass
class Evaluation:
    """The greedy policy on the held-out tasks."""

    tasks: list[TaskResult] = field(default_factory=list)

    @property
    def success(self) -> float:
        """The fraction of tasks reached within their step limit."""
        return sum(t.reached for t in self.tasks) / len(self.tasks) if self.tasks else 0.0

    @property
    def steps(self) -> int:
        return sum(t.steps for t in self.tasks)

    @property
    def hits(self) -> float:
        """Mean hits per task."""
        return sum(t.hits for t in self.tasks) / len(self.tasks) if self.tasks else 0.0

    @property
    def unknown_fraction(self) -> float:
        """The fraction of steps taken in states the policy does not hold."""
        steps = self.steps
        return sum(t.unknown_steps for t in self.tasks) / steps if steps else 0.0

    @property
    def answered_fraction(self) -> float:
        """The fraction of steps in unknown states that the ``unknown`` handler answered."""
        steps = self.steps
        return sum(t.answered_steps for t in self.tasks) / steps if steps else 0.0

    def curve_values(self) -> dict[str, Any]:
        """The evaluation's columns of a ``curves.csv`` row."""
        return {
            "success": self.success,
            "hits_per_task": self.hits,
            "unknown_fraction": self.unknown_fraction,
            "eval_steps": self.steps,
        }

    def to_json(self) -> dict[str, Any]:
        return {
            "success": self.success,
            "hits_per_task": self.hits,
            "steps": self.steps,
            "unknown_fraction": self.unknown_fraction,
            "answered_fraction": self.answered_fraction,
            "reached": [t.reached for t in self.tasks],
        }


#: Answers for a state the Q-table does not hold: ``handler(state)`` gives an action, or None
#: to draw one at random.
UnknownHandler = Callable[[Hashable], RActionKey | None]


def greedy_action(
    qtable: QTable, state: Hashable, rng: np.random.Generator, min_updates: int = 0
) -> tuple[RActionKey, bool]:
    """The greedy policy's action in ``state`` (bootstrapped on the demonstrated r-action
    below ``min_updates``, :meth:`QTable.best`) and whether the table holds the state (if not,
    one of the 8 r-actions uniformly at random from ``rng``)."""
    if state in qtable:
        return qtable.best(state, min_updates)[0], True
    return ALL_RACTIONS[int(rng.integers(len(ALL_RACTIONS)))], False


def evaluate(
    env: EpisodeEnv,
    tasks: list[HeldOutTask],
    qtable: QTable,
    rng: np.random.Generator,
    *,
    on_task: Callable[[int, TaskResult], None] | None = None,
    unknown: UnknownHandler | None = None,
    min_updates: int = 0,
) -> Evaluation:
    """Run the greedy policy of ``qtable`` on every held-out task in ``env``; in a state it
    does not hold, ``unknown(state)`` answers if given, else (or when it answers None) an
    action is drawn from ``rng``; ``on_task(i, result)`` after each task. ``min_updates``
    bootstraps the greedy choice on the demonstrated r-action (:meth:`QTable.best`)."""
    evaluation = Evaluation()
    for i, heldout in enumerate(tasks):
        state = env.reset(heldout.task)
        result = TaskResult(reached=False, steps=0, hits=0, unknown_steps=0, reward=0.0)
        for _ in range(heldout.step_limit):
            answer = None if unknown is None or state in qtable else unknown(state)
            if answer is not None:
                action, known = answer, False
                result.answered_steps += 1
            else:
                action, known = greedy_action(qtable, state, rng, min_updates)
            state, reward, reached, hit = env.step(action)
            result.steps += 1
            result.hits += int(hit)
            result.unknown_steps += int(not known)
            result.reward += reward
            if reached:
                result.reached = True
                break
        evaluation.tasks.append(result)
        if on_task is not None:
            on_task(i, result)
    return evaluation


def similar_handler(
    env: RelationalEnv,
    qtable: QTable,
    prolog: PrologBridge,
    min_shared: int = 1,
    *,
    min_updates: int = 0,
) -> UnknownHandler:
    """An ``unknown`` answer for :func:`evaluate`: the best action of the most similar r-state
    of the open trace DB (``prolog/similar.pl``: same place, goal position and goal reached,
    most shared landmark descriptions, at least ``min_shared``) to ``env``'s current r-state,
    when the Q-table holds it; None (a random draw) otherwise."""
    from tsrrlca.relational.similar import most_similar

    def answer(_state: Hashable) -> RActionKey | None:
        found = most_similar(env.rstate, min_shared=min_shared, prolog=prolog)
        if found is None or found.key not in qtable:
            return None
        return qtable.best(found.key, min_updates)[0]

    return answer
