"""A plain-Python reference implementation of the r-state and r-action predicates.

The predicates proper live in Prolog (``prolog/rstate.pl``, ``prolog/discretization.pl``);
this module computes the same :class:`~tsrrlca.relational.rstate.RState` and
:class:`~tsrrlca.relational.rstate.RAction` with the same arithmetic, in the same order of
floating-point operations, so that tests can require the two to agree exactly on random
frames and the benchmark can say what crossing into Prolog costs. It is not used to run the
method.
"""

from __future__ import annotations

import math
from typing import Any

from tsrrlca.relational.rstate import (
    Distance,
    Element,
    FrameFacts,
    Go,
    Orientation,
    RAction,
    RelationalSettings,
    RState,
    Turn,
    WallElement,
    WallLength,
)
from tsrrlca.sim.geometry import Pose
from tsrrlca.vocabulary import Landmark, LandmarkKind, Place

DEFAULT_SETTINGS = RelationalSettings()

#: The landmarks of the paper's Table 1 (distance m, angle deg, size, kind): the worked frame
#: the golden tests and the relational benchmark describe.
TABLE_1 = [
    (0.92, -17.60, 4.80, "r"),
    (1.62, -7.54, 3.00, "l"),
    (1.78, 17.60, 2.39, "l"),
    (0.87, -35.70, 1.51, "w"),
    (4.62, -8.55, 1.06, "w"),
    (2.91, -6.54, 1.88, "w"),
    (1.73, 23.63, 0.53, "w"),
    (2.13, 53.80, 2.38, "w"),
    (5.79, -14.58, 0.00, "c"),
    (2.30, 31.68, 0.00, "c"),
    (1.68, 22.33, 0.00, "c"),
    (1.87, -170.00, 0.00, "o"),
    (1.63, -150.00, 0.00, "o"),
    (1.22, 170.00, 0.00, "o"),
    (1.43, 150.00, 0.00, "o"),
]


def table_1_frame(**changes: Any) -> FrameFacts:
    """Table 1 seen by a robot at the origin heading +x, goal at (5, -3): 5.83 m away at
    -30.96 degrees, so right-front and far; the odometer stands still and turned 92 degrees
    clockwise. ``changes`` replace fields of :class:`FrameFacts`."""
    values: dict[str, Any] = {
        "landmarks": tuple(Landmark(*row) for row in TABLE_1),
        "place": Place.ROOM,
        "robot": Pose(0.0, 0.0, 0.0),
        "goal": (5.0, -3.0),
        "speed": 0.0,
        "turn_deg": -92.0,
    }
    values.update(changes)
    return FrameFacts(**values)


def wrap_degrees(angle_deg: float) -> float:
    """``angle_deg`` wrapped into (-180, 180] degrees (as ``wrap_degrees/2``)."""
    a = angle_deg - 360 * math.floor((angle_deg + 180) / 360)
    return 180.0 if a == -180 else float(a)


def round_value(value: float) -> float:
    """``value`` rounded to 2 decimals, halfway cases away from zero (as ``round/1``)."""
    scaled = value * 100
    whole = math.trunc(scaled)
    if abs(scaled - whole) >= 0.5:
        whole += 1 if scaled > 0 else -1
    return whole / 100.0


def orientation(angle_deg: float) -> Orientation:
    """The sector of a bearing (degrees); boundaries belong to the sector nearer the front."""
    a = wrap_degrees(angle_deg)
    if a < -157.5:
        return Orientation.BACK
    if a < -112.5:
        return Orientation.RIGHT_BACK
    if a < -67.5:
        return Orientation.RIGHT
    if a < -22.5:
        return Orientation.RIGHT_FRONT
    if a <= 22.5:
        return Orientation.FRONT
    if a <= 67.5:
        return Orientation.LEFT_FRONT
    if a <= 112.5:
        return Orientation.LEFT
    if a <= 157.5:
        return Orientation.LEFT_BACK
    return Orientation.BACK


def distance_description(metres: float) -> Distance:
    """hit (<= 0.3 m), close (<= 1.5 m), near (<= 4.0 m) or far."""
    if metres <= 0.3:
        return Distance.HIT
    if metres <= 1.5:
        return Distance.CLOSE
    if metres <= 4.0:
        return Distance.NEAR
    return Distance.FAR


def wall_length(metres: float) -> WallLength | None:
    """small (0.15 m to 1.5 m), medium (<= 4.0 m), large; None below 0.15 m (not a wall)."""
    if metres < 0.15:
        return None
    if metres <= 1.5:
        return WallLength.SMALL
    if metres <= 4.0:
        return WallLength.MEDIUM
    return WallLength.LARGE


