"""Reading and checking map files (format ``tsrrlca-map/1``, described in ``docs/maps.md``).

:func:`load_map` turns a YAML file into a checked :class:`~tsrrlca.sim.maps.Map` or raises
:class:`~tsrrlca.errors.MapError` with a message naming the file, the element (``walls[3]``,
``regions['kitchen']``) and the problem. Reading goes in two passes: one small function per
element kind checks types and builds the parts; then the building is checked as a whole
(closed outer walls, doors that are gaps, regions that tile the free space, every region
reachable by the robot, goals and starts where the robot fits).

File units: metres, and **degrees** for start headings. The model holds radians.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import shapely
import yaml
from shapely.geometry import LineString, MultiPolygon, Point, Polygon
from shapely.ops import polygonize, unary_union

from tsrrlca import MAPS_DIR
from tsrrlca.errors import MapError
from tsrrlca.limits import (
    MAX_MAP_AREA,
    MAX_MAP_BYTES,
    MAX_MAP_ELEMENTS,
    MAX_MAP_SEGMENTS,
    MAX_MAP_SIDE,
    MAX_MAP_VERTICES,
    MAX_NESTING,
    clipped,
    nesting_depth,
    shown,
)
from tsrrlca.sim.geometry import Pose, point_segment_distances
from tsrrlca.sim.maps import ROBOT_RADIUS, Door, Map, Obstacle, Region
from tsrrlca.vocabulary import Place

#: The ``format`` line this reader accepts.
FORMAT = "tsrrlca-map/1"
#: Accepted door widths, jamb to jamb (m): wide enough for the robot, narrow enough to be a door.
DOOR_WIDTH_RANGE = (0.7, 1.2)
#: How far (m) a door's in-door region reaches into the spaces on both sides, unless given.
DEFAULT_DOOR_REACH = 0.4
#: Accepted values of a door's ``reach`` (m).
DOOR_REACH_RANGE = (0.1, 1.5)
#: Lengths (m) below this are treated as zero: points closer than this coincide.
LENGTH_TOLERANCE = 1e-6
#: Areas (m^2) below this are treated as zero: overlaps and gaps smaller than this are ignored.
AREA_TOLERANCE = 1e-6

_TOP_LEVEL_REQUIRED = ("format", "name", "size", "walls", "regions")
_TOP_LEVEL_OPTIONAL = ("description", "doors", "obstacles", "goals", "starts")
_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_-]*$")
_LABELS = "room, corridor, intersection, door"


class _ElementError(Exception):
    """A problem with one element; :func:`parse_map` prefixes the file name."""

    def __init__(self, element: str, message: str) -> None:
        super().__init__(f"{element}: {message}" if element else message)


# --------------------------------------------------------------------------------------------
# Entry points


def load_map(path: str | Path) -> Map:
    """Read and check the map file at ``path``.

    Raises:
        MapError: the file cannot be read or describes no valid building; the message names
            the file, the element and the problem.
    """
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_MAP_BYTES + 1)
    except OSError as exc:
        raise MapError(f"{path}: cannot read the map file: {exc.strerror or exc}") from None
    if len(data) > MAX_MAP_BYTES:
        raise MapError(
            f"{path}: the map file is larger than {MAX_MAP_BYTES // 1024} kB, the largest map "
            "this tsrrlca reads (a building is a few kB)"
        )
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise MapError(
            f"{path}: byte {exc.start}: not UTF-8 text; expected a YAML map file"
        ) from None
    return parse_map(text, source=path)


def parse_map(text: str, source: str | Path = "<string>") -> Map:
    """Check a map document given as YAML text; ``source`` names it in error messages."""
    try:
        return build_map(_parse_yaml(text), source=source)
    except _ElementError as problem:
        raise MapError(f"{source}: {problem}") from None


def build_map(document: Any, source: str | Path = "<document>") -> Map:
    """Check an already parsed map document (the mapping a YAML file holds)."""
    try:
        return _build(document, source)
    except _ElementError as problem:
        raise MapError(f"{source}: {problem}") from None


#: The validation buildings (``val1``, ``val2``), for choosing designs without Maps 2 and 3.
VALIDATION_DIR = MAPS_DIR / "validation"


def bundled_maps() -> list[str]:
    """Names of the maps shipped in ``maps/`` (``map1``, ``map2``, ``map3``)."""
    return sorted(p.stem for p in MAPS_DIR.glob("*.yaml"))


def validation_maps() -> list[str]:
    """Names of the validation maps shipped in ``maps/validation/`` (``val1``, ``val2``)."""
    return sorted(p.stem for p in VALIDATION_DIR.glob("*.yaml"))


def resolve_map_path(spec: str | Path) -> Path:
    """A map file path: ``spec`` itself if it exists, else the bundled or validation map of that
    name.

    Raises:
        MapError: neither a file nor a bundled or validation map.
    """
    path = Path(spec)
    if path.exists():
        return path
    for folder in (MAPS_DIR, VALIDATION_DIR):
        bundled = folder / f"{spec}.yaml"
        if bundled.exists():
            return bundled
    names = ", ".join(bundled_maps() + validation_maps())
    raise MapError(f"{spec}: no such map file, and not a bundled map ({names})")


def bundled_map(name: str) -> Map:
    """Load one of the bundled maps by name, e.g. ``bundled_map("map1")``; the validation maps
    load the same way (``bundled_map("val1")``)."""
    return load_map(resolve_map_path(name))


def summary(world: Map) -> str:
    """One line describing a map: size and element counts."""
    counts = {place: len(world.regions_of(place)) for place in Place}
    widths = [d.width for d in world.doors]
    door_text = _count(len(widths), "door")
    if widths:
        door_text += f" ({min(widths):.2f}-{max(widths):.2f} m)"
    parts = [
        _count(counts[Place.ROOM], "room"),
        _count(counts[Place.CORRIDOR], "corridor"),
        _count(counts[Place.INTERSECTION], "intersection"),
        door_text,
        _count(len(world.walls), "wall segment"),
        _count(len(world.obstacles), "obstacle"),
        _count(len(world.goals), "goal"),
        _count(len(world.starts), "start"),
    ]
    return f"{world.name} {world.width:.1f} x {world.height:.1f} m: " + ", ".join(parts)


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"


# --------------------------------------------------------------------------------------------
# YAML


class _StrictLoader(yaml.SafeLoader):
    """A safe YAML loader that refuses duplicate keys instead of keeping the last one, and reads
    ``3.0e8`` and ``1e-3`` as numbers (YAML 1.1 asks for a dot and a signed exponent; YAML 1.2,
    and every user, do not)."""


_MERGE_TAG = "tag:yaml.org,2002:merge"


def _construct_mapping(loader: _StrictLoader, node: yaml.MappingNode, deep: bool = False) -> dict:
    seen: dict[Any, int] = {}
    for key_node, _ in node.value:
        if key_node.tag == _MERGE_TAG:  # '<<: *base' merges a mapping (flattened below)
            continue
        key = loader.construct_object(key_node, deep=True)
        line = key_node.start_mark.line + 1
        try:
            first = seen.get(key)
        except TypeError:
            raise _ElementError(
                f"line {line}", f"a key must be text or a number, got {shown(key)}"
            ) from None
        if first is not None:
            raise _ElementError(
                f"line {line}",
                f"duplicate key {shown(key)} (first at line {first}); names must be unique",
            )
        seen[key] = line
    loader.flatten_mapping(node)
    return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)
_StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def _parse_yaml(text: str) -> Any:
    try:
        document = yaml.load(text, Loader=_StrictLoader)  # a SafeLoader subclass
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "unknown place"
        problem = clipped(exc.problem or str(exc), 200)
        raise _ElementError("", f"YAML syntax error at {where}: {problem}") from None
    except yaml.YAMLError as exc:
        raise _ElementError("", f"YAML syntax error: {clipped(str(exc), 200)}") from None
    except RecursionError:
        raise _ElementError(
            "", f"YAML nested too deeply; expected at most {MAX_NESTING} levels"
        ) from None
    if nesting_depth(document) > MAX_NESTING:
        raise _ElementError("", f"YAML nested too deeply; expected at most {MAX_NESTING} levels")
    return document


# --------------------------------------------------------------------------------------------
# Values


def _number(value: Any, element: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _ElementError(element, f"expected a number, got {shown(value)}")
    if isinstance(value, int) and abs(value) > 10**15:
        raise _ElementError(element, f"expected a number of metres or degrees, got {shown(value)}")
    if not math.isfinite(value):
        raise _ElementError(element, f"expected a finite number, got {shown(value)}")
    return float(value)


def _numbers(value: Any, count: int, element: str, what: str) -> list[float]:
    if not isinstance(value, list) or len(value) != count:
        raise _ElementError(element, f"expected {what}, got {shown(value)}")
    return [_number(v, f"{element}[{i}]") for i, v in enumerate(value)]


def _point(value: Any, element: str) -> np.ndarray:
    return np.array(_numbers(value, 2, element, "a point [x, y] in metres"))


def _points(value: Any, element: str, minimum: int) -> np.ndarray:
    if not isinstance(value, list) or len(value) < minimum:
        raise _ElementError(
            element, f"expected a list of at least {minimum} points [x, y], got {shown(value)}"
        )
    if len(value) > MAX_MAP_VERTICES:
        raise _ElementError(
            element, f"{len(value)} points; expected at most {MAX_MAP_VERTICES} in a map"
        )
    return np.array([_point(p, f"{element}[{i}]") for i, p in enumerate(value)])


def _name(value: Any, element: str) -> str:
    if not isinstance(value, str) or not _NAME.match(value):
        raise _ElementError(
            element,
            f"expected a name (a letter, then letters, digits, '_' or '-'), got {shown(value)}",
        )
    return value


def _mapping(value: Any, element: str, required: Iterable[str], optional: Iterable[str]) -> dict:
    if not isinstance(value, dict):
        raise _ElementError(element, f"expected a mapping, got {shown(value)}")
    required, optional = tuple(required), tuple(optional)
    for key in value:
        if key not in required and key not in optional:
            allowed = ", ".join(required + optional)
            raise _ElementError(element, f"unknown key {shown(key)}; expected {allowed}")
    for key in required:
        if key not in value:
            raise _ElementError(element, f"missing key {shown(key)}")
    return value


def _list(document: dict, key: str) -> list:
    value = document.get(key, [])
    if value is None:
        return []
    if not isinstance(value, list):
        raise _ElementError(key, f"expected a list, got {shown(value)}")
    limit = MAX_MAP_SEGMENTS if key == "walls" else MAX_MAP_ELEMENTS
    if len(value) > limit:
        raise _ElementError(key, f"{len(value)} items; expected at most {limit} in a map")
    return value


def _named_items(items: list, key: str) -> list[tuple[str, str, dict]]:
    """``(name, element, item)`` for each item of a list of named mappings; names unique."""
    seen: dict[str, int] = {}
    named = []
    for i, item in enumerate(items):
        if not isinstance(item, dict):
            raise _ElementError(
                f"{key}[{i}]", f"expected a mapping with a 'name', got {shown(item)}"
            )
        name = _name(item.get("name"), f"{key}[{i}].name")
        if name in seen:
            raise _ElementError(
                f"{key}[{shown(name)}]", f"duplicate name (also {key}[{seen[name]}])"
            )
        seen[name] = i
        named.append((name, f"{key}[{shown(name)}]", item))
    return named


def _shape(item: dict, element: str) -> np.ndarray:
    """The ``(K, 2)`` polygon of an item given by ``rect`` or ``polygon``."""
    if ("rect" in item) == ("polygon" in item):
        raise _ElementError(element, "expected exactly one of 'rect' or 'polygon'")
    if "rect" in item:
        x0, y0, x1, y1 = _numbers(
            item["rect"], 4, f"{element}.rect", "[x_min, y_min, x_max, y_max] in metres"
        )
        if x1 <= x0 or y1 <= y0:
            raise _ElementError(f"{element}.rect", "expected x_min < x_max and y_min < y_max")
        return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    points = _points(item["polygon"], f"{element}.polygon", 3)
    if np.allclose(points[0], points[-1], atol=LENGTH_TOLERANCE):
        points = points[:-1]
    polygon = Polygon(points)
    if len(points) < 3 or not polygon.is_valid or polygon.area <= AREA_TOLERANCE:
        raise _ElementError(
            f"{element}.polygon",
            "expected a simple polygon (edges that do not cross) with a positive area",
        )
    return points


# --------------------------------------------------------------------------------------------
# Elements, one function per kind


def _check_top_level(document: Any) -> dict:
    if not isinstance(document, dict):
        raise _ElementError(
            "", f"expected a mapping of {', '.join(_TOP_LEVEL_REQUIRED)} at the top"
        )
    if "format" not in document:
        raise _ElementError("format", f"missing; the file must start with 'format: {FORMAT}'")
    return _mapping(document, "", _TOP_LEVEL_REQUIRED, _TOP_LEVEL_OPTIONAL)


def _check_format(value: Any) -> None:
    if value != FORMAT:
        hint = (
            " (this version of tsrrlca reads version 1)"
            if isinstance(value, str) and value.startswith("tsrrlca-map/")
            else ""
        )
        raise _ElementError("format", f"expected {FORMAT!r}, got {shown(value)}{hint}")


def _read_size(value: Any) -> tuple[float, float]:
    width, height = _numbers(value, 2, "size", "[width, height] in metres")
    if width <= 0.0 or height <= 0.0:
        raise _ElementError("size", f"expected a positive width and height, got {shown(value)}")
    if max(width, height) > MAX_MAP_SIDE or width * height > MAX_MAP_AREA:
        raise _ElementError(
            "size",
            f"{width:g} x {height:g} m; expected at most {MAX_MAP_SIDE:g} m a side and "
            f"{MAX_MAP_AREA:g} m^2 (the planner samples the map every 5 cm)",
        )
    return width, height


def _read_wall(item: Any, element: str) -> np.ndarray:
    """``(K, 4)`` segments of one wall: ``[x1, y1, x2, y2]`` or a polyline ``[[x, y], ...]``."""
    if isinstance(item, list) and len(item) == 4 and not any(isinstance(v, list) for v in item):
        points = np.array(_numbers(item, 4, element, "[x1, y1, x2, y2]")).reshape(2, 2)
    elif isinstance(item, list) and item and all(isinstance(v, list) for v in item):
        points = _points(item, element, 2)
    else:
        raise _ElementError(
            element,
            f"expected a segment [x1, y1, x2, y2] or a polyline [[x, y], ...], got {shown(item)}",
        )
    segments = np.hstack([points[:-1], points[1:]])
    lengths = np.linalg.norm(segments[:, 2:] - segments[:, :2], axis=1)
    if (lengths <= LENGTH_TOLERANCE).any():
        k = int(np.argmax(lengths <= LENGTH_TOLERANCE))
        raise _ElementError(element, f"segment {k} has zero length at {_fmt(points[k])}")
    return segments


def _read_walls(items: list) -> tuple[np.ndarray, list[str]]:
    """All wall segments ``(N, 4)`` and, for each, the element it came from."""
    if not items:
        raise _ElementError("walls", "expected at least the outer boundary")
    segments, labels = [], []
    for i, item in enumerate(items):
        part = _read_wall(item, f"walls[{i}]")
        segments.append(part)
        labels += [f"walls[{i}]"] * len(part)
        if len(labels) > MAX_MAP_SEGMENTS:
            raise _ElementError(
                f"walls[{i}]",
                f"more than {MAX_MAP_SEGMENTS} wall segments; expected at most that many in a map",
            )
    return np.vstack(segments), labels


def _read_door(name: str, element: str, item: dict) -> tuple[Door, float]:
    _mapping(item, element, ("name", "jambs"), ("reach",))
    jambs = _points(item["jambs"], f"{element}.jambs", 2)
    if len(jambs) != 2:
        raise _ElementError(f"{element}.jambs", f"expected two jamb points, got {len(jambs)}")
    reach = DEFAULT_DOOR_REACH
    if "reach" in item:
        reach = _number(item["reach"], f"{element}.reach")
        low, high = DOOR_REACH_RANGE
        if not low <= reach <= high:
            raise _ElementError(f"{element}.reach", f"expected {low}..{high} m, got {reach:g}")
    return Door(name=name, jambs=jambs), reach


def _read_obstacle(name: str, element: str, item: dict) -> Obstacle:
    _mapping(item, element, ("name",), ("rect", "polygon"))
    return Obstacle(name=name, polygon=_shape(item, element))


def _read_region(name: str, element: str, item: dict) -> Region:
    _mapping(item, element, ("name", "label"), ("rect", "polygon"))
    label = item["label"]
    try:
        place = Place.from_region_label(label) if isinstance(label, str) else None
    except ValueError:
        place = None
    if place is None:
        raise _ElementError(
            f"{element}.label", f"unknown label {shown(label)}; expected one of {_LABELS}"
        )
    return Region(name=name, place=place, polygon=_shape(item, element))


def _read_goals(value: Any) -> dict[str, tuple[float, float]]:
    goals = {}
    for name, xy in _named_mapping(value, "goals").items():
        x, y = _point(xy, f"goals[{shown(name)}]")
        goals[name] = (float(x), float(y))
    return goals


def _read_starts(value: Any) -> dict[str, Pose]:
    """Start poses; the file gives ``[x, y, theta_deg]``, the model holds radians."""
    starts = {}
    for name, pose in _named_mapping(value, "starts").items():
        x, y, theta_deg = _numbers(
            pose, 3, f"starts[{shown(name)}]", "[x, y, theta] (metres, metres, degrees)"
        )
        starts[name] = Pose(x, y, math.radians(theta_deg))
    return starts


def _named_mapping(value: Any, key: str) -> dict:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise _ElementError(key, f"expected a mapping of names to values, got {shown(value)}")
    if len(value) > MAX_MAP_ELEMENTS:
        raise _ElementError(
            key, f"{len(value)} items; expected at most {MAX_MAP_ELEMENTS} in a map"
        )
    for name in value:
        _name(name, f"{key}[{shown(name)}]")
    return value


# --------------------------------------------------------------------------------------------
# The building as a whole


def _check_inside_box(points: np.ndarray, element: str, width: float, height: float) -> None:
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    tol = LENGTH_TOLERANCE
    outside = (
        (points[:, 0] < -tol)
        | (points[:, 0] > width + tol)
        | (points[:, 1] < -tol)
        | (points[:, 1] > height + tol)
    )
    if outside.any():
        point = points[int(np.argmax(outside))]
        raise _ElementError(
            element,
            f"point {_fmt(point)} lies outside the map's {width:g} x {height:g} m box "
            "(see size; the origin is the lower-left corner)",
        )


def _footprint(walls: np.ndarray, doors: list[Door], width: float, height: float) -> Polygon:
    """The area the walls enclose: one polygon spanning exactly ``size``."""
    lines = unary_union([LineString(s.reshape(2, 2)) for s in walls])
    faces = list(polygonize(lines))
    area = unary_union(faces) if faces else Polygon()
    if isinstance(area, Polygon) and not area.is_empty:
        area = Polygon(area.exterior)
        if np.allclose(area.bounds, (0.0, 0.0, width, height), atol=LENGTH_TOLERANCE):
            return area
    loose = _loose_wall_ends(lines, doors)
    if area.is_empty or loose:
        ends = ", ".join(_fmt(p) for p in loose[:6]) or "none found"
        raise _ElementError(
            "walls",
            f"the outer boundary is not closed: the walls do not enclose the map's {width:g} x "
            f"{height:g} m area; wall ends that meet no other wall and no door jamb: {ends}",
        )
    if isinstance(area, MultiPolygon):
        raise _ElementError(
            "walls", f"the walls enclose {len(area.geoms)} separate areas; expected one building"
        )
    x0, y0, x1, y1 = area.bounds
    raise _ElementError(
        "size",
        f"[{width:g}, {height:g}] m does not match the walls, which enclose x {x0:g}..{x1:g}, "
        f"y {y0:g}..{y1:g} m; the outer walls must span the whole size, starting at (0, 0)",
    )


def _loose_wall_ends(lines: Any, doors: list[Door]) -> list[np.ndarray]:
    """End points of (noded) walls that touch no other wall and are no door's jamb."""
    pieces = list(getattr(lines, "geoms", [lines]))
    counts: dict[tuple[float, float], int] = {}
    for piece in pieces:
        coords = np.asarray(piece.coords)
        for end in (coords[0], coords[-1]):
            key = (round(float(end[0]), 6), round(float(end[1]), 6))
            counts[key] = counts.get(key, 0) + 1
    jambs = np.vstack([d.jambs for d in doors]) if doors else np.zeros((0, 2))
    loose = []
    for key, count in counts.items():
        point = np.array(key)
        at_jamb = len(jambs) and np.linalg.norm(jambs - point, axis=1).min() <= 1e-4
        if count == 1 and not at_jamb:
            loose.append(point)
    return loose


