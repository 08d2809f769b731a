"""The place from geometric features and a random forest: the ``forest`` place model.

The committed place model (:mod:`tsrrlca.perception.place`, ``clusters``) is a k-means clustering
of seven features with widths clipped at 4 m. This model is an alternative behind an explicit
option (``PerceptionConfig(place_model="forest")``, ``--place-model forest``): the default stays
the clusters, so r-states do not change unless asked.

Features (:func:`geometric_features`, all lengths in metres, logarithms where a name says
``log_``), computed from what perception has already found and capped at 8-16 m instead of 4 m:

* free extents through the robot along the building's axis and its diagonals (as the
  clusters' ``log_axis_width``, both ways, a back sonar behind when there is one), their ratios;
* the lateral width (free distance left plus right, laser only) and the free distance ahead;
* widths across the robot between parallel wall lines (a long line and a partner, two long
  lines, any pair), the shorter side of the pair, the longest wall lines;
* a width profile: along each axis direction ahead of the robot, the free width across it at
  0.5, 1.5, ... m ahead, summarised by its median, minimum and maximum (a corridor keeps its
  width, an aisle between furniture does not);
* the scan's openness (the free area within 1.5, 3 and 5 m over the half disc), range
  statistics, the number and span of openings (runs of beams further than 2.5 m), the spread of
  the laser points;
* the door detector's output (door evidence, the distance to a door line, the number of doors)
  and the distance to a corridor mouth's convex corner;
* the channel: the two parallel walls either side of the robot, their distance, how long each
  is seen, the share of the points on them, what lies between them and how far the direction
  runs on (:mod:`tsrrlca.perception.place_channel`, laser only).

The committed model uses 19 of them (:data:`tsrrlca.perception.training.FOREST_FEATURES`: the
extents, widths, wall lines, point spread, openings, openness within 3 m, doors and mouth
corner); the width profile and range statistics did no better on the validation maps and worse
on the real logs. A :class:`ForestClassifier` names the features it uses; it is a random
forest (scikit-learn's, fitted by :func:`tsrrlca.perception.training.train_forest_classifier`)
stored as plain arrays in JSON and evaluated with numpy, so no pickle is read.
"""

from __future__ import annotations

import json
import math
from collections.abc import Collection, Sequence
from dataclasses import dataclass, field
from functools import cache
from importlib import resources
from pathlib import Path

import numpy as np

from tsrrlca.atomic import atomic_write_text
from tsrrlca.errors import TsrrlcaError
from tsrrlca.perception.config import DEFAULT_CONFIG, PerceptionConfig
from tsrrlca.perception.doors import Doorway
from tsrrlca.perception.place import (
    LONG_LINE,
    between_jambs,
    building_axis,
    check_model_header,
    corridor_width,
    door_evidence,
    door_line_distance,
    free_distances,
    gap_line_distance,
    mouth_corner_distance,
    read_model_json,
    wall_lines,
    walled_pair,
)
from tsrrlca.perception.place_channel import CHANNEL_FEATURES, channel_features
from tsrrlca.perception.readings import LaserReadings, SonarReadings
from tsrrlca.perception.walls import WallSegment
from tsrrlca.vocabulary import Landmark, Place

#: The committed forest model, trained on Map 1 (and copies of it stretched along x and y).
FOREST_MODEL_PATH = Path(str(resources.files("tsrrlca.perception") / "place_forest.json"))
#: The committed ``buildings`` model: a forest trained on Map 1, its stretched copies and
#: floor plans drawn at random (:func:`tsrrlca.perception.training.train_buildings_classifier`).
BUILDINGS_MODEL_PATH = Path(str(resources.files("tsrrlca.perception") / "place_buildings.json"))
FOREST_FORMAT = "tsrrlca-place-forest"
FOREST_VERSION = 1

#: Cap (m): free distances and widths are clipped here, extents through the robot at twice it.
FAR = 8.0
#: A beam further than this (m) is part of an opening.
OPEN_RANGE = 2.5


def _log(value: float | None, low: float = 0.1, high: float = FAR) -> float:
    v = high if value is None else min(max(value, low), high)
    return math.log(v)


