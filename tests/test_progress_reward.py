"""The progress reward (Rewards.progress): metres gained towards the end of the task, worked out
by hand in the box room, and zero for the paper's rewards."""

from __future__ import annotations

import numpy as np
import pytest

from tsrrlca.learning.episodes import Rewards, Task, TaskWorld
from tsrrlca.relational.rstate import RActionKey
from tsrrlca.sim.geometry import Pose
from tsrrlca.traces.demonstrator import Demonstrator
from tsrrlca.traces.route import GoalView

FRONT, LEFT = RActionKey("front", "nil"), RActionKey("nil", "left")


def world(box_map, progress: float) -> TaskWorld:
    view = GoalView(planner=Demonstrator(box_map).planner())
    rewards = Rewards(progress=progress, step=-1.0)
    return TaskWorld(box_map, np.random.default_rng(0), rewards=rewards, goal_view=view)


def test_a_step_straight_at_the_goal_earns_its_metres(box_map) -> None:
    env = world(box_map, progress=4.0)
    # facing the goal along the room's middle: the route is the straight line
    env.reset(Task("navigate", Pose(1.0, 2.0, 0.0), goal=(5.0, 2.0)))
    before = env.to_go()
    reward, reached, hit = env.execute(FRONT)
    gained = before - env.to_go()
    assert not reached and not hit
    assert gained == pytest.approx(0.25, abs=0.06)  # one 0.25 m front step, on 5 cm cells
    assert reward == pytest.approx(-1.0 + 4.0 * gained)
    # turning on the spot gains nothing: only the step cost
    reward, _, _ = env.execute(LEFT)
    assert reward == pytest.approx(-1.0, abs=1e-6)


def test_the_papers_rewards_have_no_progress_term(box_map) -> None:
    env = world(box_map, progress=0.0)
    env.reset(Task("navigate", Pose(1.0, 2.0, 0.0), goal=(5.0, 2.0)))
    assert env.execute(FRONT)[0] == -1.0



def test_following_gains_what_the_distance_to_the_target_shrinks(box_map) -> None:
    env = world(box_map, progress=4.0)
    path = np.array([[3.0, 2.0], [3.1, 2.0]])
    env.reset(Task("follow", Pose(1.0, 2.0, 0.0), target_path=path, target_speed=0.05))
    assert env.to_go() == pytest.approx(2.0, abs=1e-6)  # centre to centre
