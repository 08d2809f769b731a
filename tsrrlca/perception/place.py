"""The robot's place (in-room, in-corridor, in-intersection, in-door) from one frame.

As in the paper (its reference [15]), a clustering of laser data. Each frame becomes the vector
:data:`FEATURE_NAMES`, made from the geometry perception has already found (the fitted walls,
the discontinuities, the doors, the back sonars) and chosen to mean the same thing in any
building, whatever its size and whatever the robot's heading:

* ``log_axis_width``, ``axis_ratio`` — the building's axis is the direction of the fitted walls;
  the free distance is measured along it and across it, both ways (a 0.6 m wide strip of laser
  points in front, a back sonar behind); the smaller extent is the free width, the ratio of the
  two extents the shape (a corridor is long and narrow, a room is not).
* ``log_corridor_width`` — the narrowest space between a wall line at least 2.5 m long and a
  parallel wall line on the other side of the robot (at least 1 m long, the robot level with
  it), or a back sonar echo opposite the long wall: a corridor's width.
* ``log_walled_width`` — the same between two wall lines both at least 2.5 m long, laser only.
* ``shorter_side`` — how much of the shorter wall of that walled pair is seen: a corridor wall
  runs on, a table or a bench beside a wall is short.
* ``log_mouth_corner`` — the distance to the nearest convex corner of two walls at least 0.8 m
  long, the corner of a corridor's mouth (the corners of a room are concave, a column's facets
  are short).
* ``door_evidence`` — 1 when the robot stands within 0.4 m of a door line (the reach of a map's
  in-door region) with its foot between the jambs, 0 beyond 0.8 m. The door line is that of a
  detected door, or that of a wall ending in a jamb (a discontinuity at the wall's end) which the
  robot has passed by at most 1 m: the robot is in the gap.

Widths are clipped to 4 m (a room wider than any seen in training is as wide as the widest) and
all lengths are taken as logarithms, so the features do not grow with the size of a room. The
vectors of scans at random free poses of a training map are standardised and clustered by
k-means; each cluster is named by the majority ground-truth place of its members (the map's
labelled regions). A new frame gets the place of its nearest cluster centre.

The trained model is a small JSON file (:meth:`PlaceClassifier.save`); the project ships one trained
on Map 1 (``place_model.json`` beside this module), which :func:`default_classifier` loads once.
Retrain it with ``tsrrlca train-place --map maps/map1.yaml -o FILE``
(:func:`tsrrlca.perception.training.train_place_classifier`).
"""

from __future__ import annotations

import json
import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cache
from importlib import resources
from pathlib import Path

import numpy as np

from tsrrlca.atomic import atomic_write_text
from tsrrlca.errors import TsrrlcaError
from tsrrlca.perception.config import DEFAULT_CONFIG, PerceptionConfig
from tsrrlca.perception.corners import is_seen
from tsrrlca.perception.doors import Doorway, _edge
from tsrrlca.perception.readings import LaserReadings, SonarReadings
from tsrrlca.perception.walls import WallSegment
from tsrrlca.vocabulary import Landmark, Place

#: Feature vectors up to this long are classified by the compiled nearest centre
#: (``place_kernels.nearest_centre``), which sums as numpy does only for so few numbers.
SEQUENTIAL_SUM_MAX = 7

#: The committed model, trained on Map 1.
DEFAULT_MODEL_PATH = Path(str(resources.files("tsrrlca.perception") / "place_model.json"))

MODEL_FORMAT = "tsrrlca-place-model"
MODEL_VERSION = 2

#: Names of the features, in the order of :func:`place_features` (logarithms of metres, ratios).
FEATURE_NAMES = (
    "log_axis_width",
    "axis_ratio",
    "log_corridor_width",
    "log_walled_width",
    "shorter_side",
    "log_mouth_corner",
    "door_evidence",
)

