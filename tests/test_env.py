"""The Gymnasium environments: API conformance, rewards, options, seeding."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pytest import approx

from tsrrlca.sim.env import (
    FOLLOWING_ID,
    MAX_EPISODE_STEPS,
    NAVIGATION_ID,
    FollowingEnv,
    NavigationEnv,
    action_to_command,
    command_to_action,
    register_envs,
)
from tsrrlca.sim.geometry import Pose, segment_clearance
from tsrrlca.sim.sensors import LaserConfig, SonarConfig
from tsrrlca.sim.world import SimConfig

NOISELESS = SimConfig(laser=LaserConfig(noise_std=0.0), sonar=SonarConfig(noise_std=0.0))
FORWARD = command_to_action(0.5, 0.0, SimConfig())  # 0.25 m a step
BEAMS, SONARS = 181, 4


# ------------------------------------------------------------------------------------- API
@pytest.mark.parametrize("env_id", [NAVIGATION_ID, FOLLOWING_ID])
def test_check_env_passes_with_warnings_as_errors(box_map, env_id):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make(env_id, map=box_map)
        check_env(env.unwrapped)


def test_ids_are_registered_once_with_the_time_limit():
    register_envs()
    register_envs()
    for env_id in (NAVIGATION_ID, FOLLOWING_ID):
        assert gym.spec(env_id).max_episode_steps == MAX_EPISODE_STEPS


def test_make_with_a_map_object_and_the_time_limit(box_map):
    env = gym.make(NAVIGATION_ID, map=box_map)
    obs, _ = env.reset(seed=1)
    assert obs.shape == (BEAMS + SONARS + 2,) and obs.dtype == np.float32
    assert env.observation_space.contains(obs)
    truncated = False
    for _ in range(MAX_EPISODE_STEPS):
        _, _, terminated, truncated, _ = env.step(np.zeros(2, dtype=np.float32))
        assert not terminated
    assert truncated


def test_action_scaling_onto_the_limits():
    config = SimConfig()
    # The paper's go-front-turn-left: 0.5 m/s and 90 deg; the limits are 0.7 m/s and 150 deg.
    action = command_to_action(0.5, math.pi / 2, config)
    assert action.tolist() == approx([0.5 / 0.7, 90.0 / 150.0])
    assert action_to_command(action, config) == approx((0.5, math.pi / 2))
    assert action_to_command(np.array([3.0, -3.0]), config) == approx((0.7, -math.radians(150)))


# ------------------------------------------------------------------------------------- navigation
def test_observation_layout(box_map):
    env = NavigationEnv(box_map, config=NOISELESS)
    obs, info = env.reset(seed=0, options={"start": (2.0, 1.0, 0.0), "goal": (2.0, 3.0)})
    assert obs[[0, 90, BEAMS - 1]] == approx([1.0, 4.0, 3.0])  # right, ahead, left walls
    # The +170 deg sonar at (2, 1): nearest along its ray at 177.5 deg, to x = 0 2 m behind.
    assert obs[BEAMS + 3] == approx(2.0 / math.cos(math.radians(2.5)), rel=1e-6)
    assert obs[-2] == approx(2.0)  # the goal is 2 m away ...
    assert obs[-1] == approx(math.pi / 2)  # ... on the left
    assert info["goal_distance"] == approx(2.0)
    assert info["pose"] == approx((2.0, 1.0, 0.0))


def test_reaching_the_goal_gives_100_and_terminates(box_map):
    env = NavigationEnv(box_map)
    env.reset(seed=0, options={"start": (3.0, 2.0, 0.0), "goal": (3.6, 2.0)})
    _, reward, terminated, truncated, info = env.step(FORWARD)  # 0.6 m -> 0.35 m to the goal
    assert (reward, terminated, truncated) == (100.0, True, False)
    assert info["is_success"]
    assert info["goal_distance"] == approx(0.35)


def test_a_hit_gives_minus_20_and_the_episode_goes_on(box_map):
    env = NavigationEnv(box_map)
    env.reset(seed=0, options={"start": (5.6, 2.0, 0.0), "goal": (1.0, 2.0)})
    _, reward, terminated, _, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert (reward, terminated) == (-20.0, False)
    assert info["hit"] and info["contacts"] == ("wall",)
    _, reward, _, _, info = env.step(-FORWARD)  # backing away is not a hit
    assert (reward, info["hit"]) == (0.0, False)


def test_terminate_on_hit_option(box_map):
    env = NavigationEnv(box_map, terminate_on_hit=True)
    env.reset(seed=0, options={"start": (5.6, 2.0, 0.0), "goal": (1.0, 2.0)})
    assert env.step(np.array([1.0, 0.0], dtype=np.float32))[2]


def test_nothing_happening_gives_0(box_map):
    env = NavigationEnv(box_map)
    env.reset(seed=0, options={"start": (1.0, 2.0, 0.0), "goal": (5.0, 2.0)})
    _, reward, terminated, _, info = env.step(FORWARD)
    assert (reward, terminated) == (0.0, False)
    assert info["odometry"] == approx((0.5, 0.0))
    assert info["goal_distance"] == approx(3.75)


def test_named_starts_and_goals(box_map):
    env = NavigationEnv(box_map)
    _, info = env.reset(seed=0, options={"start": "home", "goal": "far corner"})
    assert info["pose"] == approx((1.0, 1.0, 0.0))
    assert info["goal"] == (5.0, 3.0)
    with pytest.raises(ValueError, match="no start 'nowhere'"):
        env.reset(options={"start": "nowhere"})
    with pytest.raises(ValueError, match="unknown key"):
        env.reset(options={"begin": "home"})
    with pytest.raises(ValueError, match="outside map"):
        env.reset(options={"goal": (7.0, 1.0)})
    with pytest.raises(ValueError, match=r"options\['start'\]: expected \(x, y, theta\)"):
        env.reset(options={"start": (1.0, 1.0)})


def test_drawn_starts_and_goals_are_free_and_within_the_task_length(box_map):
    env = NavigationEnv(box_map)
    starts = set()
    for seed in range(20):
        _, info = env.reset(seed=seed)
        x, y, _ = info["pose"]
        gx, gy = info["goal"]
        assert box_map.is_free(x, y, 0.35) and box_map.is_free(gx, gy, 0.35)
        assert 2.0 <= abs(gx - x) + abs(gy - y) <= 18.0
        starts.add((x, y))
    assert len(starts) == 20


def rollout(env, seed, steps=25):
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    out = [obs]
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        out.append((obs, reward, terminated, info["pose"]))
        if terminated or truncated:
            break
    return out


@pytest.mark.parametrize("env_id", [NAVIGATION_ID, FOLLOWING_ID])
def test_two_envs_with_the_same_seed_roll_out_identically(box_map, env_id):
    first = rollout(gym.make(env_id, map=box_map), seed=11)
    second = rollout(gym.make(env_id, map=box_map), seed=11)
    assert np.array_equal(first[0], second[0])
    for (o1, r1, t1, p1), (o2, r2, t2, p2) in zip(first[1:], second[1:], strict=True):
        assert np.array_equal(o1, o2) and (r1, t1, p1) == (r2, t2, p2)
    other = rollout(gym.make(env_id, map=box_map), seed=12)
    assert not np.array_equal(first[0], other[0])


# ------------------------------------------------------------------------------------- following
def test_the_target_is_the_goal_and_reaching_it_gives_100(box_map):
    env = FollowingEnv(box_map, config=NOISELESS)
    obs, info = env.reset(seed=0, options={"start": (2.6, 2.0, 0.0), "target_path": [[4.0, 2.0]]})
    # The target (radius 0.25) 1.4 m ahead: the laser's front beam meets it 1.15 m away.
    assert obs[90] == approx(1.15)
    assert obs[-2:] == approx([1.4, 0.0])
    assert info["target_pose"] == approx((4.0, 2.0, 0.0))
    # Gap between the discs: 0.9 m, then 0.65 m, then 0.4 m <= 0.5 m.
    assert env.step(FORWARD)[1:3] == (0.0, False)
    _, reward, terminated, _, info = env.step(FORWARD)
    assert (reward, terminated) == (100.0, True)
    assert info["goal_distance"] == approx(0.9)


def test_the_target_moves_along_the_given_path(box_map):
    env = FollowingEnv(box_map)
    path = [[2.0, 1.0], [5.0, 1.0]]
    env.reset(seed=0, options={"start": (1.0, 3.0, 0.0), "target_path": path, "target_speed": 0.5})
    for _ in range(4):
        _, _, _, _, info = env.step(np.zeros(2, dtype=np.float32))
    assert info["target_pose"] == approx((3.0, 1.0, 0.0))
    assert not info["target_finished"]


def test_drawn_following_tasks_start_near_the_target_in_sight(box_map):
    env = FollowingEnv(box_map)
    for seed in range(10):
        _, info = env.reset(seed=seed)
        x, y, theta = info["pose"]
        tx, ty, _ = info["target_pose"]
        assert 1.5 <= math.hypot(tx - x, ty - y) <= 3.5
        assert segment_clearance((x, y), (tx, ty), box_map.segments) > 0.0
        bearing = math.atan2(ty - y, tx - x) - theta
        assert abs(math.remainder(bearing, 2 * math.pi)) <= math.pi / 4 + 1e-9
        assert box_map.is_free(tx, ty, 0.35)


def test_a_pose_object_start(box_map):
    env = FollowingEnv(box_map)
    _, info = env.reset(seed=0, options={"start": Pose(1.0, 1.0, 0.5)})
    assert info["pose"] == approx((1.0, 1.0, 0.5))


# ------------------------------------------------------------------------------------- Map 1
def test_the_default_map_is_the_papers_map_1():
    env = gym.make(NAVIGATION_ID)
    world_map = env.unwrapped.map
    assert (world_map.width, world_map.height) == (15.0, 9.0)
    for start in world_map.starts:
        obs, info = env.reset(seed=0, options={"start": start})
        assert env.observation_space.contains(obs)
        for _ in range(3):
            obs, *_ = env.step(env.action_space.sample())
            assert env.observation_space.contains(obs)
    env = gym.make(FOLLOWING_ID)
    obs, info = env.reset(seed=4)
    assert world_map.is_free(*info["target_pose"][:2], 0.35)


@pytest.mark.parametrize("map_name", ["map2", "map3"])
@pytest.mark.parametrize("env_id", [NAVIGATION_ID, FOLLOWING_ID])
def test_drawn_tasks_on_the_other_bundled_maps(map_name, env_id):
    # Map 3 is a small flat: some free points there have no 1 m straight leg out of them.
    env = gym.make(env_id, map=map_name)
    for seed in range(30):
        obs, info = env.reset(seed=seed)
        assert env.observation_space.contains(obs)
        assert env.unwrapped.map.is_free(*info["pose"][:2], 0.35)
