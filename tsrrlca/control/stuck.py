"""Asking when stuck, not only when lost: a detector of runs that make no progress.

The paper's robot asks its user for guidance in an r-state it has never met. A user also takes
the joystick when the robot dithers, turning left and right between two r-states, or keeps
pushing into a wall, although every r-state it meets is known. :class:`StuckDetector` watches a
run step by step and says when that happens; the executor then hands control to the teacher for
a short stretch and stores what it taught, as it does in unknown r-states (human-gated DAgger
does the same: the expert takes over where the learner goes wrong, and its labels join the data).

Each control step the detector is given the **distance to go** (navigation: the route's cost to
the goal on the map, in metres; following: the distance to the target), the robot's position
and whether it hit something. It fires when, over the last :attr:`StuckRule.window` steps,

* navigation gained less than :attr:`StuckRule.min_progress` metres of route, or
* following fell behind the target by more than :attr:`StuckRule.max_loss` metres, or
* following, the robot moved less than :attr:`StuckRule.min_motion` metres (straight line from
  the window's first position to its last): it stands, often in the door the target must pass,
  and the target waits for it (:mod:`tsrrlca.sim.target`), so the distance does not grow, or
* the robot hit something in :attr:`StuckRule.max_hits` steps or more.

After firing it forgets the window, so the next verdict needs a whole new window. A run that
drives to its goal (the demonstrator's: 0.3-0.5 m/s, several metres per window) never fires.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass


@dataclass(frozen=True)
class StuckRule:
    """When a run counts as stuck, and how long the teacher then drives.

    Attributes:
        window: control steps looked back over (0.5 s each).
        min_progress: navigation: metres of route to gain over the window.
        max_loss: following: metres the distance to the target may grow over the window.
        min_motion: following: metres the robot must move over the window (the
            demonstrator moves 0.8 m or more in every window of its following runs).
        max_hits: steps with a hit within the window that make the run stuck.
        stretch: control steps the teacher drives once the run is stuck.
    """

    window: int = 12
    min_progress: float = 0.5
    max_loss: float = 1.0
    min_motion: float = 0.25
    max_hits: int = 2
    stretch: int = 4

    def __post_init__(self) -> None:
        if self.window < 2 or self.stretch < 1 or self.max_hits < 1:
            raise ValueError(
                f"StuckRule: expected window >= 2, stretch >= 1 and max_hits >= 1, got "
                f"{self.window}, {self.stretch}, {self.max_hits}"
            )
        if not (self.min_progress >= 0.0 and self.max_loss >= 0.0 and self.min_motion >= 0.0):
            raise ValueError(
                f"StuckRule: expected min_progress, max_loss, min_motion >= 0, got "
                f"{self.min_progress}, {self.max_loss}, {self.min_motion}"
            )


class StuckDetector:
    """Watches one run (module docstring).

    Args:
        rule: the thresholds.
        following: the task is following (falling behind counts), not navigation.
    """

    def __init__(self, rule: StuckRule | None = None, *, following: bool = False) -> None:
        self.rule = rule or StuckRule()
        self.following = following
        self._to_go: deque[float] = deque(maxlen=self.rule.window + 1)
        self._positions: deque[tuple[float, float]] = deque(maxlen=self.rule.window + 1)
        self._hits: deque[bool] = deque(maxlen=self.rule.window)
        #: Times the detector fired in this run.
        self.fired = 0

    def reset(self) -> None:
        """Forget the window (a new run, or after the teacher's stretch)."""
        self._to_go.clear()
        self._positions.clear()
        self._hits.clear()

    def update(self, to_go: float, hit: bool, position: tuple[float, float] | None = None) -> bool:
        """Add one control step: the distance to go after it (m), whether it hit something
        and the robot's position after it (map frame, m; following needs it for the motion
        rule, which a detector never given a position does not apply). True when the run is
        stuck now (the window is then forgotten)."""
        self._to_go.append(float(to_go))
        if position is not None:
            self._positions.append((float(position[0]), float(position[1])))
        self._hits.append(bool(hit))
        if self._stuck():
            self.fired += 1
            self.reset()
            return True
        return False

    def _stuck(self) -> bool:
        rule = self.rule
        if sum(self._hits) >= rule.max_hits:
            return True
        if len(self._to_go) <= rule.window:
            return False
        change = self._to_go[-1] - self._to_go[0]  # negative: closer to the goal
        if self.following:
            return change > rule.max_loss or self._moved() < rule.min_motion
        return -change < rule.min_progress

    def _moved(self) -> float:
        """Metres between the window's first and last position (inf without a full window of
        positions)."""
        if len(self._positions) <= self.rule.window:
            return math.inf
        (x0, y0), (x1, y1) = self._positions[0], self._positions[-1]
        return math.hypot(x1 - x0, y1 - y0)
