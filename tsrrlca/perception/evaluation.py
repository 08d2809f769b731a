"""Perception measured against a map's ground truth at random free poses.

For each pose a noisy scan is read (the sensors' default noise, drawn from the seeded generator),
perceived, and compared with :func:`tsrrlca.perception.truth.visible_from`. The doors measured are
those of ``door_source``: ``"prolog"`` (the default) the doors of the frame's r-state, i.e. the
Prolog relation ``door/2`` over the frame's landmarks and fitted wall segments, which is what the
r-states of the method say, read by the reader the caller hands in
(:func:`tsrrlca.pipeline.rstate_door_reader`: perception measures what it is given and needs
nothing above it); ``"perception"`` the doors of :func:`tsrrlca.perception.doors.find_doors`.
The matching rules:

* **doors** — a detected door (mean distance and angle of its ``r`` and ``l``) matches a map door
  whose centre is within ``MATCH_DISTANCE`` (0.3 m); matching is one-to-one, nearest first.
  Precision counts detected doors within 4 m (the range at which doors are expected); recall
  counts visible doors.
* **corners** — a detected corner matches a map corner within 0.3 m, one-to-one, nearest first.
  Precision counts every detected corner, recall every visible corner.
* **walls** — precision: a detected wall is correct when its nearest point and both ends are
  within 0.3 m of one map wall line and its direction is within ``MATCH_ANGLE_DEG`` (15 deg) of
  that line's (a wall spanning a door gap is wrong: its ends lie on two walls). Recall: a visible
  wall is found when some detected wall's nearest point is within 0.3 m of the visible wall's
  nearest visible point, in a direction within 15 deg.
* **place** — the classifier's place against the labelled region of the pose.

Matches with map features that are not visible count as correct detections (the feature is
there) but are not in the recall's denominator.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from tsrrlca.perception.config import DEFAULT_CONFIG, PerceptionConfig
from tsrrlca.perception.percept import Analysis, analyse, place_classifier
from tsrrlca.perception.place import PlaceClassifier
from tsrrlca.perception.place_forest import ForestClassifier
from tsrrlca.perception.sampling import random_free_poses
from tsrrlca.perception.truth import (
    DOOR_VISIBLE_RANGE,
    MapTruth,
    map_truth,
    visible_from,
)
from tsrrlca.perception.walls import WallSegment
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.maps import Map
from tsrrlca.sim.sensors import read_scan
from tsrrlca.vocabulary import Place

MATCH_DISTANCE = 0.30
MATCH_ANGLE_DEG = 15.0
#: Where the measured doors come from: the r-state's door relation, or perception's door finder.
DOOR_SOURCES = ("prolog", "perception")
#: ``doors(analysis)``: ``(distance m, angle deg)`` of a frame's doors (robot frame).
DoorReader = Callable[[Analysis], list[tuple[float, float]]]


@dataclass
class Tally:
    """Counts behind a precision and a recall."""

    correct: int = 0  # detections that match a map feature
    detected: int = 0  # detections counted for precision
    found: int = 0  # visible features matched by a detection
    visible: int = 0  # visible features

    @property
    def precision(self) -> float | None:
        return self.correct / self.detected if self.detected else None

    @property
    def recall(self) -> float | None:
        return self.found / self.visible if self.visible else None

    def as_dict(self) -> dict:
        return {
            "precision": _round(self.precision),
            "recall": _round(self.recall),
            "correct": self.correct,
            "detected": self.detected,
            "found": self.found,
            "visible": self.visible,
        }


def _round(value: float | None) -> float | None:
    return None if value is None else round(value, 4)


@dataclass
class Evaluation:
    """The tallies of a run over many poses."""

    map_name: str
    poses: int = 0
    door_source: str = "prolog"
    doors: Tally = field(default_factory=Tally)
    corners: Tally = field(default_factory=Tally)
    walls: Tally = field(default_factory=Tally)
    confusion: dict[Place, dict[Place, int]] = field(
        default_factory=lambda: {t: dict.fromkeys(Place, 0) for t in Place}
    )

    @property
    def place_accuracy(self) -> float | None:
        total = sum(sum(row.values()) for row in self.confusion.values())
        right = sum(self.confusion[p][p] for p in Place)
        return right / total if total else None

    def as_dict(self) -> dict:
        return {
            "map": self.map_name,
            "poses": self.poses,
            "door_source": self.door_source,
            "doors": self.doors.as_dict(),
            "corners": self.corners.as_dict(),
            "walls": self.walls.as_dict(),
            "place": {
                "accuracy": _round(self.place_accuracy),
                "confusion": {
                    t.value: {p.value: n for p, n in row.items()}
                    for t, row in self.confusion.items()
                },
            },
        }


def match_points(detected: np.ndarray, truth: np.ndarray, radius: float) -> dict[int, int]:
    """One-to-one matching of ``(A, 2)`` detections to ``(B, 2)`` truths within ``radius`` (m),
    nearest pairs first. Returns ``{detection index: truth index}``."""
    if len(detected) == 0 or len(truth) == 0:
        return {}
    d = np.linalg.norm(detected[:, None, :] - truth[None, :, :], axis=-1)
    pairs = sorted(zip(*np.nonzero(d <= radius), strict=True), key=lambda ij: d[ij])
    matched: dict[int, int] = {}
    taken: set[int] = set()
    for i, j in pairs:
        if int(i) not in matched and int(j) not in taken:
            matched[int(i)] = int(j)
            taken.add(int(j))
    return matched


def _direction_gap_deg(a: float, b: float) -> float:
    gap = abs(a - b) % 180.0
    return min(gap, 180.0 - gap)


def _segment_distance(points: np.ndarray, line: np.ndarray) -> np.ndarray:
    a, b = line[:2], line[2:]
    ab = b - a
    t = np.clip((points - a) @ ab / max(float(ab @ ab), 1e-12), 0.0, 1.0)
    return np.linalg.norm(points - (a + t[:, None] * ab), axis=1)


def wall_is_correct(
    start: np.ndarray, end: np.ndarray, nearest: np.ndarray, direction_deg: float, truth: MapTruth
) -> bool:
    """True when a detected wall (map frame) lies along one map wall line (rules above)."""
    probe = np.stack([start, end, nearest])
    for g, line in enumerate(truth.lines):
        if _direction_gap_deg(direction_deg, truth.line_direction_deg(g)) > MATCH_ANGLE_DEG:
            continue
        if (_segment_distance(probe, line) <= MATCH_DISTANCE).all():
            return True
    return False


def _to_map(pose: Pose, points: np.ndarray) -> np.ndarray:
    return pose.to_map_frame(np.asarray(points, dtype=float).reshape(-1, 2))


def check_door_source(door_source: str) -> str:
    """``door_source`` if it is one of :data:`DOOR_SOURCES`, else ValueError naming it."""
    if door_source not in DOOR_SOURCES:
        raise ValueError(f"door_source: expected one of {DOOR_SOURCES}, got {door_source!r}")
    return door_source


def perceived_doors(analysis: Analysis) -> list[tuple[float, float]]:
    """``(distance m, angle deg)`` of the doors of perception's door finder (robot frame)."""
    return [(door.distance, door.angle_deg) for door in analysis.percept.doors]


