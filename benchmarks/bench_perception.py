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
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Callable

import numpy as np

from tsrrlca.perception import default_classifier, perceive
from tsrrlca.perception.evaluation import evaluate_map
from tsrrlca.perception.percept import frame_geometry
from tsrrlca.perception.place import DEFAULT_MODEL_PATH, PlaceClassifier
from tsrrlca.perception.sampling import random_free_poses
from tsrrlca.sim.mapfile import bundled_map
from tsrrlca.sim.sensors import Scan, read_scan

MAPS = ("map1", "map2")


def frame_times(work: Callable[[Scan], object], scans: list[Scan], repeats: int) -> np.ndarray:
    """``(F,)`` seconds per frame: the fastest of ``repeats`` runs of ``work`` on each scan."""
    best = np.full(len(scans), np.inf)
    for _ in range(repeats):
        for i, scan in enumerate(scans):
            started = time.perf_counter()
            work(scan)
            best[i] = min(best[i], time.perf_counter() - started)
    return best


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
    for k, name in enumerate(MAPS):
        world = bundled_map(name)
        rng = np.random.default_rng(100 + k)
        scans += [
            read_scan(p, world.segments, rng=rng) for p in random_free_poses(world, frames, rng)
        ]
    note = (
        f"{len(scans)} noisy frames of {' and '.join(MAPS)}, fastest of {repeats} per frame; "
        f"{model}"
    )

    def landmarks(scan: Scan) -> object:
        return frame_geometry(scan).landmarks

    def place(scan: Scan) -> object:
        return classifier.classify_features(frame_geometry(scan).place_features())

    whole = frame_times(lambda s: perceive(s, classifier=classifier), scans, repeats) * 1e3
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
            "benchmark": "perception: landmarks only (discontinuities, walls, corners, sonar), "
            "median",
            "value": float(np.median(only_landmarks)),
            "unit": "ms",
            "note": note,
        },
    ]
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
        result = evaluate_map(bundled_map(name), poses=eval_poses, seed=0, classifier=classifier)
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


if __name__ == "__main__":
    for row in run(quick=True):
        print(f"{row['benchmark']}: {row['value']:.3f} {row['unit']} ({row['note']})")
