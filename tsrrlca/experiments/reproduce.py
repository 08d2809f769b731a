"""``tsrrlca reproduce``: the paper's evaluation (Section 7) end to end.

Stages, each writing under the output directory ``DIR`` and skipped when its output is already
there (so an interrupted reproduction goes on where it stopped):

1. ``traces/{navigate,follow}/``: 20 + 20 demonstrations on Map 1 (the human-like demonstrator);
2. ``db/{navigate,follow}/``: behavioural cloning (Algorithm 1) into the trace DBs;
3. ``learning/{task}-{method}-s{seed}/``: rQ-learning with TS-RRLCA and RRL for both tasks, and
   grid Q-learning (RL) for navigation, one run per seed (Figure 7);
4. ``baseline/{task}.npz``: the flat baseline, k-NN behavioural cloning on raw readings;
5. ``experiments/{map}-{task}-s{seed}/``: on Maps 1, 2 and 3, 10 navigation and 10 following tasks
   from 2 m to 18 m (Manhattan), each run with the discrete and the continuous TS-RRLCA policy
   (guidance from the demonstrator as automatic teacher, stored in that directory's copy of the
   DB, so guidance accumulates over the tasks of one map as in the paper), by the demonstrator
   itself (the reference path) and by the flat baseline;
6. ``results.json`` (every figure of the report, deterministic given the seed), ``manifest.json``
   (command, revision, machine, wall times), ``report.md`` and ``report.html``.

Learning runs and experiment groups run in parallel worker processes (``--workers``), or on a
Ray cluster (``--ray ADDRESS``, the optional extra ``tsrrlca[ray]``).
"""

from __future__ import annotations

import json
import os
import shutil
import time
import zlib
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, replace
from multiprocessing import get_context
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from tsrrlca.atomic import atomic_write_text, read_json_object
from tsrrlca.errors import TsrrlcaError
from tsrrlca.machine import machine_info
from tsrrlca.relational.rstate import KEY_ELEMENTS, check_key_elements
from tsrrlca.relational.trace_db import copy_db

if TYPE_CHECKING:
    from tsrrlca.control.executor import ExecutorOptions
    from tsrrlca.relational.prolog import PrologBridge

TASKS = ("navigate", "follow")
MAPS = ("map1", "map2", "map3")
#: The policy rows of an experiment: stage 1 and stage 2 with the teacher on call, stage 2 with
#: no teacher at all (run before anything is taught on the map), and the two references.
POLICIES = ("discrete", "continuous", "alone", "demonstrator", "flat")


def map_index(map_name: str) -> int:
    """A stable number for a map (its place in :data:`MAPS`, else from its file name), used
    to seed the tasks and the noise of its experiments."""
    if map_name in MAPS:
        return MAPS.index(map_name)
    return len(MAPS) + zlib.crc32(map_label(map_name).encode()) % 1_000_000


def map_label(map_name: str) -> str:
    """A map's name in directory names and tables: a bundled name as it is, a file's stem."""
    return Path(map_name).stem if map_name.endswith((".yaml", ".yml")) else map_name


#: (task, method) pairs learned, as in the paper's Figure 7.
LEARNED = (
    ("navigate", "tsrrlca"),
    ("navigate", "rrl"),
    ("navigate", "rl"),
    ("follow", "tsrrlca"),
    ("follow", "rrl"),
)
#: Shortest and longest task (Manhattan distance, m), as in the paper.
TASK_LENGTHS = (2.0, 18.0)


@dataclass(frozen=True)
class Size:
    """How big a reproduction is."""

    traces: int
    """demonstrations per task on Map 1 (the paper: 20)"""
    seeds: int
    """learning seeds (mean and spread over them)"""
    iterations: dict[str, int]
    """Q updates per learning run, by method"""
    eval_every: int
    """iterations between greedy evaluations on held-out tasks"""
    eval_tasks: int
    """held-out tasks per evaluation"""
    tasks_per_map: int
    """tasks per map and task kind (the paper: 10)"""


