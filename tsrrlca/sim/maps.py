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

from tsrrlca.sim.geometry import Pose
from tsrrlca.vocabulary import Place

#: The robot is a disc of this radius (m); goals and starts keep at least this clearance.
ROBOT_RADIUS = 0.25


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

    def contains(self, points: np.ndarray) -> np.ndarray:
        return _polygon_contains(self.polygon, points)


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

    @cached_property
    def segments(self) -> np.ndarray:
        """All segments that stop a laser beam or the robot: walls and obstacle edges, ``(M, 4)``."""
        parts = [np.asarray(self.walls, dtype=float).reshape(-1, 4)]
        parts += [o.edges() for o in self.obstacles]
        return np.vstack(parts)

    def place_at(self, x: float, y: float) -> Place | None:
        """The labelled place at a point, or None outside every region."""
        for region in self.regions:
            if region.contains(np.array([[x, y]]))[0]:
                return region.place
        return None

    def region_at(self, x: float, y: float) -> Region | None:
        for region in self.regions:
            if region.contains(np.array([[x, y]]))[0]:
                return region
        return None

    def clearance(self, points: np.ndarray) -> np.ndarray:
        """Distance (m) from each point ``(P, 2)`` to the nearest wall or obstacle edge, ``(P,)``."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        s = self.segments
        a, b = s[:, :2][None], s[:, 2:][None]
        ab = b - a
        t = np.clip(
            ((p[:, None] - a) * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-12), 0.0, 1.0
        )
        nearest = a + t[..., None] * ab
        return np.linalg.norm(p[:, None] - nearest, axis=-1).min(axis=1)

    def is_free(self, x: float, y: float, clearance: float = 0.0) -> bool:
        """True if the point lies inside a labelled region, outside every obstacle, with at
        least ``clearance`` metres to the nearest wall or obstacle edge."""
        point = np.array([[x, y]])
        if self.place_at(x, y) is None:
            return False
        if any(o.contains(point)[0] for o in self.obstacles):
            return False
        return bool(self.clearance(point)[0] >= clearance)