def _check_door(
    door: Door, element: str, walls: np.ndarray, wall_labels: list[str], obstacles: list[Obstacle]
) -> None:
    """A door is a gap of the right width in a wall line: walls stop at both jambs."""
    low, high = DOOR_WIDTH_RANGE
    if not low <= door.width <= high:
        raise _ElementError(
            element, f"width {door.width:.3f} m (jamb to jamb); expected {low}..{high} m"
        )
    along = (door.jambs[1] - door.jambs[0]) / door.width
    for jamb in door.jambs:
        if not _on_collinear_wall(jamb, along, walls):
            raise _ElementError(
                element,
                f"jamb {_fmt(jamb)} is not on a wall in line with the opening; a door is a gap "
                "in a wall, so a wall must stop at each jamb",
            )
    shrink = 1e-3
    opening = LineString([door.jambs[0] + along * shrink, door.jambs[1] - along * shrink])
    for segment, label in zip(walls, wall_labels, strict=True):
        if opening.intersects(LineString(segment.reshape(2, 2))):
            raise _ElementError(element, f"not a gap: {label} crosses the opening")
    for obstacle in obstacles:
        if opening.intersects(Polygon(obstacle.polygon)):
            raise _ElementError(
                element, f"not a gap: obstacles[{obstacle.name!r}] blocks the opening"
            )


