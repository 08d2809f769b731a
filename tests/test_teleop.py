"""Teleoperation, headless: SDL's dummy video driver and key events posted into pygame's queue."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pygame
import pytest

from tsrrlca import MAPS_DIR
from tsrrlca.cli import main
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.mapfile import load_map
from tsrrlca.sim.maps import Map
from tsrrlca.traces import teleop
from tsrrlca.traces.format import read_trace
from tsrrlca.traces.teleop import (
    KEY_FORWARD_SPEED,
    KEY_SPEED_RAMP,
    KEY_TURN,
    TeleopTask,
    run_teleop,
)

DT = 0.5


@pytest.fixture(autouse=True)
def headless(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    monkeypatch.setenv("SDL_AUDIODRIVER", "dummy")


@pytest.fixture(scope="module")
def map1() -> Map:
    return load_map(MAPS_DIR / "map1.yaml")


def scripted(script: dict[int, list[tuple[int, int]]]):
    """An ``on_tick`` that posts ``(event type, key)`` pairs once, when ``steps`` reaches each
    key of ``script``."""
    done: set[int] = set()

    def on_tick(drive, steps: int) -> None:
        if steps in script and steps not in done:
            done.add(steps)
            for kind, key in script[steps]:
                pygame.event.post(pygame.event.Event(kind, key=key))

    return on_tick


DOWN, UP = pygame.KEYDOWN, pygame.KEYUP

#: The west end of Map 1's corridor, facing east, where the navigation drives start.
WEST_END = Pose(1.0, 4.5, 0.0)


def drive_east(map1: Map, path: Path, on_tick, goal=(14.2, 4.5), **options):
    """A headless navigation drive from :data:`WEST_END` towards ``goal``, written to ``path``;
    ``on_tick`` presses the keys."""
    task = TeleopTask("navigate", WEST_END, goal=goal)
    return run_teleop(map1, task, path, realtime=False, on_tick=on_tick, **options)


def test_arrow_keys_drive_the_robot_and_escape_saves(map1: Map, tmp_path: Path) -> None:
    script = {
        0: [(DOWN, pygame.K_UP)],  # forward for 4 steps
        4: [(UP, pygame.K_UP), (DOWN, pygame.K_LEFT)],  # release, turn left for 3 steps
        7: [(UP, pygame.K_LEFT)],
        9: [(DOWN, pygame.K_ESCAPE)],
    }
    result = drive_east(map1, tmp_path / "drive.npz", scripted(script), seed=1)
    assert result.finished_by == "key"
    trace = read_trace(tmp_path / "drive.npz")
    assert len(trace) == 9
    # Forward: the speed ramps 0.25, 0.5, 0.5, 0.5 m/s, then ramps down while turning.
    expected_speed = [0.25, 0.5, 0.5, 0.5, 0.25, 0.0, 0.0, 0.0, 0.0]
    np.testing.assert_allclose(trace.odometry_speed, expected_speed, atol=1e-6)
    np.testing.assert_allclose(trace.odometry_turn, [0] * 4 + [KEY_TURN] * 3 + [0, 0], atol=1e-9)
    poses = trace.truth.poses
    assert poses[4, 0] == pytest.approx(1.0 + DT * (0.25 + 0.5 * 3), abs=1e-3)
    assert poses[4, 1] == pytest.approx(4.5, abs=1e-6)
    assert poses[-1, 2] == pytest.approx(3 * KEY_TURN, abs=1e-6)
    assert not trace.truth.hits.any()
    header = trace.header
    assert header.demonstrator["kind"] == "teleop"
    assert header.demonstrator["input"] == "keyboard"
    assert header.outcome["finished_by"] == "key" and header.seed == 1
    assert header.task_spec["goal"] == [14.2, 4.5]


def test_reaching_the_goal_ends_the_trace(map1: Map, tmp_path: Path) -> None:
    forward = scripted({0: [(DOWN, pygame.K_UP)]})
    result = drive_east(map1, tmp_path / "goal.npz", forward, goal=(2.6, 4.5), max_steps=50)
    assert result.finished_by == "goal"
    trace = read_trace(result.path)
    final = trace.truth.poses[-1, :2] + DT * trace.odometry_speed[-1] * np.array([1.0, 0.0])
    assert math.hypot(final[0] - 2.6, final[1] - 4.5) <= 0.5
    assert trace.header.outcome["reached"]


def test_window_close_and_ctrl_c_save_what_was_recorded(map1: Map, tmp_path: Path) -> None:
    turn_then_close = scripted({0: [(DOWN, pygame.K_LEFT)], 3: [(pygame.QUIT, 0)]})
    closed = drive_east(map1, tmp_path / "closed.npz", turn_then_close)
    assert closed.finished_by == "window" and len(read_trace(closed.path)) == 3

    def interrupt(drive, steps: int) -> None:
        if steps == 0:
            pygame.event.post(pygame.event.Event(DOWN, key=pygame.K_UP))
        if steps == 5:
            raise KeyboardInterrupt

    stopped = drive_east(map1, tmp_path / "stopped.npz", interrupt)
    assert stopped.finished_by == "interrupt"
    trace = read_trace(stopped.path)
    assert len(trace) == 5 and trace.header.outcome["finished_by"] == "interrupt"
    assert trace.truth.poses[-1, 0] > 1.5


def test_following_with_the_keys_records_the_target(map1: Map, tmp_path: Path) -> None:
    path = np.array([[2.5, 4.5], [8.0, 4.5]])
    result = run_teleop(
        map1,
        TeleopTask("follow", Pose(1.0, 4.5, 0.0), target_path=path, target_speed=0.3),
        tmp_path / "follow.npz",
        realtime=False,
        max_steps=6,
        on_tick=scripted({0: [(DOWN, pygame.K_UP)]}),
    )
    assert result.finished_by == "steps"
    trace = read_trace(result.path)
    targets = trace.truth.target_poses
    np.testing.assert_allclose(targets[:, 0], 2.5 + 0.3 * DT * np.arange(6), atol=1e-6)
    np.testing.assert_allclose(trace.truth.target_path, path)
    gap = targets[:, 0] - trace.truth.poses[:, 0]
    np.testing.assert_allclose(trace.goal_distance, gap, atol=1e-9)


def test_nothing_is_recorded_before_the_first_drive_key(map1: Map, tmp_path: Path) -> None:
    """The clock starts with the first drive key: a person reading the screen is not recorded
    as standing still, and a drive ended before any key writes nothing."""
    ticks = {"n": 0}

    def wait_then_quit(drive, steps: int) -> None:
        ticks["n"] += 1
        if ticks["n"] == 20:
            pygame.event.post(pygame.event.Event(DOWN, key=pygame.K_ESCAPE))

    result = drive_east(map1, tmp_path / "idle.npz", wait_then_quit)
    assert result.path is None and result.finished_by == "key"
    assert not (tmp_path / "idle.npz").exists()


def test_joystick_axes_drive_proportionally() -> None:
    controls = teleop.Controls()
    controls.axes = [-0.5, -1.0]  # stick pushed forward and half left
    command = controls.command()
    assert command.speed == pytest.approx(teleop.JOYSTICK_SPEED)
    assert command.turn == pytest.approx(0.5 * teleop.JOYSTICK_TURN)
    assert controls.used_joystick
    controls.axes = [0.05, 0.05]  # inside the dead zone: keys rule again
    controls.held = {"down"}
    assert controls.command().speed == pytest.approx(teleop.JOYSTICK_SPEED - KEY_SPEED_RAMP)
    controls.held = {"stop"}
    assert controls.command().speed == 0.0


def test_teleop_command_line_writes_a_valid_trace(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``tsrrlca teleop`` with the goal and start given by name, keys scripted."""
    real = teleop.run_teleop

    def scripted_run(*args, **kwargs):
        kwargs.update(
            realtime=False, on_tick=scripted({0: [(DOWN, pygame.K_UP)], 3: [(DOWN, pygame.K_q)]})
        )
        return real(*args, **kwargs)

    monkeypatch.setattr(teleop, "run_teleop", scripted_run)
    out = tmp_path / "cli.npz"
    code = main(
        ["teleop", "--map", "map1", "--task", "navigate", "--goal", "east_corridor_end",
         "--start", "west_corridor", "--seed", "4", "-o", str(out)]
    )  # fmt: skip
    assert code == 0
    trace = read_trace(out)
    assert len(trace) == 3 and trace.header.map_name == "map1"
    assert trace.header.map_file == "maps/map1.yaml" and len(trace.header.map_sha256) == 64
    assert trace.header.task_spec["goal_name"] == "east_corridor_end"
    assert trace.header.task_spec["start_name"] == "west_corridor"
    assert "--start=west_corridor" in trace.header.created["command"]
    assert trace.odometry_speed[-1] == pytest.approx(KEY_FORWARD_SPEED)


def test_teleop_command_line_refuses_bad_input(tmp_path: Path, capsys) -> None:
    out = str(tmp_path / "x.npz")
    assert main(["teleop", "--map", "map1", "--task", "navigate", "--goal", "moon", "-o", out]) == 1
    assert "--goal moon" in capsys.readouterr().err
    assert main(["teleop", "--map", "map1", "--task", "navigate", "--start=-5,1,0", "-o", out]) == 1
    assert "point (-5.00, 1.00) in map 'map1' is outside the map" in capsys.readouterr().err
    assert main(["teleop", "--map", "map1", "--task", "navigate", "-o", str(tmp_path / "x")]) == 1
    assert ".npz" in capsys.readouterr().err
