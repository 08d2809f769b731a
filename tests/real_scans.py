"""The real-scan excerpt (``tests/data/real-scans.log``, five scans of three buildings, sources
named in the file) and its hand labels, shared by the perception tests."""

from __future__ import annotations

from pathlib import Path

from tsrrlca.vocabulary import Place

EXCERPT = Path(__file__).parent / "data" / "real-scans.log"

#: scan -> (place, walls as (x1, y1, x2, y2) m in the robot frame, doors (None: not labelled)).
TRUTH = {
    # ACES, the north corridor: 2 m wide, a recess in the right wall 3.2-4.2 m ahead
    0: (
        Place.CORRIDOR,
        [(0.0, -1.0, 3.2, -1.15), (4.2, -1.2, 7.4, -1.3), (0.1, 0.85, 6.4, 0.5)],
        [],
    ),
    # ACES, the central corridor 2 m before the rotunda: walls on both sides for 1.7 m
    1: (Place.CORRIDOR, [(0.0, -0.84, 1.7, -0.82), (0.0, 1.44, 1.75, 1.46)], []),
    # Orebro, the west corridor seen at 40 degrees: both walls, 2.3 m apart
    2: (Place.CORRIDOR, [(0.6, -1.0, 2.0, 0.2), (0.8, 2.2, 4.9, 5.5)], None),
    # Orebro, an office full of furniture: chair and table legs 3-5 m ahead, no door
    3: (Place.ROOM, [], []),
    # Freiburg 101, the hall: walls 9 m apart
    4: (Place.ROOM, [(0.0, -5.0, 7.9, -0.45), (0.3, 4.4, 3.7, 7.0)], []),
}


def as_labelled(place: Place, index: int) -> bool:
    """Whether ``place`` is scan ``index``'s label (a corridor may be called an intersection)."""
    label = TRUTH[index][0]
    if label == Place.CORRIDOR:
        return place in (Place.CORRIDOR, Place.INTERSECTION)
    return place == label
