"""Asking when stuck, not only when lost: a detector of runs that make no progress.

The paper's robot asks its user for guidance in an r-state it has never met. A user also takes
the joystick when the robot dithers, turning left and right between two r-states, or keeps
pushing into a wall, although every r-state it meets is known. :class:`StuckDetector` watches a
run step by step and says when that happens; the executor then hands control to the teacher for
a short stretch and stores what it taught, as it does in unknown r-states (human-gated DAgger
does the same: the expert takes over where the learner goes wrong, and its labels join the data).

Each control step the detector is given the **distance to go** (navigation: the route's cost to
the goal on the map, in metres; following: the distance to the target) and whether the robot
hit something. It fires when, over the last :attr:`StuckRule.window` steps,

* navigation gained less than :attr:`StuckRule.min_progress` metres of route, or
* following fell behind the target by more than :attr:`StuckRule.max_loss` metres, or
* the robot hit something in :attr:`StuckRule.max_hits` steps or more.

After firing it forgets the window, so the next verdict needs a whole new window. A run that
drives to its goal (the demonstrator's: 0.3-0.5 m/s, several metres per window) never fires.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass


@dataclass(frozen=True)
class StuckRule:
    """When a run counts as stuck, and how long the teacher then drives.

    Attributes:
        window: control steps looked back over (0.5 s each).
        min_progress: navigation: metres of route to gain over the window.
        max_loss: following: metres the distance to the target may grow over the window.
        max_hits: steps with a hit within the window that make the run stuck.
        stretch: control steps the teacher drives once the run is stuck.
    """

    window: int = 12
    min_progress: float = 0.5
    max_loss: float = 1.0
    max_hits: int = 2
    stretch: int = 4

    def __post_init__(self) -> None:
        if self.window < 2 or self.stretch < 1 or self.max_hits < 1:
            raise ValueError(
                f"StuckRule: expected window >= 2, stretch >= 1 and max_hits >= 1, got "
                f"{self.window}, {self.stretch}, {self.max_hits}"
            )
        if not (self.min_progress >= 0.0 and self.max_loss >= 0.0):
            raise ValueError(
                f"StuckRule: expected min_progress, max_loss >= 0, got {self.min_progress}, "
                f"{self.max_loss}"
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
        self._hits: deque[bool] = deque(maxlen=self.rule.window)
        #: Times the detector fired in this run.
        self.fired = 0

    def reset(self) -> None:
        """Forget the window (a new run, or after the teacher's stretch)."""
        self._to_go.clear()
        self._hits.clear()

    def update(self, to_go: float, hit: bool) -> bool:
        """Add one control step: the distance to go after it (m) and whether it hit something.
        True when the run is stuck now (the window is then forgotten)."""
        self._to_go.append(float(to_go))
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
            return change > rule.max_loss
        return -change < rule.min_progress