SIZES = {
    "default": Size(
        traces=20,
        seeds=3,
        iterations={"tsrrlca": 6000, "rrl": 6000, "rl": 12000},
        eval_every=1000,
        eval_tasks=6,
        tasks_per_map=10,
    ),
    "quick": Size(
        traces=3,
        seeds=1,
        iterations={"tsrrlca": 400, "rrl": 400, "rl": 400},
        eval_every=200,
        eval_tasks=2,
        tasks_per_map=1,
    ),
}


#: The named set-ups a reproduction runs (``--setup``). ``paper`` is the paper's method as
#: written; ``tsrrlca`` is this project's default, chosen on Map 1's held-out tasks and the
#: validation buildings (``docs/ablation.md``): navigation relates to the next sub-goal in sight
#: on the route, unknown r-states act as the most similar known one (while learning, in the
#: evaluations and when running), the greedy choice keeps the demonstrated r-action until a
#: pair has been updated 1,000 times, and learning adds a reward of 4 per metre gained towards
#: the end of the task and a cost of 1 per step. Following relates to the latest point of the
#: target's trail in sight (``trail``), and the policies run on a steering safety layer
#: (``safety``: :mod:`tsrrlca.traces.safety`; learning runs without it, ``learn_safety``, and
#: its held-out evaluations run the greedy policy on the layer, ``evaluate_on_layer``, as the
#: policy will run: the curves and stage 1's verdicts are the policy as it is used).
#: The r-state key keeps the doors within 1.5 m only (``doors@close``), with the walls and
#: obstacles at hit distance: far doors split r-states without deciding the step.
#: With a teacher on call, the experiments also ask it when a run makes no progress
#: (``stuck``: :mod:`tsrrlca.control.stuck`; first measured off, as it then made following
#: worse, and on once a stretch in a known r-state kept the policy's choice). In an r-state the
#: DB does not hold but the policy met while learning, the policy acts on its own values
#: (``learned_rstates``). The continuous navigation policy regresses over every register of
#: its r-state, as the paper says, the following policy over those with the chosen r-action
#: only (``lwr_registers``: fewer requests for the teacher in both, but a following robot with
#: no teacher lost more runs regressing over all of them).
SETUPS: dict[str, dict[str, Any]] = {
    "paper": {
        "key_elements": list(KEY_ELEMENTS),
        "similar": False,
        "goal_relation": "far",
        "stuck": False,
        "learn_unknown": "teacher",
        "min_updates": 0,
        "progress_reward": 0.0,
        "step_reward": 0.0,
        "safety": "off",
        "learned_rstates": False,
    },
    "tsrrlca": {
        "key_elements": ["doors@close", "walls@hit", "obstacles@hit"],
        "similar": True,
        "goal_relation": "trail",
        "stuck": True,
        "learn_unknown": "similar",
        "min_updates": 1000,
        "progress_reward": 4.0,
        "step_reward": -1.0,
        "safety": "steer",
        "learned_rstates": True,
        "lwr_registers": {"navigate": "all", "follow": "same-raction"},
        "evaluate_on_layer": True,
    },
}


