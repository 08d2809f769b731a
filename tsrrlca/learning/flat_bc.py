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

import dataclasses
import functools
import json
import math
import os
import zipfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from sklearn.neighbors import KNeighborsRegressor
from sklearn.pipeline import Pipeline, make_pipeline
from sklearn.preprocessing import StandardScaler
from threadpoolctl import ThreadpoolController

from tsrrlca.errors import TsrrlcaError
from tsrrlca.limits import MAX_BASELINE_BYTES, clipped, shown
from tsrrlca.sim.sensors import LaserConfig, SonarConfig
from tsrrlca.sim.world import SimConfig
from tsrrlca.traces.format import Trace

#: Sectors the 180 deg laser is pooled into.
LASER_SECTORS = 18
#: The file format of a saved flat policy: an ``.npz`` archive (no pickles) of the training
#: features and commands and a JSON header; loading fits the model again on them.
FORMAT = "tsrrlca-flat-bc/2"
#: Most training frames a saved flat policy may hold.
MAX_FRAMES = 2_000_000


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


def trace_samples(
    traces: Iterable[Trace], goal_relation: str = "far"
) -> tuple[np.ndarray, np.ndarray]:
    """Features ``(N, F)`` and demonstrated commands ``(N, 2)`` (speed m/s, turn rad) of every
    frame of ``traces``; the odometer's reading of the step taken from the frame is the command,
    as for behavioural cloning. The goal is the trace's own (``far``), or the one the r-states
    relate to under ``goal_relation`` (:func:`tsrrlca.learning.cloning.trace_goal`, which reads
    the robot's localisation on the trace's map)."""
    from tsrrlca.traces.route import GoalRelation

    relation = GoalRelation.parse(goal_relation, "goal_relation")
    views: dict = {}
    features, commands = [], []
    for trace in traces:
        if relation is GoalRelation.FAR:
            distances, bearings = trace.goal_distance, trace.goal_bearing
        else:
            from tsrrlca.learning.cloning import trace_goal

            distances, bearings = trace_goal(trace, relation, views)
        for j, frame in enumerate(trace):
            features.append(
                frame_features(
                    frame.laser_ranges,
                    frame.sonar_ranges,
                    float(distances[j]),
                    float(bearings[j]),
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
    features: np.ndarray = dataclasses.field(repr=False, default_factory=lambda: np.zeros((0, 0)))
    """``(N, F)`` the training frames' features (what :meth:`save` stores)"""
    commands: np.ndarray = dataclasses.field(repr=False, default_factory=lambda: np.zeros((0, 2)))
    """``(N, 2)`` the training frames' commands (speed m/s, turn rad)"""
    goal_relation: str = "far"
    """the goal its features hold (:class:`tsrrlca.traces.route.GoalRelation`): the task's
    own, or the one the relational policies relate to"""

    @classmethod
    def fit(
        cls,
        traces: Sequence[Trace],
        neighbours: int = 5,
        limits: SimConfig | None = None,
        goal_relation: str = "far",
    ) -> FlatPolicy:
        """Fit on the frames of ``traces``, their goal under ``goal_relation``."""
        if neighbours < 1:
            raise TsrrlcaError(f"neighbours: expected at least 1, got {neighbours}")
        features, commands = trace_samples(traces, goal_relation)
        policy = cls.fit_samples(features, commands, neighbours, limits or SimConfig())
        return dataclasses.replace(policy, goal_relation=str(goal_relation))

    @classmethod
    def fit_samples(
        cls, features: np.ndarray, commands: np.ndarray, neighbours: int, limits: SimConfig
    ) -> FlatPolicy:
        """Fit on ``(N, F)`` features and ``(N, 2)`` commands."""
        k = min(neighbours, len(features))
        model = make_pipeline(StandardScaler(), KNeighborsRegressor(k, weights="distance"))
        model.fit(features, commands)
        return cls(model, k, len(features), limits, features, commands)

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
        """Write the policy atomically: an ``.npz`` archive (no pickles) of the training
        features and commands and a JSON header (format, neighbours, the robot's limits, the
        goal relation)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        header = {
            "format": FORMAT,
            "neighbours": self.neighbours,
            "limits": dataclasses.asdict(self.limits),
            "goal_relation": self.goal_relation,
        }
        text = json.dumps(header, allow_nan=False).encode("utf-8")
        partial = path.with_name(path.name + ".part")
        with open(partial, "wb") as f:
            np.savez(
                f,
                allow_pickle=False,
                header=np.frombuffer(text, dtype=np.uint8),
                features=np.asarray(self.features, dtype=np.float64),
                commands=np.asarray(self.commands, dtype=np.float64),
            )
            f.flush()
            os.fsync(f.fileno())
        partial.replace(path)
        return path

    @classmethod
    def load(cls, path: str | Path) -> FlatPolicy:
        """Read a policy written by :meth:`save`, checking every field, and fit it again on the
        stored frames (the same frames give the same model).

        Raises:
            TsrrlcaError: not such a file, or a field out of shape or bounds; the message names
                the file and the field.
        """
        path = Path(path)
        try:
            size = path.stat().st_size
            if size > MAX_BASELINE_BYTES:
                raise TsrrlcaError(
                    f"{path}: {size:,} bytes; expected a flat policy of at most "
                    f"{MAX_BASELINE_BYTES:,}"
                )
            with np.load(path, allow_pickle=False) as data:
                arrays = {name: _member(data, name, path) for name in _FIELDS}
        except (OSError, ValueError, EOFError, zipfile.BadZipFile, AttributeError) as exc:
            raise TsrrlcaError(
                f"{path}: not a flat behavioural-cloning policy ({clipped(str(exc), 120)})"
            ) from None
        try:
            header = json.loads(arrays["header"].tobytes().decode("utf-8"))
        except (UnicodeDecodeError, ValueError, RecursionError):
            raise TsrrlcaError(f"{path}: field 'header': expected UTF-8 JSON") from None
        if not isinstance(header, dict) or header.get("format") != FORMAT:
            raise TsrrlcaError(f"{path}: field 'header': format: expected {FORMAT!r}")
        features, commands = arrays["features"], arrays["commands"]
        if features.ndim != 2 or not 1 <= len(features) <= MAX_FRAMES or features.shape[1] < 4:
            raise TsrrlcaError(
                f"{path}: field 'features': expected (N, F) floats, 1 <= N <= {MAX_FRAMES:,}, "
                f"got shape {features.shape}"
            )
        if commands.shape != (len(features), 2):
            raise TsrrlcaError(
                f"{path}: field 'commands': expected shape ({len(features)}, 2), got "
                f"{commands.shape}"
            )
        for name, values in (("features", features), ("commands", commands)):
            if values.dtype.kind != "f" or not np.isfinite(values).all():
                raise TsrrlcaError(f"{path}: field {name!r}: expected finite floats")
        neighbours = header.get("neighbours")
        if not isinstance(neighbours, int) or isinstance(neighbours, bool) or neighbours < 1:
            raise TsrrlcaError(
                f"{path}: field 'header': neighbours: expected an integer >= 1, got "
                f"{shown(neighbours)}"
            )
        limits = _limits_from_json(header.get("limits"), path)
        relation = header.get("goal_relation", "far")
        if relation not in ("far", "route", "trail"):
            raise TsrrlcaError(
                f"{path}: field 'header': goal_relation: expected far, route or trail, got "
                f"{shown(relation)}"
            )
        policy = cls.fit_samples(features, commands, min(neighbours, 1000), limits)
        return dataclasses.replace(policy, goal_relation=relation)


_FIELDS = ("header", "features", "commands")


def _member(data: Any, name: str, path: Path) -> np.ndarray:
    """One array of a saved policy, its declared size checked before it is read."""
    if name not in data.files:
        raise TsrrlcaError(f"{path}: field {name!r}: missing")
    with data.zip.open(f"{name}.npy") as fh:
        version = np.lib.format.read_magic(fh)
        read = (
            np.lib.format.read_array_header_1_0
            if version == (1, 0)
            else np.lib.format.read_array_header_2_0
        )
        shape, _, dtype = read(fh)
    if int(np.prod(shape, dtype=object)) * dtype.itemsize > MAX_BASELINE_BYTES:
        raise TsrrlcaError(f"{path}: field {name!r}: larger than {MAX_BASELINE_BYTES:,} bytes")
    return np.asarray(data[name])


def _limits_from_json(value: Any, path: Path) -> SimConfig:
    """The robot's limits a saved policy clips its commands to."""
    try:
        fields = dict(value)
        laser = LaserConfig(**fields.pop("laser"))
        sonar = fields.pop("sonar")
        sonar = SonarConfig(**{**sonar, "angles_deg": tuple(sonar["angles_deg"])})
        return SimConfig(**fields, laser=laser, sonar=sonar)
    except (TypeError, ValueError, KeyError, OverflowError) as exc:
        raise TsrrlcaError(
            f"{path}: field 'header': limits: expected the simulator's settings "
            f"({clipped(str(exc), 120)})"
        ) from None


@functools.cache
def _threads() -> ThreadpoolController:
    """The process's thread pools (found once: looking them up costs about a millisecond)."""
    return ThreadpoolController()
