"""Teleoperation: a person drives the simulated robot and the drive is recorded as a trace.

``tsrrlca teleop`` opens a pygame-ce window showing the map, the robot, its laser and the goal
(or the moving target). The robot is driven with the arrow keys or a joystick; every control
period (0.5 s of simulated time, paced to the wall clock) the current command goes through
:meth:`World.step` and a frame is recorded. The trace is written when the task is done (goal
reached, or the target has arrived and the robot has stopped near it), when the person presses
Esc or Q or closes the window, and also on Ctrl-C: nothing recorded is lost. The clock and the
recording start with the first drive key (or joystick deflection), so the time a person takes to
read the screen is not recorded as standing still.

Keys: Up / Down drive forward / backward (held; the speed ramps up over about a second);
Left / Right turn (held; Shift turns faster); Space stops at once. A joystick's first two axes
do the same proportionally (forward is stick up).

pygame-ce is imported only here (``pip install tsrrlca[teleop]``).
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from tsrrlca.errors import TsrrlcaError
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.maps import Map
from tsrrlca.sim.world import SimConfig, World
from tsrrlca.traces.demonstrator import FOLLOW_BAND, GOAL_REACHED_DISTANCE
from tsrrlca.traces.format import (
    Command,
    SensorSetup,
    Trace,
    TraceRecorder,
    creation_info,
    write_trace,
)

#: Forward and backward speed (m/s) the arrow keys drive at once ramped up.
KEY_FORWARD_SPEED = 0.5
KEY_BACKWARD_SPEED = -0.3
#: Largest change of the key-driven speed per control step (m/s).
KEY_SPEED_RAMP = 0.25
#: Heading change per control step (rad) while Left/Right is held; with Shift.
KEY_TURN = math.radians(30.0)
KEY_FAST_TURN = math.radians(75.0)
#: Joystick axes below this magnitude read as zero.
JOYSTICK_DEAD_ZONE = 0.12
#: Joystick full deflection: speed (m/s) and heading change per step (rad).
JOYSTICK_SPEED = 0.7
JOYSTICK_TURN = math.radians(90.0)
#: Screen refresh rate while waiting for the next control step (frames per second).
FPS = 30


def _pygame() -> Any:
    """Import pygame-ce quietly, or say how to install it."""
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    try:
        import pygame
    except ImportError:
        raise TsrrlcaError(
            "teleop needs pygame-ce: pip install 'tsrrlca[teleop]' (or pip install pygame-ce)"
        ) from None
    return pygame


@dataclass
class TeleopTask:
    """What the person is asked to do."""

    task: str  # navigate | follow
    start: Pose
    goal: tuple[float, float] | None = None  # navigation
    goal_name: str | None = None
    start_name: str | None = None
    target_path: np.ndarray | None = None  # following: (K, 2) waypoints (m)
    target_speed: float = 0.3  # (m/s)

    def to_json(self) -> dict[str, Any]:
        spec: dict[str, Any] = {
            "start": [self.start.x, self.start.y, self.start.theta],
            "start_name": self.start_name,
        }
        if self.task == "navigate":
            spec |= {"goal": list(self.goal or ()), "goal_name": self.goal_name}
        else:
            assert self.target_path is not None
            spec |= {
                "target_start": self.target_path[0].tolist(),
                "target_end": self.target_path[-1].tolist(),
                "target_speed": self.target_speed,
            }
        return spec


@dataclass
class Controls:
    """The person's input: keys held and joystick axes, turned into a command each step."""

    held: set[str] = field(default_factory=set)
    axes: list[float] = field(default_factory=lambda: [0.0, 0.0])
    speed: float = 0.0  # the key-driven speed, ramped (m/s)
    used_joystick: bool = False

    def command(self) -> Command:
        """The command for the next control step (speed m/s, heading change rad)."""
        ax, ay = (a if abs(a) >= JOYSTICK_DEAD_ZONE else 0.0 for a in self.axes[:2])
        if "stop" in self.held:
            self.speed = 0.0
            return Command(0.0, 0.0)
        if ax or ay:
            self.used_joystick = True
            self.speed = -ay * JOYSTICK_SPEED
            return Command(self.speed, -ax * JOYSTICK_TURN)
        wanted = 0.0
        if "up" in self.held and "down" not in self.held:
            wanted = KEY_FORWARD_SPEED
        elif "down" in self.held and "up" not in self.held:
            wanted = KEY_BACKWARD_SPEED
        self.speed = float(
            np.clip(wanted, self.speed - KEY_SPEED_RAMP, self.speed + KEY_SPEED_RAMP)
        )
        turn = KEY_FAST_TURN if "shift" in self.held else KEY_TURN
        direction = ("left" in self.held) - ("right" in self.held)
        return Command(self.speed, direction * turn)