def go_description(speed: float, settings: RelationalSettings = DEFAULT_SETTINGS) -> Go:
    """front above the dead band (m/s), back below its negation, nil in between."""
    if speed > settings.go_nil_band:
        return Go.FRONT
    if speed < -settings.go_nil_band:
        return Go.BACK
    return Go.NIL


def turn_description(angle_deg: float, settings: RelationalSettings = DEFAULT_SETTINGS) -> Turn:
    """The paper's turn classes (degrees per control step) with a dead band for nil."""
    if abs(angle_deg) <= settings.turn_nil_band:
        return Turn.NIL
    if angle_deg < 0:
        if angle_deg > -45:
            return Turn.SLIGHT_RIGHT
        return Turn.RIGHT if angle_deg > -135 else Turn.FAR_RIGHT
    if angle_deg < 45:
        return Turn.SLIGHT_LEFT
    return Turn.LEFT if angle_deg < 135 else Turn.FAR_LEFT


def _point(angle_deg: float, metres: float) -> Element:
    return Element(
        orientation(angle_deg),
        distance_description(metres),
        round_value(angle_deg),
        round_value(metres),
    )


#: Prolog's ``rstate:door_jamb_reach`` (m): a wall segment with an end this close to a jamb ends
#: at that jamb.
DOOR_JAMB_REACH = 0.15
#: Prolog's ``rstate:door_wall_angle`` (degrees): a wall segment ending at a jamb runs within this
#: angle of the line between the jambs.
DOOR_WALL_ANGLE_DEG = 25.0

Point = tuple[float, float]
Segment = tuple[float, float, float, float]  # x1, y1, x2, y2 (m), robot frame


def _jamb_point(mark: Landmark) -> Point:
    a = mark.angle_deg * math.pi / 180
    return mark.distance * math.cos(a), mark.distance * math.sin(a)


def _door_width(right: Landmark, left: Landmark) -> float:
    d1, a1, d2, a2 = right.distance, right.angle_deg, left.distance, left.angle_deg
    return math.sqrt(
        max(0.0, d1 * d1 + d2 * d2 - 2 * d1 * d2 * math.cos((a2 - a1) * math.pi / 180))
    )


def _jamb_in_wall_line(
    jamb: Point, door_line: tuple[Point, Point], wall_segments: tuple[Segment, ...]
) -> bool:
    """No wall ends at ``jamb``, or one that ends there runs along ``door_line``."""
    x, y = jamb
    ending = [
        (x1, y1, x2, y2)
        for x1, y1, x2, y2 in wall_segments
        if min(
            math.sqrt((x1 - x) * (x1 - x) + (y1 - y) * (y1 - y)),
            math.sqrt((x2 - x) * (x2 - x) + (y2 - y) * (y2 - y)),
        )
        <= DOOR_JAMB_REACH
    ]
    if not ending:
        return True
    (xr, yr), (xl, yl) = door_line
    vx, vy = xl - xr, yl - yr
    for x1, y1, x2, y2 in ending:
        ux, uy = x2 - x1, y2 - y1
        angle = math.atan2(abs(ux * vy - uy * vx), abs(ux * vx + uy * vy)) * 180 / math.pi
        if angle <= DOOR_WALL_ANGLE_DEG:
            return True
    return False


def plausible_door(
    right: Landmark,
    left: Landmark,
    wall_segments: tuple[Segment, ...] = (),
    settings: RelationalSettings = DEFAULT_SETTINGS,
) -> bool:
    """The jambs are within the door widths (m) and in line with the walls that end at them."""
    width = _door_width(right, left)
    if not settings.door_min_width <= width <= settings.door_max_width:
        return False
    line = (_jamb_point(right), _jamb_point(left))
    return all(_jamb_in_wall_line(jamb, line, wall_segments) for jamb in line)


