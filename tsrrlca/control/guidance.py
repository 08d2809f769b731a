"""Guidance in r-states the trace DB does not hold: teachers, and storing what they teach.

Section 7.2 of the paper: a policy learned on Map 1 is run on Maps 2 and 3; "when the robot
reached an unseen r-state, it asked the user for guidance. Through a joystick, the user
indicates the robot which r-action to execute in the unseen r-state and the robot saves this
new r-state-r-action pair in the DB." A :class:`Teacher` answers one
:class:`GuidanceRequest` with an :class:`~tsrrlca.relational.rstate.RAction`:

* :class:`AutomaticTeacher`, for unattended runs: the demonstrator's command for the moment
  (:meth:`~tsrrlca.traces.demonstrator.Demonstrator.command_for`, nominal style) turned into an
  r-action by the same predicates that describe a demonstration's odometry (the frame's
  landmarks and goal with the command's speed and turn), exactly as rQ-learning's teacher.
  The r-action keeps the command's numbers (``go(front, 0.42)``, ``turn(slight-left, 12.5)``),
  so the continuous policy later regresses on what the teacher really did.
* :class:`PromptTeacher`, for a person at a terminal: shows the r-state and offers the paper's
  8 r-actions (Section 7.1); the answer is stored with the numbers it is executed with
  (0.5 m/s, 45/90/135 degrees).
* Anything else with a ``guide(request)`` method and a ``name``: this is the hook for another
  input device (a joystick window, a remote operator).

:class:`GuidanceStore` adds each taught pair to the persistent trace DB as soon as it is given
(one :meth:`TraceDB.add`, flushed to the journal before it returns, so a crash right after
loses nothing), as a frame of the trace ``guidance-<teacher>-<task>-<map>``.

Units: metres, seconds, radians; degrees in r-action turns (as the paper shows them).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from typing import Protocol, TextIO

from tsrrlca.errors import TsrrlcaError
from tsrrlca.learning.actions import ALL_RACTIONS, RACTION_NAMES, action_label
from tsrrlca.learning.episodes import Task
from tsrrlca.perception import Percept
from tsrrlca.pipeline import frame_facts
from tsrrlca.relational.prolog import PrologBridge
from tsrrlca.relational.rstate import Go, RAction, RActionKey, RState, Turn
from tsrrlca.relational.trace_db import Register, TraceDB
from tsrrlca.sim.geometry import Pose
from tsrrlca.traces.demonstrator import Demonstrator, PlanningError, TaskState

#: The teachers ``tsrrlca run --teacher`` offers.
TEACHERS = ("auto", "prompt", "none")


class GuidanceAbortedError(TsrrlcaError):
    """The person at the prompt stopped the run."""


@dataclass(frozen=True)
class GuidanceRequest:
    """What a teacher is asked about: the robot in an r-state the DB does not hold.

    Attributes:
        rstate: the robot's r-state (with its numbers).
        percept: the frame's landmarks and place (to describe the teacher's command).
        task: the task being run.
        pose: the robot's pose (map frame; the automatic teacher plans from it, as the
            person would look at the robot).
        goal_distance, goal_bearing: the goal as the robot perceives it (m, rad).
        target_pose: the followed target's pose (following only).
        speed: the robot's forward speed now (m/s).
        step: the control step of the run.
    """

    rstate: RState
    percept: Percept
    task: Task
    pose: Pose
    goal_distance: float
    goal_bearing: float
    target_pose: Pose | None = None
    speed: float = 0.0
    step: int = 0


class Teacher(Protocol):
    """Answers guidance requests; ``name`` tags the DB trace of the pairs it teaches."""

    name: str

    def guide(self, request: GuidanceRequest) -> RAction | None:
        """The r-action to execute in ``request.rstate``, or None when there is no answer."""
        ...


def executed_raction(action: RActionKey) -> RAction:
    """The r-action ``action`` with the numbers it is executed with (Section 5.1)."""
    go, turn = Go(action.go), Turn(action.turn)
    return RAction(go, go.speed, turn, turn.degrees)


class AutomaticTeacher:
    """The demonstrator as the teacher (see the module docstring).

    Args:
        demonstrator: plans on the map the robot runs in.
        prolog: the bridge whose predicates describe the command.
    """

    name = "auto"

    def __init__(self, demonstrator: Demonstrator, prolog: PrologBridge) -> None:
        self.demonstrator = demonstrator
        self.prolog = prolog

    def guide(self, request: GuidanceRequest) -> RAction | None:
        """The demonstrator's command now, as an r-action; None if it cannot plan from here."""
        task = request.task
        state = TaskState(
            pose=request.pose,
            task=task.kind,
            goal=task.goal,
            target_pose=request.target_pose,
            speed=request.speed,
            target_speed=task.target_speed,
        )
        try:
            command = self.demonstrator.command_for(state)
        except PlanningError:
            return None
        facts = frame_facts(
            request.percept,
            request.goal_distance,
            request.goal_bearing,
            command.speed,
            command.turn,
        )
        rstate, raction = self.prolog.rstate_raction(facts)
        assert rstate.key == request.rstate.key, "the teacher describes the robot's own frame"
        return raction


