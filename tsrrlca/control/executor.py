"""Running a learned policy: navigation to a goal or following a moving target, in any map.

Each control step (0.5 s) the robot reads its laser and sonars, perceives landmarks and its
place, and the Prolog predicates give its r-state (:func:`tsrrlca.pipeline.observe`, with the
goal as the robot perceives it). Then:

1. **Which r-action** (the discrete choice, stage 1). In an r-state the trace DB holds (a
   *known* r-state), the saved policy's greedy r-action (:meth:`Policy.choose`); a known
   r-state the policy never visited gets the DB's most demonstrated r-action there. An r-state
   taught during this run gets the taught r-action. An r-state the DB does not hold but the
   policy met while learning (its Q-table holds it: the learner gave it the r-actions of a
   similar r-state) is *learned*: the policy's greedy r-action there, as the learners'
   held-out evaluation does (:attr:`ExecutorOptions.learned`). In an *unknown* r-state
   (neither), optionally the r-action of the most similar known r-state
   (:mod:`tsrrlca.relational.similar`); otherwise the robot asks its teacher
   (:mod:`tsrrlca.control.guidance`), stores the answer in the persistent DB at once, counts
   it, and from then on that r-state is known and its choice is the taught r-action. Without
   a teacher (or when it has no answer) one of the paper's 8 r-actions is drawn at random, as
   the learning curves' evaluation does.
2. **How it is executed.** *Discrete* (the paper's first stage): go 0.5 / 0 / -0.5 m/s and
   turn 0 / +-45 / +-90 / +-135 degrees over the step. *Continuous* (the second stage): the
   same discrete r-action refined by locally weighted regression over the DB's registers of
   the r-state (:func:`tsrrlca.control.lwr.continuous_action`: triangulation, Gaussian
   weights, clamped to the robot's limits of 0.7 m/s and 150 degrees per step). Acting as a
   similar r-state, or in a learned r-state (which has no registers of its own), the
   regression runs over the most similar known r-state's registers.

**When the continuous action is recomputed.** The paper recomputes it "every time the robot
reaches a new r-state". By default (:attr:`Recompute.STEP`) it is recomputed at every control
step instead: the r-state key (place, doors, goal) is coarse, so one r-state often spans
metres of travel, and the regression's weights depend on where the robot is relative to the
demonstrations, which changes by up to 0.35 m per step; holding one command for a whole
r-state means, for instance, turning at the same rate until the key changes. A decision costs
a few milliseconds, far below the 0.5 s control period (``benchmarks/bench_decision.py``).
:attr:`Recompute.RSTATE` is the paper's literal rule: the decision and the command are kept
while the r-state key stays the same.

A run ends when the task is reached or at the step limit (a failure). **Success**:
navigation, the robot's centre within 0.5 m of the goal; following, the target has come to
the end of its path and the gap between the two discs is at most 0.5 m (the learners' test,
:meth:`TaskWorld.reached`), within the step limit. Hits do not end a run; they are counted.
The run records the true poses (for evaluation only: the robot never sees them), the
discrete and the executed commands, hits, the proximity penalty of every pose
(:mod:`tsrrlca.control.metrics`: from the robot's surface to the map's nearest wall or
obstacle), where each decision came from, and the guidance given; :func:`save_run` writes it
as JSON, atomically.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import Any

import numpy as np

from tsrrlca.atomic import atomic_write_json
from tsrrlca.control.guidance import GuidanceRequest, GuidanceStore, Teacher, guidance_trace
from tsrrlca.control.lwr import LWROptions, RegisterSet, continuous_action
from tsrrlca.control.metrics import (
    RunMetrics,
    path_length,
    proximity_penalty,
    run_metrics,
    surface_clearance,
)
from tsrrlca.control.stuck import StuckDetector, StuckRule
from tsrrlca.errors import TsrrlcaError
from tsrrlca.learning.actions import (
    ALL_RACTIONS,
    STANDSTILL,
    command_of,
    demonstrated_order,
)
from tsrrlca.learning.episodes import FRONT_STEP, Rewards, Task, TaskWorld, step_limit
from tsrrlca.learning.policy import Policy
from tsrrlca.perception import PlaceClassifier
from tsrrlca.pipeline import Observation, observe
from tsrrlca.relational.prolog import PrologBridge
from tsrrlca.relational.prolog import bridge as default_bridge
from tsrrlca.relational.rstate import Go, RActionKey, RState, RStateKey, Turn
from tsrrlca.relational.similar import SimilarRState, most_similar
from tsrrlca.relational.trace_db import TraceDB
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.maps import Map
from tsrrlca.sim.world import SimConfig, World
from tsrrlca.traces.demonstrator import FOLLOW_BAND, Demonstrator, HumanStyle
from tsrrlca.traces.planner import Planner, PlanningError
from tsrrlca.traces.route import GoalRelation, GoalView, Route
from tsrrlca.traces.safety import Safety, safe_command

RUN_FORMAT = "tsrrlca-run"
RUN_VERSION = 1
MODES = ("discrete", "continuous")


class Recompute(StrEnum):
    """When the continuous action is recomputed (module docstring)."""

    STEP = "step"
    RSTATE = "rstate"


class Source(StrEnum):
    """Where a step's r-action came from."""

    POLICY = "policy"  # the policy's greedy r-action in a known r-state
    DEMONSTRATED = "demonstrated"  # known r-state the policy does not hold: most demonstrated
    TAUGHT = "taught"  # an r-state taught earlier in this run
    GUIDANCE = "guidance"  # asked the teacher now
    SIMILAR = "similar"  # the r-action of the most similar known r-state
    LEARNED = "learned"  # an r-state met while learning, not in the DB: the policy's choice
    HELD = "held"  # a turn on the spot kept from the last step instead of turning back
    UNKNOWN = "unknown"  # no teacher, no similar r-state: drawn at random
    DEMONSTRATOR = "demonstrator"  # the demonstrator drove (reference runs)


