"""Perception speed per frame (landmarks + place) and, beside it, the accuracy it buys.

Frames are noisy scans at seeded random free poses of Map 1 and Map 2 (the training map and the
largest one). Each frame is perceived ``repeats`` times and its fastest time kept (the one least
disturbed by other work on the shared machine); the figures are the median and 90th percentile
over frames. The accuracy rows are ``eval-perception`` on fewer poses than the documented table
(docs/perception.md), with the same settings, so a faster detector cannot lose accuracy unseen.
Every row is measured with the place model committed now (``tsrrlca/perception/place_model.json``,
read when the benchmark runs), and its note names that model (training map, seed, clusters and
the first digits of the file's SHA-256), so a row kept from an earlier run shows which model
it measured.

Each frame's scan (laser + sonars at its pose) is simulated again and timed the same way
(fastest of ``repeats`` per frame, in passes taking turns with the passes perceiving the
frames), and a frame is also given as a ratio to the median scan: on a loaded machine the
ratio holds better than the single figures.

The rows "previous" time the detectors as they were before they were vectorized
(``tsrrlca/perception/reference.py``) on the same frames in the same run, interleaved frame by
frame, so the ratio holds on a loaded machine where the single figures do not. Real scans are
the five of ``tests/data/real-scans.log`` (three buildings; 180, 181 and 360 beams); the 180- and
360-beam rows are simulated frames at the same poses with the two lasers.

``python benchmarks/bench_perception.py --parts`` prints where a frame's time goes: each
detector, the Landmark objects, the place, as medians and as ratios to one scan of Map 1.

``python benchmarks/bench_perception.py --check`` compares the vectorized detectors with the
previous ones over the 500 ``eval-perception`` poses of Maps 1-3 and of the validation maps
(walls, corners, doors, place features and place must be identical; it prints the largest
difference in the landmarks' numbers).
"""

from __future__ import annotations

import hashlib
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from tsrrlca.perception import default_classifier, perceive
from tsrrlca.perception.evaluation import evaluate_map
from tsrrlca.perception.logs import read_carmen_log
from tsrrlca.perception.percept import frame_geometry
from tsrrlca.perception.place import DEFAULT_MODEL_PATH, PlaceClassifier
from tsrrlca.perception.reference import reference_geometry, reference_wall_landmark
from tsrrlca.perception.sampling import random_free_poses
from tsrrlca.pipeline import rstate_door_reader
from tsrrlca.relational.prolog import bridge
from tsrrlca.sim.mapfile import bundled_map, load_map, resolve_map_path
from tsrrlca.sim.sensors import LaserConfig, Scan, read_scan
from tsrrlca.vocabulary import LandmarkKind

MAPS = ("map1", "map2")
CHECK_MAPS = ("map1", "map2", "map3", "maps/validation/val1.yaml", "maps/validation/val2.yaml")
REAL_SCANS = Path(__file__).resolve().parents[1] / "tests" / "data" / "real-scans.log"

#: The clock of every timing here: the thread's CPU time, so that the time the process waits
#: for a core on a shared machine is not counted (the load still slows what runs).
CLOCK = time.thread_time


def frame_times(work: Callable[[Scan], object], scans: list[Scan], repeats: int) -> np.ndarray:
    """``(F,)`` seconds per frame: the fastest of ``repeats`` runs of ``work`` on each scan."""
    best = np.full(len(scans), np.inf)
    for _ in range(repeats):
        for i, scan in enumerate(scans):
            started = CLOCK()
            work(scan)
            best[i] = min(best[i], CLOCK() - started)
    return best


def paired_times(
    new: Callable[[Scan], object], old: Callable[[Scan], object], scans: list[Scan], repeats: int
) -> tuple[np.ndarray, np.ndarray]:
    """``(F,)`` seconds per frame of ``new`` and of ``old``, each the fastest of ``repeats``,
    the two run one after the other on each frame (the same load on both)."""
    best_new, best_old = np.full(len(scans), np.inf), np.full(len(scans), np.inf)
    for _ in range(repeats):
        for i, scan in enumerate(scans):
            started = CLOCK()
            new(scan)
            middle = CLOCK()
            old(scan)
            best_new[i] = min(best_new[i], middle - started)
            best_old[i] = min(best_old[i], CLOCK() - middle)
    return best_new, best_old


