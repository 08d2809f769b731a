"""Simulator speed on Map 1: steps with a full scan, the physics alone, one scan, the env.

The robot drives the paper's discrete actions (0.5 m/s with turns of 0, +-45, +-90, +-135 deg,
drawn from a seeded generator), hitting walls now and then as a learner would. Each figure is the
fastest of repeated blocks; the machine is shared, so expect 10-50% between runs.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import gymnasium as gym
import numpy as np
from timing import best_seconds, row

from tsrrlca.sim.env import MAX_EPISODE_STEPS, NAVIGATION_ID, command_to_action
from tsrrlca.sim.mapfile import bundled_map
from tsrrlca.sim.world import SimConfig, World

MAP = "map1"
TURNS = np.radians([0.0, 45.0, -45.0, 90.0, -90.0, 135.0, -135.0])


def discrete_driver(world: World, seed: int, scan: bool) -> Callable[[], None]:
    """One control step of a seeded random discrete-action driver (and a scan, if asked)."""
    rng = np.random.default_rng(seed)

    def step() -> None:
        world.step(0.5, float(rng.choice(TURNS)))
        if scan:
            world.scan()

    return step


def run(quick: bool) -> list[dict]:
    calls, repeats = (50, 3) if quick else (400, 5)
    world_map = bundled_map(MAP)
    config = SimConfig()
    start = world_map.starts[sorted(world_map.starts)[0]]
    world = World(world_map, rng=np.random.default_rng(0), config=config)
    world.reset(start)
    segments = len(world_map.segments)
    sensing = (
        f"{config.laser.beams} beams + {len(config.sonar.angles_deg)} sonars x "
        f"{config.sonar.rays_per_cone} rays against {segments} segments"
    )
    physics = f"{config.substeps} substeps of {1000 * config.substep:.0f} ms"

    with_scan = best_seconds(discrete_driver(world, 1, scan=True), calls, repeats)
    world.reset(start)  # the same drive again (same seed), without the scans
    without_scan = best_seconds(discrete_driver(world, 1, scan=False), calls, repeats)
    one_scan = best_seconds(world.scan, calls * 4, repeats)
    env_step, env_reset = _env_seconds(min(calls, MAX_EPISODE_STEPS // 2), repeats)
    return [
        row(
            f"control steps per second with a full scan ({MAP})",
            1.0 / with_scan,
            "steps/s",
            f"{physics}; {sensing}; {config.dt / with_scan:.0f}x real time",
        ),
        row("one control step without scan", 1e6 * without_scan, "us", physics),
        row("one scan (laser + sonars)", 1e6 * one_scan, "us", sensing),
        row(
            f"{NAVIGATION_ID} env.step ({MAP})",
            1e6 * env_step,
            "us",
            "step + scan + observation and info",
        ),
        row(
            f"{NAVIGATION_ID} env.reset ({MAP})",
            1e6 * env_reset,
            "us",
            "drawn start and goal, a new physics space",
        ),
    ]


def _env_seconds(calls: int, repeats: int) -> tuple[float, float]:
    """Time (s) of one env step and of one env reset (drawn start and goal), fastest of
    ``repeats`` episodes."""
    env = gym.make(NAVIGATION_ID, map=MAP)
    rng = np.random.default_rng(3)
    config = env.unwrapped.config
    steps, resets = [], []
    for seed in range(repeats):
        started = time.perf_counter()
        env.reset(seed=seed)
        resets.append(time.perf_counter() - started)
        started = time.perf_counter()
        for _ in range(calls):
            action = command_to_action(0.5, float(rng.choice(TURNS)), config)
            if any(env.step(action)[2:4]):
                env.reset()
        steps.append((time.perf_counter() - started) / calls)
    return min(steps), min(resets)
