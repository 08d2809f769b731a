"""One frame in, natural landmarks and a place out: :func:`perceive`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tsrrlca.perception.config import DEFAULT_CONFIG, PLACE_MODELS, PerceptionConfig
from tsrrlca.perception.corners import corner_landmarks, find_corner_points
from tsrrlca.perception.discontinuities import find_discontinuities
from tsrrlca.perception.doors import Doorway, find_doors
from tsrrlca.perception.obstacles import find_obstacles
from tsrrlca.perception.place import PlaceClassifier, default_classifier, place_features
from tsrrlca.perception.place_forest import ForestClassifier, default_buildings, default_forest
from tsrrlca.perception.readings import (
    LaserReadings,
    SonarReadings,
    laser_readings,
    sonar_readings,
)
from tsrrlca.perception.walls import WallSegment, find_wall_segments, wall_landmarks
from tsrrlca.sim.sensors import Scan
from tsrrlca.vocabulary import Landmark, LandmarkKind, Place


@dataclass(frozen=True, slots=True)
class Percept:
    """What one frame shows: the natural landmarks (Table 1) and the robot's place.

    ``landmarks`` are in the order of Table 1: discontinuities (``r`` and ``l``), walls, corners,
    obstacles; each group by angle (right to left). ``doors`` pairs an ``r`` with a following
    ``l`` by the rule of :mod:`tsrrlca.perception.doors` (which also looks at the walls).
    """

    landmarks: tuple[Landmark, ...]
    place: Place
    doors: tuple[Doorway, ...] = ()
    wall_segments: tuple[WallSegment, ...] = ()
    """The fitted walls behind the ``w`` landmarks (robot frame), for the door relation."""

    def wall_ends(self) -> tuple[tuple[float, float, float, float], ...]:
        """Each fitted wall as ``(x1, y1, x2, y2)`` (m, robot frame), as the r-state's frame
        facts take them."""
        return tuple(
            (float(w.start[0]), float(w.start[1]), float(w.end[0]), float(w.end[1]))
            for w in self.wall_segments
        )

    def door_indices(self) -> tuple[tuple[int, int], ...]:
        """``(right, left)`` 0-based positions in ``landmarks`` of each door's ``r`` and ``l``."""
        position = {id(m): i for i, m in enumerate(self.landmarks)}
        return tuple((position[id(d.right)], position[id(d.left)]) for d in self.doors)

    def of_kind(self, *kinds: LandmarkKind | str) -> tuple[Landmark, ...]:
        """The landmarks of the given kinds, in their order."""
        wanted = {LandmarkKind(k) for k in kinds}
        return tuple(m for m in self.landmarks if m.kind in wanted)


@dataclass(frozen=True)
class Geometry:
    """Everything the detectors find in one frame (robot frame, m), before the place."""

    laser: LaserReadings
    sonar: SonarReadings
    discontinuities: tuple[Landmark, ...]
    segments: tuple[WallSegment, ...]
    corner_points: tuple[np.ndarray, ...]
    obstacles: tuple[Landmark, ...]
    doors: tuple[Doorway, ...]

    @property
    def landmarks(self) -> tuple[Landmark, ...]:
        """Table 1's order: discontinuities, walls, corners, obstacles; each by angle."""
        return (
            self.discontinuities
            + wall_landmarks(self.segments)
            + corner_landmarks(list(self.corner_points))
            + self.obstacles
        )

    def place_features(self, config: PerceptionConfig = DEFAULT_CONFIG) -> np.ndarray:
        """The place classifier's features of this frame."""
        return place_features(
            self.laser, self.sonar, self.segments, self.doors, self.discontinuities, config
        )


def frame_geometry(scan: Scan, config: PerceptionConfig = DEFAULT_CONFIG) -> Geometry:
    """Run every landmark detector on one scan."""
    laser = laser_readings(scan, config)
    sonar = sonar_readings(scan, config)
    edges = find_discontinuities(laser, config)
    segments = find_wall_segments(laser, config)
    return Geometry(
        laser=laser,
        sonar=sonar,
        discontinuities=edges,
        segments=segments,
        corner_points=tuple(find_corner_points(segments, laser, config)),
        obstacles=find_obstacles(sonar),
        doors=find_doors(edges, config, segments),
    )


@dataclass(frozen=True)
class Analysis:
    """A percept with the geometry behind it, for measuring and drawing."""

    percept: Percept
    geometry: Geometry

    @property
    def laser(self) -> LaserReadings:
        return self.geometry.laser

    @property
    def sonar(self) -> SonarReadings:
        return self.geometry.sonar

    @property
    def segments(self) -> tuple[WallSegment, ...]:
        return self.geometry.segments

    @property
    def corner_points(self) -> tuple[np.ndarray, ...]:
        return self.geometry.corner_points


def place_classifier(name: str) -> PlaceClassifier | ForestClassifier:
    """The committed place model called ``name`` (one of ``PLACE_MODELS``), read once."""
    if name == "clusters":
        return default_classifier()
    if name == "forest":
        return default_forest()
    if name == "buildings":
        return default_buildings()
    raise ValueError(f"place_model: expected one of {PLACE_MODELS}, got {name!r}")


def analyse(
    scan: Scan,
    *,
    classifier: PlaceClassifier | ForestClassifier | None = None,
    config: PerceptionConfig = DEFAULT_CONFIG,
) -> Analysis:
    """:func:`perceive`, keeping the geometry (readings, fitted walls, corner points)."""
    geometry = frame_geometry(scan, config)
    classifier = classifier or place_classifier(config.place_model)
    if isinstance(classifier, ForestClassifier):
        place = classifier.classify_geometry(geometry, config)
    else:
        place = classifier.classify_features(geometry.place_features(config))
    percept = Percept(
        landmarks=geometry.landmarks,
        place=place,
        doors=geometry.doors,
        wall_segments=geometry.segments,
    )
    return Analysis(percept, geometry)


def perceive(
    scan: Scan,
    *,
    classifier: PlaceClassifier | ForestClassifier | None = None,
    config: PerceptionConfig = DEFAULT_CONFIG,
) -> Percept:
    """The natural landmarks and the place of one scan.

    Args:
        scan: one laser + sonar reading (robot frame). Bad readings are dropped or clamped as
            :mod:`tsrrlca.perception.readings` says; no frame raises.
        classifier: the place classifier; None uses the committed model named by
            ``config.place_model`` (by default the clusters, :func:`default_classifier`).
        config: detector thresholds.
    """
    return analyse(scan, classifier=classifier, config=config).percept