def alternating_times(
    work: Callable[[Scan], object],
    scans: list[Scan],
    other: Callable[[tuple], object],
    items: list[tuple],
    repeats: int,
) -> tuple[np.ndarray, np.ndarray]:
    """``(F,)`` seconds per frame of ``work`` and ``(I,)`` per item of ``other``, each the
    fastest of ``repeats``: a pass of one over all its inputs, then a pass of the other, in
    turn, so that both meet the machine's load over the same stretch of time and each runs
    with its own data in the caches."""
    best_work, best_other = np.full(len(scans), np.inf), np.full(len(items), np.inf)
    for _ in range(repeats):
        for i, scan in enumerate(scans):
            started = CLOCK()
            work(scan)
            best_work[i] = min(best_work[i], CLOCK() - started)
        for i, item in enumerate(items):
            started = CLOCK()
            other(item)
            best_other[i] = min(best_other[i], CLOCK() - started)
    return best_work, best_other


def model_note(classifier: PlaceClassifier) -> str:
    """Which place model the rows measured: the committed file, read now."""
    info = classifier.info
    digest = hashlib.sha256(DEFAULT_MODEL_PATH.read_bytes()).hexdigest()[:12]
    return (
        f"place model {DEFAULT_MODEL_PATH.name} ({info['k']} clusters, trained on "
        f"{info['map']} seed {info['seed']}, sha256 {digest})"
    )