@dataclass(frozen=True)
class ExecutorOptions:
    """How a policy is run.

    Attributes:
        continuous: refine the discrete r-action by LWR (stage 2) instead of executing it.
        recompute: when the continuous action is recomputed.
        similar: in an unknown r-state, act as the most similar known one before asking.
        learned: an r-state the DB does not hold but the policy's Q-table does (met while
            learning) gets the policy's greedy r-action, and counts as met; off: it is
            unknown, as an r-state never met.
        min_shared: landmark descriptions a similar r-state must share (>= 0).
        lwr: kernel, combination, registers, triangulation and limits of the regression.
        step_factor, step_extra: the step limit is ``step_factor`` times the steps of going
            straight (navigation: the Manhattan distance in 0.25 m steps, or the route planned
            on the map where that is longer; following: the target's path at its speed) plus
            ``step_extra`` (:func:`run_step_limit`).
        goal_tolerance: the success distance (m; see the module docstring).
        stuck: ask the teacher also when the run makes no progress (:mod:`tsrrlca.control.stuck`),
            and let it drive for a short stretch; None: only in unknown r-states (the paper).
        safety: the safety layer under the policy (:mod:`tsrrlca.traces.safety`): ``slow``
            the forward speed or ``steer`` around what the laser says the step would touch;
            ``off``: the command as the policy gives it.
        hold_turn: a turn on the spot is kept for up to this many steps when the next
            r-state's choice is a turn on the spot the other way (:func:`held_turn`: the
            robot then turns on until it faces a way its policy drives), instead of turning
            back and forth between two r-states; 0: every step's choice as it comes.
    """

    continuous: bool = False
    recompute: Recompute = Recompute.STEP
    similar: bool = False
    learned: bool = True
    min_shared: int = 1
    lwr: LWROptions = field(default_factory=LWROptions)
    step_factor: float = 3.0
    step_extra: int = 40
    goal_tolerance: float = 0.5
    stuck: StuckRule | None = None
    safety: Safety = Safety.OFF
    hold_turn: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "recompute", Recompute(self.recompute))
        object.__setattr__(self, "safety", Safety(self.safety))
        if not isinstance(self.hold_turn, int) or self.hold_turn < 0:
            raise ValueError(f"hold_turn: expected an integer >= 0, got {self.hold_turn!r}")
        if not isinstance(self.min_shared, int) or self.min_shared < 0:
            raise ValueError(f"min_shared: expected an integer >= 0, got {self.min_shared!r}")
        if not (self.step_factor > 0.0 and self.step_extra >= 0):
            raise ValueError(
                f"step_factor, step_extra: expected > 0 and >= 0, got {self.step_factor!r}, "
                f"{self.step_extra!r}"
            )

    @property
    def mode(self) -> str:
        return "continuous" if self.continuous else "discrete"


@dataclass(frozen=True)
class Decision:
    """The r-action of one step and where it came from.

    Attributes:
        action: the discrete r-action.
        source: where it came from.
        key: the r-state acted as: the robot's own, or the similar one.
        shared: descriptions shared with the similar r-state (0 otherwise).
    """

    action: RActionKey
    source: Source
    key: RStateKey
    shared: int = 0


@dataclass(frozen=True)
class GuidanceEvent:
    """One step the teacher answered, and why it was asked.

    Attributes:
        reason: ``unknown`` (an r-state the DB does not hold) or ``stuck`` (the run made no
            progress, :mod:`tsrrlca.control.stuck`).
        continued: a later step of a stuck stretch: the teacher still drives, nobody is asked
            again (a request is counted once, at its first step).
    """

    step: int
    key: RStateKey
    action: RActionKey | None
    trace: str | None
    frame: int | None
    seconds: float
    reason: str = "unknown"
    continued: bool = False

    def to_json(self) -> dict[str, Any]:
        return {
            "step": self.step,
            "rstate": _key_json(self.key),
            "raction": None if self.action is None else list(self.action),
            "register": None if self.trace is None else [self.trace, self.frame],
            "seconds": self.seconds,
            "reason": self.reason,
            "continued": self.continued,
        }