def evaluate_pose(
    world: Map,
    truth: MapTruth,
    pose: Pose,
    rng: np.random.Generator,
    classifier: PlaceClassifier | ForestClassifier,
    result: Evaluation,
    config: PerceptionConfig = DEFAULT_CONFIG,
    doors: DoorReader = perceived_doors,
) -> None:
    """Perceive one noisy scan at ``pose`` and add its counts to ``result``, the doors read by
    ``doors`` (those of ``result.door_source``)."""
    scan = read_scan(pose, world.segments, rng=rng)
    analysis = analyse(scan, classifier=classifier, config=config)
    seen = visible_from(truth, pose)
    result.poses += 1

    found = doors(analysis)
    local = np.array(
        [
            [distance * math.cos(math.radians(angle)), distance * math.sin(math.radians(angle))]
            for distance, angle in found
        ]
    )
    door_points = _to_map(pose, local)
    matched = match_points(door_points, truth.door_centres, MATCH_DISTANCE)
    counted = [i for i, (distance, _) in enumerate(found) if distance <= DOOR_VISIBLE_RANGE]
    result.doors.detected += len(counted)
    result.doors.correct += sum(i in matched for i in counted)
    result.doors.visible += len(seen.doors)
    result.doors.found += len(set(matched.values()) & set(seen.doors.tolist()))

    corner_points = _to_map(pose, np.array(analysis.corner_points))
    matched = match_points(corner_points, truth.corners, MATCH_DISTANCE)
    result.corners.detected += len(corner_points)
    result.corners.correct += len(matched)
    result.corners.visible += len(seen.corners)
    result.corners.found += len(set(matched.values()) & set(seen.corners.tolist()))

    _tally_walls(pose, analysis.segments, seen.walls, truth, result)

    label = world.place_at(pose.x, pose.y)
    if label is not None:
        result.confusion[label][analysis.percept.place] += 1


