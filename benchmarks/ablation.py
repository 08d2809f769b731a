"""The ablation of docs/ablation.md: each lead on and off, on Map 1's held-out tasks and on the
validation buildings (never Maps 2 and 3, which stay for the final figures).

Every variant shares one set of demonstrations (20 + 20 on Map 1, the reproduction's), is
cloned and learned with the reproduction's default size (3 seeds, 6,000 iterations, 6 held-out
tasks), and then runs the reproduction's experiments on the maps given: the discrete and the
continuous policy with the automatic teacher on call, the continuous policy with no teacher at
all, the demonstrator and the flat baseline.

    .venv/bin/python benchmarks/ablation.py --work /tmp/ablation --variants paper,route
    .venv/bin/python benchmarks/ablation.py --list

Results go to WORK/VARIANT/ (the reproduction's layout) and a table per variant to
WORK/ablation.json and stdout. Stages already done are not redone.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tsrrlca.experiments import reproduce as rp  # noqa: E402

PAPER_KEY = ["doors", "walls@hit", "obstacles@hit"]
CLOSE_KEY = ["doors", "walls@close"]
NEAR_DOORS_KEY = ["doors@close", "walls@hit", "obstacles@hit"]

PAPER = {
    "key_elements": PAPER_KEY,
    "similar": False,
    "goal_relation": "far",
    "stuck": False,
    "learned_rstates": False,
}
ROUTE = {**PAPER, "goal_relation": "route"}
#: similar r-states for unknown ones while learning, progress reward, plain greedy
LEARN_SIMILAR = {**ROUTE, "similar": True, "progress_reward": 4.0, "learn_unknown": "similar"}
STEP_COST = {**LEARN_SIMILAR, "stuck": True, "step_reward": -1.0, "min_updates": 0}
NO_DOORS = {**STEP_COST, "key_elements": ["walls@hit", "obstacles@hit"]}
DEFAULT = {**STEP_COST, "min_updates": 1000}


def _v(base: dict[str, Any], **changes: Any) -> dict[str, Any]:
    return {**base, **changes}


#: ``doors-close-trail-steer``, the default before r-states met while learning (``learned``)
CHOSEN = _v(
    DEFAULT, stuck=False, key_elements=NEAR_DOORS_KEY, goal_relation="trail", safety="steer"
)


#: name -> (reproduction variant, what it changes); in the order they were measured
VARIANTS: dict[str, tuple[dict[str, Any], str]] = {
    "paper": (
        PAPER,
        "the paper's set-up: far goal, unknown r-states asked (teacher) or random (alone)",
    ),
    "stuck": (_v(PAPER, stuck=True), "+ ask when stuck"),
    "similar": (_v(PAPER, similar=True), "+ most similar r-state where one is unknown"),
    "route": (ROUTE, "+ the route's next sub-goal as the goal"),
    "route-similar": (_v(ROUTE, similar=True), "route + similar"),
    "route-similar-stuck": (_v(ROUTE, similar=True, stuck=True), "route + similar + stuck"),
    "route-similar-close": (
        _v(ROUTE, similar=True, key_elements=CLOSE_KEY),
        "route + similar, walls within 1.5 m in the key",
    ),
    "route-similar-close-stuck": (
        _v(ROUTE, similar=True, stuck=True, key_elements=CLOSE_KEY),
        "route + similar + stuck, walls within 1.5 m in the key",
    ),
    "route-progress": (
        _v(ROUTE, similar=True, progress_reward=4.0),
        "route + similar + a reward of 4 per metre of route gained",
    ),
    "route-progress-stuck": (
        _v(ROUTE, similar=True, stuck=True, progress_reward=4.0),
        "route + similar + progress reward + stuck",
    ),
    "route-learn-similar": (
        _v(LEARN_SIMILAR, min_updates=20),
        "route + similar while learning too + progress reward + baseline bootstrapping (20)",
    ),
    "step-cost": (
        STEP_COST,
        "route + similar while learning + progress reward + a step cost of -1, plain greedy",
    ),
    "route-nodoors": (
        NO_DOORS,
        "step-cost, with no doors in the key (the sub-goal leads through them)",
    ),
    "tsrrlca": (
        DEFAULT,
        "step-cost with the demonstrated choice kept below 1,000 updates (then asking when stuck)",
    ),
    "tsrrlca-nostuck": (
        _v(DEFAULT, stuck=False, learn_from="tsrrlca"),
        "the chosen default: tsrrlca without asking when stuck (the same learning runs)",
    ),
    "tsrrlca-safety": (
        _v(DEFAULT, safety="slow", learn_from="tsrrlca"),
        "tsrrlca with the laser safety layer under the policy",
    ),
    "tsrrlca-safety-nostuck": (
        _v(DEFAULT, stuck=False, safety="slow", learn_from="tsrrlca"),
        "the default with the safety layer (and without asking when stuck)",
    ),
    "safety-learned": (
        _v(DEFAULT, stuck=False, safety="slow", learn_safety="slow"),
        "the default with the safety layer in the loop while learning too",
    ),
    "tsrrlca-steer": (
        _v(DEFAULT, stuck=False, safety="steer", learn_from="tsrrlca"),
        "the default with the steering safety layer (swerve, not stop) under the policy",
    ),
    "doors-close": (
        _v(DEFAULT, stuck=False, key_elements=NEAR_DOORS_KEY),
        "the default with only the doors within 1.5 m in the key",
    ),
    "doors-close-steer": (
        _v(
            DEFAULT,
            stuck=False,
            key_elements=NEAR_DOORS_KEY,
            safety="steer",
            learn_from="doors-close",
        ),
        "doors-close with the steering safety layer under the policy",
    ),
    "trail": (
        _v(DEFAULT, stuck=False, goal_relation="trail"),
        "the default with following relating to the latest point of the target's trail in sight",
    ),
    "trail-steer": (
        _v(DEFAULT, stuck=False, goal_relation="trail", safety="steer", learn_from="trail"),
        "trail with the steering safety layer under the policy",
    ),
    "doors-close-trail-steer": (CHOSEN, "trail-steer with only the doors within 1.5 m in the key"),
    "learned": (
        _v(CHOSEN, learned_rstates=True, learn_from="doors-close-trail-steer"),
        "doors-close-trail-steer acting in r-states met while learning (not in the DB) on the "
        "policy's own Q-values",
    ),
    "learned-stuck": (
        _v(CHOSEN, stuck=True, learned_rstates=True, learn_from="doors-close-trail-steer"),
        "learned with the teacher also asked when a run makes no progress",
    ),
    "follow-standstill": (
        _v(CHOSEN, learned_rstates=True, follow_standstill=True),
        "doors-close-trail-steer with standing still among a following robot's r-actions",
    ),
    "hold-turn": (
        _v(
            CHOSEN,
            stuck=True,
            learned_rstates=True,
            hold_turn=3,
            learn_from="doors-close-trail-steer",
        ),
        "learned-stuck keeping a turn on the spot for up to 3 steps against turning back",
    ),
    "all-registers": (
        _v(
            CHOSEN,
            stuck=True,
            learned_rstates=True,
            lwr_registers="all",
            learn_from="doors-close-trail-steer",
        ),
        "learned-stuck with the continuous action regressed over every register of the r-state "
        "(the paper's reading), not only those with the chosen r-action",
    ),
    "setup": (
        rp.SETUPS["tsrrlca"],
        "the project's set-up as the reproduction runs it (tsrrlca reproduce --setup tsrrlca)",
    ),
    "front-walls": (
        _v(rp.SETUPS["tsrrlca"], key_elements=[*NEAR_DOORS_KEY, "walls@close:front"]),
        "setup with the walls within 1.5 m in front of the robot in the key",
    ),
    "ahead-walls": (
        _v(
            rp.SETUPS["tsrrlca"],
            key_elements=[*NEAR_DOORS_KEY, "walls@close:front+left-front+right-front"],
        ),
        "setup with the walls within 1.5 m in front and to the front left and right in the key",
    ),
    "similar-close": (
        _v(PAPER, similar=True, key_elements=CLOSE_KEY),
        "the earlier variant: far goal, similar, walls within 1.5 m",
    ),
}
VALIDATION = ["map1", "maps/validation/val1.yaml", "maps/validation/val2.yaml"]


def prepare(work: Path, name: str, variant: dict[str, Any]) -> Path:
    """The variant's directory, with the shared demonstrations, its DB and the flat baseline."""
    common = work / "common"
    size = rp.SIZES["default"]
    rp.record_stage(common, size, 2010)
    out = work / name
    out.mkdir(parents=True, exist_ok=True)
    if not (out / "traces").exists():
        (out / "traces").symlink_to((common / "traces").resolve())
    source = variant.get("learn_from")
    if source is not None:  # the same learning runs as another variant
        for part in ("db", "learning"):
            if not (out / part).exists():
                (out / part).symlink_to((work / source / part).resolve())
    if not all((out / "db" / task / "trace_db.journal").exists() for task in rp.TASKS):
        rp.clone_stage(out, variant["goal_relation"], rp.keyed_bridge(variant["key_elements"]))
    rp.baseline_stage(out, variant.get("goal_relation", "far"))
    return out