def _on_collinear_wall(point: np.ndarray, direction: np.ndarray, walls: np.ndarray) -> bool:
    a, b = walls[:, :2], walls[:, 2:]
    ab = b - a
    length = np.linalg.norm(ab, axis=1)
    t = np.clip(((point - a) * ab).sum(axis=1) / length**2, 0.0, 1.0)
    distance = np.linalg.norm(a + t[:, None] * ab - point, axis=1)
    sine = np.abs(ab[:, 0] * direction[1] - ab[:, 1] * direction[0]) / length
    return bool(((distance <= 1e-4) & (sine <= 1e-3)).any())


def _door_rectangle(door: Door, reach: float) -> Polygon:
    """The in-door region: jamb to jamb across, ``reach`` m into both sides."""
    along = (door.jambs[1] - door.jambs[0]) / door.width
    normal = np.array([-along[1], along[0]]) * reach
    j0, j1 = door.jambs
    return Polygon([j0 - normal, j1 - normal, j1 + normal, j0 + normal])


def _check_no_overlaps(shapes: list[tuple[str, Polygon]]) -> None:
    if len(shapes) < 2:
        return
    tree = shapely.STRtree([s for _, s in shapes])
    for i, j in zip(*tree.query([s for _, s in shapes], predicate="intersects"), strict=True):
        if i >= j:
            continue
        (name_i, a), (name_j, b) = shapes[i], shapes[j]
        common = a.intersection(b)
        if common.area > AREA_TOLERANCE:
            raise _ElementError(
                name_i,
                f"overlaps {name_j} ({common.area:.3f} m^2 around "
                f"{_fmt(common.representative_point())}); regions must not overlap",
            )