#: Walls shorter than this (m) are not part of a wall line.
LINE_MIN_WALL = 0.3
#: Walls within this angle (deg) of each other are parallel; collinear when their lines are also
#: within ``LINE_OFFSET`` (m) of each other.
PARALLEL_DEG = 10.0
LINE_OFFSET = 0.15
#: A wall line this long (m) bounds a corridor; the line on the other side must be
#: ``PARTNER_LENGTH`` long, the robot level with it within ``LEVEL_MARGIN`` (m).
LONG_LINE = 2.5
PARTNER_LENGTH = 1.0
LEVEL_MARGIN = 1.0
#: A back sonar whose axis is within this angle (deg) of a direction measures the free space that
#: way.
SONAR_CONE_DEG = 25.0
#: Half-width (m) of the strip of laser points that measures the free distance in a direction.
STRIP_HALF_WIDTH = 0.3
#: Widths are clipped to ``[MIN_WIDTH, MAX_WIDTH]`` (m); "no such width" is ``MAX_WIDTH``.
MIN_WIDTH = 0.3
MAX_WIDTH = 4.0
#: Walls of a corridor-mouth corner are at least this long (m); their ends within
#: ``CORNER_REACH`` (m) of the corner. Corners further than ``MOUTH_FAR`` (m) count as that far.
CORNER_WALL = 0.8
CORNER_REACH = 0.35
CORNER_MIN_ANGLE_DEG = 45.0
MOUTH_FAR = 3.0
#: Door evidence is 1 within ``DOOR_NEAR`` (m) of a door line and 0 beyond ``DOOR_FAR`` (m).
DOOR_NEAR = 0.4
DOOR_FAR = 0.8
#: A wall at least ``JAMB_WALL`` (m) long whose end is within ``JAMB_REACH`` (m) of a
#: discontinuity ends in a jamb; the robot in the gap has passed that end by at most
#: ``GAP_WIDTH`` (m).
JAMB_WALL = 0.4
JAMB_REACH = 0.15
GAP_WIDTH = 1.0

_PARALLEL = math.cos(math.radians(PARALLEL_DEG))
_SONAR_CONE = math.radians(SONAR_CONE_DEG)
_CORNER_SINE = math.sin(math.radians(CORNER_MIN_ANGLE_DEG))


@dataclass
class WallLine:
    """Collinear walls in the robot frame: the points ``p`` with ``p . normal = offset`` (m).

    Attributes:
        ux, uy: unit vector along the line (that of its longest wall); the normal is
            ``(-uy, ux)``, and ``offset`` the line's signed distance from the robot along it.
        length: the walls' visible lengths added up (m).
        low, high: the extent of the walls along ``(ux, uy)`` (m; the robot's foot is at 0).
    """

    ux: float
    uy: float
    offset: float
    length: float
    low: float
    high: float

    def along(self, x: float, y: float) -> float:
        """Coordinate (m) of the point ``(x, y)`` along the line."""
        return x * self.ux + y * self.uy

    def across(self, x: float, y: float) -> float:
        """Signed distance (m) of the point ``(x, y)`` along the line's normal."""
        return y * self.ux - x * self.uy


def wall_lines(segments: Sequence[WallSegment]) -> list[WallLine]:
    """Group the walls into lines, longest first: a wall joins a line it is parallel to (within
    ``PARALLEL_DEG``) and collinear with (within ``LINE_OFFSET``). Walls under
    ``LINE_MIN_WALL`` are left out."""
    lines: list[WallLine] = []
    for s in sorted(segments, key=lambda w: -w.length):
        if s.length < LINE_MIN_WALL:
            continue
        x1, y1, x2, y2, ux, uy = s.coords
        for line in lines:
            if abs(line.ux * ux + line.uy * uy) >= _PARALLEL and (
                abs(line.across(x1, y1) - line.offset) <= LINE_OFFSET
            ):
                a, b = sorted((line.along(x1, y1), line.along(x2, y2)))
                line.length += s.length
                line.low, line.high = min(line.low, a), max(line.high, b)
                break
        else:
            a, b = x1 * ux + y1 * uy, x2 * ux + y2 * uy
            lines.append(WallLine(ux, uy, y1 * ux - x1 * uy, s.length, min(a, b), max(a, b)))
    return lines


def building_axis(lines: Sequence[WallLine]) -> float:
    """The direction (rad, robot frame) of the walls modulo 90 deg, their lengths squared as
    weights; 0 (the robot's heading) when there are no walls."""
    s4 = c4 = 0.0
    for line in lines:
        t = math.atan2(line.uy, line.ux)
        weight = line.length**2
        s4 += weight * math.sin(4.0 * t)
        c4 += weight * math.cos(4.0 * t)
    return math.atan2(s4, c4) / 4.0 if (s4 or c4) else 0.0


