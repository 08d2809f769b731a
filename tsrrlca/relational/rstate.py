"""Typed r-states and r-actions (Section 4 of the paper) and the facts of one frame.

An :class:`RState` is what the Prolog predicates of ``prolog/rstate.pl`` say about one frame,
an :class:`RAction` what they say about its odometer reading; both keep the nominal
descriptions and, like the paper's Table 2, the numeric values (rounded to 2 decimals) of every
detected element. Their ``key`` holds only the nominal descriptions, each predicate's list
sorted: two frames are in *the same r-state* when their keys are equal (``docs/relational.md``).
Which element predicates enter the key is :data:`KEY_ELEMENTS` (by default the doors only);
:attr:`RState.description` keeps every nominal description.

Units: angles in degrees (robot frame, counter-clockwise positive), distances in metres,
speeds in m/s. These classes are plain values: the bridge (:mod:`tsrrlca.relational.prolog`)
and the reference implementation (:mod:`tsrrlca.relational.reference`) build them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum
from functools import lru_cache
from typing import Any, NamedTuple

from tsrrlca.sim.geometry import Pose
from tsrrlca.vocabulary import Landmark, Place


class Orientation(StrEnum):
    """The eight sectors of a bearing (boundaries belong to the sector nearer the front)."""

    FRONT = "front"
    LEFT_FRONT = "left-front"
    LEFT = "left"
    LEFT_BACK = "left-back"
    BACK = "back"
    RIGHT_BACK = "right-back"
    RIGHT = "right"
    RIGHT_FRONT = "right-front"


class Distance(StrEnum):
    """Distance classes: hit <= 0.3 m < close <= 1.5 m < near <= 4.0 m < far."""

    HIT = "hit"
    CLOSE = "close"
    NEAR = "near"
    FAR = "far"


class WallLength(StrEnum):
    """Wall length classes: 0.15 m <= small <= 1.5 m < medium <= 4.0 m < large."""

    SMALL = "small"
    MEDIUM = "medium"
    LARGE = "large"


class Go(StrEnum):
    """The ``go`` r-action: the odometer's speed described."""

    FRONT = "front"
    NIL = "nil"
    BACK = "back"

    @property
    def speed(self) -> float:
        """The speed (m/s) the paper executes for this description (Section 5.1)."""
        return _GO_SPEED[self]


class Turn(StrEnum):
    """The ``turn`` r-action: the heading change of one control step described."""

    SLIGHT_RIGHT = "slight-right"
    RIGHT = "right"
    FAR_RIGHT = "far-right"
    SLIGHT_LEFT = "slight-left"
    LEFT = "left"
    FAR_LEFT = "far-left"
    NIL = "nil"

    @property
    def degrees(self) -> float:
        """The turn (degrees, counter-clockwise positive) the paper executes (Section 5.1)."""
        return _TURN_DEGREES[self]


_GO_SPEED = {Go.FRONT: 0.5, Go.NIL: 0.0, Go.BACK: -0.5}
_TURN_DEGREES = {
    Turn.SLIGHT_RIGHT: -45.0,
    Turn.RIGHT: -90.0,
    Turn.FAR_RIGHT: -135.0,
    Turn.SLIGHT_LEFT: 45.0,
    Turn.LEFT: 90.0,
    Turn.FAR_LEFT: 135.0,
    Turn.NIL: 0.0,
}

# Fast look-ups from the strings that come back from Prolog.
ORIENTATIONS = {o.value: o for o in Orientation}
DISTANCES = {d.value: d for d in Distance}
WALL_LENGTHS = {w.value: w for w in WallLength}
GOS = {g.value: g for g in Go}
TURNS = {t.value: t for t in Turn}
PLACES = {p.value: p for p in Place}