def _regions_with_doors(
    regions: list[tuple[str, Region]], doors: list[tuple[str, Door, float]]
) -> list[tuple[str, Region]]:
    """The file's regions with each door's in-door region cut out of them, plus those regions.

    A region labelled ``door`` that holds a door's centre replaces that door's rectangle.
    """
    custom = {}
    for element, region in regions:
        if region.place != Place.DOOR:
            continue
        inside = [d for _, d, _ in doors if region.contains(d.centre[None])[0]]
        if len(inside) != 1:
            raise _ElementError(
                element,
                f"a region labelled door must hold exactly one door's centre; it holds "
                f"{len(inside)}",
            )
        custom[inside[0].name] = region.name
    made = [
        (f"{element} (its in-door region)", door.name, _door_rectangle(door, reach))
        for element, door, reach in doors
        if door.name not in custom
    ]
    _check_no_overlaps([(e, p) for e, _, p in made])
    _check_no_overlaps([(e, Polygon(r.polygon)) for e, r in regions])
    cutter = unary_union([p for _, _, p in made]) if made else Polygon()
    result = []
    for element, region in regions:
        polygon = Polygon(region.polygon)
        if cutter.intersects(polygon):
            polygon = polygon.difference(cutter)
            polygon = _single_polygon(polygon, element)
        result.append((element, Region(region.name, region.place, _ring(polygon))))
    for element, name, polygon in made:
        result.append((element, Region(name, Place.DOOR, _ring(polygon))))
    return result