def door_pairs(
    landmarks: tuple[Landmark, ...],
    wall_segments: tuple[Segment, ...] = (),
    settings: RelationalSettings = DEFAULT_SETTINGS,
) -> list[tuple[int, int]]:
    """``(right, left)`` 1-based positions in ``landmarks`` of each door, by the right's sweep.

    The sweep meets the discontinuities by bearing, then ``l`` before ``r``, then by distance,
    then by position. Prolog's ``door/2`` is a fold over the sweep (each ``l`` closes the most
    recent open ``r`` that makes a plausible door with it, dropping the ``r``'s opened after
    it); this is its equivalent characterization, so that the tests compare two formulations:
    ``l`` closes ``r`` when they make a plausible door, ``r`` is open at ``l`` (no door closes
    between them whose ``r`` is ``r`` or one met before it), and no ``r`` met between them that
    is open at ``l`` makes a plausible door with ``l``.
    """
    sweep = [
        index
        for *_, index in sorted(
            (m.angle_deg, m.kind.value, m.distance, index)
            for index, m in enumerate(landmarks, start=1)
            if m.kind in (LandmarkKind.RIGHT_DISCONTINUITY, LandmarkKind.LEFT_DISCONTINUITY)
        )
    ]
    marks = [landmarks[index - 1] for index in sweep]
    lefts = [j for j, m in enumerate(marks) if m.kind == LandmarkKind.LEFT_DISCONTINUITY]
    closed_by: dict[int, int | None] = {}  # sweep rank of an l -> rank of the r it closes

    def is_open(i: int, j: int) -> bool:
        """The ``r`` at rank ``i`` is still open when the sweep meets rank ``j``."""
        for k in lefts:
            if i < k < j:
                right = closes(k)
                if right is not None and right <= i:
                    return False
        return True

    def closes(j: int) -> int | None:
        if j not in closed_by:
            candidates = [
                i
                for i in range(j)
                if marks[i].kind == LandmarkKind.RIGHT_DISCONTINUITY
                and plausible_door(marks[i], marks[j], wall_segments, settings)
                and is_open(i, j)
            ]
            closed_by[j] = max(candidates, default=None)
        return closed_by[j]

    pairs = [(right, j) for j in lefts if (right := closes(j)) is not None]
    return [(sweep[right], sweep[left]) for right, left in sorted(pairs)]


def doors(
    landmarks: tuple[Landmark, ...],
    settings: RelationalSettings = DEFAULT_SETTINGS,
    wall_segments: tuple[Segment, ...] = (),
) -> tuple[Element, ...]:
    """``doors_detected``: each door's mean bearing and distance, by its right's sweep."""
    found = []
    for right_index, left_index in door_pairs(landmarks, wall_segments, settings):
        right, left = landmarks[right_index - 1], landmarks[left_index - 1]
        found.append(
            _point((right.angle_deg + left.angle_deg) / 2, (right.distance + left.distance) / 2)
        )
    return tuple(found)


def goal_polar(facts: FrameFacts) -> tuple[float, float]:
    """``(bearing deg in (-180, 180], distance m)`` of the goal from the robot."""
    dx = facts.goal[0] - facts.robot.x
    dy = facts.goal[1] - facts.robot.y
    metres = math.sqrt(dx * dx + dy * dy)
    bearing = (math.atan2(dy, dx) - facts.robot.theta) * (180 / math.pi)
    return wrap_degrees(bearing), metres


def rstate(facts: FrameFacts, settings: RelationalSettings = DEFAULT_SETTINGS) -> RState:
    """The r-state of a frame, as ``rstate/1`` computes it."""
    walls = []
    corners = []
    obstacles = []
    for m in facts.landmarks:
        if m.kind == LandmarkKind.WALL:
            length = wall_length(m.attribute)
            if length is not None:
                p = _point(m.angle_deg, m.distance)
                walls.append(
                    WallElement(p.orientation, p.distance, length, p.angle_deg, p.distance_m)
                )
        elif m.kind == LandmarkKind.CORNER:
            corners.append(_point(m.angle_deg, m.distance))
        elif m.kind == LandmarkKind.OBSTACLE:
            obstacles.append(_point(m.angle_deg, m.distance))
    bearing, metres = goal_polar(facts)
    return RState(
        place=facts.place,
        doors=doors(facts.landmarks, settings, facts.wall_segments),
        walls=tuple(walls),
        corners=tuple(corners),
        obstacles=tuple(obstacles),
        goal_position=(orientation(bearing), distance_description(metres)),
        goal_reached=metres <= settings.goal_reached_radius,
        key_elements=settings.key_elements,
    )


def raction(facts: FrameFacts, settings: RelationalSettings = DEFAULT_SETTINGS) -> RAction:
    """The r-action of a frame, as ``raction/1`` computes it."""
    return RAction(
        go=go_description(facts.speed, settings),
        speed=round_value(facts.speed),
        turn=turn_description(facts.turn_deg, settings),
        turn_deg=round_value(facts.turn_deg),
    )