@dataclass(frozen=True)
class ReproduceConfig:
    """Everything a reproduction depends on (``results.json`` records it)."""

    size: str = "default"
    seed: int = 2010
    seeds: int | None = None
    workers: int = 2
    setup: str = "tsrrlca"
    """the named set-up (:data:`SETUPS`): this project's default, or the paper's"""
    key_elements: tuple[str, ...] | None = None
    """the r-state key (``RelationalSettings.key_elements``); None: the relational default"""
    similar: bool | None = None
    """act in an unknown r-state as the most similar known one: in the held-out evaluations
    of TS-RRLCA, and in the experiments before asking for guidance; None: the set-up's"""
    goal_relation: str | None = None
    """navigation: the goal the r-states relate to, far (the paper's) or route (the next
    sub-goal in sight on the route, :mod:`tsrrlca.traces.route`); None: the set-up's"""
    stuck: bool | None = None
    """the experiments ask the teacher also when a run makes no progress, and let it drive
    for a short stretch (:mod:`tsrrlca.control.stuck`); None: the set-up's"""
    safety: str | None = None
    """the safety layer under the policies in the experiments, off, slow or steer
    (:mod:`tsrrlca.traces.safety`); None: the set-up's"""

    def __post_init__(self) -> None:
        from tsrrlca.traces.route import GoalRelation

        if self.setup not in SETUPS:
            raise TsrrlcaError(f"--setup: expected one of {', '.join(SETUPS)}, got {self.setup!r}")
        if self.goal_relation is not None:
            GoalRelation.parse(self.goal_relation)
        if self.safety is not None and self.safety not in ("off", "slow", "steer"):
            raise TsrrlcaError(f"--safety: expected off, slow or steer, got {self.safety!r}")
        if self.key_elements is not None:
            try:
                check_key_elements(self.key_elements)
            except ValueError as exc:
                raise TsrrlcaError(f"--key-elements: {exc}") from None

    def method(self) -> dict[str, Any]:
        """What the results depend on besides the size: the set-up with its overrides."""
        chosen = dict(SETUPS[self.setup])
        for name in ("similar", "goal_relation", "stuck", "safety"):
            if getattr(self, name) is not None:
                chosen[name] = getattr(self, name)
        if self.key_elements is not None:
            chosen["key_elements"] = list(self.key_elements)
        return {"setup": self.setup, **chosen}

    def resolved(self) -> Size:
        size = SIZES[self.size]
        return size if self.seeds is None else replace(size, seeds=self.seeds)

    def seed_list(self) -> list[int]:
        return [self.seed + k for k in range(self.resolved().seeds)]


# ------------------------------------------------------------------------------ parallel jobs


Job = tuple[Callable[..., Any], tuple[Any, ...]]


def run_jobs(
    jobs: Sequence[Job],
    workers: int,
    ray_address: str | None,
    on_done: Callable[[int, Any], None],
) -> list[Any]:
    """Run ``fn(*args)`` for every job (in worker processes, or on Ray) and return the results
    in job order; ``on_done(index, result)`` is called as each finishes."""
    results: list[Any] = [None] * len(jobs)
    if ray_address is not None:
        try:
            import ray
        except ImportError as exc:
            raise TsrrlcaError(
                "--ray: install the extra first: pip install 'tsrrlca[ray]'"
            ) from exc
        os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")  # when `local` starts Ray here
        ray.init(address=ray_address, ignore_reinit_error=True, log_to_driver=False)
        remote = ray.remote(_call)
        pending = {remote.remote(fn, args): i for i, (fn, args) in enumerate(jobs)}
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            i = pending.pop(done[0])
            results[i] = ray.get(done[0])
            on_done(i, results[i])
        return results
    if workers <= 1:
        for i, (fn, args) in enumerate(jobs):
            results[i] = fn(*args)
            on_done(i, results[i])
        return results
    from tsrrlca.experiments.workers import die_with_parent  # workers end with this process

    context, parent = get_context("spawn"), (os.getpid(),)
    with ProcessPoolExecutor(workers, context, die_with_parent, parent) as pool:
        futures = {pool.submit(fn, *args): i for i, (fn, args) in enumerate(jobs)}
        for future in as_completed(futures):
            i = futures[future]
            results[i] = future.result()
            on_done(i, results[i])
    return results


def _call(fn: Callable[..., Any], args: tuple[Any, ...]) -> Any:
    return fn(*args)


# ------------------------------------------------------------------------------ stages


def record_stage(out: Path, size: Size, seed: int) -> dict[str, Any]:
    """Stage 1: the demonstrations on Map 1."""
    from tsrrlca.sim.mapfile import load_map, resolve_map_path
    from tsrrlca.traces.format import trace_files
    from tsrrlca.traces.recording import record_traces, summary_json

    path = resolve_map_path("map1")
    world = load_map(path)
    summaries = {}
    for task in TASKS:
        directory = out / "traces" / task
        if directory.is_dir() and len(trace_files(directory)) == size.traces:
            summaries[task] = {"traces": size.traces, "skipped": True}
            continue
        if directory.exists():
            shutil.rmtree(directory)
        summary = record_traces(world, task, size.traces, seed, directory, map_file=path)
        summaries[task] = summary_json(summary)
    return summaries


