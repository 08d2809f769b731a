"""How well a run went: path length, time, proximity penalty, hits and smoothness.

The measures of the paper's Section 7.2-7.3, computed from what a run records (true poses,
executed commands, hit flags), never from what the robot perceived:

* **path length** (m): the length of the polyline through the robot's true positions.
* **time** (s): simulated time, control steps times the control period (0.5 s).
* **proximity penalty** (the paper's Figure 10(b), after its reference [17]): each pose is
  given -100 when the robot is very close to a wall or obstacle (0 to 0.3 m), -3 when close
  (0.3-1.0 m), -1 when near (1.0-2.0 m), 0 beyond; a run's penalty is the sum over its poses.
  **The distance is measured from the robot's surface** (its disc of radius 0.25 m) to the
  nearest wall or obstacle edge of the map: the paper's first band starts at 0 m, i.e. at
  contact, which only the surface can reach (the centre of a 0.25 m disc never comes closer
  than 0.25 m). Band edges belong to the nearer band (0.3 m is -100). The same sum measured
  from the centre is reported beside it (``penalty_centre``); the moving target of a following
  task is not part of the map and does not count.
* **hits**: control steps in which the robot touched a wall, an obstacle or the target.
* **smoothness**: the mean absolute change of the executed turn from one step to the next
  (degrees per step) and of the executed speed (m/s per step): a policy that alternates left
  and right turns scores high, one that holds a steady curve scores near 0. Also the mean
  absolute turn (degrees per step) and the total heading change (degrees).

Units: metres, seconds, radians in, degrees only in the reported turn measures.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from tsrrlca.sim.maps import ROBOT_RADIUS, Map

#: The proximity bands: (upper distance m, value), nearest first; beyond the last, 0.
PENALTY_BANDS: tuple[tuple[float, float], ...] = ((0.3, -100.0), (1.0, -3.0), (2.0, -1.0))


def proximity_penalty(distances: np.ndarray | float) -> np.ndarray:
    """The penalty of each distance (m) to the nearest wall or obstacle (:data:`PENALTY_BANDS`;
    a band's upper edge belongs to it). Distances below 0 (overlap) count as 0 m."""
    d = np.maximum(np.asarray(distances, dtype=float), 0.0)
    values = np.zeros_like(d)
    for upper, value in reversed(PENALTY_BANDS):
        values = np.where(d <= upper, value, values)
    return values


def centre_clearance(map: Map, positions: np.ndarray) -> np.ndarray:
    """``(N,)`` distance (m) from each robot centre ``(N, 2)`` to the nearest wall or obstacle
    edge of ``map``."""
    p = np.asarray(positions, dtype=float).reshape(-1, 2)
    if len(p) == 0:
        return np.zeros(0)
    return map.clearance(p)


def surface_clearance(map: Map, positions: np.ndarray, radius: float = ROBOT_RADIUS) -> np.ndarray:
    """``(N,)`` gap (m) between the robot's disc of ``radius`` at each centre ``(N, 2)`` and
    the nearest wall or obstacle edge (0 when touching or overlapping)."""
    return np.maximum(centre_clearance(map, positions) - radius, 0.0)


def path_length(positions: np.ndarray) -> float:
    """Length (m) of the polyline through ``(N, 2)`` positions (0 for fewer than 2)."""
    p = np.asarray(positions, dtype=float).reshape(-1, 2)
    if len(p) < 2:
        return 0.0
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())


@dataclass(frozen=True)
class Smoothness:
    """How steadily a run was driven (see the module docstring).

    Attributes:
        turn_change_deg: mean |turn_t - turn_t-1| of the executed turns (degrees per step).
        speed_change: mean |speed_t - speed_t-1| of the executed speeds (m/s per step).
        mean_abs_turn_deg: mean |turn| (degrees per step).
        total_turn_deg: sum of |turn| (degrees).
    """

    turn_change_deg: float
    speed_change: float
    mean_abs_turn_deg: float
    total_turn_deg: float


def smoothness(speeds: np.ndarray, turns: np.ndarray) -> Smoothness:
    """:class:`Smoothness` of the executed ``(N,)`` speeds (m/s) and turns (rad per step)."""
    s = np.asarray(speeds, dtype=float).reshape(-1)
    t = np.degrees(np.asarray(turns, dtype=float).reshape(-1))
    if len(t) == 0:
        return Smoothness(0.0, 0.0, 0.0, 0.0)
    turn_change = float(np.abs(np.diff(t)).mean()) if len(t) > 1 else 0.0
    speed_change = float(np.abs(np.diff(s)).mean()) if len(s) > 1 else 0.0
    return Smoothness(turn_change, speed_change, float(np.abs(t).mean()), float(np.abs(t).sum()))


@dataclass(frozen=True)
class RunMetrics:
    """The measures of one run.

    Attributes:
        path_length_m: length of the true path (m).
        time_s: simulated time (s).
        steps: control steps.
        penalty: proximity penalty summed over the poses, from the robot's surface.
        penalty_per_step: ``penalty / poses``.
        penalty_centre: the same sum measured from the robot's centre.
        min_clearance_m: the smallest gap between the robot's surface and the map (m).
        hits: steps with a hit.
        smoothness: :class:`Smoothness` of the executed commands.
    """

    path_length_m: float
    time_s: float
    steps: int
    penalty: float
    penalty_per_step: float
    penalty_centre: float
    min_clearance_m: float
    hits: int
    smoothness: Smoothness

    def to_json(self) -> dict[str, Any]:
        data = asdict(self)
        data["smoothness"] = asdict(self.smoothness)
        return data


def run_metrics(
    map: Map,
    poses: np.ndarray,
    speeds: np.ndarray,
    turns: np.ndarray,
    hits: np.ndarray,
    *,
    dt: float = 0.5,
    radius: float = ROBOT_RADIUS,
) -> RunMetrics:
    """The measures of a run on ``map``.

    Args:
        poses: ``(N + 1, 3)`` true poses (x m, y m, theta rad): the start and after each step.
        speeds, turns: ``(N,)`` executed commands (m/s, rad per step).
        hits: ``(N,)`` whether each step hit something.
        dt: the control period (s).
        radius: the robot's radius (m).
    """
    p = np.asarray(poses, dtype=float).reshape(-1, 3)
    xy = p[:, :2]
    gap = surface_clearance(map, xy, radius)
    centre = centre_clearance(map, xy)
    penalties = proximity_penalty(gap)
    steps = len(np.asarray(hits).reshape(-1))
    return RunMetrics(
        path_length_m=path_length(xy),
        time_s=steps * dt,
        steps=steps,
        penalty=float(penalties.sum()),
        penalty_per_step=float(penalties.mean()) if len(penalties) else 0.0,
        penalty_centre=float(proximity_penalty(centre).sum()),
        min_clearance_m=float(gap.min()) if len(gap) else math.inf,
        hits=int(np.count_nonzero(hits)),
        smoothness=smoothness(speeds, turns),
    )
