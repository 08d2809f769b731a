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
  frame's place is its own.

:func:`smooth_places` applies a new filter to a whole sequence (a trace, a log). The filter
depends only on the places given, in order: the same sequence gives the same places.

An r-state made with the filtered place describes the robot's last ``window`` frames, not the
current one alone; whoever uses it says so (the paper's ``place`` is one frame's).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Sequence

from tsrrlca.vocabulary import Place

#: Frames voted over by default: 1.5 s of the paper's 0.5 s control period (3, 5, 7 and 9 were
#: measured along paths of Map 1 and the validation maps and on the real logs: 3 was the one that
#: lost nowhere, docs/perception.md).
DEFAULT_WINDOW = 3
#: Places given as they come, by default: a door is crossed in a frame or two.
DEFAULT_PASSTHROUGH = (Place.DOOR,)


class PlaceFilter:
    """The place of the last ``window`` frames by vote (module docstring), one frame at a time.

    ``update(place)`` adds a frame's own place and returns the filtered place; ``reset()``
    forgets the frames (a new trace, a robot moved by hand).
    """

    def __init__(
        self, window: int = DEFAULT_WINDOW, passthrough: Iterable[Place] = DEFAULT_PASSTHROUGH
    ) -> None:
        if isinstance(window, bool) or not isinstance(window, int) or window < 1:
            raise ValueError(f"PlaceFilter: window: expected a whole number >= 1, got {window!r}")
        self.window = window
        self.passthrough = frozenset(Place(p) for p in passthrough)
        self._recent: deque[Place] = deque(maxlen=window)

    def reset(self) -> None:
        """Forget every frame seen."""
        self._recent.clear()

    def update(self, place: Place | str) -> Place:
        """Add one frame's place; the place of the last ``window`` frames."""
        place = Place(place)
        self._recent.append(place)
        if place in self.passthrough:
            return place
        counts: dict[Place, int] = {}
        latest: dict[Place, int] = {}
        for i, p in enumerate(self._recent):
            if p not in self.passthrough:
                counts[p] = counts.get(p, 0) + 1
                latest[p] = i
        return max(counts, key=lambda p: (counts[p], latest[p]))


def smooth_places(
    places: Sequence[Place | str],
    window: int = DEFAULT_WINDOW,
    passthrough: Iterable[Place] = DEFAULT_PASSTHROUGH,
) -> list[Place]:
    """Each frame's place by :class:`PlaceFilter` over the frames of ``places`` (in order)."""
    places_filter = PlaceFilter(window, passthrough)
    return [places_filter.update(p) for p in places]