def clone_stage(
    out: Path, goal_relation: str = "far", prolog: PrologBridge | None = None
) -> dict[str, Any]:
    """Stage 2: Algorithm 1 for each task's traces, keyed as ``prolog`` keys (default: the
    process's bridge)."""
    from tsrrlca.learning.cloning import clone_traces

    bc = {}
    for task in TASKS:
        summary = clone_traces(
            out / "traces" / task, out / "db" / task, prolog, goal_relation=goal_relation
        )
        bc[task] = {
            "frames": summary.frames,
            "rstates": summary.rstates,
            "pairs": summary.pairs,
            "possible_pairs": summary.possible_pairs,
            "reduction": summary.reduction,
            "traces": summary.traces,
        }
    return bc


def learning_dir(out: Path, task: str, method: str, seed: int) -> Path:
    return out / "learning" / f"{task}-{method}-s{seed}"


def keyed_bridge(key_elements: Sequence[str]) -> PrologBridge:
    """The process's Prolog bridge keyed on ``key_elements``: the r-state key of a set-up,
    a value each stage and job is handed (the process's bridge keeps its own)."""
    from tsrrlca.relational.prolog import bridge

    return bridge().keyed(key_elements)


def learn_job(
    out: str, task: str, method: str, seed: int, size: Size, variant: dict[str, Any]
) -> dict[str, Any]:
    """One learning run (in a worker process). Skipped when its policy is already there."""
    from tsrrlca.learning.curves import final_success, iterations_to, read_curves
    from tsrrlca.learning.rl_grid import RLConfig, learn_grid
    from tsrrlca.learning.rq_learning import RQConfig, learn

    prolog = keyed_bridge(variant["key_elements"])
    root = Path(out)
    run = learning_dir(root, task, method, seed)
    schedule = {
        "iterations": size.iterations[method],
        "seed": seed,
        "eval_every": size.eval_every,
        "eval_tasks": size.eval_tasks,
        "checkpoint_every": min(1000, size.eval_every),
    }
    if not (run / "policy.json").exists() or not (run / "curves.csv").exists():
        if run.exists():
            shutil.rmtree(run)
        if method == "rl":
            rewards = {
                "progress_reward": variant.get("progress_reward", 0.0),
                "step_reward": variant.get("step_reward", 0.0),
            }
            learn_grid(RLConfig(**rewards, **schedule), run)
        else:
            relational = method == "tsrrlca"  # the method with a trace DB
            similar = "similar" if variant["similar"] and relational else "random"
            config = RQConfig(
                method=method,
                task=task,
                eval_unknown=similar,
                goal_relation=variant.get("goal_relation", "far"),
                progress_reward=variant.get("progress_reward", 0.0),
                step_reward=variant.get("step_reward", 0.0),
                unknown=variant.get("learn_unknown", "teacher") if relational else "teacher",
                min_updates=variant.get("min_updates", 0) if relational else 0,
                safety=variant.get("learn_safety", "off"),
                eval_safety=curve_layer(variant),
                standstill=task == "follow" and bool(variant.get("follow_standstill", False)),
                **schedule,
            )
            learn(config, run, root / "db" / task, bridge=prolog)
    rows = read_curves(run / "curves.csv")
    return {
        "task": task,
        "method": method,
        "seed": seed,
        "run": str(run.relative_to(root)),
        "iterations": size.iterations[method],
        "iterations_to_90": iterations_to(rows, 0.9),
        "final_success": final_success(rows),
        **other_layer_success(run, method, variant),
    }


#: The held-out evaluation of a run's final policy on the layer its curve did not use.
ON_LAYER_NAME = "on_layer.json"


def curve_layer(variant: dict[str, Any]) -> str | None:
    """The safety layer the relational learners' held-out evaluations (the curves) run the
    greedy policy through: the experiments' layer where the set-up evaluates on it
    (``evaluate_on_layer``), else None (the learning's own)."""
    return variant.get("safety", "off") if variant.get("evaluate_on_layer") else None