def free_distances(
    angles: Sequence[float], points: np.ndarray, laser_max: float, sonar: SonarReadings | None
) -> list[float | None]:
    """Free distance (m) from the robot in each direction of ``angles`` (rad, robot frame).

    In front (within 90 deg of the heading): the nearest laser point of ``points`` ``(E, 2)``
    (echoes only) in a strip ``STRIP_HALF_WIDTH`` either side of the direction, the laser's max
    range if there is none. Behind: the nearest range of the back sonars whose axis is within
    ``SONAR_CONE_DEG`` of the direction, projected on it. None when nothing looks that way.
    """
    rel = [math.remainder(a, 2.0 * math.pi) for a in angles]
    front = [i for i, r in enumerate(rel) if abs(r) <= math.pi / 2]
    result: list[float | None] = [None] * len(rel)
    if front:
        from tsrrlca.perception import place_kernels  # here: importing perception loads no numba

        directions = np.array([(math.cos(rel[i]), math.sin(rel[i])) for i in front])
        points = np.ascontiguousarray(points, dtype=float).reshape(-1, 2)
        nearest = place_kernels.strip_nearest(points, directions, STRIP_HALF_WIDTH).tolist()
        for i, d in zip(front, nearest, strict=True):
            result[i] = d if d < math.inf else laser_max
    if sonar is None:
        return result
    echoes = list(zip(sonar.angles.tolist(), sonar.ranges.tolist(), strict=True))
    for i, r in enumerate(rel):
        if result[i] is not None:
            continue
        for axis, echo in echoes:
            gap = abs(math.remainder(axis - r, 2.0 * math.pi))
            if gap <= _SONAR_CONE:
                value = min(echo, sonar.max_range) * math.cos(gap)
                result[i] = value if result[i] is None else min(result[i], value)
    return result


def axis_extents(
    axis: float, points: np.ndarray, laser_max: float, sonar: SonarReadings | None
) -> tuple[float, float]:
    """Free extent (m) through the robot along the building's axis and across it: the free
    distances both ways (:func:`free_distances`) added; a way not observed counts as the
    opposite one."""
    ways = free_distances([axis + k * math.pi / 2 for k in range(4)], points, laser_max, sonar)
    extents = []
    for ahead, behind in ((ways[0], ways[2]), (ways[1], ways[3])):
        known = [d for d in (ahead, behind) if d is not None]
        extents.append(sum(known) if len(known) == 2 else 2.0 * known[0])
    return extents[0], extents[1]


def _opposite_distance(a: WallLine, b: WallLine) -> float | None:
    """Distance (m) from the robot to ``b`` if ``b`` is parallel to ``a`` and on its other side,
    the robot level with ``b`` (its foot within ``b``'s walls, with ``LEVEL_MARGIN``)."""
    dot = a.ux * b.ux + a.uy * b.uy
    if abs(dot) < _PARALLEL:
        return None
    offset_b = b.offset if dot > 0.0 else -b.offset
    if a.offset * offset_b >= 0.0:
        return None
    low, high = (b.low, b.high) if dot > 0.0 else (-b.high, -b.low)
    if not low - LEVEL_MARGIN <= 0.0 <= high + LEVEL_MARGIN:
        return None
    return abs(offset_b)


def walled_pair(
    lines: Sequence[WallLine], partner_length: float = PARTNER_LENGTH
) -> tuple[float, float] | None:
    """The narrowest pair of parallel wall lines on opposite sides of the robot, one at least
    ``LONG_LINE`` long, the other at least ``partner_length`` with the robot level with it:
    ``(width m, length m of the shorter line)``; None when there is no such pair."""
    best: tuple[float, float] | None = None
    for a in lines:
        if a.length < LONG_LINE:
            continue
        for b in lines:
            if b is a or b.length < partner_length:
                continue
            distance = _opposite_distance(a, b)
            if distance is None:
                continue
            width = abs(a.offset) + distance
            if best is None or width < best[0]:
                best = (width, min(a.length, b.length))
    return best


