"""The map file reader: a small valid document loads, and each kind of broken file is refused
with a message naming the file, the element and the problem."""

from __future__ import annotations

import copy
import math
import re
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import yaml

from tsrrlca import PROJECT_ROOT
from tsrrlca.cli import main
from tsrrlca.errors import MapError
from tsrrlca.sim.mapfile import (
    bundled_maps,
    load_map,
    parse_map,
    resolve_map_path,
    validation_maps,
)
from tsrrlca.vocabulary import Place

VALID_TEXT = """\
format: tsrrlca-map/1
name: tiny
size: [6.0, 4.0]
walls:
  - [[0.0, 0.0], [6.0, 0.0], [6.0, 4.0], [0.0, 4.0], [0.0, 0.0]]
  - [3.0, 0.0, 3.0, 1.5]
  - [3.0, 2.4, 3.0, 4.0]
doors:
  - {name: middle_door, jambs: [[3.0, 1.5], [3.0, 2.4]]}
obstacles:
  - {name: table, rect: [0.8, 0.8, 1.6, 1.6]}
regions:
  - {name: west_room, label: room, rect: [0.0, 0.0, 3.0, 4.0]}
  - {name: east_room, label: room, rect: [3.0, 0.0, 6.0, 4.0]}
goals:
  east: [4.5, 2.0]
starts:
  west: [1.5, 3.0, -90.0]
"""
VALID = yaml.safe_load(VALID_TEXT)


def _write(tmp_path: Path, document: dict | str) -> Path:
    path = tmp_path / "broken.yaml"
    text = document if isinstance(document, str) else yaml.safe_dump(document, sort_keys=False)
    path.write_text(text, encoding="utf-8")
    return path


