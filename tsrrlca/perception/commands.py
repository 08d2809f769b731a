"""Sub-commands for perception: ``perceive``, ``train-place`` and ``eval-perception``.

``perceive --map FILE --robot X,Y,THETA_DEG [-o overlay.png]`` reads one scan at a pose and
prints its landmarks as Table 1 of the paper (N, DL, thetaL, A, T), the doors and the place;
``-o`` draws them over the scan. ``perceive --log FILE --scan N`` does the same for scan ``N`` of
a real CARMEN laser log (:mod:`tsrrlca.perception.logs`). ``train-place --map FILE -o
MODEL.json`` trains the place classifier on a map's labelled regions. ``eval-perception --map
FILE`` measures landmarks and place against the map's ground truth at random free poses
(``--doors prolog``, the default, measures the doors of the r-state; ``--doors perception``
those of perception's door finder). ``FILE`` may also be the name of a bundled map (``map1``,
``map2``, ``map3``). Every random draw comes from ``--seed``.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from tsrrlca.arguments import add_seed_argument, positive_int
from tsrrlca.errors import TsrrlcaError
from tsrrlca.sim.commands import parse_robot_pose


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``perceive``, ``train-place`` and ``eval-perception`` to the command line."""
    from tsrrlca.perception.config import DEFAULT_CLUSTERS, DEFAULT_TRAINING_POSES, PLACE_MODELS

    def add_place_model(parser: argparse.ArgumentParser, what: str) -> None:
        parser.add_argument(
            "--place-model",
            choices=PLACE_MODELS,
            default="clusters",
            help=f"{what}: the k-means clusters (default, as every r-state), the random forest "
            "over geometric features trained on Map 1 (forest), or the forest trained on Map 1 "
            "and random floor plans with the channel features and the door predicate "
            "(buildings; docs/perception.md, Place)",
        )

    perceive = subparsers.add_parser(
        "perceive",
        help="landmarks (Table 1) and place of one scan at a pose, or of a real logged scan",
        description=(
            "Read the laser and sonars at a pose of a map (--map, --robot), or take scan N of a "
            "real laser log (--log, --scan; CARMEN format, no sonars, ranges beyond 8 m read as "
            "nothing), print the natural landmarks in the layout of the paper's Table 1 (N, DL "
            "m, thetaL deg, A, T), the doors and the place; optionally draw them over the scan. "
            "Write negative values as --robot=-1,2,90."
        ),
    )
    perceive.add_argument("--map", help="map file (YAML) or bundled map name")
    perceive.add_argument(
        "--robot",
        type=parse_robot_pose,
        metavar="X,Y,THETA_DEG",
        help="robot pose: position in metres, heading in degrees (counter-clockwise from +x)",
    )
    perceive.add_argument(
        "--log",
        type=Path,
        help="a real laser log instead of a map: CARMEN (.log, .log.gz) or a ROS bag (the one "
        "sensor_msgs/LaserScan topic)",
    )
    perceive.add_argument(
        "--scan",
        type=int,
        default=0,
        metavar="N",
        help="with --log: the scan to perceive, 0-based among the log's laser lines (default 0)",
    )
    perceive.add_argument("-o", "--output", type=Path, help="overlay picture to write (.png)")
    add_seed_argument(perceive, "the sensor noise")
    perceive.add_argument(
        "--no-noise", action="store_true", help="noise-free readings instead of seeded noise"
    )
    perceive.add_argument(
        "--model", type=Path, help="place model (default: the one trained on Map 1)"
    )
    add_place_model(perceive, "the committed place model, unless --model is given")
    perceive.set_defaults(func=_perceive)

    train = subparsers.add_parser(
        "train-place",
        help="train the place classifier on a map's labelled regions",
        description=(
            "Cluster the features of noisy scans at random free poses of a map (k-means) and "
            "name each cluster by the majority labelled place of its scans; write the model."
        ),
    )
    train.add_argument("--map", required=True, help="map file (YAML) or bundled map name")
    train.add_argument(
        "--poses",
        type=positive_int,
        default=DEFAULT_TRAINING_POSES,
        help="scans to train on (default %(default)s)",
    )
    train.add_argument(
        "--clusters",
        type=positive_int,
        default=DEFAULT_CLUSTERS,
        help="k-means clusters (default %(default)s)",
    )
    add_seed_argument(train)
    train.add_argument("-o", "--output", required=True, type=Path, help="model to write (.json)")
    add_place_model(train, "the kind of model to train (forest: --poses and --clusters unused)")
    train.set_defaults(func=_train_place)

    evaluate = subparsers.add_parser(
        "eval-perception",
        help="precision/recall of doors, corners, walls and place accuracy on a map",
        description=(
            "Perceive noisy scans at random free poses of a map and compare with what the map "
            "says is visible: precision and recall of doors, corners and walls, place accuracy "
            "and confusion matrix. Matching rules: docs/perception.md."
        ),
    )
    evaluate.add_argument("--map", help="map file (YAML) or bundled map name")
    evaluate.add_argument(
        "--log",
        type=Path,
        help=(
            "a real CARMEN laser log instead of a map: the place of every scan (it has no "
            "ground truth), counted and, with -o, drawn along the robot's path"
        ),
    )
    evaluate.add_argument(
        "-o", "--output", type=Path, help="with --log: the picture of the places (.png)"
    )
    evaluate.add_argument(
        "--poses", type=positive_int, default=500, help="random poses (default %(default)s)"
    )
    add_seed_argument(evaluate)
    evaluate.add_argument(
        "--doors",
        choices=("prolog", "perception"),
        default="prolog",
        help=(
            "doors to measure: the r-state's (the Prolog relation door/2 over the frame's "
            "landmarks and walls; default) or perception's door finder"
        ),
    )
    evaluate.add_argument("--json", action="store_true", help="print one JSON object")
    evaluate.add_argument(
        "--model", type=Path, help="place model (default: the one trained on Map 1)"
    )
    add_place_model(evaluate, "the committed place model, unless --model is given")
    evaluate.set_defaults(func=_eval_perception)


