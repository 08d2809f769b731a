"""Training the place classifier on a map's labelled regions.

The committed model is ``train_place_classifier(bundled_map("map1"), poses=3000, seed=1,
clusters=128)``: 3000 noisy scans at poses drawn uniformly over Map 1's labelled free space with
uniform headings (so places come in proportion to their free area), k-means with 128 clusters,
each named by its scans' majority place. How these settings were chosen is in
``docs/perception.md`` (Place).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from tsrrlca.errors import TsrrlcaError
from tsrrlca.perception.config import (
    DEFAULT_CLUSTERS,
    DEFAULT_CONFIG,
    DEFAULT_TRAINING_POSES,
    PerceptionConfig,
)
from tsrrlca.perception.percept import frame_geometry
from tsrrlca.perception.place import FEATURE_NAMES, PlaceClassifier, fit_place_classifier
from tsrrlca.perception.place_channel import CHANNEL_FEATURES
from tsrrlca.perception.place_forest import ForestClassifier, geometric_features
from tsrrlca.perception.sampling import random_free_poses
from tsrrlca.sim.geometry import Pose, cast_rays
from tsrrlca.sim.maps import Map
from tsrrlca.sim.sensors import read_scan
from tsrrlca.vocabulary import Place

#: Seed of the committed model (its scans and clusters: DEFAULT_TRAINING_POSES, DEFAULT_CLUSTERS).
COMMITTED_SEED = 1


def sample_place_features(
    world: Map, count: int, rng: np.random.Generator, config: PerceptionConfig = DEFAULT_CONFIG
) -> tuple[np.ndarray, list[Place]]:
    """Features and ground-truth places of ``count`` noisy scans at random free poses of ``world``.

    Returns:
        ``(count, F)`` features and the labelled place of each pose.
    """
    features, labels = [], []
    for pose in random_free_poses(world, count, rng):
        scan = read_scan(pose, world.segments, rng=rng)
        features.append(frame_geometry(scan, config).place_features(config))
        place = world.place_at(pose.x, pose.y)
        assert place is not None  # random_free_poses keeps labelled positions only
        labels.append(place)
    return np.array(features).reshape(count, len(FEATURE_NAMES)), labels


def train_place_classifier(
    world: Map,
    poses: int = DEFAULT_TRAINING_POSES,
    seed: int = 0,
    clusters: int = DEFAULT_CLUSTERS,
    config: PerceptionConfig = DEFAULT_CONFIG,
) -> PlaceClassifier:
    """A classifier trained on ``poses`` noisy scans at random free poses of ``world``.

    All random draws (poses, sensor noise, k-means seeding) come from ``seed``. The training
    accuracy (the clusters' majority places against the labels of their own scans) is recorded
    in ``info``.
    """
    rng = np.random.default_rng(seed)
    features, labels = sample_place_features(world, poses, rng, config)
    info = {
        "map": world.name,
        "poses": poses,
        "seed": seed,
        "k": clusters,
        "sampling": "uniform over the labelled free space, uniform headings",
    }
    classifier = fit_place_classifier(features, labels, clusters, rng, info)
    predicted = [classifier.classify_features(f) for f in features]
    accuracy = sum(p == t for p, t in zip(predicted, labels, strict=True)) / len(labels)
    classifier.info["training_accuracy"] = round(accuracy, 4)
    return classifier


#: The forest model's columns (of :data:`tsrrlca.perception.place_forest.GEOMETRIC_FEATURES`).
FOREST_FEATURES = (
    "log_axis_min", "log_axis_max", "axis_ratio", "log_diag_min", "diag_ratio", "log_lateral",
    "log_corridor_width", "log_walled_width", "log_pair_width", "shorter_side", "longest_line",
    "cloud_ratio", "cloud_minor", "cloud_major", "door_evidence", "door_line",
    "log_mouth_corner", "openings", "open_3",
)  # fmt: skip
#: Stretch factors along x and y of the training map's copies (every pair but (1, 1)).
FOREST_STRETCHES = (0.8, 1.0, 1.25, 1.5, 2.0)
FOREST_POSES = 6000
FOREST_POSES_PER_COPY = 400
FOREST_TREES = 60
FOREST_MIN_LEAF = 20
#: Seed of the committed forest model.
FOREST_SEED = 1


def stretched_map(world: Map, sx: float, sy: float) -> Map:
    """``world`` stretched by ``sx`` along x and ``sy`` along y, its doors as wide as before.

    Walls, obstacles and regions are scaled about the origin; each door keeps its width, centred
    where its centre goes, and the walls that end at its jambs end at the new jambs. The map is
    read again from its source file and checked as any map (a wall of the result may not cross a
    region, a door must stay 0.7-1.2 m wide).
    """
    import yaml

    from tsrrlca.sim.mapfile import parse_map

    if world.source is None:
        raise TsrrlcaError(f"map {world.name!r}: no source file to stretch")
    data = yaml.safe_load(world.source.read_text(encoding="utf-8"))
    moved: dict[tuple[float, float], tuple[float, float]] = {}
    for door in data.get("doors", []):
        (ax, ay), (bx, by) = door["jambs"]
        cx, cy = (ax + bx) / 2.0, (ay + by) / 2.0
        for jx, jy in door["jambs"]:
            moved[(round(jx, 6), round(jy, 6))] = (cx * sx + jx - cx, cy * sy + jy - cy)

    def point(xy: list[float]) -> list[float]:
        x, y = moved.get((round(xy[0], 6), round(xy[1], 6)), (xy[0] * sx, xy[1] * sy))
        return [round(x, 4), round(y, 4)]

    def rect(r: list[float]) -> list[float]:
        return point(r[:2]) + point(r[2:])

    data["size"] = point(data["size"])
    data["walls"] = [
        [point(p) for p in w] if isinstance(w[0], list) else rect(w) for w in data["walls"]
    ]
    for door in data.get("doors", []):
        door["jambs"] = [point(p) for p in door["jambs"]]
    for key in ("obstacles", "regions"):
        for item in data.get(key, []):
            if "rect" in item:
                item["rect"] = [round(float(v), 4) for v in np.multiply(item["rect"], [sx, sy] * 2)]
            else:
                item["polygon"] = [point(p) for p in item["polygon"]]
    data.pop("goals", None)
    data.pop("starts", None)
    data["name"] = f"{world.name}_x{round(sx * 100)}_y{round(sy * 100)}"
    return parse_map(yaml.safe_dump(data), source=f"{world.source} stretched {sx} x {sy}")


def sample_forest_features(
    world: Map, count: int, rng: np.random.Generator, config: PerceptionConfig = DEFAULT_CONFIG
) -> tuple[np.ndarray, list[Place]]:
    """``(count, F)`` forest features (:data:`FOREST_FEATURES`) and the labelled places of
    ``count`` noisy scans at random free poses of ``world``."""
    rows, labels = [], []
    for pose in random_free_poses(world, count, rng):
        g = frame_geometry(read_scan(pose, world.segments, rng=rng), config)
        named = geometric_features(g.laser, g.sonar, g.segments, g.doors, g.discontinuities, config)
        rows.append([named[n] for n in FOREST_FEATURES])
        place = world.place_at(pose.x, pose.y)
        assert place is not None  # random_free_poses keeps labelled positions only
        labels.append(place)
    return np.array(rows, dtype=float).reshape(count, len(FOREST_FEATURES)), labels


def train_forest_classifier(
    world: Map,
    poses: int = FOREST_POSES,
    poses_per_copy: int = FOREST_POSES_PER_COPY,
    stretches: tuple[float, ...] = FOREST_STRETCHES,
    seed: int = FOREST_SEED,
    trees: int = FOREST_TREES,
    min_leaf: int = FOREST_MIN_LEAF,
    config: PerceptionConfig = DEFAULT_CONFIG,
) -> ForestClassifier:
    """The forest model trained on ``poses`` scans of ``world`` and ``poses_per_copy`` scans of
    each stretched copy of it (:func:`stretched_map`, every pair of ``stretches`` but (1, 1)).

    Only ``world`` is used: its copies teach that a corridor is a corridor and a room a room at
    other widths and lengths. All draws come from ``seed`` (poses, noise, the forest's).
    """
    rng = np.random.default_rng(seed)
    parts = [sample_forest_features(world, poses, rng, config)]
    for sx in stretches:
        for sy in stretches:
            if sx == 1.0 and sy == 1.0:
                continue
            parts.append(
                sample_forest_features(stretched_map(world, sx, sy), poses_per_copy, rng, config)
            )
    info = {
        "map": world.name,
        "poses": poses,
        "poses_per_copy": poses_per_copy,
        "stretches": list(stretches),
        "seed": seed,
    }
    return _fit_forest(parts, FOREST_FEATURES, trees, min_leaf, rng, info)


def _fit_forest(
    parts: list[tuple[np.ndarray, list[Place]]],
    features: tuple[str, ...],
    trees: int,
    min_leaf: int,
    rng: np.random.Generator,
    info: dict[str, object],
    door_predicate: bool = False,
) -> ForestClassifier:
    """A forest of ``trees`` trees (``min_leaf`` scans a leaf, its seed drawn from ``rng``)
    fitted to the sampled ``parts`` (feature rows in ``features``' columns, their places),
    its ``info`` the given one followed by the forest's settings, the number of scans and its
    accuracy on them (the forest's own places, before any door predicate)."""
    from sklearn.ensemble import RandomForestClassifier

    rows = np.vstack([p[0] for p in parts])
    labels = [label.value for p in parts for label in p[1]]
    forest = RandomForestClassifier(
        n_estimators=trees,
        min_samples_leaf=min_leaf,
        random_state=int(rng.integers(2**31 - 1)),
        n_jobs=1,
    ).fit(rows, labels)
    info = {
        **info,
        "trees": trees,
        "min_leaf": min_leaf,
        "scans": len(labels),
        "sampling": "uniform over the labelled free space, uniform headings",
    }
    classifier = ForestClassifier.from_sklearn(forest, features, info, door_predicate)
    predicted = [classifier.classify_features(f).value for f in rows]
    accuracy = sum(p == t for p, t in zip(predicted, labels, strict=True)) / len(labels)
    classifier.info["training_accuracy"] = round(accuracy, 4)
    return classifier


#: The ``buildings`` model: the forest's columns and the channel's
#: (:data:`tsrrlca.perception.place_channel.CHANNEL_FEATURES`), trained on Map 1, its stretched
#: copies and floor plans drawn at random of two kinds.
BUILDINGS_FEATURES = FOREST_FEATURES + CHANNEL_FEATURES
BUILDINGS_COUNT = 40
#: Seeds of the floor plans (:func:`tsrrlca.sim.floorplans.generated_buildings`): offices
#: (the default :class:`~tsrrlca.sim.floorplans.PlanRanges`) and wide corridors
#: (:data:`~tsrrlca.sim.floorplans.WIDE_CORRIDORS`); the rest of the draws (poses, noise, the
#: forest's) of the committed ``buildings`` model come from ``BUILDINGS_SEED``.
BUILDINGS_PLAN_SEED = 7
BUILDINGS_WIDE_SEED = 24
BUILDINGS_SEED = 1
BUILDINGS_POSES = 4000
BUILDINGS_DRIVING_POSES = 3000
BUILDINGS_POSES_PER_PLAN = 300
#: Share of each wide-corridor plan's scans taken at driving poses (:func:`driving_poses`).
BUILDINGS_WIDE_DRIVING = 0.3


#: Driving poses keep this far (m) from walls; their heading is drawn among ``DRIVE_HEADINGS``
#: directions in proportion to the free distance that way squared, plus ``DRIVE_SPREAD_DEG``.
DRIVE_CLEARANCE = 0.45
DRIVE_HEADINGS = 32
DRIVE_SPREAD_DEG = 10.0


def driving_poses(world: Map, count: int, rng: np.random.Generator) -> list[Pose]:
    """``count`` poses as a driven robot has them: positions uniform over the free space at
    least ``DRIVE_CLEARANCE`` from walls, headings mostly where the free space is long (along a
    corridor, into a room's open part), as in a real log."""
    directions = np.linspace(-math.pi, math.pi, DRIVE_HEADINGS, endpoint=False)
    poses = []
    for p in random_free_poses(world, count, rng, clearance=DRIVE_CLEARANCE):
        weight = cast_rays((p.x, p.y), directions, 8.0, world.segments) ** 2
        heading = float(rng.choice(directions, p=weight / weight.sum()))
        heading += float(rng.normal(0.0, math.radians(DRIVE_SPREAD_DEG)))
        poses.append(Pose(p.x, p.y, math.remainder(heading, 2.0 * math.pi)))
    return poses


def sample_building_features(
    world: Map,
    count: int,
    rng: np.random.Generator,
    features: tuple[str, ...],
    config: PerceptionConfig = DEFAULT_CONFIG,
    driving: bool = False,
) -> tuple[np.ndarray, list[Place]]:
    """``(2 count, F)`` features (``features``, of the forest's geometric features) and labelled
    places of ``count`` noisy scans at random free poses of ``world``, each scan twice: as read
    (laser and back sonars) and with its sonars taken away, as a laser alone (a real log) reads
    it. ``driving``: at :func:`driving_poses` instead of uniform headings."""
    rows, labels = [], []
    for pose in (driving_poses if driving else random_free_poses)(world, count, rng):
        scan = read_scan(pose, world.segments, rng=rng)
        alone = replace(scan, sonar_angles=np.zeros(0), sonar_ranges=np.zeros(0))
        place = world.place_at(pose.x, pose.y)
        assert place is not None  # random_free_poses keeps labelled positions only
        for frame in (scan, alone):
            g = frame_geometry(frame, config)
            named = geometric_features(
                g.laser, g.sonar, g.segments, g.doors, g.discontinuities, config
            )
            rows.append([named[n] for n in features])
            labels.append(place)
    return np.array(rows, dtype=float).reshape(len(rows), len(features)), labels


def train_buildings_classifier(
    world: Map,
    buildings: int = BUILDINGS_COUNT,
    plan_seed: int = BUILDINGS_PLAN_SEED,
    wide_seed: int = BUILDINGS_WIDE_SEED,
    poses: int = BUILDINGS_POSES,
    driving: int = BUILDINGS_DRIVING_POSES,
    poses_per_copy: int = FOREST_POSES_PER_COPY,
    poses_per_plan: int = BUILDINGS_POSES_PER_PLAN,
    seed: int = BUILDINGS_SEED,
    trees: int = FOREST_TREES,
    min_leaf: int = FOREST_MIN_LEAF,
    features: tuple[str, ...] = BUILDINGS_FEATURES,
    config: PerceptionConfig = DEFAULT_CONFIG,
) -> ForestClassifier:
    """The ``buildings`` model: a forest (as :func:`train_forest_classifier`'s, over
    ``features``) with the door predicate (``in-door`` whenever the robot stands between a seen
    door's jambs), trained on every scan with and without its sonars
    (:func:`sample_building_features`) of

    * ``poses`` scans of ``world`` at random poses and ``driving`` at driving poses
      (:func:`driving_poses`);
    * ``poses_per_copy`` scans of each stretched copy of ``world`` (as the forest's);
    * ``poses_per_plan`` scans of each of ``buildings`` office floor plans of ``plan_seed`` and
      of ``buildings`` wide-corridor plans of ``wide_seed``
      (:data:`tsrrlca.sim.floorplans.WIDE_CORRIDORS`, ``BUILDINGS_WIDE_DRIVING`` of them at
      driving poses).

    The plans teach what a corridor, a room, a crossing and a door look like in many
    buildings; no bundled test or validation map is used. Draws other than the plans' come
    from ``seed``."""
    from tsrrlca.sim.floorplans import WIDE_CORRIDORS, generated_buildings

    rng = np.random.default_rng(seed)
    parts = [
        sample_building_features(world, poses, rng, features, config),
        sample_building_features(world, driving, rng, features, config, driving=True),
    ]
    for sx in FOREST_STRETCHES:
        for sy in FOREST_STRETCHES:
            if sx == 1.0 and sy == 1.0:
                continue
            copy = stretched_map(world, sx, sy)
            parts.append(sample_building_features(copy, poses_per_copy, rng, features, config))
    for plan in generated_buildings(buildings, plan_seed):
        parts.append(sample_building_features(plan, poses_per_plan, rng, features, config))
    driven = round(poses_per_plan * BUILDINGS_WIDE_DRIVING)
    for plan in generated_buildings(buildings, wide_seed, WIDE_CORRIDORS):
        parts.append(sample_building_features(plan, poses_per_plan - driven, rng, features, config))
        parts.append(sample_building_features(plan, driven, rng, features, config, driving=True))
    info = {
        "map": world.name,
        "poses": poses,
        "driving_poses": driving,
        "poses_per_copy": poses_per_copy,
        "stretches": list(FOREST_STRETCHES),
        "floor_plans": buildings,
        "plan_seed": plan_seed,
        "wide_corridor_plans": buildings,
        "wide_seed": wide_seed,
        "poses_per_plan": poses_per_plan,
        "wide_driving_share": BUILDINGS_WIDE_DRIVING,
        "sonars": "every scan with and without its sonars",
        "seed": seed,
    }
    return _fit_forest(parts, features, trees, min_leaf, rng, info, door_predicate=True)