class TeleopDrive:
    """One teleoperated demonstration: the world, the controls, the recorder.

    The drive knows nothing about windows; :func:`run_teleop` feeds it pygame events and
    draws it. ``finished`` becomes the reason the drive ended (``goal``, ``arrived``,
    ``key``, ``window``, ``interrupt`` or ``steps``).
    """

    def __init__(self, map_: Map, task: TeleopTask, seed: int | None, config: SimConfig) -> None:
        self.map = map_
        self.task = task
        self.config = config
        self.world = World(map_, rng=np.random.default_rng(seed), config=config)
        self.world.reset(
            task.start,
            target_path=task.target_path if task.task == "follow" else None,
            target_speed=task.target_speed,
        )
        sensors = SensorSetup(laser=config.laser, sonar=config.sonar, control_period=config.dt)
        self.recorder = TraceRecorder(task.task, sensors)
        self.controls = Controls()
        self.collisions = 0
        self.finished: str | None = None
        self.started = False  # the clock and the recording start with the first drive input
        self.scan = self.world.scan()
        self.last_command = Command(0.0, 0.0)

    def handle_key(self, key: str, down: bool) -> None:
        """A key (``up``, ``down``, ``left``, ``right``, ``shift``, ``stop``, ``quit``) pressed
        (``down`` True) or released. The first drive key starts the recording."""
        if key == "quit" and down:
            self.finished = "key"
            return
        if down:
            self.controls.held.add(key)
            self.started = self.started or key in ("up", "down", "left", "right")
        else:
            self.controls.held.discard(key)

    def handle_axis(self, axis: int, value: float) -> None:
        """A joystick axis (0: left/right, 1: forward/back) moved to ``value`` in [-1, 1]."""
        if axis in (0, 1):
            self.controls.axes[axis] = float(value)
            self.started = self.started or abs(value) >= JOYSTICK_DEAD_ZONE

    def goal_point(self) -> tuple[float, float]:
        if self.task.task == "navigate":
            assert self.task.goal is not None
            return self.task.goal
        target = self.world.target_pose
        assert target is not None
        return (target.x, target.y)

    def control_step(self) -> None:
        """Read the sensors, execute the current command for one control period, record."""
        pose, t, scan = self.world.pose, self.world.time, self.scan
        target = self.world.target_pose
        goal = self.goal_point()
        command = self.controls.command()
        result = self.world.step(command.speed, command.turn)
        self.collisions += int(result.hit)
        self.recorder.add_step(scan, pose, t, result, goal, target)
        self.last_command = Command(*result.command)
        self.scan = self.world.scan()
        self._check_done()

    def _check_done(self) -> None:
        pose = self.world.pose
        gx, gy = self.goal_point()
        distance = math.hypot(gx - pose.x, gy - pose.y)
        if self.task.task == "navigate" and distance <= GOAL_REACHED_DISTANCE:
            self.finished = "goal"
        elif (
            self.task.task == "follow"
            and self.world.target_finished
            and distance <= FOLLOW_BAND[1]
            and abs(self.last_command.speed) < 1e-6
        ):
            self.finished = "arrived"

    def trace(
        self, seed: int | None, map_file: str, map_sha256: str, command_line: list[str] | None
    ) -> Trace:
        """The trace of the frames recorded so far, with the drive's outcome."""
        pose = self.world.pose
        gx, gy = self.goal_point()
        outcome = {
            "finished_by": self.finished,
            "collisions": self.collisions,
            "frames": len(self.recorder),
            "duration": self.world.time,
            "final_distance": math.hypot(gx - pose.x, gy - pose.y),
        }
        if self.task.task == "navigate":
            outcome["reached"] = outcome["final_distance"] <= GOAL_REACHED_DISTANCE
        else:
            outcome["target_finished"] = self.world.target_finished
        return self.recorder.build(
            map_name=self.map.name,
            map_file=map_file,
            map_sha256=map_sha256,
            seed=seed,
            demonstrator={
                "kind": "teleop",
                "input": "joystick" if self.controls.used_joystick else "keyboard",
                "keys": {
                    "forward_speed": KEY_FORWARD_SPEED,
                    "backward_speed": KEY_BACKWARD_SPEED,
                    "speed_ramp": KEY_SPEED_RAMP,
                    "turn": KEY_TURN,
                    "fast_turn": KEY_FAST_TURN,
                },
            },
            task_spec=self.task.to_json(),
            outcome=outcome,
            created=creation_info(command_line),
            target_path=self.task.target_path,
        )


