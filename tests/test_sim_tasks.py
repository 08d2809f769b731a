"""A task's reward and end, defined once (tsrrlca/sim/tasks.py): the worked values, and the
Gymnasium environments and the learners' episodes giving the same ones step by step."""

from __future__ import annotations

import numpy as np
import pytest

from tsrrlca.learning.episodes import Task, TaskWorld
from tsrrlca.relational.rstate import RActionKey
from tsrrlca.sim.env import FollowingEnv, NavigationEnv, command_to_action
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.sensors import LaserConfig, SonarConfig
from tsrrlca.sim.tasks import Rewards, task_reached
from tsrrlca.sim.world import SimConfig

NOISELESS = SimConfig(laser=LaserConfig(noise_std=0.0), sonar=SonarConfig(noise_std=0.0))
FRONT = RActionKey("front", "nil")  # 0.5 m/s for 0.5 s: 0.25 m a step
CONFIG = SimConfig()  # robot and target discs of 0.25 m


def test_navigation_is_reached_within_the_tolerance_of_the_goal() -> None:
    assert task_reached("navigate", 0.5, 0.5, CONFIG)
    assert not task_reached("navigate", 0.5001, 0.5, CONFIG)
    assert task_reached("navigate", 0.8, 1.0, CONFIG)


def test_following_is_reached_by_the_gap_once_the_target_has_finished() -> None:
    # centres 1.0 m apart: a gap of 1.0 - 0.25 - 0.25 = 0.5 m
    assert task_reached("follow", 1.0, 0.5, CONFIG, target_finished=True)
    assert not task_reached("follow", 1.0, 0.5, CONFIG, target_finished=False)
    assert not task_reached("follow", 1.01, 0.5, CONFIG, target_finished=True)
    with pytest.raises(ValueError, match="task kind"):
        task_reached("explore", 0.0, 0.5, CONFIG)


def test_the_rewards_of_a_step() -> None:
    paper = Rewards()
    assert [paper.of(True, True), paper.of(False, True), paper.of(False, False)] == [
        100.0,
        -20.0,
        0.0,
    ]
    shaped = Rewards(step=-1.0, progress=2.0)
    assert shaped.of(False, False, gained=0.25) == -0.5  # -1 + 2 * 0.25
    assert shaped.of(True, False, gained=-0.5) == 99.0


def test_navigation_env_and_task_world_give_the_same_steps(box_map) -> None:
    """The robot drives 0.25 m a step from 0.9 m short of the goal: both reach it on the
    second step (0.4 m away) with +100, and give 0 on the first (0.65 m away)."""
    start, goal = Pose(1.0, 2.0, 0.0), (1.9, 2.0)
    gym_env = NavigationEnv(box_map, config=NOISELESS)
    gym_env.reset(seed=0, options={"start": (start.x, start.y, start.theta), "goal": goal})
    world = TaskWorld(box_map, np.random.default_rng(0), sim_config=NOISELESS)
    world.reset(Task("navigate", start, goal=goal))
    action = command_to_action(0.5, 0.0, NOISELESS)
    steps = []
    for _ in range(2):
        _, reward, terminated, _, _ = gym_env.step(action)
        steps.append(((reward, terminated), world.execute(FRONT)[:2]))
    assert steps == [((0.0, False), (0.0, False)), ((100.0, True), (100.0, True))]


def test_following_env_waits_for_the_target_as_the_learners_do(box_map) -> None:
    """A slow target 1.4 m ahead: the gap is 0.9, 0.675, then 0.45 m <= 0.5 m after the
    second step, while the target is still on its way. Following-v0 ends there; with
    ``wait_for_target`` it goes on, as the learners' TaskWorld does."""
    start, path, speed = Pose(2.6, 2.0, 0.0), np.array([[4.0, 2.0], [5.5, 2.0]]), 0.05
    options = {"start": (2.6, 2.0, 0.0), "target_path": path, "target_speed": speed}
    action = command_to_action(0.5, 0.0, NOISELESS)
    at_once, waiting = (
        FollowingEnv(box_map, config=NOISELESS, wait_for_target=wait) for wait in (False, True)
    )
    world = TaskWorld(box_map, np.random.default_rng(0), sim_config=NOISELESS)
    world.reset(Task("follow", start, target_path=path, target_speed=speed))
    for env in (at_once, waiting):
        env.reset(seed=0, options=options)
    outcomes = []
    for _ in range(2):
        now = at_once.step(action)[1:3]
        later = waiting.step(action)
        outcomes.append((now, later[1:3], world.execute(FRONT)[:2]))
    assert outcomes == [
        ((0.0, False), (0.0, False), (0.0, False)),
        ((100.0, True), (0.0, False), (0.0, False)),
    ]
    assert not later[4]["target_finished"]