def _single_polygon(shape: Any, element: str) -> Polygon:
    polygons = [g for g in getattr(shape, "geoms", [shape]) if g.area > AREA_TOLERANCE]
    if len(polygons) != 1 or polygons[0].interiors:
        raise _ElementError(
            element,
            "the in-door regions of the doors cut it into pieces or leave a hole in it; "
            "a door must lie on the region's edge",
        )
    return shapely.simplify(polygons[0], 0.0)


def _ring(polygon: Polygon) -> np.ndarray:
    return np.asarray(polygon.exterior.coords)[:-1].copy()


def _check_obstacles(
    obstacles: list[Obstacle], footprint: Polygon, walls: np.ndarray, wall_labels: list[str]
) -> None:
    for obstacle in obstacles:
        element = f"obstacles[{obstacle.name!r}]"
        shape = Polygon(obstacle.polygon)
        _check_within_walls(shape, element, "lies partly", footprint, walls, wall_labels)


def _check_within_walls(
    shape: Polygon,
    element: str,
    outside_verb: str,
    footprint: Polygon,
    walls: np.ndarray,
    wall_labels: list[str],
) -> None:
    """``shape`` lies inside the building's ``footprint`` (else: "``element``: ``outside_verb``
    outside the walls, around (x, y)") and no wall runs through it (:func:`_check_not_crossed`)."""
    outside = shape.difference(footprint)
    if outside.area > AREA_TOLERANCE:
        raise _ElementError(
            element,
            f"{outside_verb} outside the walls, around {_fmt(outside.representative_point())}",
        )
    _check_not_crossed(shape, element, walls, wall_labels)