@dataclass(frozen=True, slots=True)
class Element:
    """A detected door, corner or obstacle: ``[Orientation, Distance, AngleDeg, Metres]``."""

    orientation: Orientation
    distance: Distance
    angle_deg: float
    distance_m: float

    @property
    def nominal(self) -> tuple[str, str]:
        return (self.orientation.value, self.distance.value)

    def as_list(self) -> list[Any]:
        return [self.orientation.value, self.distance.value, self.angle_deg, self.distance_m]


@dataclass(frozen=True, slots=True)
class WallElement:
    """A detected wall: ``[Orientation, Distance, Length, AngleDeg, Metres]``."""

    orientation: Orientation
    distance: Distance
    length: WallLength
    angle_deg: float
    distance_m: float

    @property
    def nominal(self) -> tuple[str, str, str]:
        return (self.orientation.value, self.distance.value, self.length.value)

    def as_list(self) -> list[Any]:
        return [
            self.orientation.value,
            self.distance.value,
            self.length.value,
            self.angle_deg,
            self.distance_m,
        ]


#: The element predicates of an r-state, as named in the key settings.
ELEMENT_KINDS = ("doors", "walls", "corners", "obstacles")

#: The elements whose nominal descriptions make the key by default: every door, and the walls
#: and obstacles at ``hit`` distance (the ones the robot is running into). Each entry is a kind
#: (every element of it), ``"kind@distance"`` (the elements at that distance class or
#: closer) or ``"kind@distance:orientations"`` (those of them in the orientations named,
#: joined by ``+``: ``"walls@close:front"``, the walls within 1.5 m in front). The other
#: walls, corners and obstacles are still described in every r-state (stage 2 uses their
#: numbers) but do not split it: with all four kinds in full nearly every pose is an r-state
#: of its own and no r-state recurs in another building (``docs/relational.md``). Prolog's
#: setting ``key_elements`` has the same default.
KEY_ELEMENTS: tuple[str, ...] = ("doors", "walls@hit", "obstacles@hit")

#: Distance classes from nearest to farthest (the order of ``kind@distance`` limits).
DISTANCE_ORDER = ("hit", "close", "near", "far")


def key_element_spec(spec: str) -> tuple[str, str]:
    """``(kind, limit)`` of a ``key_elements`` entry: ``"walls"`` is ``("walls", "far")``,
    ``"walls@hit"`` is ``("walls", "hit")``; ValueError for anything else."""
    kind, limit, _ = key_element_rule(spec)
    return kind, limit


def key_element_rule(spec: str) -> tuple[str, str, frozenset[str] | None]:
    """``(kind, limit, orientations)`` of a ``key_elements`` entry, as Prolog's
    ``key_element_spec/4``: orientations None (every one) unless the entry names them,
    ``"walls@close:front+left-front"`` is ``("walls", "close", {"front", "left-front"})``;
    ValueError for anything else."""
    kind, at, rest = str(spec).partition("@")
    limit, colon, named = rest.partition(":")
    if not at:
        limit = "far"
    orientations = frozenset(named.split("+")) if colon else None
    if (
        kind not in ELEMENT_KINDS
        or limit not in DISTANCE_ORDER
        or (at and not limit)
        or "@" in rest
        or (orientations is not None and not orientations <= _ORIENTATION_NAMES)
    ):
        raise ValueError(
            f"key_elements: expected a kind ({', '.join(ELEMENT_KINDS)}), kind@distance "
            f"({', '.join(DISTANCE_ORDER)}) or kind@distance:orientation+..., got {spec!r}"
        )
    return kind, limit, orientations


_ORIENTATION_NAMES = frozenset(o.value for o in Orientation)


def check_key_elements(kinds: tuple[str, ...] | list[str]) -> tuple[str, ...]:
    """``kinds`` as a tuple, or ValueError naming the entry that is not a kind or
    ``kind@distance``."""
    kinds = tuple(kinds)
    if kinds not in _CHECKED_KEYS:
        for kind in kinds:
            key_element_spec(kind)
        if len(_CHECKED_KEYS) < 256:
            _CHECKED_KEYS.add(kinds)
    return kinds