def _load_map(name: str):
    from tsrrlca.sim.mapfile import load_map, resolve_map_path

    return load_map(resolve_map_path(name))


def _classifier(path: Path | None, place_model: str = "clusters"):
    """The place model of ``--model FILE`` (either kind, by its format), else the committed one
    named by ``--place-model``."""
    from tsrrlca.perception.percept import place_classifier
    from tsrrlca.perception.place import PlaceClassifier
    from tsrrlca.perception.place_forest import FOREST_FORMAT, ForestClassifier

    if path is None:
        return place_classifier(place_model)
    try:
        forest = FOREST_FORMAT in path.read_text(encoding="utf-8")[:200]
    except OSError:
        forest = False
    return ForestClassifier.load(path) if forest else PlaceClassifier.load(path)


def _perceive(args: argparse.Namespace) -> int:
    import numpy as np

    from tsrrlca.perception.overlay import draw_analysis, landmark_table
    from tsrrlca.perception.percept import analyse
    from tsrrlca.sim.sensors import read_scan

    if args.log is not None:
        if args.map is not None or args.robot is not None:
            raise TsrrlcaError("perceive: give either --log or --map with --robot, not both")
        return _perceive_log(args)
    if args.map is None or args.robot is None:
        raise TsrrlcaError("perceive: --map and --robot are needed (or --log)")
    world = _load_map(args.map)
    pose = args.robot
    if not (0.0 <= pose.x <= world.width and 0.0 <= pose.y <= world.height):
        raise TsrrlcaError(
            f"--robot: ({pose.x}, {pose.y}) is outside map {world.name!r} "
            f"(0..{world.width} x 0..{world.height} m)"
        )
    rng = None if args.no_noise else np.random.default_rng(args.seed)
    scan = read_scan(pose, world.segments, rng=rng)
    analysis = analyse(scan, classifier=_classifier(args.model, args.place_model))
    percept = analysis.percept
    heading = math.degrees(pose.theta)
    noise = "noise-free" if args.no_noise else f"noise seed {args.seed}"
    print(f"{world.name} at x={pose.x:.2f} m, y={pose.y:.2f} m, theta={heading:.1f} deg ({noise})")
    _print_percept(percept, landmark_table)
    truth = world.place_at(pose.x, pose.y)
    truth_text = truth.value if truth is not None else "outside every region"
    print(f"place: {percept.place.value} (map region: {truth_text})")
    if args.output is not None:
        title = f"{world.name}  x={pose.x:.2f} y={pose.y:.2f} theta={heading:.0f} deg"
        path = draw_analysis(analysis, args.output, world=world, pose=pose, title=title)
        print(f"wrote {path}")
    return 0


def _print_percept(percept, landmark_table) -> None:
    print(landmark_table(percept.landmarks))
    for door, (right, left) in zip(percept.doors, percept.door_indices(), strict=True):
        n_right, n_left = right + 1, left + 1
        print(
            f"door: landmarks {n_right} (r) and {n_left} (l), {door.distance:.2f} m at "
            f"{door.angle_deg:.2f} deg, {door.width:.2f} m wide"
        )