def _check_not_crossed(
    shape: Polygon, element: str, walls: np.ndarray, wall_labels: list[str]
) -> None:
    """No wall runs through the inside of ``shape`` (walls along its edges are fine)."""
    boundary = shape.boundary
    for segment, label in zip(walls, wall_labels, strict=True):
        line = LineString(segment.reshape(2, 2))
        if not line.intersects(shape):
            continue
        inside = line.intersection(shape).length - line.intersection(boundary).length
        if inside > LENGTH_TOLERANCE:
            pieces = line.intersection(shape).difference(boundary)
            longest = max(getattr(pieces, "geoms", [pieces]), key=lambda g: g.length)
            where = longest.interpolate(0.5, normalized=True)
            raise _ElementError(
                element,
                f"{label} runs through it at {_fmt(where)}; a region lies between walls (split "
                "it along the wall)",
            )


def _check_regions(
    regions: list[tuple[str, Region]],
    footprint: Polygon,
    free_space: Any,
    walls: np.ndarray,
    wall_labels: list[str],
) -> None:
    """Regions lie inside the walls, no wall crosses one, and together they cover free space."""
    for element, region in regions:
        shape = Polygon(region.polygon)
        _check_within_walls(shape, element, "reaches", footprint, walls, wall_labels)
    uncovered = free_space.difference(unary_union([Polygon(r.polygon) for _, r in regions]))
    if uncovered.area > AREA_TOLERANCE:
        pieces = sorted(getattr(uncovered, "geoms", [uncovered]), key=lambda g: -g.area)
        raise _ElementError(
            "regions",
            f"free space around {_fmt(pieces[0].representative_point())} "
            f"({uncovered.area:.3f} m^2 in all) lies in no region; regions must cover it all",
        )


