"""The place classifier: features, k-means, cluster naming, the model file."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from tsrrlca.errors import TsrrlcaError
from tsrrlca.perception import laser_readings, sonar_readings
from tsrrlca.perception.place import (
    FEATURE_NAMES,
    WIDTH_OPEN,
    PlaceClassifier,
    default_classifier,
    fit_place_classifier,
    free_width,
    kmeans,
    place_features,
)
from tsrrlca.perception.training import train_place_classifier
from tsrrlca.perception.walls import find_wall_segments
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.maps import Door, Map, Region
from tsrrlca.sim.sensors import read_scan
from tsrrlca.vocabulary import Place


def test_kmeans_separates_blobs_and_is_seeded():
    rng = np.random.default_rng(3)
    blobs = np.vstack([rng.normal(c, 0.1, size=(40, 2)) for c in ((0, 0), (5, 0), (0, 5))])
    centres, assignment = kmeans(blobs, 3, np.random.default_rng(1))
    for k in range(3):
        assert len(set(assignment[k * 40 : (k + 1) * 40].tolist())) == 1
    assert sorted(np.round(centres).tolist()) == [[0, 0], [0, 5], [5, 0]]
    again, _ = kmeans(blobs, 3, np.random.default_rng(1))
    assert np.array_equal(centres, again)


def test_clusters_are_named_by_majority():
    features = np.array([[0.0], [0.1], [0.2], [10.0], [10.1], [10.2]])
    labels = [Place.ROOM, Place.ROOM, Place.DOOR, Place.CORRIDOR, Place.CORRIDOR, Place.CORRIDOR]
    clf = fit_place_classifier(features, labels, 2, np.random.default_rng(0))
    assert sorted(p.value for p in clf.places) == ["in-corridor", "in-room"]
    assert clf.classify_features(np.array([0.05])) == Place.ROOM
    assert clf.classify_features(np.array([9.0])) == Place.CORRIDOR
    sizes = sorted(clf.info["clusters"], key=len)
    assert {"in-room": 2, "in-door": 1} in sizes


def test_model_round_trip(tmp_path):
    clf = default_classifier()
    path = tmp_path / "model.json"
    clf.save(path)
    loaded = PlaceClassifier.load(path)
    assert loaded.places == clf.places
    np.testing.assert_allclose(loaded.centres, clf.centres, rtol=1e-5)
    probe = np.linspace(0.0, 5.0, len(FEATURE_NAMES))
    assert loaded.classify_features(probe) == clf.classify_features(probe)


def test_default_model_was_trained_on_map1():
    clf = default_classifier()
    assert clf.info["map"] == "map1"
    assert clf.feature_names == FEATURE_NAMES
    assert default_classifier() is clf  # loaded once


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"format": "other"}, "format"),
        ({"version": 99}, "version"),
        ({"features": ["a"]}, "features"),
        ({"scale": [0.0] * len(FEATURE_NAMES)}, "scale"),
        ({"places": ["in-kitchen"]}, "places"),
        ({"centres": [[1.0, 2.0]]}, "centres"),
    ],
)
def test_bad_model_fields_are_named(tmp_path, change, field):
    data = default_classifier().to_dict()
    data.update(change)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(TsrrlcaError, match=field):
        PlaceClassifier.load(path)


def test_unreadable_model(tmp_path):
    with pytest.raises(TsrrlcaError, match="cannot read"):
        PlaceClassifier.load(tmp_path / "missing.json")
    (tmp_path / "junk.json").write_text("{not json")
    with pytest.raises(TsrrlcaError, match="not JSON"):
        PlaceClassifier.load(tmp_path / "junk.json")


CORRIDOR = np.array([[-6.0, -1.0, 6.0, -1.0], [-6.0, 1.0, 6.0, 1.0]])


def test_free_width_between_parallel_walls():
    scan = read_scan(Pose(0.0, 0.3, 0.0), CORRIDOR)
    segments = find_wall_segments(laser_readings(scan))
    assert free_width(segments) == pytest.approx(2.0, abs=0.02)


def test_free_width_closed_by_a_back_sonar():
    # facing one corridor wall 1 m ahead; the other is 1 m behind, seen by the back sonars
    scan = read_scan(Pose(0.0, 0.0, math.pi / 2), CORRIDOR)
    segments = find_wall_segments(laser_readings(scan))
    assert free_width(segments) == WIDTH_OPEN
    # each back sonar's nearest ray is 2.5 deg off the normal, its axis 10 deg off
    expected = 1.0 + math.cos(math.radians(10.0)) / math.cos(math.radians(2.5))
    assert free_width(segments, sonar_readings(scan)) == pytest.approx(expected, abs=0.01)


def test_features_of_empty_and_open_scans():
    readings = laser_readings(read_scan(Pose(0.0, 0.0, 0.0), np.zeros((0, 4))))
    empty = type(readings)(np.zeros(0), np.zeros(0), 8.0)
    assert place_features(empty).tolist() == [0.0] * len(FEATURE_NAMES)
    features = dict(zip(FEATURE_NAMES, place_features(readings).tolist(), strict=True))
    assert features["range_mean"] == 8.0 and features["range_std"] == 0.0
    assert features["max_range_fraction"] == 1.0
    assert features["free_width"] == WIDTH_OPEN
    assert features["longest_wall"] == 0.0
    # the free area of an all-max-range half scan: a half disc of radius 8 m, less the chords
    half_disc = 0.5 * math.pi * 8.0**2
    assert features["free_area"] == pytest.approx(half_disc, rel=1e-3)


def small_building() -> Map:
    """A 2 m corridor (y 0..2) with a 5 x 4 m room north of it, joined by a 0.9 m door."""
    walls = np.array(
        [
            [0.0, 0.0, 10.0, 0.0],
            [10.0, 0.0, 10.0, 6.0],
            [10.0, 6.0, 0.0, 6.0],
            [0.0, 6.0, 0.0, 0.0],
            [0.0, 2.0, 2.0, 2.0],
            [2.9, 2.0, 10.0, 2.0],
            [5.0, 2.0, 5.0, 6.0],
        ]
    )
    door = Door("room_door", np.array([[2.0, 2.0], [2.9, 2.0]]))
    rect = lambda x0, y0, x1, y1: np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])  # noqa: E731
    regions = (
        Region("door", Place.DOOR, rect(2.0, 1.6, 2.9, 2.4)),
        Region("corridor", Place.CORRIDOR, rect(0.0, 0.0, 10.0, 2.0)),
        Region("room", Place.ROOM, rect(0.0, 2.0, 5.0, 6.0)),
        Region("hall", Place.ROOM, rect(5.0, 2.0, 10.0, 6.0)),
    )
    return Map("small", 10.0, 6.0, walls, doors=(door,), regions=regions)


def test_training_is_seeded_and_recorded():
    world = small_building()
    a = train_place_classifier(world, poses=60, seed=5, clusters=4)
    b = train_place_classifier(world, poses=60, seed=5, clusters=4)
    np.testing.assert_array_equal(a.centres, b.centres)
    assert a.places == b.places
    assert a.info["map"] == "small" and a.info["poses"] == 60 and a.info["seed"] == 5
    assert 0.0 <= a.info["training_accuracy"] <= 1.0
    assert sum(sum(c.values()) for c in a.info["clusters"]) == 60