def other_layer_success(run: Path, method: str, variant: dict[str, Any]) -> dict[str, float]:
    """The final greedy policy's success on the run's held-out tasks (the same tasks and
    noise as its curve) through the other safety layer, where the set-up's learning and its
    experiments use different ones: ``final_success_on_layer``, through the layer the
    experiments run the policies on, when the curve evaluated the policy as it learned; or
    ``final_success_as_learned``, through the learning's layer, when the curve evaluated it on
    the experiments' layer (:func:`curve_layer`). Nothing for the grid learner, or where both
    layers are the same."""
    learned = variant.get("learn_safety", "off")
    running = variant.get("safety", "off")
    if method == "rl" or running == learned:
        return {}
    if curve_layer(variant) == running:
        return {"final_success_as_learned": layer_success(run, method, variant, learned)}
    return {"final_success_on_layer": layer_success(run, method, variant, running)}


def layer_success(run: Path, method: str, variant: dict[str, Any], layer: str) -> float:
    """The final greedy policy of ``run`` on its held-out tasks through ``layer``
    (``tsrrlca evaluate RUN --safety LAYER``), kept in ``RUN/on_layer.json`` once measured."""
    from tsrrlca.learning.run_evaluation import evaluate_run

    saved = run / ON_LAYER_NAME
    if saved.exists():
        record = json.loads(saved.read_text())
        if record.get("safety") == layer:
            return float(record["success"])
    unknown = "similar" if variant["similar"] and method == "tsrrlca" else "random"
    result = evaluate_run(str(run), unknown=unknown, safety=layer)
    _write_json(saved, {"safety": layer, "unknown": unknown, "success": result["success"]})
    return float(result["success"])


def experiment_tasks(map_name: str, kind: str, count: int, seed: int) -> list[Any]:
    """``count`` tasks on a map, their lengths spread from 2 m to 18 m (Manhattan; following:
    the target's path), as far as the map allows; the same for every learning seed."""
    from tsrrlca.learning.episodes import draw_task
    from tsrrlca.sim.mapfile import bundled_map
    from tsrrlca.traces.demonstrator import Demonstrator
    from tsrrlca.traces.recording import TaskSampler

    world = bundled_map(map_name)
    sampler = TaskSampler(world, Demonstrator(world).planner())
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(map_index(map_name),)))
    candidates = [draw_task(sampler, kind, rng) for _ in range(max(6 * count, 12))]
    lengths = np.array([t.path_length() for t in candidates])
    lo = max(TASK_LENGTHS[0], float(lengths.min()))
    hi = min(TASK_LENGTHS[1], float(lengths.max()))
    wanted = np.linspace(lo, hi, count) if count > 1 else np.array([(lo + hi) / 2.0])
    chosen: list[int] = []
    for length in wanted:
        order = np.argsort(np.abs(lengths - length), kind="stable")
        chosen.append(next(int(i) for i in order if int(i) not in chosen))
    return [candidates[i] for i in chosen]


def lwr_registers(variant: dict[str, Any], task: str) -> str:
    """The registers the continuous policy of ``task`` regresses over in ``variant``
    (:class:`tsrrlca.control.lwr.Registers`): its ``lwr_registers``, one value for both tasks
    or a value per task; by default those with the chosen r-action (``same-raction``)."""
    chosen = variant.get("lwr_registers", "same-raction")
    return chosen.get(task, "same-raction") if isinstance(chosen, dict) else chosen


def experiment_options(
    variant: dict[str, Any], task: str, *, continuous: bool, teacher: bool = False
) -> ExecutorOptions:
    """How the experiments run ``task``'s TS-RRLCA policy in ``variant``: discrete or
    ``continuous``, with a ``teacher`` on call (then also asked when stuck, if the variant
    says so) or alone."""
    from tsrrlca.control.executor import ExecutorOptions
    from tsrrlca.control.lwr import LWROptions
    from tsrrlca.control.stuck import StuckRule

    return ExecutorOptions(
        continuous=continuous,
        similar=bool(variant["similar"]),
        learned=bool(variant.get("learned_rstates", True)),
        stuck=StuckRule() if teacher and variant.get("stuck") else None,
        safety=variant.get("safety", "off"),
        hold_turn=int(variant.get("hold_turn", 0)),
        lwr=LWROptions(registers=lwr_registers(variant, task)),
    )


