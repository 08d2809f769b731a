"""The ``buildings`` place model (``--place-model buildings``): what it was trained on, the door
predicate it carries, accuracy pinned on the training and validation maps, and the
hand-labelled real scans. The default place model stays the clusters."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from real_scans import EXCERPT, TRUTH, as_labelled

from tsrrlca.errors import TsrrlcaError
from tsrrlca.perception.config import PerceptionConfig
from tsrrlca.perception.evaluation import evaluate_map
from tsrrlca.perception.logs import read_carmen_log
from tsrrlca.perception.percept import analyse, place_classifier
from tsrrlca.perception.place import between_jambs
from tsrrlca.perception.place_forest import (
    GEOMETRIC_FEATURES,
    ForestClassifier,
    default_buildings,
)
from tsrrlca.perception.training import BUILDINGS_FEATURES
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.mapfile import load_map, resolve_map_path
from tsrrlca.sim.sensors import read_scan
from tsrrlca.vocabulary import Place

BUILDINGS = PerceptionConfig(place_model="buildings")


def test_committed_buildings_model_was_trained_on_map1_and_floor_plans():
    model = default_buildings()
    assert place_classifier("buildings") is model
    assert model.info["map"] == "map1"
    assert model.info["floor_plans"] == model.info["wide_corridor_plans"] == 40
    assert model.features == BUILDINGS_FEATURES
    assert set(model.features) <= set(GEOMETRIC_FEATURES)
    assert set(model.places) == set(Place)
    assert model.door_predicate


def test_the_door_predicate_decides_in_door():
    """A robot standing in Map 1's doorway (between the jambs of a door it sees) is in-door,
    whatever the forest would say."""
    world = load_map(resolve_map_path("map1"))
    door = world.doors[0]
    (ax, ay), (bx, by) = door.jambs
    cx, cy = (ax + bx) / 2.0, (ay + by) / 2.0
    normal = math.atan2(bx - ax, -(by - ay))  # square to the door line
    found = 0
    for heading in (normal, normal + math.pi):
        for shift in (-0.1, 0.1):
            pose = Pose(cx + shift * math.cos(normal), cy + shift * math.sin(normal), heading)
            g = analyse(read_scan(pose, world.segments), config=BUILDINGS).geometry
            if between_jambs(g.segments, g.doors, g.discontinuities):
                found += 1
                assert default_buildings().classify_geometry(g) == Place.DOOR
    assert found >= 1


def test_the_door_predicate_is_read_and_checked(tmp_path):
    data = default_buildings().to_dict()
    assert data["door_predicate"] is True
    data["door_predicate"] = "yes"
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(TsrrlcaError, match="door_predicate"):
        ForestClassifier.load(path)


#: Place accuracy of the buildings model, 200 poses, seed 0 (doors of perception's finder):
#: measured 0.87 / 0.88 / 0.86, pinned 0.03 lower (docs/perception.md has the 500-pose
#: figures). Map 1 is the training map (these poses are not its training poses). The goal,
#: 0.93, is not reached.
BUILDINGS_FLOORS = {"map1": 0.84, "val1": 0.85, "val2": 0.83}


@pytest.mark.parametrize("name", sorted(BUILDINGS_FLOORS))
def test_buildings_accuracy_on_the_bundled_and_validation_maps(name):
    world = load_map(resolve_map_path(name))
    result = evaluate_map(world, poses=200, seed=0, config=BUILDINGS, door_source="perception")
    assert result.place_accuracy >= BUILDINGS_FLOORS[name]


@pytest.mark.parametrize("index", sorted(TRUTH))
def test_buildings_on_the_real_scans(index):
    if index == 1:
        pytest.xfail("ACES's central corridor before the rotunda: called a room (a known miss)")
    scan = read_carmen_log(EXCERPT)[index].scan
    assert as_labelled(analyse(scan, config=BUILDINGS).percept.place, index)


def test_buildings_model_has_no_hidden_state():
    """The same frame gives the same place twice and in another order (no frame memory)."""
    world = load_map(resolve_map_path("val1"))
    rng = np.random.default_rng(4)
    scans = [read_scan(Pose(x, 6.0, 0.0), world.segments, rng=rng) for x in (6.0, 9.0, 12.0)]
    first = [analyse(s, config=BUILDINGS).percept.place for s in scans]
    again = [analyse(s, config=BUILDINGS).percept.place for s in reversed(scans)]
    assert first == list(reversed(again))


def test_only_the_wanted_features_give_the_same_values():
    """A model's place computes only the features it needs; they are the values of the full
    set (the width profile is left out for the forest and the buildings models)."""
    from tsrrlca.perception.place_forest import PROFILE_FEATURES, default_forest, geometric_features

    world = load_map(resolve_map_path("val2"))
    rng = np.random.default_rng(5)
    for x, y in ((3.0, 3.0), (10.0, 7.0), (15.0, 2.5)):
        scan = read_scan(Pose(x, y, 0.7), world.segments, rng=rng)
        g = analyse(scan).geometry
        args = (g.laser, g.sonar, g.segments, g.doors, g.discontinuities)
        full = geometric_features(*args)
        assert set(full) == set(GEOMETRIC_FEATURES)
        for model in (default_buildings(), default_forest()):
            some = geometric_features(*args, wanted=model.features)
            assert PROFILE_FEATURES.isdisjoint(some)
            assert {n: some[n] for n in model.features} == {n: full[n] for n in model.features}
