"""Perception: one frame of laser and sonar readings becomes natural landmarks and a place.

>>> from tsrrlca.perception import perceive
>>> percept = perceive(scan)                     # doctest: +SKIP
>>> [m.as_tuple() for m in percept.landmarks]    # (DL m, thetaL deg, A, T), Table 1's order
>>> percept.place                                # Place.ROOM, ...

The detectors, each usable alone on a :class:`~tsrrlca.sim.sensors.Scan`:
:func:`discontinuities` (``r``, ``l``), :func:`walls` (``w``), :func:`corners` (``c``),
:func:`obstacles` (``o``); :func:`find_doors` pairs discontinuities into doors. The method and its
measured accuracy are in ``docs/perception.md``.
"""

from tsrrlca.perception.config import DEFAULT_CONFIG, PerceptionConfig
from tsrrlca.perception.corners import corners
from tsrrlca.perception.discontinuities import discontinuities
from tsrrlca.perception.doors import Doorway, find_doors
from tsrrlca.perception.obstacles import obstacles
from tsrrlca.perception.percept import Percept, perceive
from tsrrlca.perception.place import PlaceClassifier, default_classifier, place_features
from tsrrlca.perception.place_filter import PlaceFilter, smooth_places
from tsrrlca.perception.readings import LaserReadings, SonarReadings, laser_readings, sonar_readings
from tsrrlca.perception.walls import WallSegment, walls

__all__ = [
    "DEFAULT_CONFIG",
    "Doorway",
    "LaserReadings",
    "Percept",
    "PerceptionConfig",
    "PlaceClassifier",
    "PlaceFilter",
    "SonarReadings",
    "WallSegment",
    "corners",
    "default_classifier",
    "discontinuities",
    "find_doors",
    "laser_readings",
    "obstacles",
    "perceive",
    "place_features",
    "smooth_places",
    "sonar_readings",
    "walls",
]