def geometric_features(
    readings: LaserReadings,
    sonar: SonarReadings | None,
    segments: Sequence[WallSegment],
    doors: Sequence[Doorway],
    discontinuities: Sequence[Landmark],
    config: PerceptionConfig = DEFAULT_CONFIG,
    wanted: Collection[str] | None = None,
) -> dict[str, float]:
    """The features of one frame by name (:data:`GEOMETRIC_FEATURES`, module docstring).

    ``sonar`` None or empty: the free space behind the robot is unknown (an extent through the
    robot doubles the front distance) and no width is closed by a sonar echo. ``wanted``: the
    names a caller needs; the width profile (:func:`width_profile`) and the channel
    (:func:`~tsrrlca.perception.place_channel.channel_features`) are left out when none of
    theirs is among them (every other value is the same either way).
    """
    f: dict[str, float] = {}
    has_sonar = sonar is not None and len(sonar.ranges) > 0
    son = sonar if has_sonar else None
    lines = wall_lines(segments)
    echo = readings.echo
    pts = readings.echo_points()
    rmax = readings.max_range
    ranges = np.minimum(readings.ranges, rmax)
    angles = readings.angles
    axis = building_axis(lines)
    # free distances along 8 axis directions
    dirs = [axis + k * math.pi / 4 for k in range(8)]
    d = free_distances(dirs, pts, rmax, son)
    ext = []
    for k in range(4):
        a, b = d[k], d[k + 4]
        known = [x for x in (a, b) if x is not None]
        ext.append(sum(known) if len(known) == 2 else 2.0 * known[0] if known else float("nan"))
    e_axis = sorted([ext[0], ext[2]])
    e_diag = sorted([ext[1], ext[3]])
    f["log_axis_min"] = _log(e_axis[0], 0.3, 2 * FAR)
    f["log_axis_max"] = _log(e_axis[1], 0.3, 2 * FAR)
    f["axis_ratio"] = e_axis[0] / max(e_axis[1], 0.1)
    f["log_diag_min"] = _log(e_diag[0], 0.3, 2 * FAR)
    f["diag_ratio"] = e_diag[0] / max(e_diag[1], 0.1)
    # lateral width (laser only): left + right free distance
    lat = free_distances([math.pi / 2, -math.pi / 2], pts, rmax, None)
    f["log_lateral"] = _log((lat[0] or rmax) + (lat[1] or rmax), 0.3, 2 * FAR)
    f["log_ahead"] = _log(free_distances([0.0], pts, rmax, None)[0], 0.1, FAR)
    # walled widths, cap 8
    cw = corridor_width(lines, son)
    f["log_corridor_width"] = _log(cw, 0.3, FAR)
    wp = walled_pair(lines, partner_length=LONG_LINE)
    f["log_walled_width"] = _log(None if wp is None else wp[0], 0.3, FAR)
    sp = walled_pair(lines)
    f["log_pair_width"] = _log(None if sp is None else sp[0], 0.3, FAR)
    f["shorter_side"] = 0.0 if sp is None else min(sp[1], FAR)
    # wall lines
    lengths = sorted((ln.length for ln in lines), reverse=True)
    f["longest_line"] = min(lengths[0], FAR) if lengths else 0.0
    f["second_line"] = min(lengths[1], FAR) if len(lengths) > 1 else 0.0
    on_walls = sum(len(s.indices) for s in segments)
    f["wall_fraction"] = on_walls / max(int(echo.sum()), 1)
    # long lines: fraction along the axis vs across
    # range statistics
    r = np.where(echo, ranges, rmax)
    f["mean_range"] = float(r.mean())
    f["std_range"] = float(r.std())
    f["no_echo"] = float((~echo).mean())
    for t in (1.0, 2.0, 3.0, 5.0):
        f[f"frac_below_{t:g}"] = float((r < t).mean())
    # openness: area of the scan polygon clipped at radii, over the half disc
    da = np.diff(angles, prepend=angles[0])
    da = np.clip(da, 0.0, math.radians(5.0))
    for radius in (1.5, 3.0, 5.0):
        rc = np.minimum(r, radius)
        area = 0.5 * float((rc**2 * da).sum())
        full = 0.5 * radius**2 * float(da.sum())
        f[f"open_{radius:g}"] = area / max(full, 1e-9)
    # openings: runs of beams further than OPEN_RANGE
    far = r > OPEN_RANGE
    runs = _runs(far)
    widths = []
    for i, j in runs:
        span = angles[j - 1] - angles[i] if j - 1 > i else 0.0
        widths.append(span)
    f["openings"] = float(sum(1 for w in widths if w >= math.radians(8)))
    f["opening_max"] = max(widths) if widths else 0.0
    # point cloud shape
    if len(pts) >= 3:
        cov = np.cov(pts.T)
        ev = np.sort(np.linalg.eigvalsh(cov))
        f["cloud_minor"] = math.sqrt(max(ev[0], 0.0))
        f["cloud_major"] = math.sqrt(max(ev[1], 0.0))
        f["cloud_ratio"] = f["cloud_minor"] / max(f["cloud_major"], 1e-3)
    else:
        f["cloud_minor"] = f["cloud_major"] = 0.0
        f["cloud_ratio"] = 1.0
    # clearance
    nearest = float(r.min()) if len(r) else rmax
    if has_sonar:
        nearest = min(nearest, float(np.min(sonar.ranges)))
    f["log_clearance"] = _log(nearest, 0.05, FAR)
    # doors
    jambs = discontinuities or ()
    near = [
        x for x in (door_line_distance(doors), gap_line_distance(segments, jambs)) if x is not None
    ]
    f["door_evidence"] = door_evidence(min(near) if near else None)
    dl = door_line_distance(doors)
    f["door_line"] = min(dl, 3.0) if dl is not None else 3.0
    f["doors"] = float(len(doors))
    mc = mouth_corner_distance(segments, readings, config)
    f["log_mouth_corner"] = _log(mc, 0.05, 5.0)
    if wanted is None or not PROFILE_FEATURES.isdisjoint(wanted):
        f.update(width_profile(axis, pts, rmax))
    if wanted is None or not set(CHANNEL_FEATURES).isdisjoint(wanted):
        f.update(channel_features(readings, segments))
    return f


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    m = np.concatenate([[False], mask, [False]])
    edges = np.flatnonzero(np.diff(m.astype(np.int8)))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist(), strict=True))


