"""Perception against the maps' ground truth, pinned: the committed (default) place model's
accuracy and the landmarks' precision and recall on small fixed samples of ``eval-perception``
poses. A change that loses more than about 0.02 of any of them fails here.

The place is drawn as ``eval-perception --poses N --seed 0`` draws it (the poses first, then one
noisy scan per pose from the same generator), so the figures are that command's. Measured on
the revision that added this test; docs/perception.md has the 500-pose figures.
"""

from __future__ import annotations

import numpy as np
import pytest

from tsrrlca.perception import perceive
from tsrrlca.perception.evaluation import evaluate_map
from tsrrlca.perception.sampling import random_free_poses
from tsrrlca.sim.mapfile import load_map, resolve_map_path
from tsrrlca.sim.sensors import read_scan
from tsrrlca.vocabulary import Place

POSES = 150

#: (frames right of 150, in-door frames right, in-door frames) measured with the committed
#: clusters: Map 1 is the training map (not these poses), val1 and val2 are buildings it has
#: never seen, Maps 2 and 3 the paper's test maps.
PLACE_MEASURED = {
    "map1": (128, 8, 12),
    "map2": (124, 2, 3),
    "map3": (121, 7, 11),
    "val1": (119, 3, 6),
    "val2": (117, 8, 11),
}


def default_places(name: str, poses: int) -> list[tuple[Place, Place | None]]:
    """``(classified, labelled)`` place of each ``eval-perception`` pose of map ``name``."""
    world = load_map(resolve_map_path(name))
    rng = np.random.default_rng(0)
    return [
        (perceive(read_scan(p, world.segments, rng=rng)).place, world.place_at(p.x, p.y))
        for p in random_free_poses(world, poses, rng)
    ]


@pytest.mark.parametrize("name", sorted(PLACE_MEASURED))
def test_default_place_accuracy_holds(name):
    pairs = default_places(name, POSES)
    right = sum(got == want for got, want in pairs)
    doors = [got for got, want in pairs if want == Place.DOOR]
    measured, door_right, door_count = PLACE_MEASURED[name]
    assert len(doors) == door_count  # the same poses as when measured
    assert right / POSES >= measured / POSES - 0.02
    assert sum(got == Place.DOOR for got in doors) >= door_right - 1


#: eval-perception --poses 40 --seed 0 --doors perception: (correct, detected, found, visible)
#: of doors, corners and walls.
LANDMARKS_MEASURED = {
    "map1": {"doors": (29, 29, 27, 27), "corners": (79, 79, 62, 69), "walls": (248, 248, 182, 198)},
    "map3": {"doors": (31, 31, 29, 32), "corners": (79, 79, 53, 62), "walls": (233, 235, 162, 177)},
}


@pytest.mark.parametrize("name", sorted(LANDMARKS_MEASURED))
def test_landmark_precision_and_recall_hold(name):
    result = evaluate_map(
        load_map(resolve_map_path(name)), poses=40, seed=0, door_source="perception"
    )
    for kind, (correct, detected, found, visible) in LANDMARKS_MEASURED[name].items():
        tally = getattr(result, kind)
        assert tally.visible == visible  # the same poses as when measured
        assert tally.precision >= correct / detected - 0.02, kind
        assert tally.recall >= found / visible - 0.02, kind