def _robot_space(
    footprint: Polygon, walls: np.ndarray, obstacles: list[Obstacle], radius: float
) -> Polygon:
    """The largest connected area where the robot's centre can be (configuration space)."""
    blocked = [LineString(s.reshape(2, 2)) for s in walls] + [Polygon(o.polygon) for o in obstacles]
    space = footprint.difference(unary_union(blocked).buffer(radius, quad_segs=8))
    parts = list(getattr(space, "geoms", [space]))
    if not parts or space.is_empty:
        raise _ElementError("walls", f"no place in the map fits a robot of radius {radius} m")
    return max(parts, key=lambda g: g.area)


def _check_reachable(regions: list[tuple[str, Region]], space: Polygon, radius: float) -> None:
    """Every region shares the robot's connected free space: all reachable from each other."""
    shares = [(space.intersection(Polygon(r.polygon)).area, element) for element, r in regions]
    best = max(shares)[1]
    for area, element in shares:
        if area <= AREA_TOLERANCE:
            raise _ElementError(
                element,
                f"cannot be reached from {best} by a robot of radius {radius} m (doors or gaps "
                "too narrow, or no door)",
            )


def _check_position(
    name: str,
    xy: tuple[float, float],
    world: Map,
    labels: list[str],
    space: Polygon,
    footprint: Polygon,
) -> None:
    """A goal or start lies in free space, at least the robot radius from walls and obstacles."""
    point = Point(xy)
    where = _fmt(xy)
    if not footprint.covers(point):
        raise _ElementError(name, f"{where} lies outside the walls")
    for obstacle in world.obstacles:
        if Polygon(obstacle.polygon).covers(point):
            raise _ElementError(name, f"{where} lies inside obstacles[{obstacle.name!r}]")
    distances = point_segment_distances(np.asarray(xy, dtype=float)[None], world.segments)[0]
    nearest = int(np.argmin(distances))
    if distances[nearest] < ROBOT_RADIUS - LENGTH_TOLERANCE:
        raise _ElementError(
            name,
            f"{where} is {distances[nearest]:.3f} m from {labels[nearest]}; expected at least "
            f"{ROBOT_RADIUS} m (the robot radius)",
        )
    if space.distance(point) > LENGTH_TOLERANCE:
        raise _ElementError(
            name, f"{where} cannot be reached from the rest of the map by the robot"
        )


def _fmt(point: Any) -> str:
    if isinstance(point, Point):
        point = (point.x, point.y)
    return f"({float(point[0]):.2f}, {float(point[1]):.2f})"


# --------------------------------------------------------------------------------------------
# Putting it together