def corridor_width(lines: Sequence[WallLine], sonar: SonarReadings | None) -> float | None:
    """Width (m) of the free space across the robot: :func:`walled_pair`'s, or a long wall line
    (``LONG_LINE``) and a back-sonar echo on the other side (the sonar's axis within
    ``SONAR_CONE_DEG`` of the way away from the wall), whichever is narrower; None when nothing
    bounds the robot."""
    pair = walled_pair(lines)
    best = None if pair is None else pair[0]
    if sonar is None:
        return best
    cone = math.cos(_SONAR_CONE)
    echoes = [
        (math.cos(axis), math.sin(axis), echo)
        for axis, echo in zip(sonar.angles.tolist(), sonar.ranges.tolist(), strict=True)
        if echo < sonar.max_range
    ]
    for a in lines:
        if a.length < LONG_LINE:
            continue
        side = -math.copysign(1.0, a.offset)  # the way away from the wall, along its normal
        for cx, cy, echo in echoes:
            along = side * (cy * a.ux - cx * a.uy)
            if along >= cone:
                width = abs(a.offset) + echo * along
                best = width if best is None else min(best, width)
    return best


def mouth_corner_distance(
    segments: Sequence[WallSegment], readings: LaserReadings, config: PerceptionConfig
) -> float | None:
    """Distance (m) to the nearest seen convex corner of two walls at least ``CORNER_WALL`` long
    (a corridor mouth's corner); None if there is none.

    Two walls make a corner when their lines meet at ``CORNER_MIN_ANGLE_DEG`` or more and an end
    of each lies within ``CORNER_REACH`` of the meeting point. The corner is convex when the robot
    is outside the angle the two walls span from it; it is seen as :func:`corners.is_seen` says.
    """
    walls = [s.coords for s in segments if s.length >= CORNER_WALL]
    best = None
    for i, (ax, ay, aex, aey, aux, auy) in enumerate(walls):
        for bx, by, bex, bey, bux, buy in walls[i + 1 :]:
            cross = aux * buy - auy * bux
            if abs(cross) < _CORNER_SINE:
                continue
            t = ((bx - ax) * buy - (by - ay) * bux) / cross
            px, py = ax + t * aux, ay + t * auy
            arms = []
            for sx, sy, ex, ey in ((ax, ay, aex, aey), (bx, by, bex, bey)):
                d_start, d_end = math.hypot(sx - px, sy - py), math.hypot(ex - px, ey - py)
                if min(d_start, d_end) > CORNER_REACH:
                    break
                arms.append((ex - px, ey - py) if d_start <= d_end else (sx - px, sy - py))
            if len(arms) < 2:
                continue
            # the robot is inside the walls' angle when -p = m * arm1 + n * arm2 with m, n > 0
            (a1, a2), (b1, b2) = arms
            det = a1 * b2 - a2 * b1
            m = (-px * b2 + py * b1) / det
            n = (-a1 * py + a2 * px) / det
            if m > 0.0 and n > 0.0:
                continue  # concave: the corner of a room or of a corridor's end
            distance = math.hypot(px, py)
            if best is not None and distance >= best:
                continue
            if is_seen((px, py), readings, config.corner_seen_tolerance):
                best = distance
    return best


def door_line_distance(doors: Sequence[Doorway]) -> float | None:
    """Smallest distance (m) from the robot to the jamb line of a detected door whose jambs the
    robot's foot on that line lies between; None if there is none."""
    best = None
    for door in doors:
        (ax, ay), (bx, by) = _edge(door.right), _edge(door.left)
        dx, dy = bx - ax, by - ay
        t = -(ax * dx + ay * dy) / max(dx * dx + dy * dy, 1e-12)
        if 0.0 <= t <= 1.0:
            distance = math.hypot(ax + t * dx, ay + t * dy)
            best = distance if best is None else min(best, distance)
    return best


def gap_line_distance(
    segments: Sequence[WallSegment], discontinuities: Sequence[Landmark]
) -> float | None:
    """Smallest distance (m) from the robot to the line of a wall that ends in a jamb (a
    discontinuity within ``JAMB_REACH`` of the wall's end) which the robot's foot on the line has
    passed by at most ``GAP_WIDTH``: the robot stands in the gap beside the jamb. Walls whose
    line is further than ``DOOR_FAR`` (where the evidence is 0) are not looked at; None if no
    wall qualifies."""
    if not discontinuities:
        return None
    edges = [_edge(m) for m in discontinuities]
    best = None
    for s in segments:
        if s.length < JAMB_WALL:
            continue
        x1, y1, x2, y2, ux, uy = s.coords
        distance = abs(y1 * ux - x1 * uy)
        if distance > DOOR_FAR or (best is not None and distance >= best):
            continue
        # the foot (0 along the wall) lies beyond the start when the start is ahead of it (> 0),
        # beyond the end when the end is behind it (< 0)
        for (ex, ey), passed in (((x1, y1), x1 * ux + y1 * uy), ((x2, y2), -(x2 * ux + y2 * uy))):
            if 0.0 <= passed <= GAP_WIDTH and any(
                math.hypot(jx - ex, jy - ey) <= JAMB_REACH for jx, jy in edges
            ):
                best = distance
    return best


