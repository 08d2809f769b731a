"""Stage 1 speed on Map 1: rQ-learning iterations per second and where an iteration's time goes.

Rows:

- ``tsrrlca.learning.rq_learning.learn`` (TS-RRLCA, navigation, and following for a third as
  many iterations) end to end, iterations per second without the held-out evaluations, on a
  DB cloned from 5 demonstrations (so the teacher is asked in r-states the DB lacks, as in a
  real run; in following it plans a route to the target each time), and the shares of the run
  that went to the simulator, perception + Prolog, and the rest (teacher, learning,
  bookkeeping);
- one iteration taken apart, the learner's operations done by hand on the same world: physics
  (one control step), the laser and sonar scan, perception, the Prolog predicates (what
  ``tsrrlca.pipeline.observe`` does after perception), and the learning itself (the r-actions
  offered, the epsilon-greedy choice, the Q update), each as a share of the sum; the fastest
  of repeated blocks;
- the grid baseline (RL) end to end: iterations per second without the evaluations.

``python benchmarks/bench_learning.py --profile`` prints a profile of learning instead
(cProfile of 1,000 iterations of ``learn`` after a first, unprofiled run of 200: the functions
with the most time of their own and of their callees, and the share of each part of the
project, the automatic teacher being ``tsrrlca.traces``).
"""

from __future__ import annotations

import json
import math
import tempfile
import time
from pathlib import Path

import numpy as np

from tsrrlca.learning.actions import ALL_RACTIONS, command_of
from tsrrlca.learning.cloning import clone_traces
from tsrrlca.learning.episodes import RelationalEnv, draw_task
from tsrrlca.learning.qtable import QTable
from tsrrlca.learning.rl_grid import RLConfig, learn_grid
from tsrrlca.learning.rq_learning import RQConfig, learn
from tsrrlca.perception import perceive
from tsrrlca.pipeline import frame_facts
from tsrrlca.relational.prolog import bridge
from tsrrlca.sim.mapfile import bundled_map
from tsrrlca.traces.demonstrator import Demonstrator
from tsrrlca.traces.recording import TaskSampler, record_traces

MAP = "map1"


def _learn_rows(db: Path, root: Path, iterations: int, task: str = "navigate") -> list[dict]:
    config = RQConfig(
        task=task,
        iterations=iterations,
        checkpoint_every=iterations,
        eval_every=iterations,
        eval_tasks=1,
    )
    learn(config, root / f"tsrrlca-{task}", db)
    timings = json.loads((root / f"tsrrlca-{task}" / "manifest.json").read_text())["timings"]
    learning = timings["wall"] - timings["evaluation"]
    note = f"{iterations} iterations, DB of 5 demonstrations, evaluations left out"
    name = "navigation" if task == "navigate" else "following"
    return [
        _row(
            f"TS-RRLCA rQ-learning iterations per second ({name})",
            iterations / learning,
            "iterations/s",
            note,
        ),
        _row(
            "  share: simulator (physics and scans)",
            100 * timings["simulation"] / learning,
            "%",
            "of learn() without evaluations",
        ),
        _row(
            "  share: perception and Prolog",
            100 * timings["perception_and_prolog"] / learning,
            "%",
            "observe(): landmarks, place, r-state predicates",
        ),
        _row(
            "  share: teacher, learning and bookkeeping",
            100 * timings["learning_and_bookkeeping"] / learning,
            "%",
            "teacher in unknown r-states, choice, update, checkpoints",
        ),
    ]


def _parts(steps: int, repeats: int) -> dict[str, float]:
    """Seconds per iteration of each part, from the fastest of ``repeats`` blocks."""
    building = bundled_map(MAP)
    prolog = bridge()
    sampler = TaskSampler(building, Demonstrator(building).planner())
    rng = np.random.default_rng(0)
    env = RelationalEnv(building, np.random.default_rng(1), prolog)
    qtable = QTable(-1.0)
    best: dict[str, float] | None = None
    for _ in range(repeats):
        totals = dict.fromkeys(("physics", "scan", "perception", "prolog", "learning"), 0.0)
        key = env.reset(draw_task(sampler, "navigate", rng))
        qtable.add(key, ALL_RACTIONS)
        for _ in range(steps):
            t0 = time.perf_counter()
            action = qtable.epsilon_greedy(key, 0.1, rng)
            t1 = time.perf_counter()
            result = env.world.step(*command_of(action))
            t2 = time.perf_counter()
            scan = env.world.scan()
            t3 = time.perf_counter()
            percept = perceive(scan)
            t4 = time.perf_counter()
            distance, bearing = env.goal_polar()
            rstate, _raction = prolog.rstate_raction(frame_facts(percept, distance, bearing))
            t5 = time.perf_counter()
            next_key = rstate.key
            qtable.add(next_key, ALL_RACTIONS)
            reward = -20.0 if result.hit else 0.0
            qtable.update(key, action, reward + 0.9 * qtable.max_value(next_key), 0.1)
            key = next_key
            t6 = time.perf_counter()
            totals["learning"] += (t1 - t0) + (t6 - t5)
            totals["physics"] += t2 - t1
            totals["scan"] += t3 - t2
            totals["perception"] += t4 - t3
            totals["prolog"] += t5 - t4
        if best is None or sum(totals.values()) < sum(best.values()):
            best = totals
    assert best is not None
    return {k: v / steps for k, v in best.items()}