@dataclass
class _Parts:
    """The elements of a map file after the first pass (types and values checked)."""

    name: str
    description: str
    width: float
    height: float
    walls: np.ndarray
    wall_labels: list[str]  # the file element each wall segment came from
    doors: list[tuple[str, Door, float]]  # (element, door, reach)
    obstacles: list[Obstacle]
    regions: list[tuple[str, Region]]  # (element, region) as the file gives them
    goals: dict[str, tuple[float, float]]
    starts: dict[str, Pose]

    def points(self) -> list[tuple[str, np.ndarray]]:
        """Every element's points, for the bounding-box check."""
        items = list(zip(self.wall_labels, self.walls, strict=True))
        items += [(element, door.jambs) for element, door, _ in self.doors]
        items += [(f"obstacles[{o.name!r}]", o.polygon) for o in self.obstacles]
        items += [(element, region.polygon) for element, region in self.regions]
        items += [(f"goals[{n!r}]", np.array(xy)) for n, xy in self.goals.items()]
        items += [(f"starts[{n!r}]", pose.xy) for n, pose in self.starts.items()]
        return items


def _build(document: Any, source: str | Path) -> Map:
    parts = _read_parts(document)
    for element, points in parts.points():
        _check_inside_box(points, element, parts.width, parts.height)
    footprint = _footprint(parts.walls, [d for _, d, _ in parts.doors], parts.width, parts.height)
    for element, door, _ in parts.doors:
        _check_door(door, element, parts.walls, parts.wall_labels, parts.obstacles)
    _check_obstacles(parts.obstacles, footprint, parts.walls, parts.wall_labels)
    regions = _regions_with_doors(parts.regions, parts.doors)
    free_space = footprint.difference(unary_union([Polygon(o.polygon) for o in parts.obstacles]))
    _check_regions(regions, footprint, free_space, parts.walls, parts.wall_labels)
    space = _robot_space(footprint, parts.walls, parts.obstacles, ROBOT_RADIUS)
    _check_reachable(regions, space, ROBOT_RADIUS)
    world = Map(
        name=parts.name,
        width=parts.width,
        height=parts.height,
        walls=parts.walls,
        doors=tuple(d for _, d, _ in parts.doors),
        obstacles=tuple(parts.obstacles),
        regions=tuple(r for _, r in regions),
        goals=parts.goals,
        starts=parts.starts,
        source=Path(source) if isinstance(source, Path) else None,
        description=parts.description,
    )
    labels = parts.wall_labels + [
        f"obstacles[{o.name!r}]" for o in parts.obstacles for _ in o.polygon
    ]
    for goal, xy in parts.goals.items():
        _check_position(f"goals[{goal!r}]", xy, world, labels, space, footprint)
    for start, pose in parts.starts.items():
        _check_position(f"starts[{start!r}]", (pose.x, pose.y), world, labels, space, footprint)
    return world


def _read_parts(document: Any) -> _Parts:
    """First pass: the document's keys, types and values, element by element."""
    document = _check_top_level(document)
    _check_format(document["format"])
    description = document.get("description", "") or ""
    if not isinstance(description, str):
        raise _ElementError("description", f"expected text, got {shown(description)}")
    width, height = _read_size(document["size"])
    walls, wall_labels = _read_walls(_list(document, "walls"))
    doors = [
        (element, *_read_door(name, element, item))
        for name, element, item in _named_items(_list(document, "doors"), "doors")
    ]
    obstacles = [
        _read_obstacle(*item) for item in _named_items(_list(document, "obstacles"), "obstacles")
    ]
    regions = [
        (element, _read_region(name, element, item))
        for name, element, item in _named_items(_list(document, "regions"), "regions")
    ]
    if not regions:
        raise _ElementError("regions", "expected at least one region")
    _check_unique_region_names(regions, doors)
    vertices = sum(len(o.polygon) for o in obstacles) + sum(len(r.polygon) for _, r in regions)
    if vertices > MAX_MAP_VERTICES:
        raise _ElementError(
            "regions",
            f"{vertices} polygon points in the regions and obstacles; expected at most "
            f"{MAX_MAP_VERTICES} in a map",
        )
    return _Parts(
        name=_name(document["name"], "name"),
        description=description.strip(),
        width=width,
        height=height,
        walls=walls,
        wall_labels=wall_labels,
        doors=doors,
        obstacles=obstacles,
        regions=regions,
        goals=_read_goals(document.get("goals")),
        starts=_read_starts(document.get("starts")),
    )


def _check_unique_region_names(
    regions: list[tuple[str, Region]], doors: list[tuple[str, Door, float]]
) -> None:
    """Doors name their in-door regions, so door and region names share one name space."""
    region_names = {r.name: element for element, r in regions}
    for element, door, _ in doors:
        if door.name in region_names:
            raise _ElementError(
                element,
                f"duplicate name: {region_names[door.name]} has the same name (a door names its "
                "in-door region)",
            )
