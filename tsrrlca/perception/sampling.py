"""Random robot poses in a map's free space, for training and measuring perception."""

from __future__ import annotations

import math

import numpy as np

from tsrrlca.errors import TsrrlcaError
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.maps import Map

#: Robot radius (m) plus a margin: sampled poses leave the robot clear of every wall.
DEFAULT_CLEARANCE = 0.30


def random_free_poses(
    world: Map,
    count: int,
    rng: np.random.Generator,
    clearance: float = DEFAULT_CLEARANCE,
    max_tries_per_pose: int = 2000,
) -> list[Pose]:
    """``count`` poses drawn uniformly over the map's labelled free space, headings uniform.

    A position is drawn uniformly in the map's bounding box and kept when it lies in a labelled
    region, outside every obstacle, at least ``clearance`` metres (m) from every wall and obstacle
    edge; so places are sampled in proportion to their free area.

    Raises:
        TsrrlcaError: when ``max_tries_per_pose * count`` draws found too few free positions.
    """
    poses: list[Pose] = []
    tries = 0
    limit = max_tries_per_pose * max(count, 1)
    while len(poses) < count:
        if tries >= limit:
            raise TsrrlcaError(
                f"map {world.name!r}: found only {len(poses)} of {count} free poses with "
                f"clearance {clearance} m in {tries} draws; is the map's free space labelled?"
            )
        tries += 1
        x = float(rng.uniform(0.0, world.width))
        y = float(rng.uniform(0.0, world.height))
        theta = float(rng.uniform(-math.pi, math.pi))
        if world.is_free(x, y, clearance):
            poses.append(Pose(x, y, theta))
    return poses