def door_evidence(distance: float | None) -> float:
    """1 within ``DOOR_NEAR`` (m) of a door line, falling linearly to 0 at ``DOOR_FAR``."""
    if distance is None:
        return 0.0
    return min(max((DOOR_FAR - distance) / (DOOR_FAR - DOOR_NEAR), 0.0), 1.0)


def between_jambs(
    segments: Sequence[WallSegment],
    doors: Sequence[Doorway],
    discontinuities: Sequence[Landmark] | None,
) -> bool:
    """The door predicate: the robot stands in a doorway, within ``DOOR_NEAR`` (the reach of a
    map's in-door region) of the line of a detected door with its foot between the jambs, or of
    a wall ending in a jamb whose end it has passed (:func:`gap_line_distance`): the frames whose
    ``door_evidence`` is 1."""
    near = [
        d
        for d in (door_line_distance(doors), gap_line_distance(segments, discontinuities or ()))
        if d is not None
    ]
    return bool(near) and min(near) <= DOOR_NEAR


def _log_width(width: float | None) -> float:
    """log of a width (m) clipped to ``[MIN_WIDTH, MAX_WIDTH]``; None is ``MAX_WIDTH``."""
    value = MAX_WIDTH if width is None else min(max(width, MIN_WIDTH), MAX_WIDTH)
    return math.log(value)


def place_features(
    readings: LaserReadings,
    sonar: SonarReadings | None = None,
    segments: Sequence[WallSegment] = (),
    doors: Sequence[Doorway] = (),
    discontinuities: Sequence[Landmark] | None = None,
    config: PerceptionConfig = DEFAULT_CONFIG,
) -> np.ndarray:
    """``(F,)`` the features :data:`FEATURE_NAMES` of one frame.

    Args:
        readings: the usable laser readings; ranges that saw nothing count as the max range.
        sonar: the usable sonar readings (they measure the free space behind the robot).
        segments, doors: the frame's fitted walls and doors.
        discontinuities: the frame's ``r``/``l`` landmarks (jambs); None counts as none.

    A frame without walls has the widest widths and no corner; a frame that saw nothing in front
    has free distances of the laser's max range there.
    """
    axis, walled, side, corridor = _line_features(segments, sonar)
    points = readings.echo_points()
    along, across = axis_extents(axis, points, readings.max_range, sonar)
    width, length = min(along, across), max(along, across)
    corner = mouth_corner_distance(segments, readings, config)
    jambs = discontinuities or ()
    near_doors = [
        d for d in (door_line_distance(doors), gap_line_distance(segments, jambs)) if d is not None
    ]
    return np.array(
        [
            _log_width(width),
            width / max(length, 0.1),
            _log_width(corridor),
            _log_width(None if walled is None else walled[0]),
            0.0 if side is None else min(side[1], MAX_WIDTH),
            math.log(MOUTH_FAR if corner is None else min(max(corner, 0.05), MOUTH_FAR)),
            door_evidence(min(near_doors) if near_doors else None),
        ]
    )


#: The thresholds :func:`place_kernels.line_features` takes, in its order.
_LINE_CONSTANTS = np.array(
    [LINE_MIN_WALL, _PARALLEL, LINE_OFFSET, LONG_LINE, PARTNER_LENGTH, LEVEL_MARGIN,
     math.cos(_SONAR_CONE), 2.0]
)  # fmt: skip
_LINE_CONSTANTS.flags.writeable = False
_NO_SONAR = np.zeros(0)


