"""The place over the last frames: a vote, because a robot does not jump between places.

One frame's place (:mod:`tsrrlca.perception.place`) is decided from that frame alone, and a
frame can look like another place: an aisle between a desk and a wall like a corridor, a
corridor with an open side like a room. Consecutive frames of a robot (0.5 s apart in the
paper's set-up) see nearly the same thing from nearly the same pose, and a robot does not go
from a corridor into a room and back between two of them. :class:`PlaceFilter` gives, for each
new frame, the place most of the last ``window`` frames had:

* the places of the last ``window`` frames (this one included) are counted; the most frequent
  one is the place. A tie goes to the tied place seen most recently, so a change of place takes
  effect as soon as it is as frequent as the old one;
* ``in-door`` is **passed through**: a door is crossed in one or two frames, and a vote would
  hide it. A frame whose own place is ``in-door`` is ``in-door``, and door frames take no part
  in the votes of the other frames (``passthrough=()`` votes on doors too);
* until ``window`` frames have been seen, the vote is over the frames there are, so the first
  frame's place is its own;
* **the door memory** (``door_memory``, metres; off by default): a door is found in a frame
  while one of its jambs is in the laser's half circle (:func:`~tsrrlca.perception.place.\
between_jambs`); once the robot is past the door line facing away from it, neither jamb is, though
  the robot is still in the doorway (a map's in-door region reaches 0.4 m beyond the line). With
  the memory, a frame is ``in-door`` also while the robot has travelled at most ``door_memory``
  since the last frame whose own place was ``in-door`` (and every frame whose own place is
  ``in-door`` is, ``passthrough`` or not); the frames kept vote with their own places.
  The distance travelled is the frame-to-frame odometry the caller gives (``update``'s
  ``travelled``: the path length since the previous frame, >= 0), so turning on the spot in a
  doorway keeps the door.

:func:`smooth_places` applies a new filter to a whole sequence (a trace, a log). The filter
depends only on the places (and distances travelled) given, in order: the same sequence gives
the same places.

An r-state made with the filtered place describes the robot's last ``window`` frames, not the
current one alone; whoever uses it says so (the paper's ``place`` is one frame's).
"""

from __future__ import annotations

import math
import numbers
from collections import deque
from collections.abc import Iterable, Sequence

from tsrrlca.vocabulary import Place

#: Frames voted over by default: 1.5 s of the paper's 0.5 s control period (3, 5, 7 and 9 were
#: measured along paths of Map 1 and the validation maps and on the real logs: 3 was the one that
#: lost nowhere, docs/perception.md).
DEFAULT_WINDOW = 3
#: Places given as they come, by default: a door is crossed in a frame or two.
DEFAULT_PASSTHROUGH = (Place.DOOR,)
#: A door memory to use when one is wanted (m travelled after the last in-door frame): the reach
#: of a map's in-door region beyond the door line (0.4 m) and a little more, as the last frame
#: with a jamb in view may come before the line. 0.25, 0.4, 0.5, 0.6, 0.8 and 1.0 were measured
#: along paths of Map 1 and the validation maps, a frame every 0.25 m (docs/perception.md).
DOOR_MEMORY = 0.5


class PlaceFilter:
    """The place of the last ``window`` frames by vote (module docstring), one frame at a time.

    ``update(place, travelled)`` adds a frame's own place and returns the filtered place;
    ``reset()`` forgets the frames (a new trace, a robot moved by hand). ``door_memory`` (m, None
    for none) keeps ``in-door`` over the frames after a door while the robot has travelled at most
    that far since the last in-door frame; ``update`` then needs each frame's ``travelled``.
    """

    def __init__(
        self,
        window: int = DEFAULT_WINDOW,
        passthrough: Iterable[Place] = DEFAULT_PASSTHROUGH,
        door_memory: float | None = None,
    ) -> None:
        if isinstance(window, bool) or not isinstance(window, int) or window < 1:
            raise ValueError(f"PlaceFilter: window: expected a whole number >= 1, got {window!r}")
        if door_memory is not None and not _is_distance(door_memory):
            raise ValueError(
                f"PlaceFilter: door_memory: expected None or a distance >= 0 (m), "
                f"got {door_memory!r}"
            )
        self.window = window
        self.passthrough = frozenset(Place(p) for p in passthrough)
        self.door_memory = None if door_memory is None else float(door_memory)
        self._recent: deque[Place] = deque(maxlen=window)
        #: distance travelled (m) since the last frame whose own place was in-door; None before
        self._since_door: float | None = None

    def reset(self) -> None:
        """Forget every frame seen (and the last door)."""
        self._recent.clear()
        self._since_door = None

    def update(self, place: Place | str, travelled: float | None = None) -> Place:
        """Add one frame's place; the place of the last ``window`` frames.

        ``travelled`` is the distance (m, >= 0) the robot moved since the previous frame; it is
        needed only with a ``door_memory`` (a first frame's is not used)."""
        place = Place(place)
        if travelled is not None and not _is_distance(travelled):
            raise ValueError(
                f"PlaceFilter.update: travelled: expected a distance >= 0 (m), got {travelled!r}"
            )
        if self.door_memory is not None:
            if travelled is None:
                raise ValueError(
                    "PlaceFilter.update: travelled: a filter with a door_memory needs the "
                    "distance travelled since the previous frame"
                )
            if place == Place.DOOR:
                self._since_door = 0.0
            elif self._since_door is not None:
                self._since_door += float(travelled)
        self._recent.append(place)
        if place in self.passthrough:
            return place
        if self._since_door is not None and self._since_door <= self.door_memory:
            return Place.DOOR
        counts: dict[Place, int] = {}
        latest: dict[Place, int] = {}
        for i, p in enumerate(self._recent):
            if p not in self.passthrough:
                counts[p] = counts.get(p, 0) + 1
                latest[p] = i
        return max(counts, key=lambda p: (counts[p], latest[p]))


def _is_distance(value: object) -> bool:
    return (
        not isinstance(value, bool)
        and isinstance(value, numbers.Real)
        and math.isfinite(value)
        and value >= 0
    )


def smooth_places(
    places: Sequence[Place | str],
    window: int = DEFAULT_WINDOW,
    passthrough: Iterable[Place] = DEFAULT_PASSTHROUGH,
    door_memory: float | None = None,
    travelled: Sequence[float] | None = None,
) -> list[Place]:
    """Each frame's place by :class:`PlaceFilter` over the frames of ``places`` (in order);
    ``travelled[i]`` is the distance (m) moved from frame ``i - 1`` to frame ``i`` (needed with
    a ``door_memory``; ``travelled[0]`` is not used)."""
    places_filter = PlaceFilter(window, passthrough, door_memory)
    if travelled is None:
        return [places_filter.update(p) for p in places]
    if len(travelled) != len(places):
        raise ValueError(
            f"smooth_places: travelled: expected one distance per place ({len(places)}), "
            f"got {len(travelled)}"
        )
    return [places_filter.update(p, t) for p, t in zip(places, travelled, strict=True)]
