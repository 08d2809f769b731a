"""The vectorized detectors give what the per-candidate reference gives, to the last bit.

``tsrrlca.perception.reference`` keeps the detectors as they were written before the wall fit,
the discontinuity test, the corner search and the door check were vectorized. Here a sample of
``eval-perception``-style poses of every bundled map is compared; ``benchmarks/bench_perception.py
--check`` compares all 500 poses of each map (2,500 frames: every wall, corner, door, place
feature and place identical; wall bearings within 2e-13 deg, see docs/benchmarks.md).
"""

from __future__ import annotations

import numpy as np
import pytest

from tsrrlca.perception.percept import frame_geometry
from tsrrlca.perception.place import default_classifier
from tsrrlca.perception.reference import reference_geometry, reference_wall_landmark
from tsrrlca.perception.sampling import random_free_poses
from tsrrlca.sim.mapfile import load_map, resolve_map_path
from tsrrlca.sim.sensors import LaserConfig, read_scan
from tsrrlca.vocabulary import LandmarkKind

MAPS = ("map1", "map2", "map3", "maps/validation/val1.yaml", "maps/validation/val2.yaml")


def assert_same(scan) -> None:
    new, old = frame_geometry(scan), reference_geometry(scan)
    assert len(new.segments) == len(old.segments)
    for a, b in zip(new.segments, old.segments, strict=True):
        assert np.array_equal(a.indices, b.indices)
        assert a.start.tolist() == b.start.tolist() and a.end.tolist() == b.end.tolist()
    assert new.discontinuities == old.discontinuities
    assert [p.tolist() for p in new.corner_points] == [p.tolist() for p in old.corner_points]
    assert new.doors == old.doors
    walls = [m for m in new.landmarks if m.kind == LandmarkKind.WALL]
    expected = sorted((reference_wall_landmark(s) for s in old.segments), key=lambda m: m.angle_deg)
    for a, b in zip(walls, expected, strict=True):
        assert a.distance == pytest.approx(b.distance, abs=1e-12)
        assert a.angle_deg == pytest.approx(b.angle_deg, abs=1e-9)
        assert a.attribute == b.attribute
    features = new.place_features()
    assert features.tolist() == old.place_features().tolist()
    classifier = default_classifier()
    assert classifier.classify_features(features) == classifier.classify_features(
        old.place_features()
    )


@pytest.mark.parametrize("name", MAPS)
def test_same_landmarks_and_place_as_the_reference(name):
    world = load_map(resolve_map_path(name))
    rng = np.random.default_rng(0)
    for pose in random_free_poses(world, 25, rng):
        assert_same(read_scan(pose, world.segments, rng=rng))


@pytest.mark.parametrize("beams", [180, 181, 360, 361])
def test_same_for_any_beam_count(beams):
    world = load_map(resolve_map_path("map2"))
    rng = np.random.default_rng(beams)
    laser = LaserConfig(beams=beams)
    for pose in random_free_poses(world, 8, rng):
        assert_same(read_scan(pose, world.segments, laser=laser, rng=rng))


def test_same_noise_free_along_exactly_parallel_walls():
    """Noise-free walls parallel to the robot's axes: a line fit summed in another order gives
    directions 1e-16 off the axis, which flips the building's axis; the walls kept are fitted on
    their own points, as the reference fits them."""
    corridor = np.array([[-6.0, -1.0, 6.0, -1.0], [-6.0, 1.0, 6.0, 1.0]])
    from tsrrlca.sim.geometry import Pose

    for x in (0.0, 0.3, -0.2):
        assert_same(read_scan(Pose(0.0, x, 0.0), corridor))
