"""The forest place model (``--place-model forest``): the model file, its evaluation with numpy
against scikit-learn's, the stretched training maps, accuracy pinned on the training and
validation maps, and the hand-labelled real scans. The default place model stays the clusters."""

from __future__ import annotations

import json

import numpy as np
import pytest
from real_scans import EXCERPT, TRUTH, as_labelled
from sklearn.ensemble import RandomForestClassifier

from tsrrlca.cli import main
from tsrrlca.errors import TsrrlcaError
from tsrrlca.perception.config import DEFAULT_CONFIG, PerceptionConfig
from tsrrlca.perception.evaluation import evaluate_map
from tsrrlca.perception.logs import read_carmen_log
from tsrrlca.perception.percept import analyse, place_classifier
from tsrrlca.perception.place import default_classifier
from tsrrlca.perception.place_forest import (
    GEOMETRIC_FEATURES,
    ForestClassifier,
    default_forest,
)
from tsrrlca.perception.training import FOREST_FEATURES, stretched_map
from tsrrlca.sim.mapfile import load_map, resolve_map_path
from tsrrlca.sim.sensors import read_scan
from tsrrlca.vocabulary import Place


def test_the_default_place_model_is_still_the_clusters():
    assert DEFAULT_CONFIG.place_model == "clusters"
    assert place_classifier("clusters") is default_classifier()
    assert place_classifier("forest") is default_forest()
    with pytest.raises(ValueError, match="place_model"):
        place_classifier("other")
    world = load_map(resolve_map_path("map1"))
    scan = read_scan(world.starts[next(iter(world.starts))], world.segments)
    clusters = default_classifier().classify_features(analyse(scan).geometry.place_features())
    assert analyse(scan).percept.place == clusters


def test_committed_forest_was_trained_on_map1():
    forest = default_forest()
    assert forest.info["map"] == "map1"
    assert forest.features == FOREST_FEATURES
    assert set(forest.features) <= set(GEOMETRIC_FEATURES)
    assert set(forest.places) == set(Place)


def test_numpy_trees_agree_with_scikit_learn(tmp_path):
    rng = np.random.default_rng(0)
    x = rng.normal(size=(300, 3))
    y = np.where(x[:, 0] + 0.5 * x[:, 1] > 0, "in-room", "in-corridor")
    y[x[:, 2] > 1.2] = "in-door"
    fitted = RandomForestClassifier(n_estimators=7, min_samples_leaf=3, random_state=0).fit(x, y)
    names = ("log_axis_min", "axis_ratio", "door_evidence")
    forest = ForestClassifier.from_sklearn(fitted, names)
    path = tmp_path / "forest.json"
    forest.save(path)
    loaded = ForestClassifier.load(path)
    probe = rng.normal(size=(200, 3))
    expected = fitted.predict(probe)
    assert [loaded.classify_features(p).value for p in probe] == expected.tolist()
    np.testing.assert_allclose(
        loaded.shares(probe[0]), fitted.predict_proba(probe[:1])[0], atol=1e-3
    )


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"format": "other"}, "format"),
        ({"version": 99}, "version"),
        ({"features": ["no_such_feature"]}, "features"),
        ({"places": ["in-kitchen"]}, "places"),
        ({"left": [5]}, "shapes"),
    ],
)
def test_bad_forest_fields_are_named(tmp_path, change, field):
    data = default_forest().to_dict()
    data.update(change)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(TsrrlcaError, match=field):
        ForestClassifier.load(path)


def test_stretched_map_keeps_its_doors_and_regions():
    world = load_map(resolve_map_path("map1"))
    wide = stretched_map(world, 2.0, 0.8)
    assert (wide.width, wide.height) == pytest.approx((2.0 * world.width, 0.8 * world.height))
    widths = sorted(round(d.width, 3) for d in world.doors)
    assert sorted(round(d.width, 3) for d in wide.doors) == widths
    assert [r.place for r in wide.regions] == [r.place for r in world.regions]


#: Place accuracy of the forest, 200 poses, seed 0: measured 0.885 / 0.805 / 0.840, pinned 0.03
#: lower (docs/perception.md has the 500-pose figures). Map 1 is the training map (these poses
#: are not its training poses). The goal, 0.93, is not reached.
FOREST_FLOORS = {"map1": 0.855, "val1": 0.775, "val2": 0.81}


@pytest.mark.parametrize("name", sorted(FOREST_FLOORS))
def test_forest_accuracy_on_the_bundled_and_validation_maps(name):
    world = load_map(resolve_map_path(name))
    config = PerceptionConfig(place_model="forest")
    result = evaluate_map(world, poses=200, seed=0, config=config, door_source="perception")
    assert result.place_accuracy >= FOREST_FLOORS[name]


@pytest.mark.parametrize("index", sorted(TRUTH))
def test_forest_on_the_real_scans(index):
    if index == 4:
        pytest.xfail("Freiburg's 9 m hall: the forest calls it an intersection (a known miss)")
    scan = read_carmen_log(EXCERPT)[index].scan
    assert as_labelled(
        analyse(scan, config=PerceptionConfig(place_model="forest")).percept.place, index
    )


def test_eval_perception_with_the_forest(capsys):
    args = ["eval-perception", "--log", str(EXCERPT), "--place-model", "forest", "--json"]
    assert main(args) == 0
    counts = json.loads(capsys.readouterr().out)["places"]
    assert sum(counts.values()) == 5
