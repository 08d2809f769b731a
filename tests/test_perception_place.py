"""The place classifier: features against hand-worked geometry, k-means, cluster naming, the
model file and its reproduction by ``train-place``."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from tsrrlca.cli import main
from tsrrlca.errors import TsrrlcaError
from tsrrlca.perception import laser_readings
from tsrrlca.perception.percept import frame_geometry
from tsrrlca.perception.place import (
    DEFAULT_MODEL_PATH,
    FEATURE_NAMES,
    MAX_WIDTH,
    MOUTH_FAR,
    PlaceClassifier,
    default_classifier,
    fit_place_classifier,
    kmeans,
    place_features,
    wall_lines,
)
from tsrrlca.perception.readings import LaserReadings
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


def test_train_place_reproduces_the_committed_model(tmp_path, capsys):
    info = default_classifier().info
    out = tmp_path / "model.json"
    args = ["train-place", "--map", info["map"], "--seed", str(info["seed"])]
    args += ["--poses", str(info["poses"]), "--clusters", str(info["k"]), "-o", str(out)]
    assert main(args) == 0
    assert out.read_bytes() == DEFAULT_MODEL_PATH.read_bytes()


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
#: A wall on y = 0 with a 0.9 m door gap at the origin, and walls 3 m either side of it.
DOORWAY = np.array(
    [[-5.0, 0.0, -0.45, 0.0], [0.45, 0.0, 5.0, 0.0], [-5.0, 3.0, 5.0, 3.0], [-5.0, -3.0, 5.0, -3.0]]
)


def features_at(pose: Pose, walls: np.ndarray) -> tuple[dict[str, float], object]:
    """The named features of a noise-free scan at ``pose`` among ``walls`` (m), and the scan."""
    scan = read_scan(pose, np.asarray(walls, dtype=float))
    values = frame_geometry(scan).place_features()
    return dict(zip(FEATURE_NAMES, values.tolist(), strict=True)), scan


def square_room(half: float) -> np.ndarray:
    """The walls of a square room of side ``2 * half`` (m) centred on the origin."""
    c = np.array([[-half, -half], [half, -half], [half, half], [-half, half]])
    return np.hstack([c, np.roll(c, -1, axis=0)])


def test_corridor_seen_along():
    # 0.7 m from the left wall, 1.3 m from the right one, facing down the corridor
    f, scan = features_at(Pose(0.0, 0.3, 0.0), CORRIDOR)
    assert f["log_walled_width"] == pytest.approx(math.log(2.0), abs=0.01)
    assert f["log_corridor_width"] == pytest.approx(math.log(2.0), abs=0.01)
    assert f["log_axis_width"] == pytest.approx(math.log(2.0), abs=0.01)
    # along: nothing ahead within the 8 m laser range; behind, the nearest back-sonar range
    # within 25 deg of straight back, projected on it
    back = [
        r * math.cos(math.pi - abs(a))
        for a, r in zip(scan.sonar_angles, scan.sonar_ranges, strict=True)
        if math.pi - abs(a) <= math.radians(25.0)
    ]
    assert f["axis_ratio"] == pytest.approx(2.0 / (8.0 + min(back)), rel=0.01)
    assert f["shorter_side"] == MAX_WIDTH  # both walls seen over more than 4 m
    assert f["log_mouth_corner"] == pytest.approx(math.log(MOUTH_FAR))
    assert f["door_evidence"] == 0.0


def test_corridor_width_closed_by_the_back_sonars():
    # facing one corridor wall 1 m ahead; the other is 1 m behind, seen only by the back sonars:
    # each of the -170/170 deg sonars' nearest ray is 2.5 deg off the normal, its axis 10 deg off
    f, _ = features_at(Pose(0.0, 0.0, math.pi / 2), CORRIDOR)
    expected = 1.0 + math.cos(math.radians(10.0)) / math.cos(math.radians(2.5))
    assert f["log_corridor_width"] == pytest.approx(math.log(expected), abs=0.01)
    assert f["log_walled_width"] == pytest.approx(math.log(MAX_WIDTH))  # the laser sees one wall
    assert f["shorter_side"] == 0.0


def test_collinear_walls_make_one_line():
    # a wall 1 m ahead with a 1.2 m gap in it: two walls, one line of their summed length
    walls = np.array([[-3.0, 1.0, -0.6, 1.0], [0.6, 1.0, 3.0, 1.0]])
    segments = find_wall_segments(laser_readings(read_scan(Pose(0.0, 0.0, math.pi / 2), walls)))
    lines = wall_lines(segments)
    assert len(segments) == 2 and len(lines) == 1
    assert lines[0].length == pytest.approx(sum(s.length for s in segments))
    assert abs(lines[0].offset) == pytest.approx(1.0, abs=0.01)


@pytest.mark.parametrize(
    ("y", "evidence"),
    [(-0.2, 1.0), (-0.6, 0.5), (-1.5, 0.0)],  # 0.2, 0.6 and 1.5 m before the door line
)
def test_door_evidence_falls_with_the_distance_to_the_door_line(y, evidence):
    f, _ = features_at(Pose(0.0, y, math.pi / 2), DOORWAY)
    assert f["door_evidence"] == pytest.approx(evidence, abs=0.05)


def test_door_evidence_beside_one_jamb():
    # the left jamb is out of sight; the robot stands 0.3 m from the wall's line, its foot on the
    # line 0.45 m past the right jamb, where the laser sees the wall end against the far wall
    walls = np.array([[0.45, 0.0, 5.0, 0.0], [-5.0, 3.0, 5.0, 3.0]])
    f, _ = features_at(Pose(0.0, -0.3, math.radians(30.0)), walls)
    assert f["door_evidence"] == 1.0


def test_mouth_corner_is_convex_only():
    # two 3 m walls meeting at (1, 1), the robot outside their angle: a corridor mouth's corner
    mouth = np.array([[1.0, 1.0, 1.0, 4.0], [1.0, 1.0, 4.0, 1.0]])
    f, _ = features_at(Pose(0.0, 0.0, math.pi / 4), mouth)
    assert f["log_mouth_corner"] == pytest.approx(math.log(math.sqrt(2.0)), abs=0.01)
    # facing a corner of a room from inside it: concave, no mouth corner
    f, _ = features_at(Pose(0.0, 0.0, math.pi / 4), square_room(2.0))
    assert f["log_mouth_corner"] == pytest.approx(math.log(MOUTH_FAR))


def test_room_wider_than_the_clip_reads_as_the_clip():
    small, _ = features_at(Pose(0.0, 0.0, 0.3), square_room(1.5))
    hall, _ = features_at(Pose(0.0, 0.0, 0.3), square_room(5.0))
    assert small["log_axis_width"] == pytest.approx(math.log(3.0), abs=0.02)
    assert hall["log_axis_width"] == pytest.approx(math.log(MAX_WIDTH))
    assert small["axis_ratio"] == pytest.approx(1.0, abs=0.02)
    assert hall["axis_ratio"] == pytest.approx(1.0, abs=0.02)


def test_features_of_an_empty_frame():
    # no laser reading, no sonar: nothing bounds the robot
    empty = LaserReadings(np.zeros(0), np.zeros(0), 8.0)
    expected = [math.log(MAX_WIDTH), 1.0, math.log(MAX_WIDTH), math.log(MAX_WIDTH), 0.0]
    expected += [math.log(MOUTH_FAR), 0.0]
    assert place_features(empty).tolist() == pytest.approx(expected)


@pytest.mark.parametrize(
    ("pose", "walls", "place"),
    [
        (Pose(0.0, 0.3, 0.0), CORRIDOR, Place.CORRIDOR),
        (Pose(0.0, -0.2, math.pi / 2), DOORWAY, Place.DOOR),
        (Pose(-0.5, 0.4, 0.5), square_room(2.0), Place.ROOM),
    ],
)
def test_committed_model_on_plain_scenes(pose, walls, place):
    scan = read_scan(pose, np.asarray(walls, dtype=float))
    assert default_classifier().classify_features(frame_geometry(scan).place_features()) == place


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