def _choices() -> dict[str, RActionKey]:
    """What the prompt accepts for each r-action: its number (1-8) or its name."""
    choices: dict[str, RActionKey] = {}
    for number, action in enumerate(ALL_RACTIONS, start=1):
        choices[str(number)] = action
        choices[RACTION_NAMES[action]] = action
    return choices


class PromptTeacher:
    """A person at a terminal chooses one of the paper's 8 r-actions.

    Args:
        input: where answers are read from (default standard input).
        output: where the question is written (default standard output).
        attempts: unusable answers accepted before giving up on the request.
    """

    name = "prompt"

    def __init__(
        self, input: TextIO | None = None, output: TextIO | None = None, attempts: int = 5
    ) -> None:
        self.input = input or sys.stdin
        self.output = output or sys.stdout
        self.attempts = attempts
        self._choices = _choices()

    def question(self, request: GuidanceRequest) -> str:
        """The text shown for ``request``: the r-state and the numbered r-actions."""
        lines = [
            f"step {request.step}: an r-state the DB does not hold; which r-action?",
            request.rstate.notation(),
        ]
        for number, action in enumerate(ALL_RACTIONS, start=1):
            speed, turn = Go(action.go).speed, Turn(action.turn).degrees
            lines.append(
                f"  {number}  {RACTION_NAMES[action]:<13} {action_label(action):<22} "
                f"{speed:+.1f} m/s, {turn:+.0f} deg"
            )
        lines.append("answer 1-8 or a name (q stops the run): ")
        return "\n".join(lines)

    def guide(self, request: GuidanceRequest) -> RAction | None:
        """Ask until a usable answer comes; None after ``attempts`` unusable ones.

        Raises:
            GuidanceAbortedError: the answer is ``q`` or the input has ended.
        """
        self.output.write(self.question(request))
        self.output.flush()
        for _ in range(self.attempts):
            line = self.input.readline()
            if not line:
                raise GuidanceAbortedError("guidance: the input ended; run stopped")
            answer = line.strip().lower()
            if answer in ("q", "quit"):
                raise GuidanceAbortedError("guidance: stopped at the prompt")
            action = self._choices.get(answer)
            if action is not None:
                return executed_raction(action)
            self.output.write(f"{answer!r} is not an r-action; answer 1-8 or a name: ")
            self.output.flush()
        return None


class GuidanceStore:
    """Adds taught r-state/r-action pairs to the open trace DB, one at a time.

    Frames of the guidance trace are numbered on from the highest one the DB already holds
    for it, so pairs taught in earlier runs are kept and never collide.

    Args:
        db: the open trace DB.
        trace: the name of the guidance trace.
        prolog: the bridge the DB is open in.
    """

    def __init__(self, db: TraceDB, trace: str, prolog: PrologBridge) -> None:
        self.db = db
        self.trace = trace
        #: The frame number the next taught pair gets.
        self.next_frame: int = db.next_frame(trace)

    def add(self, rstate: RState, raction: RAction) -> Register:
        """Store one pair now (flushed to the DB's journal before returning)."""
        register = Register(rstate, raction, self.trace, self.next_frame)
        self.db.add([register])
        self.next_frame += 1
        return register


def guidance_trace(teacher: str, task: str, map_name: str) -> str:
    """The DB trace that holds the pairs ``teacher`` taught for ``task`` on ``map_name``."""
    return f"guidance-{teacher}-{task}-{map_name}"