#: Keys :func:`check_key_elements` found valid (every r-state checks its key on construction,
#: and a process uses a handful of keys).
_CHECKED_KEYS: set[tuple[str, ...]] = set()


def key_limits(kinds: tuple[str, ...]) -> dict[str, int]:
    """The farthest distance class (index in :data:`DISTANCE_ORDER`) at which ``kinds`` keep
    elements of each kind (in some orientation); kinds they leave out are absent."""
    return {kind: max(r for r, _ in rules) for kind, rules in _key_rules(tuple(kinds)).items()}


@lru_cache(maxsize=256)
def _key_rules(
    kinds: tuple[str, ...],
) -> dict[str, tuple[tuple[int, frozenset[str] | None], ...]]:
    """For each kind ``kinds`` keep elements of, the rules that keep one: ``(rank,
    orientations)``, an element kept when its distance class has at most that index in
    :data:`DISTANCE_ORDER` and its orientation is in ``orientations`` (None: any); kept per
    key (callers must not change the dict)."""
    rules: dict[str, list[tuple[int, frozenset[str] | None]]] = {}
    for spec in kinds:
        kind, limit, orientations = key_element_rule(spec)
        rules.setdefault(kind, []).append((DISTANCE_ORDER.index(limit), orientations))
    return {kind: tuple(kept) for kind, kept in rules.items()}


#: Each distance class's index in :data:`DISTANCE_ORDER`.
_DISTANCE_RANK = {Distance(d): i for i, d in enumerate(DISTANCE_ORDER)}


def key_kinds(kinds: tuple[str, ...]) -> set[str]:
    """The element kinds of which ``kinds`` keep some elements in the key."""
    return set(key_limits(kinds))


class RStateKey(NamedTuple):
    """The canonical description of an r-state: nominal values only, each list sorted.

    Plain strings (not enum members) so that it hashes like the tuples it equals.
    """

    place: str
    doors: tuple[tuple[str, str], ...]
    walls: tuple[tuple[str, str, str], ...]
    corners: tuple[tuple[str, str], ...]
    obstacles: tuple[tuple[str, str], ...]
    goal_position: tuple[str, str]
    goal_reached: bool


@dataclass(frozen=True, slots=True)
class RState:
    """The r-state of one frame, as the predicates of Table 2 describe it."""

    place: Place
    doors: tuple[Element, ...]
    walls: tuple[WallElement, ...]
    corners: tuple[Element, ...]
    obstacles: tuple[Element, ...]
    goal_position: tuple[Orientation, Distance]
    goal_reached: bool
    key_elements: tuple[str, ...] = field(default=KEY_ELEMENTS, repr=False, compare=False)
    """The element predicates that make :attr:`key` (see :data:`KEY_ELEMENTS`)."""
    key: RStateKey = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "key_elements", check_key_elements(self.key_elements))
        object.__setattr__(self, "key", self._nominal(self.key_elements))

    @property
    def description(self) -> RStateKey:
        """Every nominal description of the r-state: the key with all element kinds."""
        return self._nominal(ELEMENT_KINDS)

    def _nominal(self, kinds: tuple[str, ...]) -> RStateKey:
        rules = _key_rules(kinds)
        rank = _DISTANCE_RANK

        def part(kind: str, elements: tuple) -> tuple:
            kept = rules.get(kind)
            if kept is None or not elements:
                return ()
            if len(kept) == 1 and kept[0][1] is None:  # kind or kind@distance
                limit = kept[0][0]
                return tuple(sorted(e.nominal for e in elements if rank[e.distance] <= limit))
            return tuple(
                sorted(
                    e.nominal
                    for e in elements
                    if any(
                        rank[e.distance] <= limit
                        and (orientations is None or e.orientation.value in orientations)
                        for limit, orientations in kept
                    )
                )
            )

        return RStateKey(
            self.place.value,
            part("doors", self.doors),
            part("walls", self.walls),
            part("corners", self.corners),
            part("obstacles", self.obstacles),
            (self.goal_position[0].value, self.goal_position[1].value),
            self.goal_reached,
        )

    def canonical(self) -> RState:
        """This r-state with every element list sorted (nominal values, then bearing and
        distance), as ``rstate_canonical/2``: registers with the same key then list their
        elements in corresponding order."""
        return RState(
            self.place,
            tuple(sorted(self.doors, key=Element.as_list)),
            tuple(sorted(self.walls, key=WallElement.as_list)),
            tuple(sorted(self.corners, key=Element.as_list)),
            tuple(sorted(self.obstacles, key=Element.as_list)),
            self.goal_position,
            self.goal_reached,
            self.key_elements,
        )

    def notation(self) -> str:
        """The r-state written as in the paper's Table 2 (predicate names as in Prolog)."""
        parts = [
            f"place({self.place.value})",
            f"doors_detected({_elements_text(self.doors)})",
            f"walls_detected({_elements_text(self.walls)})",
            f"corners_detected({_elements_text(self.corners)})",
            f"obstacles_detected({_elements_text(self.obstacles)})",
            f"goal_position([{self.goal_position[0].value}, {self.goal_position[1].value}])",
            f"goal_reached({'true' if self.goal_reached else 'false'})",
        ]
        return ",\n".join(parts) + "."

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict: the Table 2 lists under the predicates' names, and the key."""
        return {
            "place": self.place.value,
            "doors_detected": [e.as_list() for e in self.doors],
            "walls_detected": [w.as_list() for w in self.walls],
            "corners_detected": [e.as_list() for e in self.corners],
            "obstacles_detected": [e.as_list() for e in self.obstacles],
            "goal_position": [self.goal_position[0].value, self.goal_position[1].value],
            "goal_reached": self.goal_reached,
        }


