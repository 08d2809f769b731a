"""The human-like demonstrator on Map 1: the 20 + 20 training traces, checked against the map.

The traces are recorded once per test run (about 5-10 s) with the same code path as
``tsrrlca record`` and then read back from their files.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from tsrrlca.sim.geometry import Pose, wrap_angle
from tsrrlca.sim.mapfile import load_map
from tsrrlca.sim.maps import Map
from tsrrlca.sim.world import SimConfig
from tsrrlca.traces.demonstrator import (
    FOLLOW_BAND,
    GOAL_REACHED_DISTANCE,
    STYLE_RANGES,
    Demonstrator,
    Driver,
    HumanStyle,
    arc_points,
)
from tsrrlca.traces.format import Command, Trace, read_traces
from tsrrlca.traces.recording import (
    FOLLOW_MANHATTAN,
    NAVIGATION_MANHATTAN,
    manhattan,
    record_traces,
)
from tsrrlca.vocabulary import Place

SEED = 2010
DT = SimConfig().dt


@pytest.fixture(scope="module")
def map1() -> Map:
    from tsrrlca import MAPS_DIR

    return load_map(MAPS_DIR / "map1.yaml")


@pytest.fixture(scope="module")
def recorded(map1: Map, tmp_path_factory: pytest.TempPathFactory) -> dict[str, list[Trace]]:
    out = tmp_path_factory.mktemp("map1-traces")
    sets = {}
    for task in ("navigate", "follow"):
        summary = record_traces(map1, task, 20, SEED, out / task)
        assert len(summary.files) == 20
        sets[task] = read_traces(out / task)
    return sets


@pytest.fixture(scope="module")
def navigation(recorded: dict[str, list[Trace]]) -> list[Trace]:
    return recorded["navigate"]


@pytest.fixture(scope="module")
def following(recorded: dict[str, list[Trace]]) -> list[Trace]:
    return recorded["follow"]


# --------------------------------------------------------------------------- both tasks


@pytest.mark.parametrize("task", ["navigate", "follow"])
def test_no_trace_ever_collides(recorded: dict[str, list[Trace]], map1: Map, task: str) -> None:
    traces = recorded[task]
    assert len(traces) == 20
    for trace in traces:
        assert not trace.truth.hits.any(), trace.source
        # Independent of the simulator's contact flag: the true poses keep the robot's disc
        # (radius 0.25 m) off every wall and obstacle edge.
        assert map1.clearance(trace.truth.poses[:, :2]).min() > 0.25, trace.source
        for obstacle in map1.obstacles:
            assert not obstacle.contains(trace.truth.poses[:, :2]).any()


@pytest.mark.parametrize("task", ["navigate", "follow"])
def test_odometer_reads_what_the_robot_did(recorded: dict[str, list[Trace]], task: str) -> None:
    for trace in recorded[task]:
        poses = trace.truth.poses
        heading_change = wrap_angle(np.diff(poses[:, 2]))
        np.testing.assert_allclose(heading_change, trace.odometry_turn[:-1], atol=1e-9)
        # The chord of a step is at most its arc length and, for turns of at most 150 deg per
        # step, at least sin(75 deg)/(75 deg in rad) of it.
        chord = np.hypot(*np.diff(poses[:, :2], axis=0).T)
        arc = np.abs(trace.odometry_speed[:-1]) * DT
        assert (chord <= arc + 1e-6).all()
        turning = np.abs(trace.odometry_turn[:-1]) / 2.0
        ratio = np.where(turning > 1e-9, np.sin(turning) / np.maximum(turning, 1e-9), 1.0)
        np.testing.assert_allclose(chord, arc * ratio, atol=2e-3)


@pytest.mark.parametrize("task", ["navigate", "follow"])
def test_commands_stay_within_the_robot_limits(recorded: dict[str, list[Trace]], task: str) -> None:
    config = SimConfig()
    for trace in recorded[task]:
        speed, turn = trace.truth.commands.T
        assert (np.abs(speed) <= config.max_speed + 1e-12).all()
        assert (np.abs(turn) <= config.max_turn + 1e-12).all()
        assert (speed >= 0.0).all(), "the demonstrator drives forwards"
        # A person changes speed smoothly: by at most 2 * accel * dt per step (braking).
        accel = trace.header.demonstrator["style"]["accel"]
        assert (np.abs(np.diff(speed)) <= 2.0 * accel * DT + 1e-9).all()


@pytest.mark.parametrize("task", ["navigate", "follow"])
def test_traces_vary_like_different_people(recorded: dict[str, list[Trace]], task: str) -> None:
    traces = recorded[task]
    styles = [t.header.demonstrator["style"] for t in traces]
    for name, (lo, hi) in STYLE_RANGES.items():
        values = np.array([s[name] for s in styles], dtype=float)
        assert ((values >= lo) & (values <= hi)).all(), name
        assert values.std() > 0.1 * (hi - lo), f"{name} hardly varies"
    top_speeds = np.array([t.truth.commands[:, 0].max() for t in traces])
    assert top_speeds.max() - top_speeds.min() > 0.1
    # Some people pause on the way: speed 0 commands between moving ones.
    paused = 0
    for trace in traces:
        speed = trace.truth.commands[:, 0]
        moving = np.nonzero(speed > 0.1)[0]
        if len(moving) and (speed[moving[0] : moving[-1]] == 0.0).any():
            paused += 1
    assert paused >= 3
    # Exact zero turns exist (the joystick's dead zone) and so do turns both ways.
    turns = np.concatenate([t.odometry_turn for t in traces])
    assert (turns == 0.0).mean() > 0.1 and (turns > 0).any() and (turns < 0).any()


# --------------------------------------------------------------------------- navigation


def test_navigation_reaches_every_goal(navigation: list[Trace]) -> None:
    for trace in navigation:
        goal = np.asarray(trace.header.task_spec["goal"])
        final = trace.truth.poses[-1, :2]
        assert np.hypot(*(final - goal)) <= GOAL_REACHED_DISTANCE, trace.source
        assert trace.goal_distance[-1] <= GOAL_REACHED_DISTANCE
        assert trace.truth.commands[-1].tolist() == [0.0, 0.0], "ends standing at the goal"
        np.testing.assert_allclose(trace.truth.goals, np.broadcast_to(goal, (len(trace), 2)))


def test_navigation_tasks_are_spread_over_the_map(navigation: list[Trace], map1: Map) -> None:
    regions = set()
    for trace in navigation:
        spec = trace.header.task_spec
        start, goal = spec["start"][:2], spec["goal"]
        assert NAVIGATION_MANHATTAN[0] <= manhattan(start, goal) <= NAVIGATION_MANHATTAN[1]
        a, b = map1.region_at(*start), map1.region_at(*goal)
        assert a is not None and b is not None and a.name != b.name
        assert Place.DOOR not in (a.place, b.place)
        np.testing.assert_allclose(trace.truth.poses[0, :2], spec["start"][:2])
        assert wrap_angle(trace.truth.poses[0, 2] - spec["start"][2]) == pytest.approx(0.0)
        regions |= {a.name, b.name}
    assert len(regions) >= 8, regions


def test_navigation_passes_doors_near_their_middle(navigation: list[Trace], map1: Map) -> None:
    """Where a trace crosses a door's line between the jambs, it is within 0.2 m of the
    middle (the doors are 0.8-1.0 m wide; the robot is 0.5 m wide)."""
    crossings = 0
    for trace in navigation:
        xy = trace.truth.poses[:, :2]
        for door in map1.doors:
            (ax, ay), (bx, _) = door.jambs
            vertical = ax == bx
            line, along = (ax, 1) if vertical else (ay, 0)
            across = xy[:, 0] if vertical else xy[:, 1]
            side = np.sign(across - line)
            for j in np.nonzero(side[:-1] * side[1:] < 0)[0]:
                t = (line - across[j]) / (across[j + 1] - across[j])
                hit = xy[j, along] + t * (xy[j + 1, along] - xy[j, along])
                lo, hi = sorted((door.jambs[0][along], door.jambs[1][along]))
                if lo <= hit <= hi:
                    crossings += 1
                    assert abs(hit - door.centre[along]) < 0.2, (trace.source, door.name)
    assert crossings >= 10


# --------------------------------------------------------------------------- following


def follow_distances(trace: Trace) -> np.ndarray:
    return np.hypot(*(trace.truth.target_poses[:, :2] - trace.truth.poses[:, :2]).T)


def test_following_keeps_the_target_in_the_band(following: list[Trace]) -> None:
    d = np.concatenate([follow_distances(t) for t in following])
    in_band = (d >= FOLLOW_BAND[0]) & (d <= FOLLOW_BAND[1])
    # Measured on these 20 traces: 99.9 % of frames within 0.5-2.0 m; a person loses a little
    # ground when the target rounds a corner.
    assert in_band.mean() >= 0.95
    assert d.min() > FOLLOW_BAND[0]
    for trace in following:
        assert trace.header.outcome["target_finished"]
        np.testing.assert_allclose(trace.goal_distance, follow_distances(trace))


def test_following_keeps_the_target_in_front(following: list[Trace]) -> None:
    bearings = np.concatenate([np.abs(t.goal_bearing) for t in following])
    # The laser sees +-90 deg: the target is inside its field of view in almost every frame.
    assert (bearings <= math.radians(90.0)).mean() >= 0.95


def test_following_adapts_speed_to_the_gap(following: list[Trace]) -> None:
    """Slower when close, faster when the target gets away."""
    close_speeds, far_speeds = [], []
    for trace in following:
        d = follow_distances(trace)[:-1]
        speed = trace.truth.commands[:-1, 0]
        close_speeds.extend(speed[d < 0.9])
        far_speeds.extend(speed[d > 1.5])
    assert np.mean(close_speeds) < np.mean(far_speeds)


def test_following_trails_between_regions(following: list[Trace], map1: Map) -> None:
    for trace in following:
        path = trace.truth.target_path
        assert path is not None and len(path) >= 2
        start = trace.truth.poses[0, :2]
        assert FOLLOW_MANHATTAN[0] <= manhattan(start, path[-1]) <= FOLLOW_MANHATTAN[1]
        assert map1.region_at(*start).name != map1.region_at(*path[-1]).name
        np.testing.assert_allclose(trace.truth.target_poses[0, :2], path[0], atol=1e-9)


# --------------------------------------------------------------------------- recording


def test_recording_is_deterministic_given_the_seed(map1: Map, tmp_path: Path) -> None:
    a = record_traces(map1, "navigate", 2, 77, tmp_path / "a")
    b = record_traces(map1, "navigate", 2, 77, tmp_path / "b")
    c = record_traces(map1, "navigate", 2, 78, tmp_path / "c")
    for fa, fb in zip(a.files, b.files, strict=True):
        ta, tb = read_traces(fa.parent), read_traces(fb.parent)
        for x, y in zip(ta, tb, strict=True):
            for name, column in x.columns().items():
                np.testing.assert_array_equal(column, y.columns()[name], err_msg=name)
    first_a, first_c = read_traces(a.files[0].parent)[0], read_traces(c.files[0].parent)[0]
    assert not np.array_equal(first_a.truth.poses[0], first_c.truth.poses[0])


def test_failed_draws_are_not_written(
    map1: Map, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A draw whose drive collided is skipped and reported; the next draw takes its place."""
    real = Demonstrator.navigate
    calls = {"n": 0}

    def collide_second(self, *args, **kwargs):
        demo = real(self, *args, **kwargs)
        calls["n"] += 1
        if calls["n"] == 2:
            demo.outcome.update(success=False, collisions=1)
        return demo

    monkeypatch.setattr(Demonstrator, "navigate", collide_second)
    summary = record_traces(map1, "navigate", 2, 5, tmp_path)
    assert [p.name for p in summary.files] == ["navigate-000.npz", "navigate-001.npz"]
    assert [a.draw for a in summary.failures] == [1]
    assert "1 collision" in summary.failures[0].error
    traces = read_traces(tmp_path)
    assert [t.header.demonstrator["draw"] for t in traces] == [0, 2]