def run(quick: bool) -> list[dict]:
    frames, repeats, eval_poses = (60, 2, 60) if quick else (300, 5, 300)
    classifier = default_classifier()
    model = model_note(classifier)
    rows: list[dict] = []
    scans: list[Scan] = []
    sensing: list[tuple] = []  # (pose, segments, generator) of each frame, to time its scan
    for k, name in enumerate(MAPS):
        world = bundled_map(name)
        rng = np.random.default_rng(100 + k)
        poses = random_free_poses(world, frames, rng)
        scans += [read_scan(p, world.segments, rng=rng) for p in poses]
        sensing += [(p, world.segments, rng) for p in poses]
    note = (
        f"{len(scans)} noisy frames of {' and '.join(MAPS)}, fastest of {repeats} per frame; "
        f"{model}"
    )

    def landmarks(scan: Scan) -> object:
        return frame_geometry(scan).landmarks

    def place(scan: Scan) -> object:
        return classifier.classify_features(frame_geometry(scan).place_features())

    def previous(scan: Scan) -> object:
        return classifier.classify_features(reference_geometry(scan).place_features())

    # passes perceiving every frame and passes simulating every frame's scan again, in turn
    whole, rescan = alternating_times(
        lambda s: perceive(s, classifier=classifier),
        scans,
        lambda f: read_scan(f[0], f[1], rng=f[2]),
        sensing,
        repeats,
    )
    whole *= 1e3
    scan_ms = float(np.median(rescan)) * 1e3
    only_landmarks = frame_times(landmarks, scans, repeats) * 1e3
    rows += [
        {
            "benchmark": "perception: perceive one frame (landmarks + place), median",
            "value": float(np.median(whole)),
            "unit": "ms",
            "note": note,
        },
        {
            "benchmark": "perception: perceive one frame (landmarks + place), 90th percentile",
            "value": float(np.percentile(whole, 90)),
            "unit": "ms",
            "note": note,
        },
        {
            "benchmark": "perception: perceive one frame / one simulated scan, medians",
            "value": float(np.median(whole)) / scan_ms,
            "unit": "ratio",
            "note": f"each frame's scan simulated again (laser + sonars), {scan_ms:.3f} ms, "
            f"fastest of {repeats} per frame, in passes taking turns with the frames'; "
            "goal 0.25 ms a frame",
        },
        {
            "benchmark": "perception: landmarks only (discontinuities, walls, corners, sonar), "
            "median",
            "value": float(np.median(only_landmarks)),
            "unit": "ms",
            "note": note,
        },
    ]
    new, old = paired_times(place, previous, scans, repeats)
    rows += [
        {
            "benchmark": "perception: detectors + place, vectorized / previous, median",
            "value": float(np.median(new) / np.median(old)),
            "unit": "ratio",
            "note": f"{float(np.median(new)) * 1e3:.3f} ms / {float(np.median(old)) * 1e3:.3f} "
            f"ms, paired per frame; {note}",
        },
    ]
    real = [s.scan for s in read_carmen_log(REAL_SCANS)]
    real_times = frame_times(place, real, repeats * 4)
    rows.append(
        {
            "benchmark": "perception: real scan / simulated frame (detectors + place), medians",
            "value": float(np.median(real_times) / np.median(new)),
            "unit": "ratio",
            "note": f"{float(np.median(real_times)) * 1e3:.3f} ms per real scan "
            f"({len(real)} scans of tests/data/real-scans.log, 180-360 beams, fastest of "
            f"{repeats * 4}) against the simulated frames above",
        }
    )
    beams180 = [scan for scan in real if len(scan.laser_ranges) == 180]
    if beams180:
        times180 = real_times[[len(scan.laser_ranges) == 180 for scan in real]]
        rows.append(
            {
                "benchmark": "perception: real 180-beam scan / simulated frame (detectors + "
                "place), medians",
                "value": float(np.median(times180) / np.median(new)),
                "unit": "ratio",
                "note": f"{float(np.median(times180)) * 1e3:.3f} ms per scan ({len(beams180)} "
                "ACES scans of tests/data/real-scans.log) against the simulated frames above",
            }
        )
    world = bundled_map(MAPS[0])
    rng = np.random.default_rng(7)
    poses = random_free_poses(world, frames // 2, rng)
    wide = {
        beams: [
            read_scan(p, world.segments, laser=LaserConfig(beams=beams), rng=rng) for p in poses
        ]
        for beams in (180, 360)
    }
    t180 = frame_times(place, wide[180], repeats)
    t360 = frame_times(place, wide[360], repeats)
    rows.append(
        {
            "benchmark": "perception: 360-beam / 180-beam laser, same poses, medians",
            "value": float(np.median(t360) / np.median(t180)),
            "unit": "ratio",
            "note": f"{float(np.median(t360)) * 1e3:.3f} / {float(np.median(t180)) * 1e3:.3f} "
            f"ms, {len(poses)} poses of {MAPS[0]}",
        }
    )
    if not quick:
        with_place = frame_times(place, scans, repeats) * 1e3
        rows.append(
            {
                "benchmark": "perception: detectors + place features + classify (no Landmark "
                "objects), median",
                "value": float(np.median(with_place)),
                "unit": "ms",
                "note": note,
            }
        )
    for name in MAPS if not quick else MAPS[1:]:
        result = evaluate_map(
            bundled_map(name),
            poses=eval_poses,
            seed=0,
            classifier=classifier,
            doors=rstate_door_reader(bridge()),
        )
        where = f"eval-perception --map {name} --poses {eval_poses} --seed 0; {model}"
        for kind, tally in (
            ("doors", result.doors),
            ("corners", result.corners),
            ("walls", result.walls),
        ):
            rows.append(
                {
                    "benchmark": f"perception accuracy {name}: {kind} precision",
                    "value": float(tally.precision or 0.0),
                    "unit": "fraction",
                    "note": where,
                }
            )
            rows.append(
                {
                    "benchmark": f"perception accuracy {name}: {kind} recall",
                    "value": float(tally.recall or 0.0),
                    "unit": "fraction",
                    "note": where,
                }
            )
        rows.append(
            {
                "benchmark": f"perception accuracy {name}: place accuracy",
                "value": float(result.place_accuracy or 0.0),
                "unit": "fraction",
                "note": where,
            }
        )
    return rows


def check(poses: int = 500) -> int:
    """Compare the vectorized detectors with the previous ones at the ``eval-perception``
    poses of every map of :data:`CHECK_MAPS`; 0 when walls, corners, doors, features and
    places are all identical."""
    classifier = default_classifier()
    frames = differing = 0
    worst = 0.0
    for name in CHECK_MAPS:
        world = load_map(resolve_map_path(name))
        rng = np.random.default_rng(0)
        for pose in random_free_poses(world, poses, rng):
            scan = read_scan(pose, world.segments, rng=rng)
            new, old = frame_geometry(scan), reference_geometry(scan)
            f_new, f_old = new.place_features(), old.place_features()
            same = (
                [(s.start.tolist(), s.end.tolist()) for s in new.segments]
                == [(s.start.tolist(), s.end.tolist()) for s in old.segments]
                and new.discontinuities == old.discontinuities
                and [p.tolist() for p in new.corner_points]
                == [p.tolist() for p in old.corner_points]
                and new.doors == old.doors
                and f_new.tolist() == f_old.tolist()
                and classifier.classify_features(f_new) == classifier.classify_features(f_old)
            )
            walls = [m for m in new.landmarks if m.kind == LandmarkKind.WALL]
            before = sorted((reference_wall_landmark(s) for s in old.segments), key=_angle)
            for a, b in zip(walls, before, strict=True):
                worst = max(worst, abs(a.distance - b.distance), abs(a.angle_deg - b.angle_deg))
            frames += 1
            differing += not same
    print(
        f"{frames} frames of {len(CHECK_MAPS)} maps: {differing} with other walls, corners, "
        f"doors, place features or place; wall landmarks within {worst:.2g} (m, deg)"
    )
    return 1 if differing else 0


def _angle(mark) -> float:
    return mark.angle_deg


def parts(frames: int = 150, repeats: int = 7) -> None:
    """Print the parts of one frame, each the median over ``frames`` noisy frames of each of
    :data:`MAPS` of its fastest of ``repeats`` (thread CPU clock), in microseconds and as a
    ratio to one simulated scan of Map 1 (laser + sonars) timed the same way in the same
    run: where a frame's time goes."""
    from tsrrlca.perception.corners import find_corner_points
    from tsrrlca.perception.discontinuities import find_discontinuities
    from tsrrlca.perception.doors import find_doors
    from tsrrlca.perception.obstacles import find_obstacles
    from tsrrlca.perception.readings import laser_readings, sonar_readings
    from tsrrlca.perception.walls import find_wall_segments

    classifier = default_classifier()
    scans: list[Scan] = []
    for k, name in enumerate(MAPS):
        world = bundled_map(name)
        rng = np.random.default_rng(100 + k)
        scans += [
            read_scan(p, world.segments, rng=rng) for p in random_free_poses(world, frames, rng)
        ]
    map1 = bundled_map(MAPS[0])
    rng = np.random.default_rng(5)
    poses = random_free_poses(map1, 50, rng)
    frame = []
    for scan in scans:
        laser, sonar = laser_readings(scan), sonar_readings(scan)
        frame.append((scan, laser, sonar, find_discontinuities(laser),
                      find_wall_segments(laser), frame_geometry(scan)))  # fmt: skip
    steps = {
        "one simulated scan of Map 1": None,
        "readings (laser and sonar cleaned)": lambda f: (
            laser_readings(f[0]),
            sonar_readings(f[0]),
        ),
        "discontinuities": lambda f: find_discontinuities(f[1]),
        "walls": lambda f: find_wall_segments(f[1]),
        "corners": lambda f: find_corner_points(f[4], f[1]),
        "obstacles (sonar)": lambda f: find_obstacles(f[2]),
        "doors": lambda f: find_doors(f[3], segments=f[4]),
        "Landmark objects (Table 1 order)": lambda f: f[5].landmarks,
        "place features": lambda f: f[5].place_features(),
        "place features + classify": lambda f: classifier.classify_features(f[5].place_features()),
        "perceive (the whole frame)": lambda f: perceive(f[0], classifier=classifier),
    }
    medians = {}
    for name, step in steps.items():
        if step is None:
            times = frame_times(
                lambda pose: read_scan(pose, map1.segments, rng=rng), poses, repeats
            )
        else:
            times = frame_times(step, frame, repeats)
        medians[name] = float(np.median(times))
    unit = medians["one simulated scan of Map 1"]
    for name, value in medians.items():
        print(f"| {name} | {value * 1e6:.1f} | {value / unit:.2f} |")


if __name__ == "__main__":
    if "--check" in sys.argv[1:]:
        sys.exit(check())
    if "--parts" in sys.argv[1:]:
        parts()
        sys.exit(0)
    for row in run(quick=True):
        print(f"{row['benchmark']}: {row['value']:.3f} {row['unit']} ({row['note']})")
