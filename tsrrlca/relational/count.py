"""How many distinct r-states does a map produce? Sample poses, perceive, describe, count.

For each of ``poses`` random free poses (uniform over the map's labelled free space, headings
uniform) the simulated laser and sonars are read (with their noise, from the given
generator), perception turns the scan into landmarks and a place, and the Prolog predicates
give the r-state for a fixed goal. Two poses are in the same r-state when their keys are
equal (``docs/relational.md``). The paper's RRL baseline counted 655 r-states on its Map 1
for the navigation task.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tsrrlca.perception import perceive
from tsrrlca.relational.prolog import PrologBridge, bridge
from tsrrlca.relational.rstate import FrameFacts, RStateKey
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.maps import Map
from tsrrlca.sim.sensors import read_scan


@dataclass(frozen=True)
class RStateCount:
    """The result of :func:`count_rstates`."""

    map_name: str
    poses: int
    goal: tuple[float, float]
    distinct: int
    """Distinct r-states (keys) over all poses."""
    distinct_without_goal: int
    """Distinct r-states once goal_position and goal_reached are left out."""
    distinct_descriptions: int
    """Distinct full descriptions (every element kind's nominal values, RState.description)."""
    distinct_per_place: dict[str, int] = field(default_factory=dict)
    poses_per_place: dict[str, int] = field(default_factory=dict)
    most_common: list[tuple[int, str]] = field(default_factory=list)
    """The five most frequent r-states: (poses, Table 2 notation)."""

    def to_json(self) -> dict[str, Any]:
        return {
            "map": self.map_name,
            "poses": self.poses,
            "goal": list(self.goal),
            "distinct_rstates": self.distinct,
            "distinct_rstates_without_goal": self.distinct_without_goal,
            "distinct_descriptions": self.distinct_descriptions,
            "distinct_rstates_per_place": self.distinct_per_place,
            "poses_per_place": self.poses_per_place,
            "most_common": [{"poses": n, "rstate": text} for n, text in self.most_common],
        }


def _without_goal(key: RStateKey) -> tuple:
    return key[:5]


def count_rstates(
    world: Map,
    poses: list[Pose],
    goal: tuple[float, float],
    rng: np.random.Generator | None,
    prolog: PrologBridge | None = None,
) -> RStateCount:
    """Count the distinct r-states of ``world`` seen from ``poses`` with goal ``goal`` (m).

    Args:
        world: the map.
        poses: robot poses (map frame).
        goal: the goal point (m, map frame) for goal_position and goal_reached.
        rng: the source of sensor noise; None reads noise-free scans.
        prolog: the bridge (default: the process's).
    """
    prolog = prolog or bridge()
    keys: Counter[RStateKey] = Counter()
    descriptions: set[RStateKey] = set()
    notation: dict[RStateKey, str] = {}
    poses_per_place: Counter[str] = Counter()
    for pose in poses:
        scan = read_scan(pose, world.segments, rng=rng)
        percept = perceive(scan)
        facts = FrameFacts(
            percept.landmarks, percept.place, pose, goal, wall_segments=percept.wall_ends()
        )
        rstate = prolog.rstate(facts)
        keys[rstate.key] += 1
        descriptions.add(rstate.description)
        notation.setdefault(rstate.key, rstate.notation())
        poses_per_place[rstate.place.value] += 1
    per_place: Counter[str] = Counter(key.place for key in keys)
    return RStateCount(
        map_name=world.name,
        poses=len(poses),
        goal=(float(goal[0]), float(goal[1])),
        distinct=len(keys),
        distinct_without_goal=len({_without_goal(k) for k in keys}),
        distinct_descriptions=len(descriptions),
        distinct_per_place=dict(sorted(per_place.items())),
        poses_per_place=dict(sorted(poses_per_place.items())),
        most_common=[(n, notation[k]) for k, n in keys.most_common(5)],
    )