PROFILE_STEPS = (0.5, 1.5, 2.5, 3.5, 4.5)


def _free_from(q: np.ndarray, n: np.ndarray, pts: np.ndarray, cap: float) -> np.ndarray:
    """Free distance from each point ``q`` (K, 2) along unit ``n`` to the laser points."""
    rel = pts[:, None, :] - q[None, :, :]  # (E, K, 2)
    along = rel @ n
    across = rel @ np.array([-n[1], n[0]])
    inside = np.where((along > 0.0) & (np.abs(across) <= 0.3), along, np.inf)
    d = inside.min(axis=0, initial=np.inf)
    return np.minimum(d, cap)


def width_profile(axis: float, pts: np.ndarray, rmax: float) -> dict[str, float]:
    """Widths across the two axis directions ahead of the robot, at points along them."""
    out: dict[str, float] = {}
    profiles = []
    for k in range(4):
        t = axis + k * math.pi / 2
        c = math.cos(math.remainder(t, 2 * math.pi))
        if c < 0.2:
            continue
        u = np.array([math.cos(t), math.sin(t)])
        v = np.array([-u[1], u[0]])
        ahead = float(_free_from(np.zeros((1, 2)), u, pts, rmax)[0])
        steps = np.array([s for s in PROFILE_STEPS if s < ahead - 0.3])
        if len(steps) == 0:
            profiles.append((ahead, np.zeros(0)))
            continue
        q = steps[:, None] * u[None, :]
        w = _free_from(q, v, pts, rmax) + _free_from(q, -v, pts, rmax)
        profiles.append((ahead, w))
    profiles.sort(key=lambda p: -p[0])
    for name, (ahead, w) in zip(
        ("long", "short"), (profiles + [(0.0, np.zeros(0))] * 2)[:2], strict=True
    ):
        out[f"{name}_ahead"] = _log(ahead, 0.1, FAR)
        if len(w):
            out[f"{name}_w_med"] = _log(float(np.median(w)), 0.3, 2 * FAR)
            out[f"{name}_w_min"] = _log(float(w.min()), 0.3, 2 * FAR)
            out[f"{name}_w_max"] = _log(float(w.max()), 0.3, 2 * FAR)
            out[f"{name}_w_n"] = float(len(w))
        else:
            out[f"{name}_w_med"] = out[f"{name}_w_min"] = out[f"{name}_w_max"] = math.log(0.3)
            out[f"{name}_w_n"] = 0.0
    return out


#: The names :func:`width_profile` gives.
PROFILE_FEATURES = frozenset(
    f"{side}_{name}"
    for side in ("long", "short")
    for name in ("ahead", "w_med", "w_min", "w_max", "w_n")
)