def _tally_walls(
    pose: Pose,
    segments: tuple[WallSegment, ...],
    visible: tuple,
    truth: MapTruth,
    result: Evaluation,
) -> None:
    heading = math.degrees(pose.theta)
    detected = []
    for s in segments:
        start, end, nearest = _to_map(pose, np.stack([s.start, s.end, s.nearest_point()]))
        direction = (s.direction_deg + heading) % 180.0
        detected.append((nearest, direction))
        result.walls.detected += 1
        result.walls.correct += wall_is_correct(start, end, nearest, direction, truth)
    for wall in visible:
        result.walls.visible += 1
        line_direction = truth.line_direction_deg(wall.line)
        result.walls.found += any(
            float(np.linalg.norm(nearest - wall.nearest)) <= MATCH_DISTANCE
            and _direction_gap_deg(direction, line_direction) <= MATCH_ANGLE_DEG
            for nearest, direction in detected
        )


def evaluate_map(
    world: Map,
    poses: int = 500,
    seed: int = 0,
    classifier: PlaceClassifier | ForestClassifier | None = None,
    config: PerceptionConfig = DEFAULT_CONFIG,
    door_source: str = "prolog",
    doors: DoorReader | None = None,
) -> Evaluation:
    """Perception on ``world`` at ``poses`` random free poses, all draws from ``seed``.

    ``door_source``: ``"prolog"`` measures the r-state's doors, read by ``doors`` (which the
    caller gives: :func:`tsrrlca.pipeline.rstate_door_reader`), ``"perception"`` perception's
    (``doors`` None). ``classifier`` None: the committed place model named by
    ``config.place_model``.

    Raises:
        ValueError: an unknown ``door_source``, or ``"prolog"`` without ``doors``.
    """
    rng = np.random.default_rng(seed)
    classifier = classifier or place_classifier(config.place_model)
    truth = map_truth(world)
    result = Evaluation(world.name, door_source=check_door_source(door_source))
    if doors is None:
        if door_source == "prolog":
            raise ValueError(
                "evaluate_map: door_source 'prolog' needs the r-state's door reader "
                "(doors=tsrrlca.pipeline.rstate_door_reader(bridge))"
            )
        doors = perceived_doors
    for pose in random_free_poses(world, poses, rng):
        evaluate_pose(world, truth, pose, rng, classifier, result, config, doors)
    return result


def _number(value: float | None) -> str:
    return "  n/a" if value is None else f"{value:5.3f}"


def format_evaluation(result: Evaluation, seed: int | None = None) -> str:
    """A readable table of ``result``: precision/recall per landmark, place confusion."""
    seeded = f", seed {seed}" if seed is not None else ""
    source = {"prolog": "the r-state's (Prolog door/2)", "perception": "perception's find_doors"}
    lines = [
        f"{result.map_name}: {result.poses} random free poses{seeded}, sensor noise on; "
        f"doors: {source[result.door_source]}",
        f"{'':9}{'precision':>10}{'recall':>8}{'correct/detected':>18}{'found/visible':>15}",
    ]
    for name, tally in (
        ("doors", result.doors),
        ("corners", result.corners),
        ("walls", result.walls),
    ):
        lines.append(
            f"{name:9}{_number(tally.precision):>10}{_number(tally.recall):>8}"
            f"{f'{tally.correct}/{tally.detected}':>18}{f'{tally.found}/{tally.visible}':>15}"
        )
    lines.append(f"place accuracy: {_number(result.place_accuracy).strip()}")
    lines.append("confusion (rows: labelled place, columns: classified as)")
    header = "".join(f"{p.value:>17}" for p in Place)
    lines.append(f"{'':17}{header}")
    for truth, row in result.confusion.items():
        lines.append(f"{truth.value:17}" + "".join(f"{row[p]:>17}" for p in Place))
    lines.append(
        f"matching: door centre within {MATCH_DISTANCE} m (detections within "
        f"{DOOR_VISIBLE_RANGE:g} m); corner within {MATCH_DISTANCE} m; wall nearest point within "
        f"{MATCH_DISTANCE} m and direction within {MATCH_ANGLE_DEG:g} deg"
    )
    return "\n".join(lines)