@dataclass
class RunResult:
    """One run, as recorded. ``N`` steps; arrays are per step unless said otherwise.

    Attributes:
        map: the map's name.
        task: the task.
        mode: ``discrete``, ``continuous`` or ``demonstrator``.
        success: reached within the step limit.
        steps, step_limit: steps taken and allowed.
        poses: ``(N + 1, 3)`` true poses (x, y m, theta rad): the start, then after each step.
        times: ``(N + 1,)`` simulated time of each pose (s).
        discrete: the discrete r-action of each step (None for the demonstrator).
        commands: ``(N, 2)`` the command sent (speed m/s, turn rad per step).
        executed: ``(N, 2)`` what the simulator executed after its limits.
        hits: ``(N,)`` whether each step hit something.
        clearance: ``(N + 1,)`` gap (m) from the robot's surface to the map at each pose.
        penalty: ``(N + 1,)`` proximity penalty of each pose.
        sources: where each step's r-action came from.
        known: ``(N,)`` whether the step's r-state had been met when the robot came to it:
            the DB held it, or (:attr:`ExecutorOptions.learned`) the policy met it while
            learning.
        decision_seconds: ``(N,)`` wall time of each decision: perception, the r-state in
            Prolog, the DB look-up, triangulation and LWR (guidance time excluded).
        registers_used: ``(N,)`` DB registers with a weight above 0 in each step's
            regression (0 for discrete steps).
        guidance: the guidance requests, in order.
        similar_steps: steps that acted as a similar r-state.
        target: ``(N + 1, 2)`` the followed target's position (following only).
        metrics: path length, time, penalty, hits, smoothness.
        info: the run's settings (policy, DB, teacher, options, seed).
        shared: ``(N,)`` landmark descriptions shared with the similar r-state a step acted
            as (0 for other steps).
    """

    map: str
    task: Task
    mode: str
    success: bool
    steps: int
    step_limit: int
    poses: np.ndarray
    times: np.ndarray
    discrete: list[RActionKey | None]
    commands: np.ndarray
    executed: np.ndarray
    hits: np.ndarray
    clearance: np.ndarray
    penalty: np.ndarray
    sources: list[str]
    known: np.ndarray
    decision_seconds: np.ndarray
    registers_used: np.ndarray
    guidance: list[GuidanceEvent]
    metrics: RunMetrics
    target: np.ndarray | None = None
    info: dict[str, Any] = field(default_factory=dict)
    shared: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))

    @property
    def guidance_count(self) -> int:
        """Requests the teacher answered (the paper's Table 3 counts these): one per unknown
        r-state asked about, one per stuck stretch."""
        return sum(1 for g in self.guidance if g.action is not None and not g.continued)

    @property
    def stuck_count(self) -> int:
        """Stuck stretches in which the teacher drove."""
        return sum(1 for g in self.guidance if g.reason == "stuck" and not g.continued)

    @property
    def taught_count(self) -> int:
        """Pairs the teacher taught (every step it answered)."""
        return sum(1 for g in self.guidance if g.action is not None)

    @property
    def similar_steps(self) -> int:
        return sum(1 for s in self.sources if s == Source.SIMILAR)

    @property
    def learned_steps(self) -> int:
        """Steps in r-states met while learning that the DB does not hold."""
        return sum(1 for s in self.sources if s == Source.LEARNED)

    @property
    def unknown_steps(self) -> int:
        return sum(1 for s in self.sources if s == Source.UNKNOWN)

    @property
    def held_steps(self) -> int:
        """Steps that kept the last step's turn on the spot (:func:`held_turn`)."""
        return sum(1 for s in self.sources if s == Source.HELD)

    def following(self) -> dict[str, Any] | None:
        """Following only: distance to the target (centres, m) and the share of poses within
        the demonstrator's band (0.5-2.0 m)."""
        if self.target is None:
            return None
        d = np.hypot(*(self.target - self.poses[:, :2]).T)
        lo, hi = FOLLOW_BAND
        return {
            "distance_mean_m": float(d.mean()),
            "distance_max_m": float(d.max()),
            "distance_final_m": float(d[-1]),
            "in_band_fraction": float(np.mean((d >= lo) & (d <= hi))),
            "band_m": [lo, hi],
        }

    def summary(self) -> dict[str, Any]:
        """The headline figures (what ``tsrrlca run --json`` prints)."""
        m = self.metrics
        summary = {
            "success": self.success,
            "time_s": m.time_s,
            "path_length_m": m.path_length_m,
            "penalty": m.penalty,
            "hits": m.hits,
            "guidance": self.guidance_count,
            "stuck": self.stuck_count,
            "taught": self.taught_count,
            "similar_steps": self.similar_steps,
            "learned_steps": self.learned_steps,
            "unknown_steps": self.unknown_steps,
            "held_steps": self.held_steps,
            "steps": self.steps,
            "step_limit": self.step_limit,
            "mode": self.mode,
            "task": self.task.kind,
            "map": self.map,
            "smoothness_turn_change_deg": m.smoothness.turn_change_deg,
            "penalty_centre": m.penalty_centre,
        }
        if len(self.decision_seconds):
            summary["decision_ms_median"] = float(np.median(self.decision_seconds) * 1e3)
            summary["decision_ms_max"] = float(np.max(self.decision_seconds) * 1e3)
        follow = self.following()
        if follow is not None:
            summary["following"] = follow
        return summary

    def to_json(self) -> dict[str, Any]:
        return {
            "format": RUN_FORMAT,
            "version": RUN_VERSION,
            "summary": self.summary(),
            "map": self.map,
            "task": self.task.to_json(),
            "mode": self.mode,
            "info": self.info,
            "metrics": self.metrics.to_json(),
            "guidance": [g.to_json() for g in self.guidance],
            "steps": {
                "pose": self.poses.tolist(),
                "time": self.times.tolist(),
                "clearance": self.clearance.tolist(),
                "penalty": self.penalty.tolist(),
                "target": None if self.target is None else self.target.tolist(),
                "discrete": [None if a is None else list(a) for a in self.discrete],
                "command": self.commands.tolist(),
                "executed": self.executed.tolist(),
                "hit": self.hits.tolist(),
                "source": list(self.sources),
                "known": self.known.tolist(),
                "decision_seconds": self.decision_seconds.tolist(),
                "registers_used": self.registers_used.tolist(),
                "shared": self.shared.tolist(),
            },
        }