def _line_features(
    segments: Sequence[WallSegment], sonar: SonarReadings | None
) -> tuple[float, tuple[float, float] | None, tuple[float, float] | None, float | None]:
    """``building_axis(lines)``, ``walled_pair(lines, partner_length=LONG_LINE)``,
    ``walled_pair(lines)`` and ``corridor_width(lines, sonar)`` of ``lines =
    wall_lines(segments)``, in one compiled call (:func:`place_kernels.line_features`, the
    same numbers)."""
    from tsrrlca.perception import place_kernels  # here: importing perception loads no numba

    coords = np.array([s.coords for s in segments], dtype=float).reshape(-1, 6)
    lengths = np.array([s.length for s in segments], dtype=float)
    if sonar is None:
        angles, ranges, top = _NO_SONAR, _NO_SONAR, 0.0
    else:
        angles, ranges, top = sonar.angles, sonar.ranges, float(sonar.max_range)
    found = place_kernels.line_features(
        coords, lengths, angles, ranges, top, sonar is not None, _LINE_CONSTANTS
    ).tolist()
    return (
        found[0],
        (found[2], found[3]) if found[1] else None,
        (found[5], found[6]) if found[4] else None,
        found[8] if found[7] else None,
    )


@dataclass(frozen=True)
class PlaceClassifier:
    """Nearest-centre classifier over k-means clusters of standardised frame features.

    Attributes:
        mean, scale: ``(F,)`` standardisation of the features (``(f - mean) / scale``).
        centres: ``(K, F)`` cluster centres in standardised units.
        places: ``(K,)`` the place each cluster is named after.
        info: how the model was trained (map, poses, seed, cluster sizes, ...), for the record.
    """

    mean: np.ndarray
    scale: np.ndarray
    centres: np.ndarray
    places: tuple[Place, ...]
    feature_names: tuple[str, ...] = FEATURE_NAMES
    info: dict = field(default_factory=dict)

    def classify_features(self, features: np.ndarray) -> Place:
        """The place of one ``(F,)`` feature vector."""
        features = np.asarray(features, dtype=float)
        if features.shape == self.mean.shape and len(features) <= SEQUENTIAL_SUM_MAX:
            from tsrrlca.perception import place_kernels  # here: importing loads no numba

            return self.places[
                place_kernels.nearest_centre(features, self.mean, self.scale, self.centres)
            ]
        z = (features - self.mean) / self.scale
        d = ((self.centres - z) ** 2).sum(axis=1)
        return self.places[int(np.argmin(d))]

    def to_dict(self) -> dict:
        return {
            "format": MODEL_FORMAT,
            "version": MODEL_VERSION,
            "features": list(self.feature_names),
            "mean": self.mean.tolist(),
            "scale": self.scale.tolist(),
            "centres": self.centres.tolist(),
            "places": [p.value for p in self.places],
            "info": self.info,
        }

    def save(self, path: str | Path) -> None:
        """Write the model as JSON (numbers rounded to 6 significant digits), atomically."""
        atomic_write_text(path, json.dumps(_rounded(self.to_dict()), indent=1) + "\n")

    @classmethod
    def from_dict(cls, data: dict, source: str = "place model") -> PlaceClassifier:
        """The classifier described by ``data``; a bad field raises :class:`TsrrlcaError`."""
        check_model_header(data, source, MODEL_FORMAT, MODEL_VERSION)
        names = tuple(data.get("features", ()))
        if names != FEATURE_NAMES:
            raise TsrrlcaError(
                f"{source}: field 'features': expected {list(FEATURE_NAMES)}, got {list(names)}"
            )
        try:
            mean = np.asarray(data["mean"], dtype=float)
            scale = np.asarray(data["scale"], dtype=float)
            centres = np.asarray(data["centres"], dtype=float)
            places = tuple(Place(p) for p in data["places"])
        except (KeyError, TypeError, ValueError) as exc:
            raise TsrrlcaError(f"{source}: mean/scale/centres/places: {exc}") from None
        f = len(FEATURE_NAMES)
        if mean.shape != (f,) or scale.shape != (f,) or np.any(scale <= 0.0):
            raise TsrrlcaError(f"{source}: fields 'mean', 'scale': expected {f} numbers, scale > 0")
        if centres.ndim != 2 or centres.shape[1] != f or len(centres) != len(places):
            raise TsrrlcaError(
                f"{source}: fields 'centres', 'places': expected K rows of {f} numbers and K places"
            )
        if len(places) == 0 or not np.all(np.isfinite(centres)):
            raise TsrrlcaError(f"{source}: field 'centres': expected at least one finite centre")
        return cls(mean, scale, centres, places, names, dict(data.get("info", {})))

    @classmethod
    def load(cls, path: str | Path) -> PlaceClassifier:
        """Read a model written by :meth:`save`."""
        return cls.from_dict(read_model_json(path), source=str(path))


