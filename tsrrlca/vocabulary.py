"""The paper's vocabulary, shared by every layer: places, landmark kinds and landmarks.

A natural landmark (Section 3 of the paper) is the tuple ``(DL, thetaL, A, T)``:

========  ==========================================================================
DL        distance from the robot to the landmark, metres
thetaL    bearing of the landmark in the robot frame, **degrees**, counter-clockwise
          (left) positive, 0 straight ahead; in (-180, 180]
A         the kind's distinctive attribute: depth (m) of a discontinuity, visible
          length (m) of a wall, 0.0 for corners and obstacles
T         the kind: ``r``/``l`` right/left discontinuity, ``w`` wall, ``c`` corner,
          ``o`` obstacle (a sonar echo)
========  ==========================================================================

Degrees are used here because the paper's terms show them (Tables 1 and 2); everything else in
the project is in radians.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum


class Place(StrEnum):
    """The robot's place (Section 4, predicate ``place``), spelt as the paper does."""

    ROOM = "in-room"
    DOOR = "in-door"
    CORRIDOR = "in-corridor"
    INTERSECTION = "in-intersection"

    @classmethod
    def from_region_label(cls, label: str) -> Place:
        """The place of a region labelled ``room``, ``door``, ``corridor`` or ``intersection``."""
        try:
            return cls("in-" + label)
        except ValueError:
            raise ValueError(
                f"region label {label!r}: expected one of room, door, corridor, intersection"
            ) from None

    @property
    def region_label(self) -> str:
        return self.value.removeprefix("in-")


class LandmarkKind(StrEnum):
    """The ``T`` attribute of a natural landmark."""

    RIGHT_DISCONTINUITY = "r"
    LEFT_DISCONTINUITY = "l"
    WALL = "w"
    CORNER = "c"
    OBSTACLE = "o"


@dataclass(frozen=True, slots=True)
class Landmark:
    """One natural landmark ``(DL, thetaL, A, T)``; see the module docstring for units."""

    distance: float
    angle_deg: float
    attribute: float
    kind: LandmarkKind

    def __post_init__(self) -> None:
        # What the detectors make (floats, not NaN, a kind, a distance >= 0) passes at once;
        # anything else is converted or refused below.
        distance, angle, attribute = self.distance, self.angle_deg, self.attribute
        if (
            type(distance) is float
            and type(angle) is float
            and type(attribute) is float
            and type(self.kind) is LandmarkKind
            and distance >= 0.0  # False for NaN
            and angle == angle
            and attribute == attribute
        ):
            return
        if not isinstance(self.kind, LandmarkKind):
            object.__setattr__(self, "kind", LandmarkKind(self.kind))
        for name in ("distance", "angle_deg", "attribute"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or value != value:  # rejects NaN too
                raise ValueError(f"Landmark.{name}: expected a finite number, got {value!r}")
            object.__setattr__(self, name, float(value))
        if self.distance < 0.0:
            raise ValueError(f"Landmark.distance: expected >= 0 m, got {self.distance}")

    def as_tuple(self) -> tuple[float, float, float, str]:
        """``(DL, thetaL, A, T)`` as in the paper's Table 1."""
        return (self.distance, self.angle_deg, self.attribute, self.kind.value)