def summarise(
    learning: list[dict[str, Any]], rows: list[dict[str, Any]], maps: list[str]
) -> dict[str, Any]:
    table: dict[str, Any] = {"stage1": {}, "maps": {}}
    for task in sorted({r["task"] for r in learning}):
        runs = [r for r in learning if r["task"] == task]
        table["stage1"][task] = {
            "final_success": [r["final_success"] for r in runs],
            "iterations_to_90": [r["iterations_to_90"] for r in runs],
        }
    for map_name in maps:
        label = rp.map_label(map_name)
        for task in rp.TASKS:
            cell: dict[str, Any] = {}
            for policy in ("discrete", "continuous", "alone", "flat"):
                sel = [
                    r
                    for r in rows
                    if r["map"] == label and r["task"] == task and r["policy"] == policy
                ]
                if not sel:
                    continue
                cell[policy] = {
                    "success": float(np.mean([r["success"] for r in sel])),
                    "hits": float(np.mean([r["hits"] for r in sel])),
                    "guidance": float(np.mean([r.get("guidance", 0) for r in sel])),
                    "unknown_steps": float(
                        np.mean([r.get("unknown_fraction", np.nan) for r in sel])
                    ),
                }
            # guidance per map and task as Table 3: summed over the tasks, mean over seeds
            seeds = sorted({r["seed"] for r in rows})
            both = [
                sum(
                    r.get("guidance", 0)
                    for r in rows
                    if r["map"] == label
                    and r["task"] == task
                    and r["seed"] == s
                    and r["policy"] in ("discrete", "continuous")
                )
                for s in seeds
            ]
            cell["table3"] = float(np.mean(both)) if both else None
            table["maps"][f"{label}/{task}"] = cell
    return table


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--work", type=Path, help="where the runs go (needed unless --list)")
    parser.add_argument("--variants", default="paper,route-similar-stuck")
    parser.add_argument("--maps", default=",".join(VALIDATION))
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--tasks-per-map", type=int, default=10)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--learn-only", action="store_true")
    parser.add_argument("--tasks", default=",".join(rp.TASKS), help="tasks to learn and run")
    parser.add_argument("--list", action="store_true")
    args = parser.parse_args(argv)
    if args.list:
        for name, (variant, what) in VARIANTS.items():
            print(f"{name:28} {what}  {variant}")
        return 0
    if args.work is None:
        parser.error("--work is needed to run variants")
    maps = [m for m in args.maps.split(",") if m]
    if any(rp.map_label(m) in ("map2", "map3") for m in maps):
        print("ablation: Maps 2 and 3 are for the final figures, not for choosing", file=sys.stderr)
        return 2
    size = replace(rp.SIZES["default"], seeds=args.seeds, tasks_per_map=args.tasks_per_map)
    seeds = [2010 + k for k in range(args.seeds)]
    results_path = args.work / "ablation.json"
    results = json.loads(results_path.read_text()) if results_path.exists() else {}
    for name in args.variants.split(","):
        variant, what = VARIANTS[name]
        started = time.perf_counter()
        out = prepare(args.work, name, variant)
        tasks = [t for t in args.tasks.split(",") if t]
        jobs = [
            (rp.learn_job, (str(out), task, "tsrrlca", seed, size, variant))
            for task in tasks
            for seed in seeds
        ]
        learning = rp.run_jobs(jobs, args.workers, None, lambda i, r: None)
        rows: list[dict[str, Any]] = []
        if not args.learn_only:
            jobs = [
                (rp.experiment_job, (str(out), m, task, seed, size, 2010, variant))
                for m in maps
                for task in tasks
                for seed in seeds
            ]
            for group in rp.run_jobs(jobs, args.workers, None, lambda i, r: None):
                rows.extend(group)
        table = summarise(learning, rows, [] if args.learn_only else maps)
        table["variant"] = {k: v for k, v in variant.items() if k != "learn_from"}
        table["what"] = what
        table["seconds"] = time.perf_counter() - started
        results[name] = table
        args.work.mkdir(parents=True, exist_ok=True)
        results_path.write_text(json.dumps(results, indent=1))
        print(f"== {name}: {what} ({table['seconds']:.0f} s)")
        for task, s1 in table["stage1"].items():
            print(f"  stage 1 {task}: final {s1['final_success']} to-90 {s1['iterations_to_90']}")
        for where, cell in table["maps"].items():
            parts = [
                f"{p} {c['success']:.2f} (hits {c['hits']:.1f}, guid {c['guidance']:.1f})"
                for p, c in cell.items()
                if isinstance(c, dict)
            ]
            print(f"  {where}: " + "; ".join(parts) + f"; table3 {cell['table3']}")
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