def check_model_header(data: object, source: str, model_format: str, model_version: int) -> None:
    """Raise TsrrlcaError naming ``source`` unless ``data`` is a JSON object whose fields
    ``format`` and ``version`` are ``model_format`` and ``model_version`` (a model this code
    reads)."""
    if not isinstance(data, dict) or data.get("format") != model_format:
        raise TsrrlcaError(f"{source}: field 'format': expected {model_format!r}")
    if data.get("version") != model_version:
        raise TsrrlcaError(f"{source}: field 'version': expected {model_version}")


def read_model_json(path: str | Path) -> dict:
    """The JSON of a place model file, or TsrrlcaError naming the file."""
    path = Path(path)
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise TsrrlcaError(f"{path}: cannot read the place model: {exc.strerror}") from None
    except json.JSONDecodeError as exc:
        raise TsrrlcaError(f"{path}: not JSON: {exc}") from None


def _rounded(value: object) -> object:
    if isinstance(value, float):
        return float(f"{value:.6g}")
    if isinstance(value, list):
        return [_rounded(v) for v in value]
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items()}
    return value


@cache
def default_classifier() -> PlaceClassifier:
    """The committed model (trained on Map 1), read once per process."""
    return PlaceClassifier.load(DEFAULT_MODEL_PATH)


def kmeans(
    data: np.ndarray,
    clusters: int,
    rng: np.random.Generator,
    restarts: int = 5,
    iterations: int = 100,
) -> tuple[np.ndarray, np.ndarray]:
    """Lloyd's k-means with k-means++ seeding, best of ``restarts`` by within-cluster sum.

    Args:
        data: ``(N, F)`` points, N >= clusters >= 1.
        rng: the only source of randomness.

    Returns:
        ``centres (K, F), assignment (N,)``.
    """
    best: tuple[float, np.ndarray, np.ndarray] | None = None
    for _ in range(restarts):
        picks = [int(rng.integers(len(data)))]
        d2 = ((data - data[picks[0]]) ** 2).sum(axis=1)  # to the nearest centre so far
        for _ in range(1, clusters):
            total = float(d2.sum())
            pick = (
                int(rng.choice(len(data), p=d2 / total))
                if total > 0
                else int(rng.integers(len(data)))
            )
            picks.append(pick)
            d2 = np.minimum(d2, ((data - data[pick]) ** 2).sum(axis=1))
        centres = data[picks].copy()
        assignment = np.zeros(len(data), dtype=int)
        for step in range(iterations):
            d2 = ((data[:, None, :] - centres[None]) ** 2).sum(-1)
            new = d2.argmin(axis=1)
            if step > 0 and np.array_equal(new, assignment):
                break
            assignment = new
            for k in range(clusters):
                members = data[assignment == k]
                if len(members):
                    centres[k] = members.mean(axis=0)
        inertia = float(((data - centres[assignment]) ** 2).sum())
        if best is None or inertia < best[0]:
            best = (inertia, centres.copy(), assignment.copy())
    assert best is not None
    return best[1], best[2]


def fit_place_classifier(
    features: np.ndarray,
    labels: Sequence[Place],
    clusters: int,
    rng: np.random.Generator,
    info: dict | None = None,
) -> PlaceClassifier:
    """Cluster ``(N, F)`` features and name each cluster by its members' majority label.

    Clusters left empty are dropped. Ties in a majority go to the place listed first in
    :class:`Place`.
    """
    features = np.asarray(features, dtype=float)
    if len(features) < clusters:
        raise TsrrlcaError(f"place training: {len(features)} scans for {clusters} clusters")
    mean = features.mean(axis=0)
    scale = features.std(axis=0)
    scale = np.where(scale > 1e-9, scale, 1.0)
    z = (features - mean) / scale
    centres, assignment = kmeans(z, clusters, rng)
    order = list(Place)
    kept_centres, kept_places, sizes = [], [], []
    for k in range(clusters):
        members = [labels[i] for i in np.flatnonzero(assignment == k)]
        if not members:
            continue
        counts = Counter(members)
        top = max(counts.values())
        kept_places.append(min((p for p in counts if counts[p] == top), key=order.index))
        kept_centres.append(centres[k])
        sizes.append({p.value: counts[p] for p in order if counts[p]})
    record = dict(info or {})
    record["clusters"] = sizes
    return PlaceClassifier(mean, scale, np.array(kept_centres), tuple(kept_places), info=record)