def save_run(result: RunResult, path: str | Path) -> Path:
    """Write ``result`` to ``path`` as JSON, atomically."""
    return atomic_write_json(path, result.to_json(), indent=None)


def load_run_json(path: str | Path) -> dict[str, Any]:
    """A saved run's JSON (checked for its format).

    Raises:
        TsrrlcaError: not a readable run file.
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise TsrrlcaError(f"{path}: cannot read the run ({exc})") from None
    if not isinstance(data, dict) or data.get("format") != RUN_FORMAT:
        raise TsrrlcaError(f"{path}: field 'format': expected {RUN_FORMAT!r}")
    return data


def turn_on_the_spot(action: RActionKey) -> int:
    """+1 for an r-action that turns left on the spot (``go`` nil), -1 right, 0 any other."""
    if action.go != Go.NIL.value or action.turn == Turn.NIL.value:
        return 0
    return 1 if Turn(action.turn).degrees > 0 else -1


#: Decisions a held turn never replaces: what the teacher said, now or earlier in the run.
_OBEYED = frozenset({Source.GUIDANCE, Source.TAUGHT})


def held_turn(previous: Decision | None, decision: Decision) -> Decision | None:
    """The last step's turn on the spot, kept (source :attr:`Source.HELD`), when ``decision``
    would turn on the spot the other way right after it; None when ``decision`` stands.

    Two neighbouring r-states whose greedy choices are ``(nil, left)`` and ``(nil, right)``
    turn the robot back and forth on the spot for ever: each turn takes it into the other
    r-state. Keeping the turn going (hysteresis on the r-action) carries it on through the
    second r-state to a heading where its policy drives. The teacher's answers are never
    replaced.

    >>> left = Decision(RActionKey("nil", "left"), Source.POLICY, ())
    >>> right = Decision(RActionKey("nil", "slight-right"), Source.POLICY, ("other",))
    >>> held_turn(left, right)
    Decision(action=RActionKey(go='nil', turn='left'), source=<Source.HELD: 'held'>, \
key=('other',), shared=0)
    >>> held_turn(left, left) is None
    True
    """
    if previous is None or decision.source in _OBEYED:
        return None
    before, now = turn_on_the_spot(previous.action), turn_on_the_spot(decision.action)
    if before == 0 or now != -before:
        return None
    return Decision(previous.action, Source.HELD, decision.key, decision.shared)


def _key_json(key: RStateKey) -> dict[str, Any]:
    """An r-state key as JSON: field by field, tuples as lists."""
    return {name: _plain(value) for name, value in key._asdict().items()}


def _plain(value: Any) -> Any:
    return [_plain(v) for v in value] if isinstance(value, tuple) else value


def policy_goal_relation(policy: Policy) -> GoalRelation:
    """The goal a policy's navigation r-states relate to (``far`` for policies learned before
    the setting existed)."""
    return GoalRelation.parse(
        str(policy.parameters.get("goal_relation", GoalRelation.FAR.value)),
        "policy parameter 'goal_relation'",
    )


def run_step_limit(
    task: Task, options: ExecutorOptions, dt: float = 0.5, planner: Planner | None = None
) -> int:
    """The step limit of a run of ``task`` (see :class:`ExecutorOptions`). Navigation with
    the map's ``planner``: the longer of the Manhattan distance and the planned route, so that
    a goal behind walls, whose route winds round them, gets its route's steps."""
    limit = step_limit(task, options.step_factor, dt, options.step_extra)
    if planner is None or task.kind != "navigate":
        return limit
    assert task.goal is not None
    try:
        route = planner.plan(np.asarray(task.start.xy), np.asarray(task.goal, dtype=float))
    except PlanningError:
        return limit
    steps = path_length(route) / FRONT_STEP
    return max(limit, math.ceil(options.step_factor * steps) + options.step_extra)


# ------------------------------------------------------------------------------ the executor