# --------------------------------------------------------------------------- the window


class _View:
    """Draws a drive into a pygame surface: map at ``scale`` pixels per metre, y up."""

    def __init__(self, pygame: Any, map_: Map, scale: float) -> None:
        self.pg = pygame
        self.map = map_
        self.scale = scale
        self.margin = 10
        self.panel = 54
        width = int(map_.width * scale) + 2 * self.margin
        height = int(map_.height * scale) + 2 * self.margin + self.panel
        self.size = (width, height)
        self.font = None
        try:
            pygame.font.init()
            self.font = pygame.font.Font(None, 20)
        except (pygame.error, OSError):
            self.font = None

    def px(self, x: float, y: float) -> tuple[int, int]:
        m = self.margin
        return (int(m + x * self.scale), int(m + (self.map.height - y) * self.scale))

    def draw(self, surface: Any, drive: TeleopDrive) -> None:
        pg, s = self.pg, self.scale
        surface.fill((250, 248, 240))
        for obstacle in self.map.obstacles:
            pg.draw.polygon(surface, (150, 140, 130), [self.px(*p) for p in obstacle.polygon])
        for x1, y1, x2, y2 in np.asarray(self.map.walls).reshape(-1, 4):
            pg.draw.line(surface, (30, 30, 30), self.px(x1, y1), self.px(x2, y2), 3)
        for door in self.map.doors:
            pg.draw.line(
                surface, (40, 150, 40), self.px(*door.jambs[0]), self.px(*door.jambs[1]), 1
            )
        pose = drive.world.pose
        if drive.task.task == "navigate":
            gx, gy = drive.goal_point()
            pg.draw.circle(
                surface, (200, 20, 120), self.px(gx, gy), int(GOAL_REACHED_DISTANCE * s), 2
            )
        else:
            if drive.task.target_path is not None:
                pts = [self.px(*p) for p in drive.task.target_path]
                if len(pts) > 1:
                    pg.draw.lines(surface, (230, 170, 190), False, pts, 1)
            target = drive.world.target_pose
            if target is not None:
                radius = int(drive.config.target_radius * s)
                pg.draw.circle(surface, (200, 20, 120), self.px(target.x, target.y), radius)
        scan = drive.scan
        ends = pose.to_map_frame(scan.laser_points())
        hit = scan.laser_ranges < scan.laser_max_range
        for (x, y), seen in zip(ends, hit, strict=True):
            if seen:
                surface.set_at(self.px(x, y), (220, 30, 30))
        centre = self.px(pose.x, pose.y)
        pg.draw.circle(surface, (42, 157, 143), centre, int(drive.config.robot_radius * s))
        tip = self.px(
            pose.x + drive.config.robot_radius * math.cos(pose.theta),
            pose.y + drive.config.robot_radius * math.sin(pose.theta),
        )
        pg.draw.line(surface, (0, 0, 0), centre, tip, 2)
        if self.font is not None:
            gx, gy = drive.goal_point()
            lines = [
                f"t {drive.world.time:5.1f} s   frames {len(drive.recorder)}   "
                f"speed {drive.last_command.speed:+.2f} m/s   "
                f"turn {math.degrees(drive.last_command.turn):+4.0f} deg   "
                f"to {'goal' if drive.task.task == 'navigate' else 'target'} "
                f"{math.hypot(gx - pose.x, gy - pose.y):.2f} m   hits {drive.collisions}",
                "arrows drive, Shift turns faster, Space stops, Esc/Q saves and quits",
            ]
            y = self.size[1] - self.panel + 6
            for line in lines:
                surface.blit(self.font.render(line, True, (20, 20, 20)), (self.margin, y))
                y += 22