def experiment_dir(out: Path, map_name: str, task: str, seed: int) -> Path:
    return out / "experiments" / f"{map_label(map_name)}-{task}-s{seed}"


def experiment_job(
    out: str,
    map_name: str,
    task: str,
    seed: int,
    size: Size,
    task_seed: int,
    variant: dict[str, Any],
) -> list[dict[str, Any]]:
    """The tasks of one map and task kind with one learning seed's policy (in a worker)."""
    from tsrrlca.control.executor import (
        ExecutorOptions,
        PolicyExecutor,
        demonstrator_run,
        load_run_json,
        save_run,
    )
    from tsrrlca.control.guidance import AutomaticTeacher
    from tsrrlca.experiments.baseline import flat_run
    from tsrrlca.experiments.metrics import run_measures
    from tsrrlca.learning.flat_bc import FlatPolicy
    from tsrrlca.learning.policy import load_policy
    from tsrrlca.relational.trace_db import TraceDB
    from tsrrlca.seeding import fresh_generator
    from tsrrlca.sim.mapfile import bundled_map
    from tsrrlca.traces.demonstrator import Demonstrator

    root = Path(out)
    here = experiment_dir(root, map_name, task, seed)
    done = here / "runs.json"
    if done.exists():
        return json.loads(done.read_text())
    if here.exists():
        shutil.rmtree(here)
    (here / "runs").mkdir(parents=True)
    learned = learning_dir(root, task, "tsrrlca", seed)
    copy_db(learned / "db", here / "db")
    world = bundled_map(map_name)
    policy = load_policy(learned / "policy.json")
    flat = FlatPolicy.load(root / "baseline" / f"{task}.npz")
    demonstrator = Demonstrator(world)
    prolog = keyed_bridge(variant["key_elements"])
    tasks = experiment_tasks(map_name, task, size.tasks_per_map, task_seed)
    noise = np.random.SeedSequence(seed, spawn_key=(map_index(map_name), TASKS.index(task)))
    rows: list[dict[str, Any]] = []
    noises = noise.spawn(len(tasks))
    safety = variant.get("safety", "off")
    runs: dict[int, dict[str, Any]] = {index: {} for index in range(len(tasks))}
    with TraceDB(here / "db", prolog) as db:
        # No teacher at all: the continuous policy on every task with the learned DB alone,
        # before anything is taught on this map (a run without a teacher stores nothing).
        alone = PolicyExecutor(
            world,
            policy,
            db,
            prolog=prolog,
            options=experiment_options(variant, task, continuous=True),
            planner=demonstrator.planner(),
        )
        for index, (spec, task_noise) in enumerate(zip(tasks, noises, strict=True)):
            runs[index]["alone"] = alone.run(spec, fresh_generator(task_noise))
        # One executor for both policies with the teacher: they share the DB, its guidance
        # trace and what was taught, the discrete run of a task going first as in the paper.
        executor = PolicyExecutor(
            world,
            policy,
            db,
            prolog=prolog,
            teacher=AutomaticTeacher(demonstrator, prolog),
            planner=demonstrator.planner(),
        )
        for index, (spec, task_noise) in enumerate(zip(tasks, noises, strict=True)):
            for mode in ("discrete", "continuous"):
                executor.options = experiment_options(
                    variant, task, continuous=mode == "continuous", teacher=True
                )
                runs[index][mode] = executor.run(spec, fresh_generator(task_noise))
            runs[index]["demonstrator"] = demonstrator_run(
                world, spec, fresh_generator(task_noise), demonstrator=demonstrator
            )
            runs[index]["flat"] = flat_run(
                world,
                spec,
                flat,
                fresh_generator(task_noise),
                options=ExecutorOptions(safety=safety),  # on the policies' layer too
                planner=demonstrator.planner(),
            )
    for index in range(len(tasks)):
        for mode in POLICIES:
            path = save_run(runs[index][mode], here / "runs" / f"{index:02d}-{mode}.json")
            rows.append(
                {
                    "map": map_label(map_name),
                    "task": task,
                    "index": index,
                    "seed": seed,
                    "policy": mode,
                    "run": str(path.relative_to(root)),
                    **run_measures(load_run_json(path)),
                }
            )
    atomic_write_text(done, json.dumps(rows))
    return rows