def _perceive_log(args: argparse.Namespace) -> int:
    from tsrrlca.perception.logs import read_log
    from tsrrlca.perception.overlay import draw_analysis, landmark_table
    from tsrrlca.perception.percept import analyse

    scans = read_log(args.log).scans
    if not 0 <= args.scan < len(scans):
        raise TsrrlcaError(
            f"--scan: {args.scan} is not a scan of {args.log} "
            f"(it has {len(scans)}: 0..{len(scans) - 1})"
        )
    logged = scans[args.scan]
    analysis = analyse(logged.scan, classifier=_classifier(args.model, args.place_model))
    pose, beams = logged.pose, len(logged.scan.laser_ranges)
    print(
        f"{args.log.name} scan {args.scan} (line {logged.line}, {beams} beams, no sonars) at "
        f"x={pose.x:.2f} m, y={pose.y:.2f} m, theta={math.degrees(pose.theta):.1f} deg in the "
        "log's frame"
    )
    _print_percept(analysis.percept, landmark_table)
    print(f"place: {analysis.percept.place.value}")
    if args.output is not None:
        title = f"{args.log.name}  scan {args.scan}"
        path = draw_analysis(analysis, args.output, title=title)
        print(f"wrote {path}")
    return 0


def _train_place(args: argparse.Namespace) -> int:
    from tsrrlca.perception.training import (
        train_buildings_classifier,
        train_forest_classifier,
        train_place_classifier,
    )

    world = _load_map(args.map)
    if args.place_model == "buildings":
        model = train_buildings_classifier(world, seed=args.seed)
        what = (
            f"a forest on {model.info['scans']} scans of {world.name}, stretched copies and "
            f"{2 * model.info['floor_plans']} floor plans (seed {args.seed}): "
        )
    elif args.place_model == "forest":
        model = train_forest_classifier(world, seed=args.seed)
        what = (
            f"a forest on {model.info['scans']} scans of {world.name} and stretched copies "
            f"(seed {args.seed}): "
        )
    else:
        model = train_place_classifier(
            world, poses=args.poses, seed=args.seed, clusters=args.clusters
        )
        what = (
            f"on {args.poses} scans of {world.name} (seed {args.seed}): "
            f"{len(model.places)} clusters, "
        )
    model.save(args.output)
    print(
        f"trained {what}training accuracy {model.info['training_accuracy']:.3f}; "
        f"wrote {args.output}"
    )
    return 0


def _eval_perception(args: argparse.Namespace) -> int:
    from tsrrlca.perception.evaluation import evaluate_map, format_evaluation
    from tsrrlca.pipeline import rstate_door_reader
    from tsrrlca.relational.prolog import bridge

    if args.log is not None:
        if args.map is not None:
            raise TsrrlcaError("eval-perception: give either --map or --log, not both")
        return _eval_log(args)
    if args.map is None:
        raise TsrrlcaError("eval-perception: --map is needed (or --log)")
    world = _load_map(args.map)
    result = evaluate_map(
        world,
        poses=args.poses,
        seed=args.seed,
        classifier=_classifier(args.model, args.place_model),
        door_source=args.doors,
        doors=rstate_door_reader(bridge()) if args.doors == "prolog" else None,
    )
    if args.json:
        print(json.dumps(result.as_dict(), sort_keys=False))
    else:
        print(format_evaluation(result, seed=args.seed))
    return 0


def _eval_log(args: argparse.Namespace) -> int:
    from collections import Counter

    import numpy as np

    from tsrrlca.perception.logs import read_log
    from tsrrlca.perception.overlay import draw_log_places
    from tsrrlca.perception.percept import analyse
    from tsrrlca.vocabulary import Place

    classifier = _classifier(args.model, args.place_model)
    scans = read_log(args.log).scans
    places, clouds = [], []
    for logged in scans:
        analysis = analyse(logged.scan, classifier=classifier)
        places.append(analysis.percept.place.value)
        laser, pose = analysis.laser, logged.pose
        clouds.append(pose.to_map_frame(laser.points()[laser.echo]))
    counts = Counter(places)
    if args.json:
        print(json.dumps({"log": str(args.log), "scans": len(scans), "places": dict(counts)}))
    else:
        print(f"{args.log.name}: {len(scans)} scans, no ground truth; places:")
        for place in Place:
            share = counts[place.value] / max(len(scans), 1)
            print(f"  {place.value:17}{counts[place.value]:>5}  {share:6.1%}")
    if args.output is not None:
        poses = np.array([(s.pose.x, s.pose.y, s.pose.theta) for s in scans])
        title = f"{args.log.name}: the place of each of its {len(scans)} scans"
        print(f"wrote {draw_log_places(poses, clouds, places, args.output, title=title)}")
    return 0