class RActionKey(NamedTuple):
    """The nominal description of an r-action."""

    go: str
    turn: str


@dataclass(frozen=True, slots=True)
class RAction:
    """The r-action of one frame: ``go(Go, Speed)`` and ``turn(Turn, AngleDeg)``."""

    go: Go
    speed: float
    turn: Turn
    turn_deg: float

    @property
    def key(self) -> RActionKey:
        return RActionKey(self.go.value, self.turn.value)

    @property
    def executed(self) -> tuple[float, float]:
        """``(speed m/s, turn degrees)`` the paper executes for the nominal r-action."""
        return (self.go.speed, self.turn.degrees)

    def notation(self) -> str:
        return f"go({self.go.value}, {_number(self.speed)}),\nturn({self.turn.value}, " + (
            f"{_number(self.turn_deg)})."
        )

    def to_json(self) -> dict[str, Any]:
        return {"go": [self.go.value, self.speed], "turn": [self.turn.value, self.turn_deg]}


def _number(value: float) -> str:
    return f"{value:.2f}"


def _elements_text(elements: tuple[Element, ...] | tuple[WallElement, ...]) -> str:
    items = (
        "[" + ", ".join(_number(v) if isinstance(v, float) else str(v) for v in e.as_list()) + "]"
        for e in elements
    )
    return "[" + ", ".join(items) + "]"


