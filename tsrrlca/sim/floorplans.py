"""Floor plans drawn at random: buildings of corridors, rooms, doors and halls, with their ground
truth, for teaching the place what a corridor, a room, an intersection and a door look like in
many buildings.

A plan (:func:`generate_floorplan`) is a map document in the format ``tsrrlca-map/1``
(docs/maps.md), checked by :func:`tsrrlca.sim.mapfile.build_map` like any map, so its labelled
regions are the ground truth ``eval-perception`` and the place's training use. Every draw comes
from the numpy ``Generator`` passed in; the same seed gives the same buildings. A building is:

* a rectangle 12-30 m wide crossed east-west by a **main corridor** 1.2-3.0 m wide, with
  blocks 2.5-8 m deep on either side of it (so 6.2-19 m high); the corridor runs from the west
  wall (or from an open **hall** at its west end, which it enters without a door, as a lobby)
  to the east wall;
* in most plans a **cross corridor** north-south, 1.2-3.0 m wide, crossing the main one (an X:
  the crossing is an ``intersection``) or leaving it to one side (a T: the junction square is an
  ``intersection``);
* the **blocks** between the corridors and the outer walls cut into **rooms** 2.4-6 m wide along
  a corridor (and at least 0.6 times as wide as deep), each with a **door** 0.75-1.2 m wide
  onto it (some neighbouring rooms also share a door), or left whole as a **hall** with one or
  two doors and, in some, a wide **opening** of 1.6-3.0 m onto the corridor (not a door: a gap
  in the corridor's wall);
* **furniture**: tables standing free, cabinets, shelves and beds against the walls, columns
  and desks in halls, now and then a cabinet or a bench against a wide corridor's wall; all of it
  keeps the doors' approach clear.

:class:`PlanRanges` holds the ranges and chances (its defaults are the figures above);
:data:`WIDE_CORRIDORS` draws public buildings with corridors 2.2-4.5 m wide, halls with wide
openings and furniture along the corridors. An arm of a corridor can be shorter than it is
wide (a short block beside a T, or a wide corridor near the east wall); its cabinets are then
put against its ends (one of them open onto the crossing), as a corridor of the other direction
would have them: the pieces go by a corridor's shape, not its direction.

Lengths are metres, rounded to 0.05 m; regions are rectangles; each door's in-door region is
made from its jambs (``reach`` 0.4 m) by the map loader.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np

from tsrrlca.sim.mapfile import build_map
from tsrrlca.sim.maps import Map

#: Ranges (m) the plans are drawn from.
BUILDING_WIDTH = (12.0, 30.0)
#: Depth (m) of the blocks of rooms on either side of the main corridor.
BLOCK_DEPTH = (2.5, 8.0)
CORRIDOR_WIDTH = (1.2, 3.0)
ROOM_WIDTH = (2.4, 6.0)
#: A room is at least this share of its depth wide.
ROOM_ASPECT = 0.6
DOOR_WIDTH = (0.75, 1.15)
OPENING_WIDTH = (1.6, 3.0)
HALL_WIDTH = (4.0, 9.0)
#: A jamb keeps this far (m) from the end of the wall it is in.
JAMB_MARGIN = 0.3
#: Furniture keeps this far (m) from other furniture and, standing free, from walls.
FURNITURE_GAP = 0.8
#: Nothing stands within this distance (m) of a door's centre.
DOOR_CLEARANCE = 1.3
#: Plans are kept to this grid (m).
GRID = 0.05


@dataclass(frozen=True)
class PlanRanges:
    """The ranges (m) and chances a plan is drawn from; the defaults are the module's constants
    (offices along corridors 1.2-3.0 m wide), :data:`WIDE_CORRIDORS` another kind of building."""

    building_width: tuple[float, float] = BUILDING_WIDTH
    block_depth: tuple[float, float] = BLOCK_DEPTH
    corridor_width: tuple[float, float] = CORRIDOR_WIDTH
    room_width: tuple[float, float] = ROOM_WIDTH
    opening_width: tuple[float, float] = OPENING_WIDTH
    hall_width: tuple[float, float] = HALL_WIDTH
    #: Chance that a block is one hall, and that a hall also has a wide opening.
    hall_chance: float = 0.25
    opening_chance: float = 0.5
    #: Chance of a lobby hall at the main corridor's west end (in plans at least 18 m wide).
    lobby_chance: float = 0.3
    #: Tries at a cabinet or a bench against a corridor's walls (each kept with a chance).
    corridor_pieces: int = 1


#: Public buildings: long corridors 2.2-3.6 m wide, seen far ahead, with halls, wide openings
#: and rooms of many sizes beside them (as the corridors of a university building).
WIDE_CORRIDORS = PlanRanges(
    building_width=(20.0, 45.0),
    block_depth=(3.0, 10.0),
    corridor_width=(2.2, 4.5),
    room_width=(2.4, 9.0),
    opening_width=(1.6, 4.0),
    hall_width=(4.0, 12.0),
    hall_chance=0.35,
    opening_chance=0.7,
    lobby_chance=0.4,
    corridor_pieces=6,
)


def _snap(value: float) -> float:
    return round(round(value / GRID) * GRID, 2)


@dataclass
class _Plan:
    """What a plan is made of while it is drawn (lengths in m)."""

    width: float
    height: float
    walls: list[list[float]] = field(default_factory=list)  # full lines, doors cut later
    doors: list[tuple[str, tuple[float, float], tuple[float, float]]] = field(default_factory=list)
    gaps: list[tuple[tuple[float, float], tuple[float, float]]] = field(default_factory=list)
    obstacles: list[tuple[str, list[float]]] = field(default_factory=list)
    regions: list[tuple[str, str, list[float]]] = field(default_factory=list)

    def door(self, name: str, a: tuple[float, float], b: tuple[float, float]) -> None:
        self.doors.append((name, a, b))
        self.gaps.append((a, b))

    def room_clear(self, rect: list[float]) -> bool:
        """``rect`` keeps ``FURNITURE_GAP`` from the furniture and ``DOOR_CLEARANCE`` from the
        centres of doors and openings."""
        x0, y0, x1, y1 = rect
        for _, (a0, b0, a1, b1) in self.obstacles:
            if (
                x0 < a1 + FURNITURE_GAP
                and a0 < x1 + FURNITURE_GAP
                and y0 < b1 + FURNITURE_GAP
                and b0 < y1 + FURNITURE_GAP
            ):
                return False
        for a, b in self.gaps:  # doors and openings
            cx, cy = (a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0
            dx = max(x0 - cx, 0.0, cx - x1)
            dy = max(y0 - cy, 0.0, cy - y1)
            if dx * dx + dy * dy < DOOR_CLEARANCE**2:
                return False
        return True


def _uniform(rng: np.random.Generator, bounds: tuple[float, float]) -> float:
    return _snap(float(rng.uniform(*bounds)))


def _cuts(
    rng: np.random.Generator, low: float, high: float, depth: float, ranges: PlanRanges
) -> list[float]:
    """Positions that cut ``[low, high]`` into rooms ``ROOM_WIDTH`` wide and at least
    ``ROOM_ASPECT`` times their ``depth`` (m; a room is not a corridor's shape); none when the
    span is too short to cut."""
    narrowest = max(ranges.room_width[0], ROOM_ASPECT * depth)
    widest = max(ranges.room_width[1], narrowest + 1.0)
    cuts, start = [], low
    while high - start >= narrowest * 2:
        piece = _snap(float(rng.uniform(narrowest, widest)))
        if high - (start + piece) < narrowest:
            break
        start = _snap(start + piece)
        cuts.append(start)
    return cuts


def _door_on(rng: np.random.Generator, low: float, high: float) -> tuple[float, float] | None:
    """A door's span ``(a, b)`` inside ``[low, high]`` with ``JAMB_MARGIN`` at both ends."""
    width = _uniform(rng, DOOR_WIDTH)
    room = high - low - 2 * JAMB_MARGIN - width
    if room < 0.0:
        return None
    a = _snap(low + JAMB_MARGIN + float(rng.uniform(0.0, room)))
    if a + width > high - JAMB_MARGIN + 1e-9:
        a = _snap(high - JAMB_MARGIN - width)
    return a, round(a + width, 2)


def _furnish_room(
    plan: _Plan, rng: np.random.Generator, name: str, rect: list[float], hall: bool
) -> None:
    """Put furniture into the room ``rect``: pieces against its walls, a table or (in a hall)
    desks and columns standing free."""
    x0, y0, x1, y1 = rect
    pieces = int(rng.integers(0, 4)) + (3 if hall else 0)
    for k in range(pieces * 4):  # a few tries per piece
        if sum(o[0].startswith(name + "_") for o in plan.obstacles) >= pieces:
            break
        kind = rng.choice(["wall", "free", "column"] if hall else ["wall", "wall", "free"])
        if kind == "column":
            side = _uniform(rng, (0.3, 0.6))
            w = h = side
        else:
            w, h = _uniform(rng, (0.6, 2.0)), _uniform(rng, (0.4, 1.0 if kind == "wall" else 1.4))
            if rng.random() < 0.5:
                w, h = h, w
        # a piece leaves the room passable: at most half the room's width and depth
        if w > (x1 - x0) / 2.0 or h > (y1 - y0) / 2.0:
            continue
        if kind == "wall":
            side_of = int(rng.integers(4))
            if side_of in (0, 1):  # against the south or north wall
                ox = _snap(float(rng.uniform(x0, x1 - w)))
                oy = y0 if side_of == 0 else _snap(y1 - h)
            else:  # against the west or east wall
                oy = _snap(float(rng.uniform(y0, y1 - h)))
                ox = x0 if side_of == 2 else _snap(x1 - w)
        else:
            margin = FURNITURE_GAP
            if min(x1 - x0 - w, y1 - y0 - h) < 2 * margin + 0.01:
                continue
            ox = _snap(float(rng.uniform(x0 + margin, x1 - margin - w)))
            oy = _snap(float(rng.uniform(y0 + margin, y1 - margin - h)))
        box = [ox, oy, round(ox + w, 2), round(oy + h, 2)]
        inside = box[0] >= x0 and box[1] >= y0 and box[2] <= x1 and box[3] <= y1
        if inside and plan.room_clear(box):
            plan.obstacles.append((f"{name}_{kind}_{k}", box))


def _corridor_furniture(
    plan: _Plan, rng: np.random.Generator, name: str, rect: list[float], along_x: bool
) -> None:
    """Now and then a cabinet or a bench against a wall of a corridor at least 2 m wide."""
    x0, y0, x1, y1 = rect
    width = (y1 - y0) if along_x else (x1 - x0)
    length = (x1 - x0) if along_x else (y1 - y0)
    if width < 2.0 or length < 3.0 or rng.random() > 0.4:
        return
    depth, run = _uniform(rng, (0.35, 0.5)), _uniform(rng, (0.8, min(2.0, length - 1.0)))
    start = _snap(float(rng.uniform(0.4, length - run - 0.4)))
    side = rng.random() < 0.5
    if along_x:
        oy = y0 if side else _snap(y1 - depth)
        box = [x0 + start, oy, round(x0 + start + run, 2), round(oy + depth, 2)]
    else:
        ox = x0 if side else _snap(x1 - depth)
        box = [ox, y0 + start, round(ox + depth, 2), round(y0 + start + run, 2)]
    box = [round(v, 2) for v in box]
    if plan.room_clear(box):
        plan.obstacles.append((f"{name}_cabinet", box))


def _block(
    plan: _Plan,
    rng: np.random.Generator,
    name: str,
    rect: list[float],
    corridor_side: str,
    opening_ok: bool,
    ranges: PlanRanges,
) -> None:
    """Fill the block ``rect`` (bounded by a corridor on ``corridor_side``: ``"south"`` or
    ``"north"``) with rooms cut along the corridor, each with a door onto it, or with a hall."""
    x0, y0, x1, y1 = rect
    door_y = y0 if corridor_side == "south" else y1
    long_hall = x1 - x0 > 3.0 * (y1 - y0)  # a hall is not a corridor's shape either
    if (
        x1 - x0 >= ranges.hall_width[0]
        and y1 - y0 >= 4.0
        and not long_hall
        and rng.random() < ranges.hall_chance
    ):
        plan.regions.append((f"{name}_hall", "room", rect))
        spans = [(x0, x1)]
        doors = 1 + int(rng.random() < 0.5)
        if doors == 2 and x1 - x0 >= 6.0:
            middle = _snap((x0 + x1) / 2.0)
            spans = [(x0, middle), (middle, x1)]
        opening = opening_ok and rng.random() < ranges.opening_chance
        for i, (a0, a1) in enumerate(spans):
            if opening and i == len(spans) - 1:
                width = _uniform(rng, ranges.opening_width)
                if a1 - a0 - 2 * JAMB_MARGIN >= width:
                    a = _snap(
                        a0 + JAMB_MARGIN + float(rng.uniform(0, a1 - a0 - 2 * JAMB_MARGIN - width))
                    )
                    plan.gaps.append(((a, door_y), (round(a + width, 2), door_y)))
                    continue
            span = _door_on(rng, a0, a1)
            if span is not None:
                plan.door(f"{name}_hall_door_{i}", (span[0], door_y), (span[1], door_y))
        _furnish_room(plan, rng, f"{name}_hall", rect, hall=True)
        return
    edges = [x0, *_cuts(rng, x0, x1, y1 - y0, ranges), x1]
    for i, (a0, a1) in enumerate(itertools.pairwise(edges)):
        room = f"{name}_room_{i}"
        plan.regions.append((room, "room", [a0, y0, a1, y1]))
        span = _door_on(rng, a0, a1)
        if span is not None:
            plan.door(f"{room}_door", (span[0], door_y), (span[1], door_y))
        if i > 0:
            plan.walls.append([a0, y0, a0, y1])
            if rng.random() < 0.2:  # a door between neighbours, away from the corridor
                far0, far1 = (y0 + 1.5, y1) if corridor_side == "south" else (y0, y1 - 1.5)
                between = _door_on(rng, far0, far1) if far1 - far0 > 1.5 else None
                if between is not None:
                    plan.door(f"{room}_side_door", (a0, between[0]), (a0, between[1]))
    for i, (a0, a1) in enumerate(itertools.pairwise(edges)):
        _furnish_room(plan, rng, f"{name}_room_{i}", [a0, y0, a1, y1], hall=False)


def _cut_walls(plan: _Plan) -> list[list[float]]:
    """The plan's wall lines with the doors and openings cut out of them."""
    out = []
    for x1, y1, x2, y2 in plan.walls:
        horizontal = y1 == y2
        lo, hi = (min(x1, x2), max(x1, x2)) if horizontal else (min(y1, y2), max(y1, y2))
        fixed = y1 if horizontal else x1
        holes = []
        for a, b in plan.gaps:
            if horizontal and a[1] == b[1] == fixed:
                holes.append((min(a[0], b[0]), max(a[0], b[0])))
            elif not horizontal and a[0] == b[0] == fixed:
                holes.append((min(a[1], b[1]), max(a[1], b[1])))
        pieces, start = [], lo
        for h0, h1 in sorted(holes):
            if h1 <= lo or h0 >= hi:
                continue
            if h0 > start:
                pieces.append((start, h0))
            start = max(start, h1)
        if hi > start:
            pieces.append((start, hi))
        for p0, p1 in pieces:
            if p1 - p0 > 1e-6:
                out.append([p0, fixed, p1, fixed] if horizontal else [fixed, p0, fixed, p1])
    return [[round(v, 2) for v in w] for w in out]


def generate_floorplan(
    rng: np.random.Generator, name: str = "plan", ranges: PlanRanges | None = None
) -> dict:
    """A random building as a ``tsrrlca-map/1`` document (the module docstring says what it
    holds) drawn from ``ranges`` (default :class:`PlanRanges`); every draw from ``rng``. Load it
    with :func:`tsrrlca.sim.mapfile.build_map`."""
    ranges = ranges or PlanRanges()
    width = _uniform(rng, ranges.building_width)
    cw = _uniform(rng, ranges.corridor_width)
    cy = _uniform(rng, ranges.block_depth)
    cy1 = round(cy + cw, 2)
    height = round(cy1 + _uniform(rng, ranges.block_depth), 2)
    plan = _Plan(width, height)
    lobby = rng.random() < ranges.lobby_chance and width >= 18.0
    hall_x = _uniform(rng, ranges.hall_width) if lobby else 0.0
    cross = rng.choice(["X", "T-north", "T-south", "none"], p=[0.35, 0.2, 0.2, 0.25])
    vx = vx1 = None
    if cross != "none":
        vw = _uniform(rng, ranges.corridor_width)
        low, high = hall_x + 3.0, width - 3.0 - vw
        if high > low:
            vx = _snap(float(rng.uniform(low, high)))
            vx1 = round(vx + vw, 2)
        else:
            cross = "none"
    north = cross in ("X", "T-north")
    south = cross in ("X", "T-south")
    # the main corridor's walls, cut where the cross corridor leaves it
    for y, opened in ((cy, south), (cy1, north)):
        if opened:
            plan.walls += [[hall_x, y, vx, y], [vx1, y, width, y]]
        else:
            plan.walls.append([hall_x, y, width, y])
    if hall_x:
        plan.walls += [[hall_x, 0.0, hall_x, cy], [hall_x, cy1, hall_x, height]]
        plan.regions.append(("hall", "room", [0.0, 0.0, hall_x, height]))
    # corridor regions: arms of the main corridor and the crossing
    if vx is not None:
        plan.regions.append(("corridor_west", "corridor", [hall_x, cy, vx, cy1]))
        plan.regions.append(("corridor_east", "corridor", [vx1, cy, width, cy1]))
        plan.regions.append(("crossing", "intersection", [vx, cy, vx1, cy1]))
    else:
        plan.regions.append(("corridor", "corridor", [hall_x, cy, width, cy1]))
    if south:
        plan.walls += [[vx, 0.0, vx, cy], [vx1, 0.0, vx1, cy]]
        plan.regions.append(("corridor_south", "corridor", [vx, 0.0, vx1, cy]))
    if north:
        plan.walls += [[vx, cy1, vx, height], [vx1, cy1, vx1, height]]
        plan.regions.append(("corridor_north", "corridor", [vx, cy1, vx1, height]))
    # blocks: south and north of the main corridor, split by the cross corridor where it runs
    for side, (y0, y1), split in (("south", (0.0, cy), south), ("north", (cy1, height), north)):
        spans = [(hall_x, vx), (vx1, width)] if split else [(hall_x, width)]
        for i, (x0, x1) in enumerate(spans):
            _block(
                plan, rng, f"{side}_{i}", [x0, y0, x1, y1],
                "north" if side == "south" else "south", opening_ok=True, ranges=ranges,
            )  # fmt: skip
    # the cross corridor's blocks beside a T are part of the blocks above; furniture in corridors
    for region, label, rect in list(plan.regions):
        if label == "corridor":
            along_x = (rect[2] - rect[0]) >= (rect[3] - rect[1])
            for k in range(ranges.corridor_pieces):
                _corridor_furniture(plan, rng, region if k == 0 else f"{region}_{k}", rect, along_x)
    if hall_x:
        _furnish_room(plan, rng, "hall", [0.0, 0.0, hall_x, height], hall=True)
    outer = [[0.0, 0.0], [width, 0.0], [width, height], [0.0, height], [0.0, 0.0]]
    return {
        "format": "tsrrlca-map/1",
        "name": name,
        "description": "A floor plan drawn at random (tsrrlca.sim.floorplans).",
        "size": [width, height],
        "walls": [outer, *_cut_walls(plan)],
        "doors": [{"name": n, "jambs": [list(a), list(b)]} for n, a, b in plan.doors],
        "obstacles": [{"name": n, "rect": box} for n, box in plan.obstacles],
        "regions": [
            {"name": n, "label": label, "rect": [round(v, 2) for v in r]}
            for n, label, r in plan.regions
        ],
    }


def generated_buildings(count: int, seed: int, ranges: PlanRanges | None = None) -> list[Map]:
    """``count`` checked buildings from ``seed`` (``plan_000``, ``plan_001``, ...) drawn from
    ``ranges`` (default :class:`PlanRanges`): each plan is loaded as a map; the same seed gives
    the same buildings."""
    rng = np.random.default_rng(seed)
    return [
        build_map(
            generate_floorplan(rng, f"plan_{i:03d}", ranges),
            source=f"floor plan {i} of seed {seed}",
        )
        for i in range(count)
    ]
