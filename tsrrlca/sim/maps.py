"""The map model: walls, doors, obstacles, labelled place regions, goals and start poses.

A :class:`Map` is the ground truth of a building: the simulator builds its physics and its
sensors from it, and perception is measured against it. Files are read and validated by
:mod:`tsrrlca.sim.mapfile` (format in ``docs/maps.md``); this module only holds the model and its
geometric queries.

All coordinates are metres in the map frame (x right, y up, origin at the lower-left corner of
the map's bounding box); headings are radians counter-clockwise from the x axis.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
from matplotlib.path import Path as _PolygonPath

from tsrrlca.sim.geometry import Pose, point_segment_distances
from tsrrlca.vocabulary import Place

#: The robot is a disc of this radius (m); goals and starts keep at least this clearance.
ROBOT_RADIUS = 0.25


#: Points this close (m) to a region's edge count as inside it (shared edges of two regions).
EDGE_TOLERANCE = 1e-6


def _polygon_contains(polygon: np.ndarray, points: np.ndarray) -> np.ndarray:
    return _PolygonPath(polygon).contains_points(np.asarray(points, dtype=float).reshape(-1, 2))


@dataclass(frozen=True)
class Door:
    """A door opening: the gap between two jambs on a wall line."""

    name: str
    jambs: np.ndarray  # (2, 2): the two jamb points (m)

    @property
    def centre(self) -> np.ndarray:
        return self.jambs.mean(axis=0)

    @property
    def width(self) -> float:
        return float(np.linalg.norm(self.jambs[1] - self.jambs[0]))


@dataclass(frozen=True)
class Obstacle:
    """A free-standing obstacle (a table, a cabinet, a column): a closed polygon."""

    name: str
    polygon: np.ndarray  # (K, 2) vertices (m), not repeating the first

    def edges(self) -> np.ndarray:
        """``(K, 4)`` segments ``x1, y1, x2, y2`` around the polygon."""
        return np.hstack([self.polygon, np.roll(self.polygon, -1, axis=0)])

    def contains(self, points: np.ndarray) -> np.ndarray:
        return _polygon_contains(self.polygon, points)


@dataclass(frozen=True)
class Region:
    """A labelled part of the free space: the ground truth of the ``place`` predicate."""

    name: str
    place: Place
    polygon: np.ndarray  # (K, 2) vertices (m)

    @cached_property
    def _path(self) -> _PolygonPath:
        return _PolygonPath(self.polygon)

    def contains(self, points: np.ndarray) -> np.ndarray:
        """``(P,)`` bool: which points ``(P, 2)`` (m) lie inside the polygon (edges undecided)."""
        return self._path.contains_points(np.asarray(points, dtype=float).reshape(-1, 2))

    def boundary_distance(self, points: np.ndarray) -> np.ndarray:
        """``(P,)`` distance (m) from each point ``(P, 2)`` to the polygon's edges."""
        edges = np.hstack([self.polygon, np.roll(self.polygon, -1, axis=0)])
        return point_segment_distances(np.asarray(points, dtype=float).reshape(-1, 2), edges).min(
            axis=1
        )


@dataclass(frozen=True)
class Map:
    """One building. Construct through :func:`tsrrlca.sim.mapfile.load_map` for a checked map."""

    name: str
    width: float
    height: float
    walls: np.ndarray  # (N, 4) wall segments x1, y1, x2, y2 (m), the outer boundary included
    doors: tuple[Door, ...] = ()
    obstacles: tuple[Obstacle, ...] = ()
    regions: tuple[Region, ...] = ()
    goals: dict[str, tuple[float, float]] = field(default_factory=dict)
    starts: dict[str, Pose] = field(default_factory=dict)
    source: Path | None = None
    description: str = ""

    @cached_property
    def segments(self) -> np.ndarray:
        """``(M, 4)`` segments that stop a laser beam or the robot: walls and obstacle edges."""
        parts = [np.asarray(self.walls, dtype=float).reshape(-1, 4)]
        parts += [o.edges() for o in self.obstacles]
        return np.vstack(parts)

    def place_at(self, x: float, y: float) -> Place | None:
        """The labelled place at a point (m), or None outside every region."""
        region = self.region_at(x, y)
        return None if region is None else region.place

    def region_at(self, x: float, y: float) -> Region | None:
        """The region holding a point (m), or None outside every region.

        A point on the edge two regions share belongs to the first of them in ``regions``.
        """
        point = np.array([[x, y]], dtype=float)
        for region in self.regions:
            if region.contains(point)[0]:
                return region
        for region in self.regions:
            if region.boundary_distance(point)[0] <= EDGE_TOLERANCE:
                return region
        return None

    def places_at(self, points: np.ndarray) -> list[Place | None]:
        """The place at each point ``(P, 2)`` (m): :meth:`place_at` for many points at once."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        places: list[Place | None] = [None] * len(p)
        pending = np.ones(len(p), dtype=bool)
        for region in self.regions:
            if not pending.any():
                break
            inside = pending & region.contains(p)
            for i in np.flatnonzero(inside):
                places[i] = region.place
            pending &= ~inside
        for i in np.flatnonzero(pending):
            places[i] = self.place_at(p[i, 0], p[i, 1])
        return places

    def region_named(self, name: str) -> Region:
        """The region called ``name`` (a door's in-door region carries the door's name).

        Raises:
            KeyError: no region has that name.
        """
        for region in self.regions:
            if region.name == name:
                return region
        raise KeyError(f"map {self.name!r} has no region {name!r}")

    def regions_of(self, place: Place) -> tuple[Region, ...]:
        """The regions labelled with ``place``, in file order."""
        return tuple(r for r in self.regions if r.place == place)

    def clearance(self, points: np.ndarray) -> np.ndarray:
        """``(P,)`` distance (m) from each point ``(P, 2)`` to the nearest wall or obstacle edge."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        return point_segment_distances(p, self.segments).min(axis=1)

    def is_free(self, x: float, y: float, clearance: float = 0.0) -> bool:
        """True if the point lies inside a labelled region, outside every obstacle, with at
        least ``clearance`` metres to the nearest wall or obstacle edge."""
        point = np.array([[x, y]])
        if self.place_at(x, y) is None:
            return False
        if any(o.contains(point)[0] for o in self.obstacles):
            return False
        return bool(self.clearance(point)[0] >= clearance)

    def sample_free_point(
        self,
        rng: np.random.Generator,
        clearance: float = ROBOT_RADIUS,
        place: Place | None = None,
        max_tries: int = 10_000,
    ) -> tuple[float, float]:
        """A uniformly drawn free point (m) with at least ``clearance`` m to walls and obstacles,
        optionally restricted to one kind of place.

        Raises:
            ValueError: no such point was found in ``max_tries`` draws.
        """
        regions = self.regions_of(place) if place is not None else self.regions
        if not regions:
            raise ValueError(f"map {self.name!r} has no {place or 'labelled'} region")
        lows = np.min([r.polygon.min(axis=0) for r in regions], axis=0)
        highs = np.max([r.polygon.max(axis=0) for r in regions], axis=0)
        for _ in range(max_tries):
            x, y = rng.uniform(lows, highs)
            if self.is_free(x, y, clearance) and (place is None or self.place_at(x, y) == place):
                return float(x), float(y)
        raise ValueError(
            f"map {self.name!r}: no free point with clearance {clearance} m"
            + (f" {place}" if place is not None else "")
            + f" in {max_tries} draws"
        )
