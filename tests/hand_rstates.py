"""R-states made by hand for the tests of the most similar r-state: elements from their
descriptions (the numbers, which no key reads, fixed), r-states from their elements."""

from __future__ import annotations

from tsrrlca.relational import rstate as rs
from tsrrlca.vocabulary import Place

#: Straight ahead at the paper's speed: the r-action of every hand-made register.
FRONT = rs.RAction(rs.Go.FRONT, 0.5, rs.Turn.NIL, 0.0)


def point(orientation: rs.Orientation, distance: rs.Distance, angle: float = 0.0) -> rs.Element:
    """A door, corner or obstacle seen at ``orientation`` and ``distance``, 1 m long."""
    return rs.Element(orientation, distance, angle, 1.0)


def wall(
    orientation: rs.Orientation,
    distance: rs.Distance,
    length: rs.WallLength = rs.WallLength.LARGE,
    angle: float = 0.0,
) -> rs.WallElement:
    """A wall seen at ``orientation`` and ``distance``, ``length`` long, 1 m away."""
    return rs.WallElement(orientation, distance, length, angle, 1.0)


def rstate(
    place: Place = Place.ROOM,
    doors: tuple[rs.Element, ...] = (),
    walls: tuple[rs.WallElement, ...] = (),
    corners: tuple[rs.Element, ...] = (),
    obstacles: tuple[rs.Element, ...] = (),
    goal: tuple[rs.Orientation, rs.Distance] = (rs.Orientation.FRONT, rs.Distance.FAR),
) -> rs.RState:
    """The r-state of these elements, its goal not reached."""
    return rs.RState(place, doors, walls, corners, obstacles, goal, False)