_KEYS = {
    "K_UP": "up",
    "K_DOWN": "down",
    "K_LEFT": "left",
    "K_RIGHT": "right",
    "K_LSHIFT": "shift",
    "K_RSHIFT": "shift",
    "K_SPACE": "stop",
    "K_ESCAPE": "quit",
    "K_q": "quit",
}


def _handle_event(pygame: Any, drive: TeleopDrive, event: Any, keymap: dict[int, str]) -> None:
    if event.type == pygame.QUIT:
        drive.finished = "window"
    elif event.type in (pygame.KEYDOWN, pygame.KEYUP):
        key = keymap.get(event.key)
        if key is not None:
            drive.handle_key(key, event.type == pygame.KEYDOWN)
    elif event.type == pygame.JOYAXISMOTION:
        drive.handle_axis(event.axis, event.value)


@dataclass
class TeleopResult:
    """What :func:`run_teleop` did."""

    path: Path | None  # the trace written (None if no frame was recorded)
    trace: Trace | None
    finished_by: str


def run_teleop(
    map_: Map,
    task: TeleopTask,
    output: str | Path,
    *,
    seed: int | None = None,
    map_file: str = "",
    map_sha256: str = "",
    config: SimConfig | None = None,
    realtime: bool = True,
    max_steps: int | None = None,
    on_tick: Callable[[TeleopDrive, int], None] | None = None,
    command_line: list[str] | None = None,
    scale: float | None = None,
) -> TeleopResult:
    """Open the window, let the person drive until done, and write the trace to ``output``.

    Args:
        realtime: pace control steps to the wall clock (0.5 s each); False steps as fast as the
            loop runs (for tests and scripted input).
        max_steps: stop after this many control steps.
        on_tick: called as ``on_tick(drive, steps_done)`` at the start of every loop pass,
            before events are read (scripted input posts events from here).

    The trace is written whatever ends the drive, Ctrl-C included, if it has a frame.
    """
    output = Path(output)
    if output.suffix != ".npz":
        raise TsrrlcaError(f"-o {output}: expected a file name ending in .npz")
    pygame = _pygame()
    config = config or SimConfig()
    drive = TeleopDrive(map_, task, seed, config)
    keymap = {getattr(pygame, name): key for name, key in _KEYS.items()}
    pygame.display.init()
    pygame.joystick.init()
    sticks = [pygame.joystick.Joystick(i) for i in range(pygame.joystick.get_count())]
    if scale is None:
        scale = min(60.0, 1100.0 / map_.width, 700.0 / map_.height)
    view = _View(pygame, map_, scale)
    screen = pygame.display.set_mode(view.size)
    pygame.display.set_caption(f"tsrrlca teleop: {task.task} on {map_.name}")
    clock = pygame.time.Clock()
    steps = 0
    next_step = time.monotonic()
    try:
        while drive.finished is None:
            if on_tick is not None:
                on_tick(drive, steps)
            for event in pygame.event.get():
                _handle_event(pygame, drive, event, keymap)
            if drive.finished is not None:
                break
            if not drive.started:
                next_step = time.monotonic()
            elif not realtime or time.monotonic() >= next_step:
                drive.control_step()
                steps += 1
                next_step += config.dt
                if max_steps is not None and steps >= max_steps and drive.finished is None:
                    drive.finished = "steps"
            view.draw(screen, drive)
            pygame.display.flip()
            if realtime:
                clock.tick(FPS)
    except KeyboardInterrupt:
        drive.finished = "interrupt"
    finally:
        del sticks
        pygame.display.quit()
        pygame.quit()
    if len(drive.recorder) == 0:
        return TeleopResult(None, None, drive.finished or "key")
    trace = drive.trace(seed, map_file, map_sha256, command_line)
    return TeleopResult(write_trace(trace, output), trace, drive.finished or "key")