def baseline_stage(out: Path, goal_relation: str = "far") -> None:
    """Stage 4: the flat baseline fitted on each task's traces, their goal under the set-up's
    goal relation (the one its policies relate to)."""
    from tsrrlca.learning.flat_bc import FlatPolicy
    from tsrrlca.traces.format import read_traces

    for task in TASKS:
        path = out / "baseline" / f"{task}.npz"
        if not path.exists():
            traces = read_traces(out / "traces" / task)
            FlatPolicy.fit(traces, goal_relation=goal_relation).save(path)


# ------------------------------------------------------------------------------ the whole


@dataclass
class Reproduction:
    """What :func:`reproduce` produced."""

    results: dict[str, Any]
    manifest: dict[str, Any]
    report: tuple[Path, Path] | None


SETTINGS_NAME = "settings.json"


def check_settings(out: Path, settings: dict[str, Any]) -> None:
    """Record what the stages in ``out`` are made with; refuse to go on in a directory made with
    other settings (its finished stages would be mixed with new ones).

    Raises:
        TsrrlcaError: ``out`` holds a reproduction with other settings.
    """
    path = out / SETTINGS_NAME
    if path.is_file():
        saved = read_json_object(path)
        keys = settings.keys() | saved.keys()
        differ = sorted(k for k in keys if saved.get(k) != settings.get(k))
        if differ:
            raise TsrrlcaError(
                f"-o {out}: holds a reproduction made with other settings "
                f"({', '.join(differ)}; see {path}); give another directory"
            )
        return
    _write_json(path, settings)


def reproduce(
    out: Path,
    config: ReproduceConfig,
    *,
    ray_address: str | None = None,
    command: Sequence[str] | None = None,
    status: Callable[[str, int, int], None] | None = None,
) -> Reproduction:
    """Run every stage into ``out``; ``status(stage, done, total)`` reports progress."""
    size = config.resolved()
    seeds = config.seed_list()
    out.mkdir(parents=True, exist_ok=True)
    variant = config.method()
    check_settings(out, {"size": asdict(size), "seed": config.seed, **variant})
    prolog = keyed_bridge(variant["key_elements"])  # the set-up's key, handed to the stages
    report = status or (lambda stage, done, total: None)
    started = time.perf_counter()
    timings: dict[str, float] = {}

    def timed(stage: str, work: Callable[[], Any]) -> Any:
        t0 = time.perf_counter()
        report(stage, 0, 1)
        value = work()
        timings[stage] = time.perf_counter() - t0
        report(stage, 1, 1)
        return value

    recording = timed("record demonstrations", lambda: record_stage(out, size, config.seed))
    bc = timed("behavioural cloning", lambda: clone_stage(out, variant["goal_relation"], prolog))
    timed("flat baseline", lambda: baseline_stage(out, variant["goal_relation"]))

    learn_jobs: list[Job] = [
        (learn_job, (str(out), task, method, seed, size, variant))
        for seed in seeds
        for task, method in LEARNED
    ]
    learned = _timed_jobs("learning", learn_jobs, config.workers, ray_address, report, timings)

    experiment_jobs: list[Job] = [
        (experiment_job, (str(out), map_name, task, seed, size, config.seed, variant))
        for seed in seeds
        for map_name in MAPS
        for task in TASKS
    ]
    groups = _timed_jobs(
        "experiments", experiment_jobs, config.workers, ray_address, report, timings
    )
    experiments = [row for group in groups for row in group]

    results = assemble_results(out, config, size, seeds, bc, learned, experiments)
    _write_json(out / "results.json", results)
    manifest = {
        "command": list(command or []),
        "revision": _revision(),
        "machine": machine_info(),
        "wall_time_s": time.perf_counter() - started,
        "stage_seconds": timings,
        "recording": recording,
        "ray": ray_address,
        "workers": config.workers,
    }
    _write_json(out / "manifest.json", manifest)
    from tsrrlca.experiments.report import write_report

    written = timed("report", lambda: write_report(out, {**results, **manifest}))
    return Reproduction(results, manifest, written)