class PolicyExecutor:
    """Runs a saved r-state policy with a trace DB on one map.

    Args:
        map: the building to run in (any map: the policy needs no re-learning).
        policy: a policy over r-states (``tsrrlca`` or ``rrl``), for the task to run.
        db: the open trace DB: its r-states are the known ones, its registers feed the
            regression, and taught pairs are added to it.
        prolog: the bridge the DB is open in (default: the process's).
        teacher: who answers in unknown r-states (None: nobody; random r-actions there).
        options: discrete or continuous, recomputation, similar r-states, step limit.
        sim_config: the simulator's numbers.
        classifier: perception's place classifier (default: perception's own).
        planner: the map's planner, for a policy whose navigation r-states relate to the
            route's sub-goal (default: the demonstrator's planner on ``map``).
    """

    def __init__(
        self,
        map: Map,
        policy: Policy,
        db: TraceDB,
        *,
        prolog: PrologBridge | None = None,
        teacher: Teacher | None = None,
        options: ExecutorOptions | None = None,
        sim_config: SimConfig | None = None,
        classifier: PlaceClassifier | None = None,
        planner: Planner | None = None,
    ) -> None:
        if policy.state_kind != "rstate":
            raise TsrrlcaError(
                f"policy of method {policy.method!r}: its states are {policy.state_kind}s; "
                "only r-state policies (tsrrlca, rrl) run in other maps"
            )
        self.map = map
        self.policy = policy
        self.db = db
        self.prolog = prolog or default_bridge()
        self.teacher = teacher
        self.options = options or ExecutorOptions()
        self.sim_config = sim_config or SimConfig()
        self.classifier = classifier
        relation = policy_goal_relation(policy)
        if relation is not GoalRelation.FAR and planner is None:
            planner = Demonstrator(map, sim_config=self.sim_config).planner()
        #: What the robot perceives of its goal: the policy's goal relation on this map.
        self.goal_view = GoalView(relation, planner=planner)
        #: The known r-states and their r-actions, most demonstrated first.
        self.offered: dict[RStateKey, tuple[RActionKey, ...]] = {
            key: demonstrated_order(db.ractions(key)) for key in db.rstate_keys()
        }
        #: r-states taught in this executor's runs -> the taught r-action.
        self.taught: dict[RStateKey, RActionKey] = {}
        self._registers: dict[RStateKey, RegisterSet] = {}
        self._similar: dict[RStateKey, SimilarRState | None] = {}
        self.store = (
            GuidanceStore(db, guidance_trace(teacher.name, policy.task, map.name), self.prolog)
            if teacher is not None
            else None
        )

    # ------------------------------------------------------------------ decisions
    def known(self, key: RStateKey) -> bool:
        """Whether the DB holds a register of the r-state ``key`` (including pairs taught)."""
        return key in self.offered

    def learned(self, key: RStateKey) -> bool:
        """Whether (with :attr:`ExecutorOptions.learned`) the policy met the r-state ``key``
        while learning: its Q-table holds it (the DB may not)."""
        return self.options.learned and key in self.policy.qtable

    def known_choice(self, key: RStateKey) -> tuple[RActionKey, Source]:
        """The r-action in the known r-state ``key``: a taught r-state's taught r-action, else
        the policy's greedy one, else the most demonstrated one other than standing still
        (the learner leaves standing still out unless told otherwise), else standing still."""
        if key in self.taught:
            return self.taught[key], Source.TAUGHT
        choice = self.policy.choose(key)
        if choice is not None:
            return choice, Source.POLICY
        offered = self.offered[key]
        moving = [a for a in offered if a != STANDSTILL]
        return (moving or list(offered))[0], Source.DEMONSTRATED

    def similar_to(self, rstate: RState) -> SimilarRState | None:
        """The most similar known r-state (cached per unknown r-state until the DB grows)."""
        key = rstate.key
        if key not in self._similar:
            self._similar[key] = most_similar(
                rstate, min_shared=self.options.min_shared, prolog=self.prolog
            )
        return self._similar[key]

    def teach(
        self,
        rstate: RState,
        request: GuidanceRequest,
        *,
        reason: str = "unknown",
        continued: bool = False,
    ) -> GuidanceEvent:
        """Ask the teacher about ``rstate``; store and remember an answer."""
        assert self.teacher is not None and self.store is not None
        started = time.perf_counter()
        raction = self.teacher.guide(request)
        trace = frame = None
        if raction is not None:
            register = self.store.add(rstate, raction)
            trace, frame = register.trace, register.frame
            was_known = rstate.key in self.offered
            known = self.offered.get(rstate.key, ())
            self.offered[rstate.key] = (
                *known,
                *((raction.key,) if raction.key not in known else ()),
            )
            if not (reason == "stuck" and was_known):
                # a known r-state keeps the policy's choice: the stretch got the robot out of
                # one pose of it, and the pair it taught joins the DB for the regression
                self.taught[rstate.key] = raction.key
            self._registers.pop(rstate.key, None)
            self._similar.clear()
        return GuidanceEvent(
            request.step,
            rstate.key,
            None if raction is None else raction.key,
            trace,
            frame,
            time.perf_counter() - started,
            reason,
            continued,
        )

    # ------------------------------------------------------------------ commands
    def register_set(self, key: RStateKey) -> RegisterSet:
        """The DB's registers of ``key``, prepared for the regression (cached)."""
        registers = self._registers.get(key)
        if registers is None:
            registers = RegisterSet.from_registers(self.db.registers(key), self.options.lwr)
            self._registers[key] = registers
        return registers

    def command(self, rstate: RState, decision: Decision) -> tuple[float, float, int]:
        """``(speed m/s, turn rad, registers used)`` that execute ``decision`` in ``rstate``."""
        if not self.options.continuous:
            speed, turn = command_of(decision.action)
            return speed, turn, 0
        registers = self.register_set(decision.key)
        action = continuous_action(
            rstate, decision.action, registers, self.options.lwr, key=decision.key
        )
        return action.speed, action.turn_rad, action.n_used

    # ------------------------------------------------------------------ running
    def run(
        self,
        task: Task,
        rng: np.random.Generator,
        *,
        max_steps: int | None = None,
        on_step: Callable[[int, Decision], None] | None = None,
        info: dict[str, Any] | None = None,
    ) -> RunResult:
        """Run ``task`` until it is reached or the step limit.

        Args:
            task: the task (its kind must be the policy's task).
            rng: source of the sensor noise and of random r-actions in unknown r-states.
            max_steps: the step limit (default :func:`run_step_limit`).
            on_step: called after each decision with the step number and the decision.
            info: extra settings to record with the run.

        Raises:
            TsrrlcaError: the task is not the policy's.
        """
        if task.kind != self.policy.task:
            raise TsrrlcaError(
                f"task {task.kind!r}: the policy was learned for {self.policy.task!r}"
            )
        noise, choices = rng.spawn(2)
        limit = (
            max_steps
            if max_steps is not None
            else run_step_limit(task, self.options, self.sim_config.dt, self.route().planner)
        )
        env = TaskWorld(
            self.map,
            noise,
            sim_config=self.sim_config,
            rewards=Rewards(goal_tolerance=self.options.goal_tolerance),
            goal_view=self.goal_view,
        )
        env.reset(task)
        log = RunLog(env.world, task.kind == "follow")
        reached = False
        speed_now = 0.0
        last: tuple[RStateKey, Decision, tuple[float, float, int]] | None = None
        rule = self.options.stuck if self.teacher is not None else None
        detector = None if rule is None else StuckDetector(rule, following=task.kind == "follow")
        takeover = 0  # steps the teacher still drives in a stuck stretch
        held = 0  # steps in a row that kept the last turn on the spot
        if detector is not None:
            start = env.world.pose
            detector.update(self.distance_to_go(env, task), False, (start.x, start.y))
        for step in range(limit):
            started = time.perf_counter()
            scan = env.world.scan()
            distance, bearing = env.goal_polar()
            obs = observe(self.prolog, scan, distance, bearing, classifier=self.classifier)
            key = obs.rstate.key
            known = self.known(key)
            met = known or self.learned(key)  # before this step's guidance can add it
            guidance_seconds = 0.0
            if takeover:
                assert rule is not None
                decision, event = self._take_over(
                    obs,
                    env,
                    task,
                    distance,
                    bearing,
                    speed_now,
                    step,
                    choices,
                    continued=takeover < rule.stretch,
                )
                takeover -= 1
                log.guidance.append(event)
                guidance_seconds = event.seconds
                command = self.command(obs.rstate, decision)
                last = (key, decision, command)
            elif (
                last is not None
                and self.options.recompute is Recompute.RSTATE
                and last[0] == key
                and known
            ):
                decision, command = last[1], last[2]
            else:
                decision, event = self._decide(
                    obs, env, task, distance, bearing, speed_now, step, choices
                )
                if event is not None:
                    log.guidance.append(event)
                    guidance_seconds = event.seconds
                kept = (
                    held_turn(last[1] if last else None, decision)
                    if self.options.hold_turn
                    else None
                )
                if kept is not None and held < self.options.hold_turn:
                    decision, held = kept, held + 1
                else:
                    held = 0
                command = self.command(obs.rstate, decision)
                last = (key, decision, command)
            if self.options.safety is not Safety.OFF:
                speed, turn = safe_command(
                    self.options.safety, scan, command[0], command[1], self.sim_config.dt
                )
                command = (speed, turn, command[2])
            decided = time.perf_counter() - started - guidance_seconds
            if on_step is not None:
                on_step(step, decision)
            result = env.world.step(command[0], command[1])
            speed_now = result.odometry.speed
            log.add(decision, command, result.command, result.hit, met, decided)
            if env.reached():
                reached = True
                break
            if detector is not None and not takeover:
                assert rule is not None
                pose = env.world.pose
                if detector.update(self.distance_to_go(env, task), result.hit, (pose.x, pose.y)):
                    takeover = rule.stretch
        return log.result(
            self.map,
            task,
            self.options.mode,
            reached,
            limit,
            self.sim_config,
            {
                "policy": {"method": self.policy.method, "task": self.policy.task},
                "teacher": None if self.teacher is None else self.teacher.name,
                "similar": self.options.similar,
                "min_shared": self.options.min_shared,
                "learned": self.options.learned,
                "goal_relation": self.goal_view.relation.value,
                "recompute": self.options.recompute.value,
                "stuck": None if rule is None else asdict(rule),
                "safety": self.options.safety.value,
                "hold_turn": self.options.hold_turn,
                "lwr": {
                    "kernel": self.options.lwr.kernel.value,
                    "combination": self.options.lwr.combination.value,
                    "registers": self.options.lwr.registers.value,
                    "method": self.options.lwr.triangulation.method.value,
                },
                **(info or {}),
            },
        )

    def _decide(
        self,
        obs: Observation,
        env: TaskWorld,
        task: Task,
        distance: float,
        bearing: float,
        speed: float,
        step: int,
        choices: np.random.Generator,
    ) -> tuple[Decision, GuidanceEvent | None]:
        key = obs.rstate.key
        if self.known(key):
            action, source = self.known_choice(key)
            return Decision(action, source, key), None
        if self.learned(key):  # the regression's registers: the most similar r-state's
            action = self.policy.choose(key)
            assert action is not None, "the policy holds the r-state"
            found = self.similar_to(obs.rstate) if self.options.continuous else None
            if found is None:
                return Decision(action, Source.LEARNED, key), None
            return Decision(action, Source.LEARNED, found.key, found.shared), None
        if self.options.similar:
            found = self.similar_to(obs.rstate)
            if found is not None:
                action, _ = self.known_choice(found.key)
                return Decision(action, Source.SIMILAR, found.key, found.shared), None
        if self.teacher is not None:
            request = _request(obs, env, task, distance, bearing, speed, step)
            event = self.teach(obs.rstate, request)
            if event.action is not None:
                return Decision(event.action, Source.GUIDANCE, key), event
            return self._random(key, choices), event
        return self._random(key, choices), None

    def _take_over(
        self,
        obs: Observation,
        env: TaskWorld,
        task: Task,
        distance: float,
        bearing: float,
        speed: float,
        step: int,
        choices: np.random.Generator,
        *,
        continued: bool,
    ) -> tuple[Decision, GuidanceEvent]:
        """A step of a stuck stretch: the teacher's r-action, taught and stored, whether the
        r-state is known or not (the policy's choice when the teacher has no answer)."""
        request = _request(obs, env, task, distance, bearing, speed, step)
        event = self.teach(obs.rstate, request, reason="stuck", continued=continued)
        if event.action is not None:
            return Decision(event.action, Source.GUIDANCE, obs.rstate.key), event
        key = obs.rstate.key
        if self.known(key):
            action, source = self.known_choice(key)
            return Decision(action, source, key), event
        return self._random(key, choices), event

    def distance_to_go(self, env: TaskWorld, task: Task) -> float:
        """What the stuck detector watches: navigation, the route's cost to the goal on the
        map (m); following, the distance to the target (m)."""
        pose = env.world.pose
        if task.kind == "follow":
            target = env.world.target_pose
            assert target is not None
            return math.hypot(target.x - pose.x, target.y - pose.y)
        assert task.goal is not None
        return self.route().to_go((pose.x, pose.y), task.goal)

    def route(self) -> Route:
        """Routes on this map (the goal view's, or made once from the demonstrator's planner)."""
        if self.goal_view.route is None:
            planner = Demonstrator(self.map, sim_config=self.sim_config).planner()
            self.goal_view = GoalView(self.goal_view.relation, Route(planner))
        assert self.goal_view.route is not None
        return self.goal_view.route

    @staticmethod
    def _random(key: RStateKey, choices: np.random.Generator) -> Decision:
        action = ALL_RACTIONS[int(choices.integers(len(ALL_RACTIONS)))]
        return Decision(action, Source.UNKNOWN, key)