@dataclass(frozen=True, slots=True)
class FrameFacts:
    """What the r-state predicates are evaluated on: one frame after perception.

    Attributes:
        landmarks: the natural landmarks (Table 1), in the order perception found them.
        place: the robot's place.
        robot: the robot's pose in the map frame (m, rad).
        goal: the goal point ``(x, y)`` in the map frame (m).
        speed: the odometer's mean forward speed over the last control step (m/s).
        turn_deg: the odometer's heading change over the last control step (degrees,
            counter-clockwise positive); see :meth:`from_odometer` for radians.
        wall_segments: the wall segments perception fitted, each ``(x1, y1, x2, y2)``: its end
            points in the robot frame (m, x ahead, y to the left). The door relation checks
            that a door's jambs are in line with the walls that end at them; with none (the
            default) that check is skipped.
    """

    landmarks: tuple[Landmark, ...]
    place: Place
    robot: Pose
    goal: tuple[float, float]
    speed: float = 0.0
    turn_deg: float = 0.0
    wall_segments: tuple[tuple[float, float, float, float], ...] = ()

    def __post_init__(self) -> None:
        landmarks = tuple(self.landmarks)
        for i, m in enumerate(landmarks):
            if not isinstance(m, Landmark):
                raise ValueError(f"FrameFacts.landmarks[{i}]: expected a Landmark, got {m!r}")
        object.__setattr__(self, "landmarks", landmarks)
        object.__setattr__(self, "place", Place(self.place))
        if len(self.goal) != 2:
            raise ValueError(f"FrameFacts.goal: expected (x, y) in m, got {self.goal!r}")
        goal = (float(self.goal[0]), float(self.goal[1]))
        object.__setattr__(self, "goal", goal)
        for name, value in (
            ("goal", goal[0]),
            ("goal", goal[1]),
            ("speed", self.speed),
            ("turn_deg", self.turn_deg),
        ):
            if not math.isfinite(value):
                raise ValueError(f"FrameFacts.{name}: expected a finite number, got {value!r}")
        object.__setattr__(self, "speed", float(self.speed))
        object.__setattr__(self, "turn_deg", float(self.turn_deg))
        ends = tuple(_wall_ends(i, w) for i, w in enumerate(self.wall_segments))
        object.__setattr__(self, "wall_segments", ends)

    @classmethod
    def from_odometer(
        cls,
        landmarks: tuple[Landmark, ...] | list[Landmark],
        place: Place,
        robot: Pose,
        goal: tuple[float, float],
        speed: float,
        turn_rad: float,
        wall_segments: tuple[tuple[float, float, float, float], ...] = (),
    ) -> FrameFacts:
        """Facts from an odometer that reports its heading change in radians."""
        return cls(
            tuple(landmarks), place, robot, goal, speed, math.degrees(turn_rad), wall_segments
        )


def _wall_ends(i: int, wall: Any) -> tuple[float, float, float, float]:
    """``FrameFacts.wall_segments[i]`` as four finite floats (m)."""
    try:
        ends = tuple(float(v) for v in wall)
    except (TypeError, ValueError):
        ends = ()
    if len(ends) != 4 or not all(math.isfinite(v) for v in ends):
        raise ValueError(
            f"FrameFacts.wall_segments[{i}]: expected (x1, y1, x2, y2), finite, in m, got {wall!r}"
        )
    return ends  # type: ignore[return-value]


@dataclass(frozen=True, slots=True)
class RelationalSettings:
    """The choices the paper leaves open, with their defaults (``docs/relational.md``).

    Attributes:
        turn_nil_band: a heading change of at most this many degrees per control step is
            ``turn(nil)`` (the paper: exactly 0; 0.0 reproduces that).
        go_nil_band: a speed of at most this many m/s either way is ``go(nil)``.
        door_min_width, door_max_width: the gap (m) between a door's discontinuities.
        goal_reached_radius: the goal is reached within this distance (m).
        key_elements: the element predicates whose descriptions make the r-state key.
    """

    turn_nil_band: float = 5.0
    go_nil_band: float = 0.1
    door_min_width: float = 0.5
    door_max_width: float = 1.4
    goal_reached_radius: float = 0.5
    key_elements: tuple[str, ...] = KEY_ELEMENTS

    def __post_init__(self) -> None:
        limits = {
            "turn_nil_band": 45.0,
            "go_nil_band": 1.0,
            "door_min_width": 100.0,
            "door_max_width": 100.0,
            "goal_reached_radius": 100.0,
        }
        for name, high in limits.items():
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not 0.0 <= value <= high:
                raise ValueError(
                    f"RelationalSettings.{name}: expected a number in [0, {high}], got {value!r}"
                )
            object.__setattr__(self, name, float(value))
        object.__setattr__(self, "key_elements", check_key_elements(self.key_elements))