def run(quick: bool) -> list[dict]:
    iterations, steps, repeats, rl_iterations = (
        (200, 50, 2, 1000) if quick else (3000, 300, 3, 20_000)
    )
    rows: list[dict] = []
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        record_traces(bundled_map(MAP), "navigate", 5, 2010, root / "traces")
        clone_traces(root / "traces", root / "db")
        rows += _learn_rows(root / "db", root, iterations)
        record_traces(bundled_map(MAP), "follow", 5, 2010, root / "follow-traces")
        clone_traces(root / "follow-traces", root / "follow-db")
        rows += _learn_rows(root / "follow-db", root, iterations // 3, "follow")
        parts = _parts(steps, repeats)
        total = sum(parts.values())
        note = f"sum of the parts below, fastest of {repeats} blocks of {steps}"
        rows.append(_row("one rQ-learning iteration taken apart", 1e3 * total, "ms", note))
        notes = {
            "physics": "one 0.5 s control step, 50 pymunk substeps",
            "scan": "181 laser beams + 4 sonars",
            "perception": "landmarks and place (tsrrlca.perception.perceive)",
            "prolog": "r-state predicates and key through janus",
            "learning": "epsilon-greedy choice, r-actions offered, Q update",
        }
        for name, seconds in parts.items():
            rows.append(_row(f"  share: {name}", 100 * seconds / total, "%", notes[name]))
        learn_grid(
            RLConfig(
                iterations=rl_iterations,
                checkpoint_every=rl_iterations,
                eval_every=rl_iterations,
                eval_tasks=1,
            ),
            root / "rl",
        )
        timings = json.loads((root / "rl" / "manifest.json").read_text())["timings"]
        rows.append(
            _row(
                "RL grid Q-learning iterations per second",
                rl_iterations / (timings["wall"] - timings["evaluation"]),
                "iterations/s",
                f"{rl_iterations} iterations, physics only (no sensors), evaluations left out",
            )
        )
    return rows


def _row(benchmark: str, value: float, unit: str, note: str) -> dict:
    assert math.isfinite(value), f"{benchmark}: measured {value}"
    return {"benchmark": benchmark, "value": float(value), "unit": unit, "note": note}


def profile(iterations: int = 1000) -> None:
    """cProfile of ``learn`` (TS-RRLCA, navigation, DB of 5 demonstrations, evaluations at
    the end only), after a first run unprofiled (numba's cache, the imports, the planner's
    clearance grid): the functions with the most cumulative and own time, and the share of
    each part of the project."""
    import cProfile
    import pstats

    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        record_traces(bundled_map(MAP), "navigate", 5, 2010, root / "traces")
        clone_traces(root / "traces", root / "db")
        warm = RQConfig(iterations=200, checkpoint_every=200, eval_every=200, eval_tasks=1)
        learn(warm, root / "warm", root / "db")
        config = RQConfig(
            iterations=iterations,
            checkpoint_every=iterations,
            eval_every=iterations,
            eval_tasks=1,
        )
        profiler = cProfile.Profile()
        profiler.enable()
        learn(config, root / "run", root / "db")
        profiler.disable()
    stats = pstats.Stats(profiler)
    stats.sort_stats("cumulative").print_stats(30)
    stats.sort_stats("tottime").print_stats(20)
    layers: dict[str, float] = {}
    for (path, _, function), (_, _, own, _, _) in stats.stats.items():  # type: ignore[attr-defined]
        layer = next(
            (f"tsrrlca.{name}" for name in LAYERS if f"tsrrlca/{name}/" in path),
            "Prolog (janus calls)" if "janus" in function or "janus" in path else "other",
        )
        if "pymunk" in path:
            layer = "pymunk (physics)"
        layers[layer] = layers.get(layer, 0.0) + own
    total = sum(layers.values())
    print(f"{iterations} iterations: {total / iterations * 1e3:.2f} ms each under the profiler")
    for layer, own in sorted(layers.items(), key=lambda item: -item[1]):
        print(f"{layer:28s} {own * 1e3:8.1f} ms  {100.0 * own / total:5.1f}%")


#: The project's packages a profile's functions are counted under (others are "other":
#: numpy, the standard library, numba's dispatch).
LAYERS = ("perception", "relational", "control", "sim", "learning", "traces", "experiments")


if __name__ == "__main__":
    import sys

    if "--profile" in sys.argv[1:]:
        profile()
    else:
        for item in run(quick=True):
            print(f"{item['benchmark']}: {item['value']:.3g} {item['unit']} ({item['note']})")