def _request(
    obs: Observation,
    env: TaskWorld,
    task: Task,
    distance: float,
    bearing: float,
    speed: float,
    step: int,
) -> GuidanceRequest:
    """What the teacher is asked about the current frame."""
    return GuidanceRequest(
        rstate=obs.rstate,
        percept=obs.percept,
        task=task,
        pose=env.world.pose,
        goal_distance=distance,
        goal_bearing=bearing,
        target_pose=env.world.target_pose,
        speed=speed,
        step=step,
    )


class RunLog:
    """What a run records, step by step, turned into a :class:`RunResult` at the end.

    Made after the world is reset, it holds the start pose and time (and, ``following``, the
    target's position). After each control step, :meth:`add` records the new true pose, the
    decision (None for a step not decided by the policy, e.g. the demonstrator's or a baseline's:
    its source is then the demonstrator's), the command asked for (speed m/s, turn rad, and a
    third value, the registers the regression used, if any), the command the robot executed,
    whether it hit something, whether the r-state was known, and the seconds the decision took;
    the guidance given goes to :attr:`guidance`. :meth:`result` measures the run on the map and
    returns it. Any driver of ``world`` can use it, so that its runs are saved, measured and
    drawn as the policies' are.
    """

    def __init__(self, world: World, following: bool) -> None:
        self.world = world
        self.poses: list[tuple[float, float, float]] = [_pose_tuple(world.pose)]
        self.times: list[float] = [world.time]
        self.target: list[tuple[float, float]] | None = [] if following else None
        self._add_target()
        self.discrete: list[RActionKey | None] = []
        self.commands: list[tuple[float, float]] = []
        self.executed: list[tuple[float, float]] = []
        self.hits: list[bool] = []
        self.sources: list[str] = []
        self.known: list[bool] = []
        self.decision_seconds: list[float] = []
        self.registers_used: list[int] = []
        self.shared: list[int] = []
        self.guidance: list[GuidanceEvent] = []

    def _add_target(self) -> None:
        if self.target is not None:
            target = self.world.target_pose
            assert target is not None
            self.target.append((target.x, target.y))

    def add(
        self,
        decision: Decision | None,
        command: tuple[float, ...],
        executed_command: tuple[float, float],
        hit: bool,
        known: bool,
        seconds: float,
    ) -> None:
        self.poses.append(_pose_tuple(self.world.pose))
        self.times.append(self.world.time)
        self._add_target()
        self.discrete.append(None if decision is None else decision.action)
        self.sources.append(Source.DEMONSTRATOR.value if decision is None else decision.source)
        self.commands.append((float(command[0]), float(command[1])))
        self.executed.append((float(executed_command[0]), float(executed_command[1])))
        self.hits.append(bool(hit))
        self.known.append(bool(known))
        self.decision_seconds.append(float(seconds))
        self.registers_used.append(int(command[2]) if len(command) > 2 else 0)
        self.shared.append(0 if decision is None else int(decision.shared))

    def result(
        self,
        map: Map,
        task: Task,
        mode: str,
        reached: bool,
        limit: int,
        config: SimConfig,
        info: dict[str, Any],
    ) -> RunResult:
        poses = np.array(self.poses, dtype=float).reshape(-1, 3)
        executed_commands = np.array(self.executed, dtype=float).reshape(-1, 2)
        hits = np.array(self.hits, dtype=bool)
        clearance = surface_clearance(map, poses[:, :2], config.robot_radius)
        metrics = run_metrics(
            map,
            poses,
            executed_commands[:, 0],
            executed_commands[:, 1],
            hits,
            dt=config.dt,
            radius=config.robot_radius,
        )
        return RunResult(
            map=map.name,
            task=task,
            mode=mode,
            success=reached,
            steps=len(self.hits),
            step_limit=limit,
            poses=poses,
            times=np.array(self.times, dtype=float),
            discrete=self.discrete,
            commands=np.array(self.commands, dtype=float).reshape(-1, 2),
            executed=executed_commands,
            hits=hits,
            clearance=clearance,
            penalty=proximity_penalty(clearance),
            sources=self.sources,
            known=np.array(self.known, dtype=bool),
            decision_seconds=np.array(self.decision_seconds, dtype=float),
            registers_used=np.array(self.registers_used, dtype=int),
            guidance=self.guidance,
            metrics=metrics,
            target=None if self.target is None else np.array(self.target, dtype=float),
            info=info,
            shared=np.array(self.shared, dtype=int),
        )


