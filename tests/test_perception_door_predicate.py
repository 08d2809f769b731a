"""The door predicate (``place.between_jambs``) on hand-made frames, and place models written
atomically."""

from __future__ import annotations

import numpy as np

from tsrrlca.perception.percept import analyse
from tsrrlca.perception.place import between_jambs
from tsrrlca.perception.place_forest import ForestClassifier, default_forest
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.sensors import read_scan


def test_a_saved_model_reads_back_and_leaves_no_temporary_file(tmp_path):
    model = default_forest()
    copy = tmp_path / "copy.json"
    model.save(copy)
    assert [p.name for p in tmp_path.iterdir()] == ["copy.json"]
    x = np.zeros(len(model.features), dtype=np.float32)
    assert np.array_equal(ForestClassifier.load(copy).shares(x), model.shares(x))


def test_the_door_predicate_holds_between_jambs_only():
    """A 0.9 m door in a wall 1 m ahead: standing in the gap (the jamb line 0.1 m ahead) the
    robot is between the jambs; 1 m back from the wall it is not."""
    from tsrrlca.sim.mapfile import parse_map

    world = parse_map(
        """
format: tsrrlca-map/1
name: one-door
size: [6.0, 6.0]
walls:
  - [[0.0, 0.0], [6.0, 0.0], [6.0, 6.0], [0.0, 6.0], [0.0, 0.0]]
  - [0.0, 3.0, 2.55, 3.0]
  - [3.45, 3.0, 6.0, 3.0]
doors:
  - {name: door, jambs: [[2.55, 3.0], [3.45, 3.0]]}
regions:
  - {name: south, label: room, rect: [0.0, 0.0, 6.0, 3.0]}
  - {name: north, label: room, rect: [0.0, 3.0, 6.0, 6.0]}
"""
    )
    for y, inside in ((2.9, True), (2.0, False)):
        g = analyse(read_scan(Pose(3.0, y, np.pi / 2), world.segments)).geometry
        assert between_jambs(g.segments, g.doors, g.discontinuities) is inside, y
