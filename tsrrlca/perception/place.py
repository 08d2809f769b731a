"""The robot's place (in-room, in-corridor, in-intersection, in-door) from one laser scan.

As in the paper (its reference [15]), a clustering of laser data: each scan becomes a vector of
:data:`FEATURE_NAMES` (range statistics, free space to the left, right and front, openings, the
visible free area, the spread of the laser points, the free width between parallel walls, the
longest wall and the nearest door); the vectors of scans taken at random free
poses of a training map are standardised and clustered by k-means; each cluster is named by the
majority ground-truth place of its members (the map's labelled regions). A new scan gets the
place of its nearest cluster centre.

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
from pathlib import Path

import numpy as np

from tsrrlca.errors import TsrrlcaError
from tsrrlca.perception.config import DEFAULT_CONFIG, PerceptionConfig
from tsrrlca.perception.discontinuities import discontinuity_indices
from tsrrlca.perception.doors import Doorway
from tsrrlca.perception.readings import LaserReadings, SonarReadings
from tsrrlca.perception.walls import WallSegment
from tsrrlca.vocabulary import Landmark, Place

#: The committed model, trained on Map 1.
DEFAULT_MODEL_PATH = Path(__file__).resolve().parent / "place_model.json"

MODEL_FORMAT = "tsrrlca-place-model"
MODEL_VERSION = 1

#: Names of the features, in the order of :func:`place_features`; lengths m, areas m².
FEATURE_NAMES = (
    "range_mean",
    "range_std",
    "range_q10",
    "range_q50",
    "range_q90",
    "max_range_fraction",
    "left",
    "right",
    "front",
    "lateral_min",
    "lateral_sum",
    "openings",
    "free_area",
    "spread_major",
    "spread_minor",
    "free_width",
    "longest_wall",
    "nearest_door",
)

#: A discontinuity at least this deep (m) counts as an opening.
OPENING_DEPTH = 1.0
#: ``free_width``: walls at least this long (m) and within this angle (deg) of parallel bound the
#: free space across the robot; the robot must be level with both (within the margin, m).
WIDTH_WALL_LENGTH = 1.0
WIDTH_PARALLEL_DEG = 10.0
WIDTH_OVERLAP_MARGIN = 1.0
#: A sonar whose axis is within this angle (deg) of the way away from a wall measures the far side.
WIDTH_SONAR_DEG = 25.0
#: ``free_width`` when no two walls (or a wall and a sonar echo) bound the robot (m).
WIDTH_OPEN = 8.0
#: ``nearest_door`` when no door is seen (m).
DOOR_FAR = 4.0
_LEFT = (math.radians(60.0), math.radians(90.0))
_RIGHT = (math.radians(-90.0), math.radians(-60.0))
_FRONT = (math.radians(-15.0), math.radians(15.0))


def _median(values: np.ndarray) -> float:
    """Median of a small array (0.0 when empty)."""
    n = len(values)
    if n == 0:
        return 0.0
    v = np.sort(values)
    return float(v[n // 2]) if n % 2 else 0.5 * float(v[n // 2 - 1] + v[n // 2])


def _sector_median(readings: LaserReadings, sector: tuple[float, float]) -> float:
    lo = np.searchsorted(readings.angles, sector[0])
    hi = np.searchsorted(readings.angles, sector[1], side="right")
    return _median(readings.ranges[lo:hi])


def _quantile(ordered: np.ndarray, q: float) -> float:
    """Linear-interpolated quantile of an ascending array (numpy's default method)."""
    position = q * (len(ordered) - 1)
    low = int(position)
    high = min(low + 1, len(ordered) - 1)
    return float(ordered[low] + (position - low) * (ordered[high] - ordered[low]))


def free_width(segments: Sequence[WallSegment], sonar: SonarReadings | None = None) -> float:
    """Width (m) of the free space across the robot: the smallest distance between two parallel
    walls on opposite sides of it (each at least ``WIDTH_WALL_LENGTH`` long, the robot level with
    both), or between such a wall and a back sonar echo on the opposite side; ``WIDTH_OPEN``
    when nothing bounds it. A corridor's width, a room's width or the gap to a table's long side.
    """
    walls = []
    for s in segments:
        if s.length < WIDTH_WALL_LENGTH:
            continue
        normal = np.array([-s.direction[1], s.direction[0]])
        walls.append((s, normal, float(s.start @ normal)))  # signed offset of the wall line
    best = WIDTH_OPEN
    parallel = math.cos(math.radians(WIDTH_PARALLEL_DEG))
    for i, (a, normal, offset_a) in enumerate(walls):
        for b, _, _ in walls[i + 1 :]:
            if abs(float(a.direction @ b.direction)) < parallel:
                continue
            offset_b = float(b.start @ normal)
            if offset_a * offset_b >= 0.0 or not (_level_with(a) and _level_with(b, a)):
                continue
            best = min(best, abs(offset_a) + abs(offset_b))
    if sonar is not None:
        limit = math.cos(math.radians(WIDTH_SONAR_DEG))
        for _, normal, offset in walls:
            away = -math.copysign(1.0, offset) * normal
            for angle, echo in zip(sonar.angles.tolist(), sonar.ranges.tolist(), strict=True):
                along = math.cos(angle) * away[0] + math.sin(angle) * away[1]
                if echo < sonar.max_range and along >= limit:
                    best = min(best, abs(offset) + echo * along)
    return best


def _level_with(wall: WallSegment, frame: WallSegment | None = None) -> bool:
    """True if the robot's foot on ``frame``'s direction falls within ``wall`` (with margin)."""
    u = (frame or wall).direction
    t = sorted((float(wall.start @ u), float(wall.end @ u)))
    return t[0] - WIDTH_OVERLAP_MARGIN <= 0.0 <= t[1] + WIDTH_OVERLAP_MARGIN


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
        sonar: the usable sonar readings (they close ``free_width`` behind the robot).
        segments, doors: the frame's walls and doors.
        discontinuities: the frame's ``r``/``l`` landmarks; None finds them in ``readings``.

    Every feature of a frame without laser readings is 0; a sector without readings has free
    space 0.
    """
    r = readings.ranges
    n = len(r)
    if n == 0:
        return np.zeros(len(FEATURE_NAMES))
    ordered = np.sort(r)
    left, right = _sector_median(readings, _LEFT), _sector_median(readings, _RIGHT)
    if discontinuities is None:
        near, far = discontinuity_indices(readings, config)
        openings = int(np.count_nonzero(np.abs(r[far] - r[near]) >= OPENING_DEPTH))
    else:
        openings = sum(m.attribute >= OPENING_DEPTH for m in discontinuities)
    x = r * np.cos(readings.angles)
    y = r * np.sin(readings.angles)
    # shoelace over origin -> points -> origin (the origin's terms vanish)
    free_area = 0.5 * abs(float(x[:-1] @ y[1:] - y[:-1] @ x[1:]))
    echo = readings.echo
    ex, ey = x[echo], y[echo]
    if len(ex) >= 2:
        dx, dy = ex - ex.mean(), ey - ey.mean()
        sxx, syy, sxy = (
            (dx @ dx) / (len(ex) - 1),
            (dy @ dy) / (len(ex) - 1),
            (dx @ dy) / (len(ex) - 1),
        )
        mid, half = 0.5 * (sxx + syy), math.hypot(0.5 * (sxx - syy), sxy)
        spread_minor, spread_major = math.sqrt(max(mid - half, 0.0)), math.sqrt(mid + half)
    else:
        spread_minor = spread_major = 0.0
    total = float(r.sum())
    return np.array(
        [
            total / n,
            math.sqrt(max(float(r @ r) / n - (total / n) ** 2, 0.0)),
            _quantile(ordered, 0.1),
            _quantile(ordered, 0.5),
            _quantile(ordered, 0.9),
            float(n - np.count_nonzero(echo)) / n,
            left,
            right,
            _sector_median(readings, _FRONT),
            min(left, right),
            left + right,
            float(openings),
            free_area,
            spread_major,
            spread_minor,
            free_width(segments, sonar),
            max((s.length for s in segments), default=0.0),
            min((d.distance for d in doors), default=DOOR_FAR),
        ]
    )


@dataclass(frozen=True)
class PlaceClassifier:
    """Nearest-centre classifier over k-means clusters of standardised scan features.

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
        z = (np.asarray(features, dtype=float) - self.mean) / self.scale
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
        """Write the model as JSON (numbers rounded to 6 significant digits)."""
        text = json.dumps(_rounded(self.to_dict()), indent=1)
        Path(path).write_text(text + "\n", encoding="utf-8")

    @classmethod
    def from_dict(cls, data: dict, source: str = "place model") -> PlaceClassifier:
        """The classifier described by ``data``; a bad field raises :class:`TsrrlcaError`."""
        if not isinstance(data, dict) or data.get("format") != MODEL_FORMAT:
            raise TsrrlcaError(f"{source}: field 'format': expected {MODEL_FORMAT!r}")
        if data.get("version") != MODEL_VERSION:
            raise TsrrlcaError(f"{source}: field 'version': expected {MODEL_VERSION}")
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
        path = Path(path)
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except OSError as exc:
            raise TsrrlcaError(f"{path}: cannot read the place model: {exc.strerror}") from None
        except json.JSONDecodeError as exc:
            raise TsrrlcaError(f"{path}: not JSON: {exc}") from None
        return cls.from_dict(data, source=str(path))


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
        centres = data[[int(rng.integers(len(data)))]]
        for _ in range(1, clusters):
            d2 = ((data[:, None, :] - centres[None]) ** 2).sum(-1).min(axis=1)
            total = float(d2.sum())
            pick = (
                int(rng.choice(len(data), p=d2 / total))
                if total > 0
                else int(rng.integers(len(data)))
            )
            centres = np.vstack([centres, data[pick]])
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