def _pose_tuple(pose: Pose) -> tuple[float, float, float]:
    return float(pose.x), float(pose.y), float(pose.theta)


# ------------------------------------------------------------------------------ the demonstrator


def demonstrator_run(
    map: Map,
    task: Task,
    rng: np.random.Generator,
    *,
    sim_config: SimConfig | None = None,
    options: ExecutorOptions | None = None,
    demonstrator: Demonstrator | None = None,
) -> RunResult:
    """The demonstrator (nominal style: no wobble, no pauses) driving ``task``, recorded and
    measured like a policy's run, for comparison. ``rng`` gives the sensor noise (spawned as
    in :meth:`PolicyExecutor.run`, so the same seed gives the same noise). Following, the
    demonstrator's route is planned from the robot's start to the target's first waypoint,
    then the target's path.

    Success: navigation, the policies' test (within 0.5 m of the goal). Following, the
    demonstrator's own rule, which is not the policies' test: it closes up behind the target
    that has finished its path and stops, as a person would, about 1.2-1.5 m behind it, without
    a collision (``RunResult.following()`` gives the final distance of every run)."""
    config = sim_config or SimConfig()
    options = options or ExecutorOptions()
    demonstrator = demonstrator or Demonstrator(map, sim_config=config)
    noise, _ = rng.spawn(2)
    limit = run_step_limit(task, options, config.dt, demonstrator.planner())
    world = World(map, rng=noise, config=config)
    style = HumanStyle.nominal()
    if task.kind == "navigate":
        assert task.goal is not None
        demo = demonstrator.navigate(world, task.start, task.goal, style, noise, max_steps=limit)
    else:
        assert task.target_path is not None
        lead = demonstrator.planner().plan(task.start.xy, task.target_path[0])
        trail = np.vstack([lead, task.target_path[1:]])
        demo = demonstrator.follow(
            world,
            task.start,
            trail,
            task.target_path,
            task.target_speed,
            style,
            noise,
            max_steps=limit,
        )
    trace = demo.recorder.build(map_name=map.name)
    truth = trace.truth
    poses = np.vstack([truth.poses, np.array(_pose_tuple(world.pose))])
    times = np.append(trace.time, world.time)
    commands = truth.commands.reshape(-1, 2)
    hits = truth.hits.astype(bool)
    target = None
    if task.kind == "follow":
        assert truth.target_poses is not None
        final = world.target_pose
        assert final is not None
        target = np.vstack([truth.target_poses[:, :2], [[final.x, final.y]]])
    clearance = surface_clearance(map, poses[:, :2], config.robot_radius)
    if task.kind == "navigate":
        assert task.goal is not None
        final = math.hypot(poses[-1, 0] - task.goal[0], poses[-1, 1] - task.goal[1])
        success = final <= options.goal_tolerance
    else:
        success = bool(demo.outcome.get("success"))
    n = len(hits)
    return RunResult(
        map=map.name,
        task=task,
        mode="demonstrator",
        success=success,
        steps=n,
        step_limit=limit,
        poses=poses,
        times=times,
        discrete=[None] * n,
        commands=commands,
        executed=commands,
        hits=hits,
        clearance=clearance,
        penalty=proximity_penalty(clearance),
        sources=[Source.DEMONSTRATOR.value] * n,
        known=np.ones(n, dtype=bool),
        decision_seconds=np.zeros(0),
        registers_used=np.zeros(n, dtype=int),
        guidance=[],
        metrics=run_metrics(
            map,
            poses,
            commands[:, 0],
            commands[:, 1],
            hits,
            dt=config.dt,
            radius=config.robot_radius,
        ),
        target=target,
        info={"demonstrator": {"style": "nominal", "outcome": demo.outcome}},
        shared=np.zeros(n, dtype=int),
    )