def _timed_jobs(
    stage: str,
    jobs: list[Job],
    workers: int,
    ray_address: str | None,
    report: Callable[[str, int, int], None],
    timings: dict[str, float],
) -> list[Any]:
    """The results of a stage's ``jobs`` (:func:`run_jobs`, progress reported per job), its
    wall time kept in ``timings[stage]``."""
    t0 = time.perf_counter()
    results = run_jobs(jobs, workers, ray_address, _counter(stage, len(jobs), report))
    timings[stage] = time.perf_counter() - t0
    return results


def _counter(stage: str, total: int, report: Callable[[str, int, int], None]):
    done = [0]

    def on_done(index: int, result: Any) -> None:
        done[0] += 1
        report(stage, done[0], total)

    report(stage, 0, total)
    return on_done


def assemble_results(
    out: Path,
    config: ReproduceConfig,
    size: Size,
    seeds: list[int],
    bc: dict[str, Any],
    learned: Iterable[dict[str, Any]],
    experiments: list[dict[str, Any]],
) -> dict[str, Any]:
    """``results.json``: deterministic given the configuration (no times, no absolute paths)."""
    learning: dict[str, dict[str, Any]] = {}
    for run in learned:
        entry = learning.setdefault(run["task"], {}).setdefault(
            run["method"], {"runs": [], "iterations_to_90": [], "final_success": []}
        )
        for other in ("final_success_on_layer", "final_success_as_learned"):
            if run.get(other) is not None:
                entry.setdefault(other, []).append(run[other])
        entry["runs"].append(run["run"])
        entry["iterations_to_90"].append(run["iterations_to_90"])
        entry["final_success"].append(run["final_success"])
        entry["iterations"] = run["iterations"]
    _add_quadratic_errors(out, experiments)
    table3: dict[str, dict[str, int]] = {}
    for row in experiments:
        if row["policy"] in ("discrete", "continuous"):
            per_map = table3.setdefault(row["task"], {})
            per_map[row["map"]] = per_map.get(row["map"], 0) + row["guidance"]
    n_seeds = len(seeds)
    table3 = {
        task: {m: round(v / n_seeds, 2) for m, v in sorted(maps.items())}
        for task, maps in table3.items()
    }
    results = {
        "config": {
            "size": config.size,
            "seed": config.seed,
            "seeds": config.seeds,
            "size_settings": asdict(size),
            **config.method(),
        },
        "seeds": seeds,
        "bc": bc,
        "learning": learning,
        "experiments": experiments,
        "table3": table3,
    }
    from tsrrlca.experiments.metrics import compute_claims

    results["claims"] = compute_claims(results)
    return results


def _add_quadratic_errors(out: Path, experiments: list[dict[str, Any]]) -> None:
    """Each run's normalised quadratic error against the demonstrator's run of the same task
    (``docs/metrics.md``); None where the demonstrator's path has no length."""
    from tsrrlca.control.executor import load_run_json
    from tsrrlca.experiments.metrics import quadratic_error, run_positions

    def task_of(row: dict[str, Any]) -> tuple:
        return (row["map"], row["task"], row["index"], row["seed"])

    reference = {
        task_of(row): run_positions(load_run_json(out / row["run"]))
        for row in experiments
        if row["policy"] == "demonstrator"
    }
    for row in experiments:
        ref = reference.get(task_of(row))
        path = run_positions(load_run_json(out / row["run"]))
        row["quadratic_error"] = None if ref is None else quadratic_error(path, ref)


def _write_json(path: Path, data: Any) -> None:
    atomic_write_text(path, json.dumps(data, indent=1, sort_keys=True) + "\n")


def _revision() -> str:
    from tsrrlca.traces.format import creation_info

    return str(creation_info(None).get("git_revision", "unknown"))
