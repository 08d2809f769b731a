"""A flat baseline: behavioural cloning straight from the raw readings, with no relations.

What a user would try before TS-RRLCA: regress the demonstrated command (speed, turn) on the
frame's raw sensor readings and the goal as the robot perceives it, with k-nearest neighbours
(scikit-learn), from the same traces TS-RRLCA learns from. It has no r-states, no Prolog, no
reinforcement learning and no guidance; comparing it with TS-RRLCA on the unseen maps is where
the relational representation has to earn its keep.

Features of a frame (:func:`frame_features`), each standardised over the training frames:

* the laser, min-pooled into :data:`LASER_SECTORS` sectors (the nearest echo of each ~10 degree
  sector, so a thin obstacle is not averaged away),
* the four sonar ranges,
* the goal's distance (m) and its bearing as ``cos``/``sin`` (no wrap-around jump at 180 deg).

The prediction is the distance-weighted mean of the ``k`` nearest training frames' commands,
clipped to the robot's limits.
"""

from __future__ import annotations

import functools
import math
import pickle
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from sklearn.neighbors import KNeighborsRegressor
from sklearn.pipeline import Pipeline, make_pipeline
from sklearn.preprocessing import StandardScaler
from threadpoolctl import ThreadpoolController

from tsrrlca.errors import TsrrlcaError
from tsrrlca.sim.world import SimConfig
from tsrrlca.traces.format import Trace

#: Sectors the 180 deg laser is pooled into.
LASER_SECTORS = 18
#: The file format of a saved flat policy.
FORMAT = "tsrrlca-flat-bc/1"


def frame_features(
    laser_ranges: np.ndarray,
    sonar_ranges: np.ndarray,
    goal_distance: float,
    goal_bearing: float,
    sectors: int = LASER_SECTORS,
) -> np.ndarray:
    """The feature vector of one frame, ``(sectors + S + 3,)``.

    Args:
        laser_ranges: ``(B,)`` laser ranges (m), right to left; ``B >= sectors``.
        sonar_ranges: ``(S,)`` sonar ranges (m).
        goal_distance: distance to the goal (m).
        goal_bearing: bearing of the goal in the robot frame (rad).
    """
    laser = np.nan_to_num(np.asarray(laser_ranges, dtype=float), nan=0.0, posinf=0.0)
    if len(laser) < sectors:
        raise ValueError(f"laser_ranges: expected at least {sectors} beams, got {len(laser)}")
    pooled = [part.min() for part in np.array_split(laser, sectors)]
    return np.concatenate(
        [
            pooled,
            np.asarray(sonar_ranges, dtype=float),
            [goal_distance, math.cos(goal_bearing), math.sin(goal_bearing)],
        ]
    )


def trace_samples(traces: Iterable[Trace]) -> tuple[np.ndarray, np.ndarray]:
    """Features ``(N, F)`` and demonstrated commands ``(N, 2)`` (speed m/s, turn rad) of every
    frame of ``traces``; the odometer's reading of the step taken from the frame is the command,
    as for behavioural cloning. Ground truth is not read."""
    features, commands = [], []
    for trace in traces:
        for frame in trace:
            features.append(
                frame_features(
                    frame.laser_ranges, frame.sonar_ranges, frame.goal_distance, frame.goal_bearing
                )
            )
            commands.append((frame.odometry.speed, frame.odometry.turn))
    if not features:
        raise TsrrlcaError("flat behavioural cloning: the traces hold no frames")
    return np.asarray(features), np.asarray(commands)


@dataclass
class FlatPolicy:
    """k-nearest-neighbour regression of the command on the raw readings."""

    model: Pipeline
    neighbours: int
    frames: int
    limits: SimConfig

    @classmethod
    def fit(
        cls, traces: Sequence[Trace], neighbours: int = 5, limits: SimConfig | None = None
    ) -> FlatPolicy:
        """Fit on the frames of ``traces``."""
        if neighbours < 1:
            raise TsrrlcaError(f"neighbours: expected at least 1, got {neighbours}")
        features, commands = trace_samples(traces)
        k = min(neighbours, len(features))
        model = make_pipeline(StandardScaler(), KNeighborsRegressor(k, weights="distance"))
        model.fit(features, commands)
        return cls(model, k, len(features), limits or SimConfig())

    def command(
        self,
        laser_ranges: np.ndarray,
        sonar_ranges: np.ndarray,
        goal_distance: float,
        goal_bearing: float,
    ) -> tuple[float, float]:
        """The command (speed m/s, turn rad over one control period) for one frame."""
        x = frame_features(laser_ranges, sonar_ranges, goal_distance, goal_bearing)
        # One query is too small for threads: with OpenMP's default (every core) the
        # neighbour search takes ~10 ms instead of ~0.5 ms, worse still beside other workers.
        with _threads().limit(limits=1, user_api="openmp"):
            speed, turn = self.model.predict(x[None, :])[0]
        max_turn = self.limits.max_turn
        return (
            float(np.clip(speed, -self.limits.max_speed, self.limits.max_speed)),
            float(np.clip(turn, -max_turn, max_turn)),
        )

    def save(self, path: str | Path) -> Path:
        """Write the policy atomically (pickle of the fitted scikit-learn pipeline)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        partial = path.with_name(path.name + ".part")
        with open(partial, "wb") as f:
            pickle.dump({"format": FORMAT, "policy": self}, f)
        partial.replace(path)
        return path

    @classmethod
    def load(cls, path: str | Path) -> FlatPolicy:
        """Read a policy written by :meth:`save` (a trusted file: it is a pickle)."""
        path = Path(path)
        try:
            with open(path, "rb") as f:
                data = pickle.load(f)
        except (OSError, pickle.UnpicklingError, EOFError) as exc:
            raise TsrrlcaError(f"{path}: not a flat behavioural-cloning policy ({exc})") from exc
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise TsrrlcaError(f"{path}: format: expected {FORMAT!r}")
        return data["policy"]


@functools.cache
def _threads() -> ThreadpoolController:
    """The process's thread pools (found once: looking them up costs about a millisecond)."""
    return ThreadpoolController()
