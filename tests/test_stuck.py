"""The stuck detector (tsrrlca.control.stuck): it fires on a run that goes round in circles or
keeps hitting, and stays quiet on the demonstrator's runs."""

from __future__ import annotations

import numpy as np
import pytest

from tsrrlca.control.stuck import StuckDetector, StuckRule
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.mapfile import bundled_map
from tsrrlca.sim.world import World
from tsrrlca.traces.demonstrator import Demonstrator, HumanStyle
from tsrrlca.traces.route import Route


def test_a_made_up_cycle_fires_once_the_window_is_full() -> None:
    rule = StuckRule(window=12, min_progress=0.5)
    detector = StuckDetector(rule)
    # (nil, left) / (nil, right) between two r-states: the distance to go swings by 0.1 m
    fired = [detector.update(10.0 + 0.1 * (k % 2), hit=False) for k in range(40)]
    assert fired.index(True) == rule.window  # the first step with a whole window behind it
    # after firing the window starts again: the next verdict needs 12 more steps
    assert fired[rule.window + 1 : 2 * rule.window + 1] == [False] * rule.window
    assert fired[2 * rule.window + 1]
    assert detector.fired == 3


def test_slow_but_steady_progress_is_not_stuck() -> None:
    detector = StuckDetector(StuckRule(window=12, min_progress=0.5))
    assert not any(detector.update(20.0 - 0.05 * k, hit=False) for k in range(200))


def test_repeated_hits_fire_even_with_progress() -> None:
    detector = StuckDetector(StuckRule(window=12, max_hits=2))
    assert not detector.update(9.0, hit=True)
    assert not detector.update(8.5, hit=False)
    assert detector.update(8.0, hit=True)


def test_following_fires_when_the_robot_falls_behind() -> None:
    detector = StuckDetector(StuckRule(window=12, max_loss=1.0), following=True)
    # keeping 1.2 m behind a moving target is following well
    assert not any(detector.update(1.2, hit=False) for _ in range(30))
    detector.reset()
    # standing still while the target drives off at 0.3 m/s: 0.15 m a step
    fired = [detector.update(1.2 + 0.15 * k, hit=False) for k in range(20)]
    assert fired.index(True) == 12


def test_following_fires_when_the_robot_stands_in_the_targets_way() -> None:
    """The target waits for a robot in its way: the distance stays, the robot does not move."""
    rule = StuckRule(window=12, max_loss=1.0, min_motion=0.25)
    detector = StuckDetector(rule, following=True)
    # turning on the spot in a door, 1.0 m from the waiting target
    fired = [detector.update(1.0, False, (4.0 + 0.01 * (k % 2), 2.0)) for k in range(30)]
    assert fired.index(True) == 12  # the 13th position closes the first full window
    assert sum(fired) == 2  # a new window after firing: steps 12 and 25
    # creeping after the target at 0.03 m a step moves 0.36 m per window: not stuck
    detector.reset()
    assert not any(detector.update(1.0, False, (0.03 * k, 0.0)) for k in range(40))
    # navigation does not apply the motion rule (its progress rule covers standing still)
    navigating = StuckDetector(StuckRule(window=12, min_progress=0.0), following=False)
    assert not any(navigating.update(9.0, False, (1.0, 1.0)) for _ in range(40))


def test_a_following_detector_given_no_positions_keeps_the_distance_rule_only() -> None:
    detector = StuckDetector(StuckRule(window=12), following=True)
    assert not any(detector.update(1.2, hit=False) for _ in range(40))


@pytest.mark.parametrize("seed", [3, 4])
def test_the_following_demonstrator_never_looks_stuck(seed) -> None:
    """The demonstrator's following runs on Map 1 (which end standing behind the target at
    its last waypoint) never make the detector fire, motion rule included."""
    from tsrrlca.control.executor import demonstrator_run
    from tsrrlca.learning.episodes import draw_task
    from tsrrlca.traces.recording import TaskSampler

    building = bundled_map("map1")
    demonstrator = Demonstrator(building)
    sampler = TaskSampler(building, demonstrator.planner())
    task = draw_task(sampler, "follow", np.random.default_rng(seed))
    run = demonstrator_run(building, task, np.random.default_rng(seed), demonstrator=demonstrator)
    assert run.success
    detector = StuckDetector(following=True)
    moving = run.poses[: len(run.target)]
    verdicts = [
        detector.update(float(np.hypot(*(t - p[:2]))), False, (p[0], p[1]))
        for p, t in zip(moving, run.target, strict=True)
    ]
    assert len(verdicts) > 2 * detector.rule.window
    assert not any(verdicts)


@pytest.mark.parametrize(
    ("start", "goal"),
    [((2.5, 2.6, 90.0), (13.0, 6.0)), ((14.2, 4.5, 180.0), (3.3, 7.0))],
)
def test_the_demonstrator_never_looks_stuck(start, goal) -> None:
    building = bundled_map("map1")
    demonstrator = Demonstrator(building)
    route = Route(demonstrator.planner())
    world = World(building, rng=np.random.default_rng(0))
    pose = Pose(start[0], start[1], np.radians(start[2]))
    demo = demonstrator.navigate(world, pose, goal, HumanStyle.nominal(), np.random.default_rng(1))
    assert demo.succeeded
    truth = demo.recorder.build(map_name="map1").truth
    poses, hits = truth.poses, truth.hits
    detector = StuckDetector()
    verdicts = [
        detector.update(route.to_go((p[0], p[1]), goal), bool(h))
        for p, h in zip(poses, hits, strict=True)
    ]
    assert len(verdicts) > 2 * detector.rule.window
    assert not any(verdicts)


def test_bad_rules_are_refused() -> None:
    with pytest.raises(ValueError, match="window >= 2"):
        StuckRule(window=1)
    with pytest.raises(ValueError, match="min_progress"):
        StuckRule(min_progress=-1.0)
    with pytest.raises(ValueError, match="min_motion"):
        StuckRule(min_motion=-0.1)
