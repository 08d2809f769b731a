"""The flat behavioural-cloning baseline: features, fitting, prediction, limits, saving."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tsrrlca.errors import TsrrlcaError
from tsrrlca.learning.flat_bc import LASER_SECTORS, FlatPolicy, frame_features, trace_samples
from tsrrlca.sim.mapfile import bundled_map
from tsrrlca.traces.format import read_traces
from tsrrlca.traces.recording import record_traces


@pytest.fixture(scope="module")
def traces(tmp_path_factory):
    out = tmp_path_factory.mktemp("flat")
    record_traces(bundled_map("map1"), "navigate", 3, 11, out)
    return read_traces(out)


def test_features_pool_the_laser_to_its_nearest_echo_per_sector():
    laser = np.full(181, 8.0)
    laser[5] = 0.7  # one close echo in the first (rightmost) sector
    x = frame_features(laser, np.array([1.0, 2.0, 3.0, 4.0]), 2.5, math.pi / 2)
    assert x.shape == (LASER_SECTORS + 4 + 3,)
    assert x[0] == 0.7 and np.all(x[1:LASER_SECTORS] == 8.0)
    assert list(x[LASER_SECTORS : LASER_SECTORS + 4]) == [1.0, 2.0, 3.0, 4.0]
    assert x[-3] == 2.5
    assert x[-2] == pytest.approx(0.0, abs=1e-12) and x[-1] == pytest.approx(1.0)


def test_features_reject_a_short_laser():
    with pytest.raises(ValueError, match="at least 18 beams"):
        frame_features(np.ones(5), np.ones(4), 1.0, 0.0)


def test_a_training_frame_predicts_its_own_command(traces):
    policy = FlatPolicy.fit(traces, neighbours=1)
    features, commands = trace_samples(traces)
    assert commands.shape == (len(features), 2)
    assert policy.frames == len(features) == sum(len(t) for t in traces)
    frame = traces[1][7]
    speed, turn = policy.command(
        frame.laser_ranges, frame.sonar_ranges, frame.goal_distance, frame.goal_bearing
    )
    assert (speed, turn) == pytest.approx((frame.odometry.speed, frame.odometry.turn))


def test_predictions_stay_within_the_robot_limits(traces):
    policy = FlatPolicy.fit(traces, neighbours=3)
    policy.model.predict = lambda x: np.array([[5.0, -9.0]])  # a wild regression
    speed, turn = policy.command(np.full(181, 8.0), np.full(4, 6.0), 3.0, 0.0)
    assert speed == policy.limits.max_speed
    assert turn == -policy.limits.max_turn


def test_saved_policy_loads_back_and_predicts_the_same(traces, tmp_path):
    policy = FlatPolicy.fit(traces)
    path = policy.save(tmp_path / "flat.npz")
    again = FlatPolicy.load(path)
    frame = traces[0][3]
    args = (frame.laser_ranges, frame.sonar_ranges, frame.goal_distance, frame.goal_bearing)
    assert again.command(*args) == policy.command(*args)
    (tmp_path / "bad.pkl").write_bytes(b"not a pickle")
    with pytest.raises(TsrrlcaError, match=r"bad\.pkl"):
        FlatPolicy.load(tmp_path / "bad.pkl")


def test_no_frames_is_an_error():
    with pytest.raises(TsrrlcaError, match="no frames"):
        FlatPolicy.fit([])


class _Straight:
    """A stand-in for a flat policy that always drives straight on at 0.5 m/s."""

    def command(self, laser, sonar, distance, bearing) -> tuple[float, float]:
        return 0.5, 0.0


def test_the_flat_baseline_runs_on_the_safety_layer_it_is_given(box_map) -> None:
    # facing the wall x = 6 from 2 m: straight on runs into it until the step limit; on the
    # steering layer the same commands never touch it
    from tsrrlca.control.executor import ExecutorOptions
    from tsrrlca.experiments.baseline import flat_run
    from tsrrlca.learning.episodes import Task
    from tsrrlca.sim.geometry import Pose

    task = Task("navigate", Pose(4.0, 2.0, 0.0), goal=(1.0, 0.8))
    plain = flat_run(box_map, task, _Straight(), np.random.default_rng(3))
    steered = flat_run(
        box_map,
        task,
        _Straight(),
        np.random.default_rng(3),
        options=ExecutorOptions(safety="steer"),
    )
    assert sum(plain.hits) > 0
    assert sum(steered.hits) == 0
    assert steered.info["safety"] == "steer" and plain.info["safety"] == "off"


def test_the_baseline_can_see_the_goal_the_relational_policies_see(traces, tmp_path):
    # under route a navigation frame's goal is the sub-goal in sight, not the far goal
    far, _ = trace_samples(traces)
    route, commands = trace_samples(traces, "route")
    assert far.shape == route.shape and len(commands) == len(far)
    assert np.array_equal(far[:, :-3], route[:, :-3])  # the readings are the same
    assert not np.allclose(far[:, -3:], route[:, -3:])  # the goal is not
    policy = FlatPolicy.fit(traces, goal_relation="route")
    loaded = FlatPolicy.load(policy.save(tmp_path / "flat.npz"))
    assert loaded.goal_relation == "route"
    assert FlatPolicy.load(FlatPolicy.fit(traces).save(tmp_path / "far.npz")).goal_relation == "far"
