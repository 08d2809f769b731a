"""The place along paths: one frame's place against the vote of the last frames.

``eval-perception`` measures the place at random poses, one frame each. A robot's frames come
in order along its path, and :mod:`tsrrlca.perception.place_filter` votes over the last ones.
This measures both on sequences:

* **simulated paths**: a robot driving planned paths between random free points of a map,
  one noisy frame every 0.25 m (0.5 m/s, the paper's 0.5 s period), heading along the path;
  the truth is the map's labelled region of each pose (in-door recall: the door poses' share
  called in-door);
* **real logs** (CARMEN, given on the command line): labelled as in docs/perception.md (ACES:
  a corridor throughout, right when corridor or intersection; Orebro: the office a room, the
  rest a corridor; Freiburg 101: the hall a room, its south alcove left out).

::

    python benchmarks/bench_perception_places.py [--model clusters|forest|buildings]
        [--paths N] [--door-rule] [--door-memory M ...] [--log FILE ...]

``--door-memory M`` adds, for each ``M`` (m), the rows of a :class:`PlaceFilter` that keeps
``in-door`` while the robot has travelled at most ``M`` since the last in-door frame (the
distance travelled between frames from the poses: the path's, or the log's odometry).

Paths are drawn from seed 0 on Map 1 and on the validation maps, Maps 2 and 3 last.
"""

from __future__ import annotations

import argparse
import itertools
import math
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from tsrrlca.perception.config import PerceptionConfig
from tsrrlca.perception.logs import read_carmen_log
from tsrrlca.perception.percept import analyse, place_classifier
from tsrrlca.perception.place import between_jambs
from tsrrlca.perception.place_filter import smooth_places
from tsrrlca.perception.sampling import random_free_poses
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.mapfile import load_map, resolve_map_path
from tsrrlca.sim.maps import Map
from tsrrlca.sim.sensors import read_scan
from tsrrlca.traces.planner import Planner, PlanningError, resample_path
from tsrrlca.vocabulary import Place

MAPS = ("map1", "maps/validation/val1.yaml", "maps/validation/val2.yaml", "map2", "map3")
WINDOWS = (1, 3, 5, 7, 9)
FRAME_SPACING = 0.25
CORRIDOR_LIKE = (Place.CORRIDOR, Place.INTERSECTION)
PASSTHROUGH: list[Place] = [Place.DOOR]


def path_poses(world: Map, paths: int, rng: np.random.Generator) -> list[list[Pose]]:
    """``paths`` planned paths between random free points, as poses 0.25 m apart."""
    planner = Planner(world)
    found: list[list[Pose]] = []
    while len(found) < paths:
        a, b = random_free_poses(world, 2, rng, clearance=0.4)
        try:
            path = planner.plan(np.array([a.x, a.y]), np.array([b.x, b.y]))
        except PlanningError:
            continue
        path = resample_path(path, FRAME_SPACING)
        if len(path) < 4:
            continue
        step = np.diff(path, axis=0)
        headings = np.arctan2(step[:, 1], step[:, 0])
        found.append(
            [
                Pose(float(x), float(y), float(h))
                for (x, y), h in zip(path[:-1], headings, strict=True)
            ]
        )
    return found


def travelled(poses: Sequence[Pose]) -> list[float]:
    """The distance (m) from each pose's predecessor to it (0 for the first)."""
    return [0.0] + [math.hypot(b.x - a.x, b.y - a.y) for a, b in itertools.pairwise(poses)]


def map_sequences(
    world: Map, paths: int, seed: int, place_of: Callable
) -> list[tuple[list[Place], list[Place | None], list[float]]]:
    """``(places, truths, travelled)`` of each path's frames."""
    rng = np.random.default_rng(seed)
    sequences = []
    for poses in path_poses(world, paths, rng):
        scans = [read_scan(p, world.segments, rng=rng) for p in poses]
        places = [place_of(s) for s in scans]
        truth = [world.place_at(p.x, p.y) for p in poses]
        sequences.append((places, truth, travelled(poses)))
    return sequences