#: Every feature :func:`geometric_features` gives, in its order.
GEOMETRIC_FEATURES = (
    "log_axis_min", "log_axis_max", "axis_ratio", "log_diag_min", "diag_ratio", "log_lateral",
    "log_ahead", "log_corridor_width", "log_walled_width", "log_pair_width", "shorter_side",
    "longest_line", "second_line", "wall_fraction", "mean_range", "std_range", "no_echo",
    "frac_below_1", "frac_below_2", "frac_below_3", "frac_below_5", "open_1.5", "open_3",
    "open_5", "openings", "opening_max", "cloud_minor", "cloud_major", "cloud_ratio",
    "log_clearance", "door_evidence", "door_line", "doors", "log_mouth_corner",
    "long_ahead", "long_w_med", "long_w_min", "long_w_max", "long_w_n",
    "short_ahead", "short_w_med", "short_w_min", "short_w_max", "short_w_n",
    *CHANNEL_FEATURES,
)  # fmt: skip


@dataclass(frozen=True)
class ForestClassifier:
    """A random forest over named geometric features, as flat arrays (one row per node).

    Attributes:
        features: the names (of :data:`GEOMETRIC_FEATURES`) of the columns the trees split on.
        feature: ``(M,)`` column split on at each node, -1 at a leaf.
        threshold: ``(M,)`` a sample goes left when its value (as float32) is ``<=`` this.
        left, right: ``(M,)`` child node indices (-1 at a leaf).
        value: ``(M, P)`` class shares at each node (only the leaves' are used).
        roots: ``(T,)`` the root node of each tree.
        places: ``(P,)`` the place of each column of ``value``.
        info: how the model was trained, for the record.
        door_predicate: the place is ``in-door`` whenever the door predicate holds
            (:func:`tsrrlca.perception.place.between_jambs`: the robot within 0.4 m of a seen
            door's line, between its jambs), the forest's otherwise.
    """

    features: tuple[str, ...]
    feature: np.ndarray
    threshold: np.ndarray
    left: np.ndarray
    right: np.ndarray
    value: np.ndarray
    roots: np.ndarray
    places: tuple[Place, ...]
    info: dict = field(default_factory=dict)
    door_predicate: bool = False

    def vector(self, named: dict[str, float]) -> np.ndarray:
        """``(F,)`` the model's columns of one frame's named features."""
        return np.array([named[n] for n in self.features], dtype=np.float32)

    def shares(self, x: np.ndarray) -> np.ndarray:
        """``(P,)`` the trees' mean class shares for one ``(F,)`` vector."""
        x = np.asarray(x, dtype=np.float32)
        node = self.roots.copy()
        while True:
            column = self.feature[node]
            inner = column >= 0
            if not inner.any():
                break
            go_left = x[np.where(inner, column, 0)] <= self.threshold[node]
            node = np.where(inner, np.where(go_left, self.left[node], self.right[node]), node)
        return self.value[node].mean(axis=0)

    def classify_features(self, x: np.ndarray) -> Place:
        """The place of one ``(F,)`` vector of the model's columns."""
        return self.places[int(np.argmax(self.shares(x)))]

    def classify_geometry(self, geometry, config: PerceptionConfig = DEFAULT_CONFIG) -> Place:
        """The place of a frame's :class:`tsrrlca.perception.percept.Geometry`."""
        if self.door_predicate and between_jambs(
            geometry.segments, geometry.doors, geometry.discontinuities
        ):
            return Place.DOOR
        named = geometric_features(
            geometry.laser,
            geometry.sonar,
            geometry.segments,
            geometry.doors,
            geometry.discontinuities,
            config,
            wanted=self.features,
        )
        return self.classify_features(self.vector(named))

    @classmethod
    def from_sklearn(
        cls,
        forest,
        features: Sequence[str],
        info: dict | None = None,
        door_predicate: bool = False,
    ):
        """The arrays of a fitted ``sklearn.ensemble.RandomForestClassifier``."""
        parts, roots, offset = [], [], 0
        for tree in forest.estimators_:
            t = tree.tree_
            shift = lambda a, o=offset: np.where(a >= 0, a + o, -1)  # noqa: E731
            value = t.value[:, 0, :]
            value = value / np.maximum(value.sum(axis=1, keepdims=True), 1e-12)
            parts.append(
                (
                    np.where(t.children_left >= 0, t.feature, -1),
                    np.where(t.children_left >= 0, t.threshold, 0.0),
                    shift(t.children_left),
                    shift(t.children_right),
                    value,
                )
            )
            roots.append(offset)
            offset += t.node_count
        feature, threshold, left, right, value = (
            np.concatenate(p) for p in zip(*parts, strict=True)
        )
        places = tuple(Place(c) for c in forest.classes_)
        return cls(
            tuple(features),
            feature.astype(np.int32),
            threshold.astype(np.float32),
            left.astype(np.int32),
            right.astype(np.int32),
            np.round(value, 4),
            np.array(roots, dtype=np.int32),
            places,
            dict(info or {}),
            door_predicate,
        )

    def to_dict(self) -> dict:
        leaves = self.feature < 0
        return {
            "format": FOREST_FORMAT,
            "version": FOREST_VERSION,
            "features": list(self.features),
            "places": [p.value for p in self.places],
            "roots": self.roots.tolist(),
            "feature": self.feature.tolist(),
            "threshold": [float(f"{t:.9g}") for t in self.threshold.tolist()],
            "left": self.left.tolist(),
            "right": self.right.tolist(),
            "leaf_value": [[round(v, 4) for v in row] for row in self.value[leaves].tolist()],
            "info": self.info,
            **({"door_predicate": True} if self.door_predicate else {}),
        }

    def save(self, path: str | Path) -> None:
        """Write the model as compact JSON, atomically (a temporary file, then renamed)."""
        atomic_write_text(path, json.dumps(self.to_dict(), separators=(",", ":")) + "\n")

    @classmethod
    def from_dict(cls, data: dict, source: str = "forest model") -> ForestClassifier:
        """The classifier described by ``data``; a bad field raises :class:`TsrrlcaError`."""
        check_model_header(data, source, FOREST_FORMAT, FOREST_VERSION)
        features = tuple(data.get("features", ()))
        unknown = [n for n in features if n not in GEOMETRIC_FEATURES]
        if not features or unknown:
            raise TsrrlcaError(f"{source}: field 'features': unknown names {unknown}")
        try:
            places = tuple(Place(p) for p in data["places"])
            feature = np.asarray(data["feature"], dtype=np.int32)
            threshold = np.asarray(data["threshold"], dtype=np.float32)
            left = np.asarray(data["left"], dtype=np.int32)
            right = np.asarray(data["right"], dtype=np.int32)
            roots = np.asarray(data["roots"], dtype=np.int32)
            leaf_value = np.asarray(data["leaf_value"], dtype=float)
        except (KeyError, TypeError, ValueError) as exc:
            raise TsrrlcaError(f"{source}: places/trees: {exc}") from None
        m = len(feature)
        shapes_ok = (
            threshold.shape == left.shape == right.shape == (m,)
            and roots.ndim == 1
            and len(roots) > 0
            and leaf_value.shape == (int((feature < 0).sum()), len(places))
        )
        inner = feature >= 0
        if not shapes_ok or m == 0:
            raise TsrrlcaError(f"{source}: fields 'feature'..'leaf_value': inconsistent shapes")
        children = np.concatenate([left[inner], right[inner], roots])
        if (
            np.any(feature >= len(features))
            or np.any(children < 0)
            or np.any(children >= m)
            or np.any(left[inner] <= np.flatnonzero(inner))
        ):
            raise TsrrlcaError(f"{source}: fields 'feature', 'left', 'right': bad node indices")
        value = np.zeros((m, len(places)))
        value[~inner] = leaf_value
        door_predicate = data.get("door_predicate", False)
        if not isinstance(door_predicate, bool):
            raise TsrrlcaError(
                f"{source}: field 'door_predicate': expected true or false, got {door_predicate!r}"
            )
        return cls(
            features,
            feature,
            threshold,
            left,
            right,
            value,
            roots,
            places,
            data.get("info", {}),
            door_predicate,
        )

    @classmethod
    def load(cls, path: str | Path) -> ForestClassifier:
        """Read a model written by :meth:`save`."""
        return cls.from_dict(read_model_json(path), source=str(path))


@cache
def default_forest() -> ForestClassifier:
    """The committed forest model, read once per process."""
    return ForestClassifier.load(FOREST_MODEL_PATH)


@cache
def default_buildings() -> ForestClassifier:
    """The committed ``buildings`` model, read once per process."""
    return ForestClassifier.load(BUILDINGS_MODEL_PATH)