def _error(tmp_path: Path, edit: Callable[[dict], None]) -> str:
    document = copy.deepcopy(VALID)
    edit(document)
    path = _write(tmp_path, document)
    with pytest.raises(MapError) as caught:
        load_map(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: "), message
    return message


# --- the valid document ----------------------------------------------------------------------


def test_valid_document_loads_with_its_parts(tmp_path: Path) -> None:
    world = load_map(_write(tmp_path, VALID_TEXT))
    assert (world.name, world.width, world.height) == ("tiny", 6.0, 4.0)
    assert world.walls.shape == (4 + 2, 4)  # the outer polyline gives four segments
    assert [d.name for d in world.doors] == ["middle_door"]
    assert world.doors[0].width == pytest.approx(0.9)
    assert world.starts["west"].theta == pytest.approx(-math.pi / 2)  # degrees in the file
    assert world.goals == {"east": (4.5, 2.0)}
    # The door's in-door region: 0.9 m across, 0.4 m into both rooms, cut out of them.
    door_region = world.region_named("middle_door")
    assert door_region.place == Place.DOOR
    assert world.place_at(3.0, 2.0) == Place.DOOR
    assert world.place_at(3.35, 2.0) == Place.DOOR
    assert world.place_at(3.45, 2.0) == Place.ROOM
    assert world.region_at(2.65, 2.0).name == "middle_door"
    assert world.region_at(2.55, 2.0).name == "west_room"
    assert world.region_at(3.0, 1.0).name in ("west_room", "east_room")  # on the shared wall
    areas = sum(_area(r.polygon) for r in world.regions)
    assert areas == pytest.approx(24.0)


def _area(polygon: np.ndarray) -> float:
    x, y = polygon[:, 0], polygon[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def test_a_region_labelled_door_replaces_the_doors_rectangle(tmp_path: Path) -> None:
    document = copy.deepcopy(VALID)
    document["regions"] = [
        {
            "name": "west_room",
            "label": "room",
            "polygon": [[0, 0], [3, 0], [3, 1.5], [2.7, 1.5], [2.7, 2.4], [3, 2.4], [3, 4], [0, 4]],
        },
        {
            "name": "east_room",
            "label": "room",
            "polygon": [[3, 0], [6, 0], [6, 4], [3, 4], [3, 2.4], [3.3, 2.4], [3.3, 1.5], [3, 1.5]],
        },
        {"name": "doorway", "label": "door", "rect": [2.7, 1.5, 3.3, 2.4]},
    ]
    world = load_map(_write(tmp_path, document))
    assert [r.name for r in world.regions_of(Place.DOOR)] == ["doorway"]
    assert world.region_at(3.25, 2.0).name == "doorway"
    assert world.region_at(3.35, 2.0).name == "east_room"  # the default reach would say door

    document["regions"][2]["rect"] = [1.0, 2.5, 2.0, 3.5]  # a door region away from any door
    with pytest.raises(MapError, match=r"regions\['doorway'\]: a region labelled door must hold"):
        load_map(_write(tmp_path, document))


def test_parse_map_names_the_source() -> None:
    with pytest.raises(MapError, match=r"^my-source: format:"):
        parse_map(VALID_TEXT.replace("tsrrlca-map/1", "tsrrlca-map/9"), source="my-source")


def test_missing_file_is_a_map_error(tmp_path: Path) -> None:
    with pytest.raises(MapError, match="cannot read the map file"):
        load_map(tmp_path / "nowhere.yaml")
    with pytest.raises(MapError, match="not a bundled map"):
        resolve_map_path("no-such-map")


def test_bundled_and_validation_maps_resolve_by_name() -> None:
    maps = PROJECT_ROOT / "maps"
    assert resolve_map_path("map1") == maps / "map1.yaml"
    assert resolve_map_path("val1") == maps / "validation" / "val1.yaml"
    assert resolve_map_path("val2") == maps / "validation" / "val2.yaml"
    assert {"val1", "val2"} <= set(validation_maps())
    assert not set(validation_maps()) & set(bundled_maps())  # the demo drives only bundled maps
    with pytest.raises(MapError, match=r"not a bundled map \(.*map3.*val1, val2"):
        resolve_map_path("val9")


@pytest.mark.parametrize("name", ["map1", "map2", "map3", "val1", "val2"])
def test_every_shipped_map_passes_check_map(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check-map", name]) == 0
    (line,) = capsys.readouterr().out.strip().splitlines()
    assert f": {name} " in line
    world = load_map(resolve_map_path(name))
    assert {r.place for r in world.regions} >= {Place.ROOM, Place.CORRIDOR, Place.DOOR}


# --- broken documents, one kind each ---------------------------------------------------------


def test_yaml_syntax_error_gives_the_line(tmp_path: Path) -> None:
    path = _write(tmp_path, VALID_TEXT.replace("size: [6.0, 4.0]", "size: [6.0, 4.0"))
    with pytest.raises(MapError) as caught:
        load_map(path)
    assert re.match(rf"^{re.escape(str(path))}: YAML syntax error at line \d+", str(caught.value))


def test_duplicate_yaml_key_is_refused(tmp_path: Path) -> None:
    text = VALID_TEXT.replace("  east: [4.5, 2.0]\n", "  east: [4.5, 2.0]\n  east: [5.0, 2.0]\n")
    path = _write(tmp_path, text)
    with pytest.raises(MapError) as caught:
        load_map(path)
    assert f"{path}: line " in str(caught.value)
    assert "duplicate key 'east'" in str(caught.value)


def _set(key: str, value: object) -> Callable[[dict], None]:
    return lambda d: d.__setitem__(key, value)


def _set_in(key: str, index: int | str, field: str | None, value: object) -> Callable[[dict], None]:
    def edit(document: dict) -> None:
        if field is None:
            document[key][index] = value
        else:
            document[key][index][field] = value

    return edit


BROKEN: dict[str, tuple[Callable[[dict], None], list[str]]] = {
    "missing format": (lambda d: d.pop("format"), ["format: missing"]),
    "wrong format version": (_set("format", "tsrrlca-map/2"), ["format:", "tsrrlca-map/1"]),
    "unknown top-level key": (_set("colour", "red"), ["unknown key 'colour'"]),
    "size not numbers": (_set("size", "big"), ["size:", "[width, height]"]),
    "wall of the wrong type": (_set_in("walls", 1, None, "a wall"), ["walls[1]:", "segment"]),
    "wall coordinate a string": (
        _set_in("walls", 1, None, [3.0, "0", 3.0, 1.5]),
        ["walls[1][1]:", "expected a number"],
    ),
    "non-finite goal": (_set_in("goals", "east", None, [math.nan, 2.0]), ["goals['east'][0]:"]),
    "infinite size": (_set("size", [math.inf, 4.0]), ["size[0]:", "finite"]),
    "size mismatch": (_set("size", [7.0, 4.0]), ["size:", "does not match the walls"]),
    "goal outside the box": (
        _set_in("goals", "east", None, [6.5, 2.0]),
        ["goals['east']:", "outside the map's 6 x 4 m box"],
    ),
    "wall outside the box": (
        _set_in("walls", 1, None, [3.0, -1.0, 3.0, 1.5]),
        ["walls[1]:", "(3.00, -1.00)", "outside"],
    ),
    "outer boundary not closed": (
        _set_in("walls", 0, None, [[0.0, 0.0], [6.0, 0.0], [6.0, 4.0], [0.0, 4.0]]),
        ["walls:", "not closed", "(0.00, 4.00)", "(0.00, 0.00)"],
    ),
    "regions overlapping": (
        _set_in("regions", 1, "rect", [2.5, 0.0, 6.0, 4.0]),
        ["regions['west_room']:", "overlaps regions['east_room']"],
    ),
    "free space not covered": (
        _set_in("regions", 1, "rect", [3.0, 0.0, 6.0, 3.5]),
        ["regions:", "lies in no region", "3.75)"],
    ),
    "unknown region label": (
        _set_in("regions", 1, "label", "hallway"),
        ["regions['east_room'].label:", "unknown label 'hallway'"],
    ),
    "region crossing a wall": (
        lambda d: d["walls"].append([1.0, 3.0, 2.0, 3.0]),
        ["regions['west_room']:", "walls[3] runs through it"],
    ),
    "door not on a wall line": (
        _set_in("doors", 0, "jambs", [[2.0, 1.5], [2.0, 2.4]]),
        ["doors['middle_door']:", "jamb (2.00, 1.50) is not on a wall"],
    ),
    "door too wide": (
        lambda d: (
            d["walls"].__setitem__(1, [3.0, 0.0, 3.0, 1.1]),
            d["doors"][0].__setitem__("jambs", [[3.0, 1.1], [3.0, 2.4]]),
        ),
        ["doors['middle_door']:", "width 1.300 m", "0.7..1.2 m"],
    ),
    "door too narrow": (
        lambda d: (
            d["walls"].__setitem__(1, [3.0, 0.0, 3.0, 1.9]),
            d["doors"][0].__setitem__("jambs", [[3.0, 1.9], [3.0, 2.4]]),
        ),
        ["doors['middle_door']:", "width 0.500 m"],
    ),
    "door not a gap": (
        lambda d: d["walls"].append([3.0, 1.0, 3.0, 2.0]),
        ["doors['middle_door']:", "not a gap: walls[3] crosses the opening"],
    ),
    "goal inside an obstacle": (
        _set_in("goals", "east", None, [1.2, 1.2]),
        ["goals['east']:", "inside obstacles['table']"],
    ),
    "goal too close to a wall": (
        _set_in("goals", "east", None, [5.9, 2.0]),
        ["goals['east']:", "0.100 m from walls[0]", "0.25 m"],
    ),
    "start too close to an obstacle": (
        _set_in("starts", "west", None, [1.2, 1.75, 0.0]),
        ["starts['west']:", "0.150 m from obstacles['table']"],
    ),
    "start not three numbers": (
        _set_in("starts", "west", None, [1.5, 3.0]),
        ["starts['west']:", "[x, y, theta]", "degrees"],
    ),
    "duplicate obstacle name": (
        lambda d: d["obstacles"].append({"name": "table", "rect": [4.0, 3.0, 4.5, 3.5]}),
        ["obstacles['table']:", "duplicate name"],
    ),
    "door named like a region": (
        _set_in("doors", 0, "name", "west_room"),
        ["doors['west_room']:", "duplicate name", "regions['west_room']"],
    ),
    "region unreachable": (
        lambda d: d["obstacles"].append({"name": "crate", "rect": [3.1, 0.0, 3.5, 4.0]}),
        ["regions['east_room']:", "cannot be reached from", "radius 0.25 m"],
    ),
    "obstacle polygon self-crossing": (
        lambda d: d["obstacles"].append(
            {"name": "bow", "polygon": [[4.0, 3.0], [5.0, 3.5], [5.0, 3.0], [4.0, 3.5]]}
        ),
        ["obstacles['bow'].polygon:", "simple polygon"],
    ),
    "region with both rect and polygon": (
        _set_in("regions", 0, "polygon", [[0, 0], [3, 0], [3, 4]]),
        ["regions['west_room']:", "exactly one of 'rect' or 'polygon'"],
    ),
    "bad name": (_set_in("obstacles", 0, "name", "my table"), ["obstacles[0].name:"]),
}


@pytest.mark.parametrize("kind", list(BROKEN))
def test_broken_map_is_refused_naming_the_element(tmp_path: Path, kind: str) -> None:
    edit, fragments = BROKEN[kind]
    message = _error(tmp_path, edit)
    for fragment in fragments:
        assert fragment in message, f"{kind}: {fragment!r} not in {message!r}"


# --- the command line ------------------------------------------------------------------------


def test_check_map_exit_codes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    good = _write(tmp_path, VALID_TEXT)
    assert main(["check-map", str(good)]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1
    assert out[0].startswith(f"{good}: tiny 6.0 x 4.0 m: 2 rooms, 0 corridors")

    bad = tmp_path / "bad.yaml"
    bad.write_text(VALID_TEXT.replace("label: room, rect: [3.0", "label: hall, rect: [3.0"))
    assert main(["check-map", str(bad)]) == 1
    err = capsys.readouterr().err
    assert f"{bad}: regions['east_room'].label: unknown label 'hall'" in err


def test_check_map_runs_as_a_program(tmp_path: Path) -> None:
    result = subprocess.run(
        [sys.executable, "-m", "tsrrlca.cli", "check-map", "map3"],
        capture_output=True,
        text=True,
        cwd=PROJECT_ROOT,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    assert "map3 8.0 x 8.0 m" in result.stdout
    missing = subprocess.run(
        [sys.executable, "-m", "tsrrlca.cli", "check-map", str(tmp_path / "none.yaml")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert missing.returncode == 1
    assert "no such map file" in missing.stderr


# --- the documented example ------------------------------------------------------------------


def test_the_example_in_docs_loads() -> None:
    text = (PROJECT_ROOT / "docs" / "maps.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```yaml\n(.*?)```", text, flags=re.DOTALL)
    examples = [b for b in blocks if b.startswith("format: tsrrlca-map/1")]
    assert examples, "docs/maps.md holds no complete example"
    world = parse_map(examples[0], source="docs/maps.md example")
    assert {r.place for r in world.regions} >= {Place.ROOM, Place.CORRIDOR, Place.DOOR}
