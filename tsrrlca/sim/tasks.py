"""The reward and the end of the paper's two tasks, defined once.

The Gymnasium environments (:mod:`tsrrlca.sim.env`) and the learners' episodes
(:class:`tsrrlca.learning.episodes.TaskWorld`, which the learners, the executor's runs and the
baselines step) both give their rewards with :meth:`Rewards.of` and end their episodes with
:func:`task_reached`:

* **navigate**: reached when the robot's centre is within ``tolerance`` (0.5 m) of the goal;
* **follow**: reached when the gap between the two discs (centre distance minus the robot's
  and the target's radii) is at most ``tolerance`` (0.5 m), once the target has come to the
  end of its path (``tsrrlca/Following-v0`` asks it only with ``wait_for_target=True``; the
  learners always do).

Rewards (the paper's, Section 7.1): +100 on the step the task is reached; otherwise -20 on a
step in which the robot hit a wall, an obstacle or the target; 0 otherwise; plus, when asked, a
reward per metre the robot came closer to the end of its task.
"""

from __future__ import annotations

from dataclasses import dataclass

from tsrrlca.sim.world import SimConfig

#: The paper's tasks.
TASKS = ("navigate", "follow")


@dataclass(frozen=True)
class Rewards:
    """The paper's rewards and the goal test's tolerance.

    Attributes:
        goal: reward on the step the task is reached.
        hit: reward on a step with a hit (when the task is not reached).
        step: reward on every other step.
        goal_tolerance: navigate: centre within this distance of the goal (m); follow: gap
            between the discs at most this (m).
        progress: reward per metre the robot comes closer to the end of its task in a step
            (negative when it falls back): navigation, along the route planned on the map (the
            planner's cost to go); following, the distance to the target. 0 is the paper's
            rewards; a positive value makes a cycle that goes nowhere worth less than a step
            towards the goal, which the far +100 alone hardly does at gamma 0.9.
    """

    goal: float = 100.0
    hit: float = -20.0
    step: float = 0.0
    goal_tolerance: float = 0.5
    progress: float = 0.0

    def of(self, reached: bool, hit: bool, gained: float = 0.0) -> float:
        """The reward of a step that brought the robot ``gained`` metres closer to the end of
        its task (negative: farther)."""
        shaping = self.progress * gained
        if reached:
            return self.goal + shaping
        return (self.hit if hit else self.step) + shaping


def task_reached(
    kind: str,
    distance: float,
    tolerance: float,
    config: SimConfig,
    target_finished: bool = True,
) -> bool:
    """Whether a task of ``kind`` is reached with the robot's centre ``distance`` metres from
    the goal's (navigate: the goal point; follow: the target's centre; module docstring).

    Raises:
        ValueError: ``kind`` is not one of :data:`TASKS`.
    """
    if kind == "navigate":
        return distance <= tolerance
    if kind == "follow":
        radii = config.robot_radius + config.target_radius
        return target_finished and distance - radii <= tolerance
    raise ValueError(f"task kind: expected one of {', '.join(TASKS)}, got {kind!r}")
