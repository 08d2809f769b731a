"""Offline agreement: what a learned policy would do in the frames of a real drive, beside what
the driver did.

A policy learned in simulation meets a real building. Before it drives there, it can be run
*offline* over the frames of a drive imported from the robot's log
(:mod:`tsrrlca.traces.real_logs`): each frame's stored laser (and sonars) goes through
perception and the r-state predicates with the frame's goal, as when the policy runs
(:func:`tsrrlca.pipeline.observe`), and the policy chooses as
:class:`~tsrrlca.control.executor.PolicyExecutor` chooses with no teacher: in an r-state its
DB holds, the greedy r-action (the most demonstrated one when the policy never updated it); in
an r-state never met, the choice of the most similar known r-state (``similar``), or no choice.
The continuous action is the LWR refinement of that choice over the DB's registers
(:func:`tsrrlca.control.lwr.continuous_action`), optionally through a safety layer.

What the driver did is the frame's odometry: its r-action is the odometry described by the
r-state predicates (go from the speed, turn from the heading change per control step), its
continuous action the speed (m/s) and turn rate (rad per control step) themselves.

Per frame (:class:`FrameChoice`) and over a drive (:class:`Agreement`):

* **agreement**: the policy's r-action has the driver's go and a turn at most one class away
  in the order far-right, right, slight-right, nil, slight-left, left, far-left
  (:func:`ractions_agree`); also the exact agreement (same go, same turn) and go alone;
* the **confusion table** of the driver's r-action (rows) against the policy's (columns);
* the **mean absolute errors** of speed (m/s) and turn rate (degrees per second) over the frames
  where the policy chose;
* the **share of frames in r-states never met**: not in the policy's DB.

Going straight ahead in every frame (:func:`straight_choices`) is the yardstick: a driver who
mostly drives down corridors agrees with it often. The flat baseline
(:mod:`tsrrlca.learning.flat_bc`) gets the same measure (:func:`flat_choices`): its command,
described as an r-action with the r-state predicates' bands (:func:`raction_of_command`),
against the driver's. Its features are the readings it was
trained on: the laser read as the 8 m one, and its sonars as no echo when the log has none.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tsrrlca.control.lwr import LWROptions, RegisterSet, continuous_action
from tsrrlca.learning.actions import STANDSTILL, action_label, demonstrated_order
from tsrrlca.learning.cloning import frame_scan
from tsrrlca.learning.policy import Policy
from tsrrlca.pipeline import observe
from tsrrlca.relational.prolog import PrologBridge
from tsrrlca.relational.rstate import Go, RActionKey, RState, RStateKey, Turn
from tsrrlca.relational.similar import most_similar
from tsrrlca.relational.trace_db import TraceDB
from tsrrlca.traces.format import Trace
from tsrrlca.traces.safety import Safety, safe_command

#: The turns in order from right to left: "within one class" is one step along this.
TURN_ORDER: tuple[str, ...] = (
    Turn.FAR_RIGHT.value,
    Turn.RIGHT.value,
    Turn.SLIGHT_RIGHT.value,
    Turn.NIL.value,
    Turn.SLIGHT_LEFT.value,
    Turn.LEFT.value,
    Turn.FAR_LEFT.value,
)
_TURN_INDEX = {turn: i for i, turn in enumerate(TURN_ORDER)}
#: The simulator's sonar range (m): the flat baseline's "no echo" for a log without sonars.
FLAT_NO_SONAR = 6.0


def ractions_agree(policy: RActionKey, driver: RActionKey) -> bool:
    """Same go, and turns at most one class apart in :data:`TURN_ORDER`."""
    return policy.go == driver.go and abs(_TURN_INDEX[policy.turn] - _TURN_INDEX[driver.turn]) <= 1


def raction_of_command(
    speed: float, turn_rad: float, go_band: float = 0.1, turn_band: float = 5.0
) -> RActionKey:
    """The r-action the r-state predicates describe a command as (``prolog/discretization.pl``):
    go ``nil`` within ``go_band`` m/s, else front or back; turn ``nil`` within ``turn_band``
    degrees per control step, else slight under 45 degrees, far from 135 on, the plain turn
    between (left positive)."""
    go = Go.FRONT if speed > go_band else Go.BACK if speed < -go_band else Go.NIL
    degrees = math.degrees(turn_rad)
    if abs(degrees) <= turn_band:
        turn = Turn.NIL
    elif degrees < 0.0:
        turn = Turn.SLIGHT_RIGHT if degrees > -45.0 else Turn.RIGHT
        turn = Turn.FAR_RIGHT if degrees <= -135.0 else turn
    else:
        turn = Turn.SLIGHT_LEFT if degrees < 45.0 else Turn.LEFT
        turn = Turn.FAR_LEFT if degrees >= 135.0 else turn
    return RActionKey(go.value, turn.value)


@dataclass(frozen=True, slots=True)
class FrameChoice:
    """One frame: the driver's action and the policy's.

    Attributes:
        trace, frame: where the frame is.
        driver: the driver's r-action; ``driver_speed`` (m/s), ``driver_turn`` (rad per
            control step) its odometry.
        policy: the policy's r-action (None: it had none to give).
        source: ``policy``, ``demonstrated``, ``similar``, ``none`` or ``flat``.
        known: whether the frame's r-state is in the policy's DB (None for the flat baseline).
        speed, turn: the policy's continuous action (m/s, rad per control step); NaN when it
            made no choice.
    """

    trace: str
    frame: int
    driver: RActionKey
    driver_speed: float
    driver_turn: float
    policy: RActionKey | None
    source: str
    known: bool | None
    speed: float = math.nan
    turn: float = math.nan


@dataclass
class Agreement:
    """The measures over a set of frames (module docstring).

    Attributes:
        name: what was measured (the policy's run, or ``flat``).
        frames: frames compared.
        agree, exact, same_go: frames where the r-actions agree (go and turn within one
            class), are the same, have the same go.
        unknown: frames in r-states never met (None for the flat baseline).
        no_choice: frames where the policy gave no r-action.
        speed_mae: mean |speed - driver's speed| (m/s) over the frames with a choice.
        turn_rate_mae: mean |turn rate - driver's| (degrees per second) over the same.
        confusion: (driver's r-action label, policy's label or ``none``) -> frames.
    """

    name: str
    frames: int
    agree: int
    exact: int
    same_go: int
    unknown: int | None
    no_choice: int
    speed_mae: float
    turn_rate_mae: float
    confusion: Counter[tuple[str, str]] = field(default_factory=Counter)

    @classmethod
    def of(cls, name: str, choices: Sequence[FrameChoice], control_period: float) -> Agreement:
        """The measures of ``choices``; turn rates are turns over ``control_period`` (s)."""
        chosen = [c for c in choices if c.policy is not None]
        speed_err = [abs(c.speed - c.driver_speed) for c in chosen]
        turn_err = [abs(math.degrees(c.turn - c.driver_turn)) / control_period for c in chosen]
        flat = all(c.known is None for c in choices)
        return cls(
            name=name,
            frames=len(choices),
            agree=sum(ractions_agree(c.policy, c.driver) for c in chosen),  # type: ignore[arg-type]
            exact=sum(c.policy == c.driver for c in chosen),
            same_go=sum(c.policy.go == c.driver.go for c in chosen),  # type: ignore[union-attr]
            unknown=None if flat else sum(c.known is False for c in choices),
            no_choice=len(choices) - len(chosen),
            speed_mae=float(np.mean(speed_err)) if chosen else math.nan,
            turn_rate_mae=float(np.mean(turn_err)) if chosen else math.nan,
            confusion=Counter(
                (
                    action_label(c.driver),
                    "none" if c.policy is None else action_label(c.policy),
                )
                for c in choices
            ),
        )

    def share(self, count: int | None) -> float | None:
        """``count`` over the frames compared (None for no count; NaN for no frames)."""
        if count is None:
            return None
        return count / self.frames if self.frames else math.nan

    def to_json(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "frames": self.frames,
            "agreement": self.share(self.agree),
            "exact_agreement": self.share(self.exact),
            "same_go": self.share(self.same_go),
            "unknown_share": self.share(self.unknown),
            "no_choice_share": self.share(self.no_choice),
            "speed_mae": _finite(self.speed_mae),
            "turn_rate_mae_deg_s": _finite(self.turn_rate_mae),
            "confusion": [
                {"driver": d, "policy": p, "frames": n}
                for (d, p), n in sorted(self.confusion.items())
            ],
        }


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


# ------------------------------------------------------------------------------ observing


@dataclass(frozen=True)
class ObservedFrame:
    """A frame after perception and the r-state predicates: its r-state and the driver's
    r-action, with the readings the continuous action and the safety layer need."""

    trace: str
    frame: int
    rstate: RState
    driver: RActionKey
    speed: float
    turn: float
    scan: Any


def observe_traces(
    traces: Iterable[Trace], prolog: PrologBridge, classifier: Any = None
) -> list[ObservedFrame]:
    """Every frame of ``traces`` through perception and the predicates (one Prolog call per
    frame), with the trace's own goal columns and odometry."""
    observed = []
    for trace in traces:
        name = trace.source.stem if trace.source is not None else trace.task
        for j in range(len(trace)):
            scan = frame_scan(trace, j)
            speed, turn = float(trace.odometry_speed[j]), float(trace.odometry_turn[j])
            seen = observe(
                prolog,
                scan,
                float(trace.goal_distance[j]),
                float(trace.goal_bearing[j]),
                speed,
                turn,
                classifier=classifier,
            )
            observed.append(
                ObservedFrame(name, j, seen.rstate, seen.raction.key, speed, turn, scan)
            )
    return observed


# ------------------------------------------------------------------------------ choosing


def policy_choices(
    observed: Sequence[ObservedFrame],
    policy: Policy,
    db: TraceDB,
    prolog: PrologBridge,
    *,
    similar: bool = True,
    min_shared: int = 1,
    lwr: LWROptions | None = None,
    safety: Safety | str = Safety.OFF,
    control_period: float = 0.5,
) -> list[FrameChoice]:
    """What ``policy`` with its open DB ``db`` chooses in each observed frame (module
    docstring): the r-action and its continuous action, never asking a teacher."""
    offered: dict[RStateKey, tuple[RActionKey, ...]] = {
        key: demonstrated_order(db.ractions(key)) for key in db.rstate_keys()
    }
    registers: dict[RStateKey, RegisterSet] = {}
    similar_keys: dict[RStateKey, RStateKey | None] = {}
    lwr = lwr or LWROptions()

    def known_choice(key: RStateKey) -> tuple[RActionKey, str]:
        choice = policy.choose(key)
        if choice is not None:
            return choice, "policy"
        moving = [a for a in offered[key] if a != STANDSTILL]
        return (moving or list(offered[key]))[0], "demonstrated"

    choices = []
    for seen in observed:
        key = seen.rstate.key
        known = key in offered
        acting_as: RStateKey | None = key if known else None
        if not known and similar:
            if key not in similar_keys:
                found = most_similar(seen.rstate, min_shared=min_shared, prolog=prolog)
                similar_keys[key] = None if found is None else found.key
            acting_as = similar_keys[key]
        if acting_as is None:
            choices.append(
                FrameChoice(
                    seen.trace, seen.frame, seen.driver, seen.speed, seen.turn, None, "none", False
                )
            )
            continue
        action, source = known_choice(acting_as)
        if not known:
            source = "similar"
        if acting_as not in registers:
            registers[acting_as] = RegisterSet.from_registers(db.registers(acting_as), lwr)
        refined = continuous_action(seen.rstate, action, registers[acting_as], lwr, key=acting_as)
        speed, turn = safe_command(
            safety, seen.scan, refined.speed, refined.turn_rad, control_period
        )
        choices.append(
            FrameChoice(
                seen.trace,
                seen.frame,
                seen.driver,
                seen.speed,
                seen.turn,
                action,
                source,
                known,
                speed,
                turn,
            )
        )
    return choices


def flat_features_of(trace: Trace, j: int, sonars: int) -> tuple[np.ndarray, np.ndarray]:
    """The laser (read as the 8 m one) and ``sonars`` sonar ranges of frame ``j`` as the flat
    baseline reads them: the frame's sonars when it has that many, else no echo
    (:data:`FLAT_NO_SONAR`)."""
    scan = frame_scan(trace, j)
    sonar = np.asarray(trace.sonar_ranges[j], dtype=float)
    if len(sonar) != sonars:
        sonar = np.full(sonars, FLAT_NO_SONAR)
    return np.asarray(scan.laser_ranges, dtype=float), sonar


def flat_choices(
    traces: Iterable[Trace], flat: Any, go_band: float = 0.1, turn_band: float = 5.0
) -> list[FrameChoice]:
    """What the flat baseline ``flat`` (a :class:`~tsrrlca.learning.flat_bc.FlatPolicy`)
    commands in each frame of ``traces``, beside the driver; both described as r-actions with
    the predicates' bands (:func:`raction_of_command`)."""
    from tsrrlca.learning.flat_bc import LASER_SECTORS

    sonars = int(flat.features.shape[1]) - LASER_SECTORS - 3

    def command(trace: Trace, j: int) -> tuple[float, float]:
        laser, sonar = flat_features_of(trace, j, sonars)
        return flat.command(
            laser, sonar, float(trace.goal_distance[j]), float(trace.goal_bearing[j])
        )

    return command_choices(traces, command, "flat", go_band, turn_band)


def straight_choices(
    traces: Iterable[Trace], speed: float = 0.5, go_band: float = 0.1, turn_band: float = 5.0
) -> list[FrameChoice]:
    """The yardstick: going straight ahead at ``speed`` (m/s) in every frame, the paper's
    ``(front, nil)``, beside the driver (described with the predicates' bands)."""
    return command_choices(traces, lambda trace, j: (speed, 0.0), "straight", go_band, turn_band)


def command_choices(
    traces: Iterable[Trace],
    command: Callable[[Trace, int], tuple[float, float]],
    source: str,
    go_band: float = 0.1,
    turn_band: float = 5.0,
) -> list[FrameChoice]:
    """The choice of a policy with no r-states (``source``), whose continuous action in frame
    ``j`` of ``trace`` is ``command(trace, j)`` (m/s, rad per control step), beside the driver
    in each frame of ``traces``: both described as r-actions with the predicates' bands
    (:func:`raction_of_command`)."""
    choices = []
    for trace in traces:
        name = trace.source.stem if trace.source is not None else trace.task
        for j in range(len(trace)):
            speed, turn = command(trace, j)
            d_speed, d_turn = float(trace.odometry_speed[j]), float(trace.odometry_turn[j])
            choices.append(
                FrameChoice(
                    name,
                    j,
                    raction_of_command(d_speed, d_turn, go_band, turn_band),
                    d_speed,
                    d_turn,
                    raction_of_command(speed, turn, go_band, turn_band),
                    source,
                    None,
                    speed,
                    turn,
                )
            )
    return choices


# ------------------------------------------------------------------------------ tables


def confusion_table(agreement: Agreement, part: str = "turn") -> str:
    """A text table of the driver's (rows) against the policy's (columns) ``go`` or ``turn``
    (``part``), frames in each cell."""
    index = 0 if part == "go" else 1
    order = [g.value for g in Go] if part == "go" else list(TURN_ORDER)
    cells: Counter[tuple[str, str]] = Counter()
    for (driver, policy), n in agreement.confusion.items():
        d = driver.strip("()").split(", ")[index]
        p = "none" if policy == "none" else policy.strip("()").split(", ")[index]
        cells[(d, p)] += n
    columns = [*order, "none"]
    width = max(len(c) for c in columns) + 1
    corner = "driver \\ policy"
    lines = [f"{corner:>16}" + "".join(f"{c:>{width}}" for c in columns)]
    for d in order:
        lines.append(f"{d:>16}" + "".join(f"{cells[(d, c)]:>{width}}" for c in columns))
    return "\n".join(lines)


def percent(value: float | None, digits: int = 0) -> str:
    """A share as a percentage with ``digits`` decimals; ``-`` when there is none."""
    return "-" if value is None or not math.isfinite(value) else f"{value:.{digits}%}"


def markdown_row(agreement: Agreement) -> str:
    """One row of the agreement table in ``docs/real-logs.md``."""
    pct = percent
    return (
        f"| {agreement.name} | {agreement.frames} | {pct(agreement.share(agreement.agree))} | "
        f"{pct(agreement.share(agreement.exact))} | {pct(agreement.share(agreement.same_go))} | "
        f"{agreement.speed_mae:.2f} | {agreement.turn_rate_mae:.1f} | "
        f"{pct(agreement.share(agreement.unknown))} | {pct(agreement.share(agreement.no_choice))} |"
    )


MARKDOWN_HEADER = (
    "| policy | frames | agreement | exact | same go | speed MAE (m/s) | turn-rate MAE (deg/s) "
    "| unknown r-states | no choice |\n|---|---|---|---|---|---|---|---|---|"
)


# ------------------------------------------------------------------------------ picture

#: Colours of a frame in :func:`draw_agreement`, by outcome.
OUTCOME_COLOURS = {
    "agrees": "#2a9d3f",
    "differs": "#d62728",
    "no choice": "#999999",
}


def frame_outcome(choice: FrameChoice) -> str:
    """``agrees``, ``differs`` or ``no choice`` (:func:`ractions_agree`)."""
    if choice.policy is None:
        return "no choice"
    return "agrees" if ractions_agree(choice.policy, choice.driver) else "differs"


def draw_agreement(
    traces: Sequence[Trace], choices: Sequence[FrameChoice], path: Any, *, title: str = ""
) -> Any:
    """Draw each drive's path (the log's poses, for the picture only) with every frame coloured
    by whether the policy agrees with the driver there, and the laser echoes of every frame in
    grey; one panel per trace. Writes the PNG ``path`` and returns it."""
    import matplotlib

    matplotlib.use("Agg")
    from pathlib import Path

    import matplotlib.pyplot as plt

    by_frame = {(c.trace, c.frame): c for c in choices}
    fig, axes = plt.subplots(1, len(traces), figsize=(6.0 * len(traces), 6.0), dpi=100)
    axes = np.atleast_1d(axes)
    for ax, trace in zip(axes, traces, strict=True):
        name = trace.source.stem if trace.source is not None else trace.task
        poses = trace.truth.poses
        angles = trace.laser_angles
        cloud = []
        for j in range(len(trace)):
            r = np.minimum(trace.laser_ranges[j], 8.0)
            seen = r < 8.0
            x, y, th = poses[j]
            cloud.append(
                np.stack(
                    [
                        x + r[seen] * np.cos(th + angles[seen]),
                        y + r[seen] * np.sin(th + angles[seen]),
                    ],
                    1,
                )
            )
        points = np.vstack(cloud) if cloud else np.zeros((0, 2))
        ax.scatter(points[:, 0], points[:, 1], s=0.1, color="#555555", linewidths=0)
        ax.plot(poses[:, 0], poses[:, 1], color="#bbbbbb", lw=0.6)
        outcomes = [frame_outcome(by_frame[(name, j)]) if (name, j) in by_frame else "no choice"
                    for j in range(len(trace))]  # fmt: skip
        for outcome, colour in OUTCOME_COLOURS.items():
            mine = [j for j, o in enumerate(outcomes) if o == outcome]
            if mine:
                ax.scatter(poses[mine, 0], poses[mine, 1], s=12, color=colour,
                           label=f"{outcome} ({len(mine)})", zorder=3)  # fmt: skip
        ax.set_aspect("equal")
        ax.set_title(name, fontsize=10)
        ax.set_xlabel("x (m)")
        ax.legend(loc="best", fontsize=8)
        ax.grid(True, lw=0.3, alpha=0.5)
    axes[0].set_ylabel("y (m)")
    if title:
        fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path