def accuracy(
    sequences, window: int, door_memory: float | None = None
) -> tuple[float, float | None, float | None]:
    """Place accuracy, in-door recall and in-door precision of the filtered places over all
    frames."""
    right = total = door_right = doors = called_door = 0
    for places, truth, moved in sequences:
        smoothed = smooth_places(places, window, PASSTHROUGH, door_memory, moved)
        for got, want in zip(smoothed, truth, strict=True):
            if want is None:
                continue
            total += 1
            right += got == want
            called_door += got == Place.DOOR
            if want == Place.DOOR:
                doors += 1
                door_right += got == Place.DOOR
    return (
        right / max(total, 1),
        door_right / doors if doors else None,
        door_right / called_door if called_door else None,
    )


def log_truth(name: str, pose: Pose) -> str | None:
    """``"corridor"``, ``"room"`` or None (left out) for a pose of one of the three logs."""
    if name.startswith("aces"):
        return "corridor"
    if name.startswith("orebro"):
        inside = -4.5 <= pose.x <= 2.7 and -12.5 <= pose.y <= 1.0
        return "room" if inside else "corridor"
    if name.startswith("freiburg"):
        alcove = -5.5 <= pose.x <= 4.5 and -1.0 <= pose.y <= 1.8
        return None if alcove else "room"
    raise ValueError(f"{name}: no labels for this log")


def log_accuracy(
    places: Sequence[Place],
    truth: Sequence[str | None],
    window: int,
    door_memory: float | None = None,
    moved: Sequence[float] | None = None,
) -> float:
    right = total = 0
    smoothed = smooth_places(places, window, PASSTHROUGH, door_memory, moved)
    for got, want in zip(smoothed, truth, strict=True):
        if want is None:
            continue
        total += 1
        right += (got in CORRIDOR_LIKE) if want == "corridor" else (got == Place.ROOM)
    return right / max(total, 1)


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="clusters")
    parser.add_argument("--paths", type=int, default=40)
    parser.add_argument("--log", nargs="*", default=[])
    parser.add_argument("--maps", nargs="*", default=list(MAPS))
    parser.add_argument("--passthrough", default="in-door", help="comma-separated places")
    parser.add_argument(
        "--door-rule",
        action="store_true",
        help="in-door whenever the door predicate holds (the robot between jambs, "
        "place.between_jambs), the model's place otherwise",
    )
    parser.add_argument(
        "--door-memory",
        nargs="*",
        type=float,
        default=[],
        metavar="M",
        help="also the rows with in-door kept over the frames within M m travelled after the "
        "last in-door frame (PlaceFilter's door_memory), one row per M",
    )
    args = parser.parse_args(argv)
    PASSTHROUGH[:] = [Place(p) for p in args.passthrough.split(",") if p]
    config = PerceptionConfig(place_model=args.model)
    classifier = place_classifier(args.model)

    def place_of(scan):
        analysis = analyse(scan, classifier=classifier, config=config)
        g = analysis.geometry
        if args.door_rule and between_jambs(g.segments, g.doors, g.discontinuities):
            return Place.DOOR
        return analysis.percept.place

    rule = "; in-door by the door predicate" if args.door_rule else ""
    print(f"place model {args.model}{rule}; windows {WINDOWS} (1: one frame's place)")
    memories: list[float | None] = [None, *args.door_memory]
    for name in args.maps:
        world = load_map(resolve_map_path(name))
        sequences = map_sequences(world, args.paths, 0, place_of)
        frames = sum(len(p) for p, _, _ in sequences)
        for memory in memories:
            cells = []
            for w in WINDOWS:
                acc, door, door_precision = accuracy(sequences, w, memory)
                cells.append(
                    f"{acc:.3f}"
                    + ("" if door is None else f" (door {door:.2f}")
                    + ("" if door_precision is None else f" p {door_precision:.2f})")
                )
            kept = "" if memory is None else f" door memory {memory:.2f} m:"
            print(f"{Path(name).stem:6s} {frames:5d} frames:{kept} " + " | ".join(cells))
    for log in args.log:
        scans = read_carmen_log(log)
        places = [place_of(s.scan) for s in scans]
        truth = [log_truth(Path(log).name, s.pose) for s in scans]
        moved = travelled([s.pose for s in scans])
        for memory in memories:
            cells = [f"{log_accuracy(places, truth, w, memory, moved):.3f}" for w in WINDOWS]
            kept = "" if memory is None else f" door memory {memory:.2f} m:"
            print(f"{Path(log).name}: {len(scans)} scans:{kept} " + " | ".join(cells))


if __name__ == "__main__":
    main()