# --------------------------------------------------------------------------- the driver


def test_arc_points_by_hand() -> None:
    straight = arc_points(Pose(1.0, 2.0, 0.0), 0.4, 0.0, 0.5, samples=2)
    np.testing.assert_allclose(straight, [[1.1, 2.0], [1.2, 2.0]])
    # A quarter turn left at 1 m/s over pi/2 s: a quarter circle of radius 1 m.
    quarter = arc_points(Pose(0.0, 0.0, 0.0), 1.0, math.pi / 2, math.pi / 2, samples=2)
    np.testing.assert_allclose(
        quarter, [[math.sin(math.pi / 4), 1 - math.cos(math.pi / 4)], [1.0, 1.0]], atol=1e-12
    )


def test_safety_check_slows_down_before_a_wall(map1: Map) -> None:
    driver = Driver(map1, HumanStyle())
    # Facing the outer wall x = 15 from 0.45 m away in the east corridor: full speed would
    # drive the disc into it, so the speed is cut until the arc keeps 0.29 m of clearance.
    pose = Pose(14.55, 4.5, 0.0)
    safe = driver.make_safe(pose, Command(0.5, 0.0))
    assert 0.0 <= safe.speed < 0.5
    end = arc_points(pose, safe.speed, 0.0, DT)[-1]
    assert 15.0 - end[0] >= 0.25 + 0.04 - 1e-9
    # Backing away from a wall already too close is allowed.
    assert driver.make_safe(Pose(14.7, 4.5, math.pi), Command(0.3, 0.0)).speed == 0.3


def test_nominal_style_has_no_wobble_or_pauses() -> None:
    style = HumanStyle.nominal()
    assert style.wobble == 0.0 and style.pause_rate == 0.0
    drawn = HumanStyle.draw(np.random.default_rng(3))
    assert drawn != HumanStyle.draw(np.random.default_rng(4))
    assert drawn == HumanStyle.draw(np.random.default_rng(3))
