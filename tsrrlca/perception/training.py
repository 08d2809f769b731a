"""Training the place classifier on a map's labelled regions.

The committed model is ``train_place_classifier(bundled_map("map1"), poses=3000, seed=1,
clusters=128)``: 3000 noisy scans at poses drawn uniformly over Map 1's labelled free space with
uniform headings (so places come in proportion to their free area), k-means with 128 clusters,
each named by its scans' majority place. How these settings were chosen is in
``docs/perception.md`` (Place).
"""

from __future__ import annotations

import numpy as np

from tsrrlca.perception.config import (
    DEFAULT_CLUSTERS,
    DEFAULT_CONFIG,
    DEFAULT_TRAINING_POSES,
    PerceptionConfig,
)
from tsrrlca.perception.percept import frame_geometry
from tsrrlca.perception.place import FEATURE_NAMES, PlaceClassifier, fit_place_classifier
from tsrrlca.perception.sampling import random_free_poses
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
