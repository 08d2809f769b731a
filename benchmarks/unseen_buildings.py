"""A reproduction's learned policies on buildings nobody tuned on (docs/unseen-buildings.md).

The buildings are drawn at random by :func:`tsrrlca.sim.floorplans.generate_floorplan` (the
first ``--buildings`` plans of each ``--plan-seed``, the same plans
:func:`tsrrlca.sim.floorplans.generated_buildings` gives), so no design was chosen by looking at
them. On each building and task kind the reproduction's own experiment
(:func:`tsrrlca.experiments.reproduce.experiment_job`) runs, with the reproduction's set-up read
from ``RUN/settings.json`` (r-state key, goal relation, safety layer, similar r-states, asking
when stuck, r-states met while learning): ``--tasks`` tasks of 2-18 m, the continuous policy
with no teacher at all (``alone``), then the discrete and the continuous policy with the
demonstrator as automatic teacher on call, the demonstrator itself and the flat baseline.

    .venv/bin/python benchmarks/unseen_buildings.py --run results --buildings 6 \\
        --plan-seed 9001 --workers 2 -o unseen

``OUT`` holds:

* ``buildings/plan{S}-{I:02d}.yaml``: each building as a map file (``tsrrlca show-map`` draws
  it, ``tsrrlca run --map`` runs on it);
* ``experiments/plan{S}-{I:02d}-{task}-s{seed}/``: the reproduction's layout, every run's JSON
  in ``runs/`` and the rows in ``runs.json``; a finished building, task kind and seed is not
  run again, so an interrupted benchmark goes on where it stopped;
* ``learning/`` and ``baseline/``: links to the reproduction's policies and flat baselines;
* ``summary.json`` (every row, the table's figures, the failed runs) and ``buildings.png``
  (the buildings with the runs' paths), both written atomically.

Units: metres, seconds; a share of steps is a fraction of a run's control steps.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tsrrlca.atomic import atomic_write, atomic_write_json, atomic_write_text  # noqa: E402
from tsrrlca.errors import TsrrlcaError  # noqa: E402
from tsrrlca.experiments import reproduce as rp  # noqa: E402

#: The policies of a building's runs, in the order of the table.
POLICIES = ("alone", "discrete", "continuous", "demonstrator", "flat")
#: The policies whose failures are the learned policy's (the references are not).
LEARNED_POLICIES = ("alone", "discrete", "continuous")
#: The fields of ``RUN/settings.json`` the experiments read, and what each must be.
SETUP_FIELDS = {
    "key_elements": "a list of r-state key elements",
    "goal_relation": "a goal relation (far, route, trail)",
    "safety": "off, slow or steer",
    "similar": "true or false",
    "stuck": "true or false",
    "learned_rstates": "true or false",
}
#: Steps at the end of a failed run described in its record (m of the path, r-actions).
LAST_STEPS = 40


# ------------------------------------------------------------------------------ set-up


def read_setup(run: Path) -> tuple[dict[str, Any], rp.Size, list[int]]:
    """The set-up a reproduction in ``run`` was made with: the variant its experiments take
    (every field of ``settings.json`` but ``size`` and ``seed``), its size and its seeds.

    Raises:
        TsrrlcaError: ``settings.json`` is missing, not JSON, or a field is missing or not
            what it must be (the message names the file and the field).
    """
    from tsrrlca.relational.rstate import check_key_elements
    from tsrrlca.traces.route import GoalRelation

    path = run / rp.SETTINGS_NAME
    if not path.is_file():
        raise TsrrlcaError(f"{path}: no such file; expected a reproduction (tsrrlca reproduce -o)")
    try:
        settings = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise TsrrlcaError(f"{path}: not JSON (line {exc.lineno}: {exc.msg})") from None
    if not isinstance(settings, dict):
        raise TsrrlcaError(f"{path}: expected a JSON object of settings")

    def bad(name: str) -> TsrrlcaError:
        got = repr(settings[name]) if name in settings else "nothing"
        return TsrrlcaError(f"{path}: field {name!r}: expected {SETUP_FIELDS[name]}, got {got}")

    for name in ("similar", "stuck", "learned_rstates"):
        if not isinstance(settings.get(name), bool):
            raise bad(name)
    if settings.get("safety") not in ("off", "slow", "steer"):
        raise bad("safety")
    try:
        GoalRelation.parse(str(settings.get("goal_relation")))
    except TsrrlcaError:
        raise bad("goal_relation") from None
    keys = settings.get("key_elements")
    try:
        if not isinstance(keys, list) or not all(isinstance(k, str) for k in keys):
            raise ValueError(keys)
        check_key_elements(keys)
    except ValueError:
        raise bad("key_elements") from None
    try:
        size = rp.Size(**settings["size"])
        seed = int(settings["seed"])
    except (KeyError, TypeError, ValueError) as exc:
        raise TsrrlcaError(
            f"{path}: fields 'size' and 'seed': expected a reproduction's size and seed ({exc})"
        ) from None
    variant = {k: v for k, v in settings.items() if k not in ("size", "seed")}
    return variant, size, [seed + k for k in range(size.seeds)]


def building_label(plan_seed: int, index: int) -> str:
    """The name of the ``index``-th building of ``plan_seed`` (``plan9001-00``)."""
    return f"plan{plan_seed}-{index:02d}"


def write_buildings(out: Path, count: int, plan_seed: int) -> list[Path]:
    """The first ``count`` plans of ``plan_seed`` as map files in ``out/buildings/`` (each
    named by :func:`building_label`); a file already there is kept if it holds the same plan.

    Raises:
        TsrrlcaError: a file there holds another plan.
    """
    from tsrrlca.sim.floorplans import generate_floorplan
    from tsrrlca.sim.mapfile import load_map

    rng = np.random.default_rng(plan_seed)  # the draws of generated_buildings(count, plan_seed)
    paths = []
    for index in range(count):
        label = building_label(plan_seed, index)
        document = generate_floorplan(rng, label)
        document["description"] += f" Plan {index} of seed {plan_seed}."
        text = yaml.safe_dump(document, sort_keys=False, default_flow_style=None, width=100)
        path = out / "buildings" / f"{label}.yaml"
        if path.exists() and path.read_text() != text:
            raise TsrrlcaError(f"{path}: holds another plan than {label}; give another -o")
        if not path.exists():
            atomic_write_text(path, text)
        load_map(path)  # checked like any map file
        paths.append(path)
    return paths


def link_reproduction(run: Path, out: Path, seeds: Sequence[int], kinds: Sequence[str]) -> None:
    """Make ``out`` read the reproduction's learned TS-RRLCA policies and flat baselines (the
    experiments read them under their output directory): links, nothing copied.

    Raises:
        TsrrlcaError: a policy, its DB or a baseline the runs need is not in ``run``.
    """
    needed = [rp.learning_dir(run, task, "tsrrlca", seed) for task in kinds for seed in seeds]
    for learned in needed:
        for part in ("policy.json", "db"):
            if not (learned / part).exists():
                raise TsrrlcaError(f"{learned / part}: no such file; the reproduction is not done")
    for task in kinds:
        if not (run / "baseline" / f"{task}.npz").is_file():
            raise TsrrlcaError(
                f"{run / 'baseline' / task}.npz: no such file; expected the flat baseline"
            )
    for source in [*needed, run / "baseline"]:
        link = out / source.relative_to(run)
        link.parent.mkdir(parents=True, exist_ok=True)
        if link.is_symlink() and link.resolve() != source.resolve():
            link.unlink()
        if not link.exists():
            link.symlink_to(source.resolve(), target_is_directory=True)


def check_out(out: Path, run: Path, variant: Mapping[str, Any]) -> None:
    """Record in ``out/unseen.json`` which reproduction and set-up its runs come from; refuse
    an ``out`` made from another (its finished runs would be mixed with new ones).

    Raises:
        TsrrlcaError: ``out`` holds runs of another reproduction or set-up.
    """
    record = {"run": str(run.resolve()), "setup": dict(variant)}
    path = out / "unseen.json"
    if path.is_file():
        saved = json.loads(path.read_text())
        if saved != json.loads(json.dumps(record)):
            raise TsrrlcaError(
                f"-o {out}: holds runs of {saved.get('run')} with its set-up ({path}); "
                "give another directory"
            )
        return
    atomic_write_json(path, record)


# ------------------------------------------------------------------------------ running


def run_benchmark(
    run: Path,
    out: Path,
    buildings: int,
    plan_seeds: Sequence[int],
    *,
    seeds: Sequence[int] | None = None,
    kinds: Sequence[str] = rp.TASKS,
    tasks: int | None = None,
    workers: int = 2,
    draw: bool = True,
    explain: bool = False,
    status: Any = None,
) -> dict[str, Any]:
    """Run the reproduction in ``run`` on ``buildings`` plans of each of ``plan_seeds`` into
    ``out``; returns the summary (also ``out/summary.json``).

    Args:
        seeds: learning seeds whose policies run (default: the reproduction's).
        kinds: the task kinds (``navigate``, ``follow``).
        tasks: tasks per building and kind (default: the reproduction's ``tasks_per_map``).
        workers: worker processes (1: in this process).
        draw: also write ``out/buildings.png``.
        explain: run the failed runs with no teacher again to record their r-states
            (:func:`explain_alone`, in the summary's ``failures`` as ``replay``).
        status: ``status(done, total)`` after each building, kind and seed.
    """
    variant, size, own_seeds = read_setup(run)
    seeds = list(seeds) if seeds else own_seeds
    if tasks is not None:
        size = replace(size, tasks_per_map=int(tasks))
    for kind in kinds:
        if kind not in rp.TASKS:
            raise TsrrlcaError(f"--kinds: expected navigate or follow, got {kind!r}")
    out.mkdir(parents=True, exist_ok=True)
    check_out(out, run, variant)
    link_reproduction(run, out, seeds, kinds)
    maps: list[tuple[int, Path]] = []
    for plan_seed in plan_seeds:
        maps += [(plan_seed, p) for p in write_buildings(out, buildings, plan_seed)]
    jobs: list[rp.Job] = []
    for plan_seed, path in maps:
        for kind in kinds:
            for seed in seeds:
                done = rp.experiment_dir(out, str(path), kind, seed) / "runs.json"
                if done.exists() and not _readable(done):
                    done.unlink()  # cut short while written: run again
                args = (str(out), str(path), kind, seed, size, plan_seed, variant)
                jobs.append((rp.experiment_job, args))
    progress = [0]

    def on_done(index: int, result: Any) -> None:
        progress[0] += 1
        if status is not None:
            status(progress[0], len(jobs))

    groups = rp.run_jobs(jobs, workers, None, on_done)  # each job keys on the variant's key
    rows = []
    for (plan_seed, path), group in zip(
        [(s, p) for s, p in maps for _ in kinds for _ in seeds], groups, strict=True
    ):
        rows += [{**row, "building": path.stem, "plan_seed": plan_seed} for row in group]
    summary = summarise(rows, out, seeds=seeds, kinds=kinds)
    if explain:
        alone: dict[tuple, list[dict[str, Any]]] = {}
        for failure in summary["failures"]:
            if failure["policy"] == "alone":
                cell = (failure["building"], failure["task"], failure["seed"])
                alone.setdefault(cell, []).append(failure)
        for (building, _, _), group in alone.items():
            plan_seed = next(s for s, p in maps if p.stem == building)
            replays = explain_alone(out, group, variant, size.tasks_per_map, plan_seed)
            for failure, replay in zip(group, replays, strict=True):
                failure["replay"] = replay
    summary.update(
        run=str(run),
        setup=variant,
        plan_seeds=list(plan_seeds),
        buildings=[p.stem for _, p in maps],
        tasks_per_building=size.tasks_per_map,
    )
    atomic_write_json(out / "summary.json", summary)
    if draw:
        draw_buildings(out, [p for _, p in maps], rows, out / "buildings.png")
    return summary


def _readable(path: Path) -> bool:
    try:
        json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return False
    return True


# ------------------------------------------------------------------------------ summary


def summarise(
    rows: Sequence[Mapping[str, Any]], out: Path, *, seeds: Sequence[int], kinds: Sequence[str]
) -> dict[str, Any]:
    """The figures of the table from the runs' rows (:func:`run_benchmark` adds what they
    were run with).

    Returns:
        ``policies[kind][policy]``: ``runs``, ``successes``, ``success_rate``,
        ``success_by_seed``, ``guidance`` (answered requests, summed over the runs, as Table 3
        counts them), ``guidance_per_building`` (per building and seed), ``stuck`` (requests
        because the run made no progress), ``hits_per_run``, ``unknown_fraction`` (mean over
        the runs of the share of steps in r-states never met: neither in the DB nor in the
        policy's Q-table, as ``results.json`` reports it), ``learned_fraction`` (the share met
        only while learning), ``time_s`` and ``path_length_m`` (means over the successful
        runs); ``by_building[building][kind][policy]``: ``[successes, runs]``, and
        ``guidance`` per seed (discrete and continuous, as Table 3); ``failures``: one record
        per failed run of a learned policy (:func:`failure_record`); ``rows``: every run.
    """
    policies: dict[str, dict[str, Any]] = {}
    for kind in kinds:
        for policy in POLICIES:
            group = [r for r in rows if r["task"] == kind and r["policy"] == policy]
            if not group:
                continue
            ok = [r for r in group if r["success"]]
            cells = len({(r["building"], r["seed"]) for r in group})
            by_seed = {str(s): _share([r for r in group if r["seed"] == s]) for s in seeds}
            policies.setdefault(kind, {})[policy] = {
                "runs": len(group),
                "successes": len(ok),
                "success_rate": len(ok) / len(group),
                "success_by_seed": by_seed,
                "guidance": sum(int(r["guidance"]) for r in group),
                "guidance_per_building": sum(int(r["guidance"]) for r in group) / cells,
                "stuck": sum(int(r.get("stuck", 0)) for r in group),
                "hits_per_run": _mean(r["hits"] for r in group),
                "unknown_fraction": _mean(r.get("unknown_fraction", 0.0) for r in group),
                "learned_fraction": _mean(r.get("learned_fraction", 0.0) for r in group),
                "time_s": _mean(r["time_s"] for r in ok),
                "path_length_m": _mean(r["path_length_m"] for r in ok),
            }
    by_building: dict[str, dict[str, Any]] = {}
    for row in rows:
        cell = by_building.setdefault(row["building"], {}).setdefault(row["task"], {})
        counts = cell.setdefault(row["policy"], [0, 0])
        counts[0] += int(bool(row["success"]))
        counts[1] += 1
        if row["policy"] in ("discrete", "continuous"):
            cell["guidance"] = cell.get("guidance", 0.0) + row["guidance"] / len(seeds)
    worlds: dict[str, Any] = {}
    reference = {
        (r["building"], r["task"], r["index"], r["seed"]): r
        for r in rows
        if r["policy"] == "demonstrator"
    }
    failures = [
        failure_record(
            row,
            out,
            worlds,
            reference.get((row["building"], row["task"], row["index"], row["seed"])),
        )
        for row in rows
        if row["policy"] in LEARNED_POLICIES and not row["success"]
    ]
    endings: dict[str, dict[str, int]] = {}
    for failure in failures:
        cell = endings.setdefault(failure["policy"], {})
        cell[failure["ending"]] = cell.get(failure["ending"], 0) + 1
    return {
        "seeds": list(seeds),
        "kinds": list(kinds),
        "policies": policies,
        "by_building": dict(sorted(by_building.items())),
        "failures": failures,
        "endings": endings,
        "rows": [dict(r) for r in rows],
    }


def _share(group: Sequence[Mapping[str, Any]]) -> float | None:
    return sum(1 for r in group if r["success"]) / len(group) if group else None


def _mean(values: Iterable[Any]) -> float | None:
    v = [float(x) for x in values if x is not None]
    return float(np.mean(v)) if v else None


#: How a failed run ended (:func:`failure_record`'s ``ending``).
ENDINGS = {
    "turning on the spot": "over its last steps it drove under 0.5 m, nine in ten of its "
    "r-actions turns on the spot",
    "out of time, moving": "it was still under way (2 m or more from where it was "
    f"{LAST_STEPS} steps before) when the step limit came",
    "other": "neither",
}


def failure_record(
    row: Mapping[str, Any],
    out: Path,
    worlds: dict[str, Any],
    reference: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Where and how one failed run ended, from its saved JSON.

    Returns:
        the run's ``building``, ``task``, ``index``, ``seed``, ``policy`` and ``run`` (path
        under ``out``); ``steps`` and ``step_limit``; ``end`` (x, y m, heading rad) and the
        region there (``region``, ``place``); ``to_go_m`` (navigation: the straight distance
        from the end to the goal; following: to the target); ``hits``; over the last
        :data:`LAST_STEPS` steps, ``last_path_m`` (the path driven), ``last_net_m`` (start to
        end of that stretch), ``last_ractions`` (r-action -> steps, most first) and
        ``last_sources`` (where those steps' r-actions came from); ``guidance`` (request
        reason -> count); ``ending`` (a key of :data:`ENDINGS`); ``demonstrator_steps``,
        the steps the demonstrator took on the same task (``reference``, its row; None
        without).
    """
    from tsrrlca.control.executor import load_run_json
    from tsrrlca.control.metrics import path_length
    from tsrrlca.sim.mapfile import load_map

    run = load_run_json(out / row["run"])
    building = row["building"]
    if building not in worlds:
        worlds[building] = load_map(out / "buildings" / f"{building}.yaml")
    world = worlds[building]
    steps = run["steps"]
    poses = np.asarray(steps["pose"], dtype=float).reshape(-1, 3)
    x, y, theta = (float(v) for v in poses[-1])
    region = world.region_at(x, y)
    if run["task"]["goal"] is not None:
        gx, gy = run["task"]["goal"]
        to_go = math.hypot(gx - x, gy - y)
    else:
        target = np.asarray(steps["target"], dtype=float).reshape(-1, 2)
        to_go = float(math.hypot(*(target[-1] - poses[-1, :2])))
    tail = poses[-(LAST_STEPS + 1) :, :2]
    ractions: dict[str, int] = {}
    for action in steps["discrete"][-LAST_STEPS:]:
        name = "none" if action is None else f"({action[0]}, {action[1]})"
        ractions[name] = ractions.get(name, 0) + 1
    sources: dict[str, int] = {}
    for source in steps["source"][-LAST_STEPS:]:
        sources[source] = sources.get(source, 0) + 1
    reasons: dict[str, int] = {}
    for event in run.get("guidance", []):
        if event.get("raction") is not None and not event.get("continued", False):
            reasons[event["reason"]] = reasons.get(event["reason"], 0) + 1
    turning = sum(n for a, n in ractions.items() if a.startswith("(nil,"))
    last_path, last_net = path_length(tail), float(np.hypot(*(tail[-1] - tail[0])))
    if last_path < 0.5 and turning >= 0.9 * sum(ractions.values()):
        ending = "turning on the spot"
    elif last_net >= 2.0:
        ending = "out of time, moving"
    else:
        ending = "other"
    return {
        "building": building,
        "task": row["task"],
        "index": row["index"],
        "seed": row["seed"],
        "policy": row["policy"],
        "run": row["run"],
        "steps": len(steps["hit"]),
        "step_limit": run["summary"]["step_limit"],
        "end": [x, y, theta],
        "region": None if region is None else region.name,
        "place": None if region is None else region.place.value,
        "to_go_m": float(to_go),
        "hits": int(np.count_nonzero(steps["hit"])),
        "last_path_m": last_path,
        "last_net_m": last_net,
        "last_ractions": dict(sorted(ractions.items(), key=lambda kv: -kv[1])),
        "last_sources": dict(sorted(sources.items(), key=lambda kv: -kv[1])),
        "guidance": reasons,
        "ending": ending,
        "demonstrator_steps": None if reference is None else int(reference["steps"]),
    }


def rstate_text(key: Any) -> str:
    """An r-state key on one line: place, doors, walls, corners, obstacles, goal (empty kinds
    left out; the key's nominal values as the paper's predicates name them)."""
    parts = [key.place]
    for name in ("doors", "walls", "corners", "obstacles"):
        values = getattr(key, name)
        if values:
            parts.append(f"{name} " + " ".join("/".join(v) for v in values))
    parts.append("goal " + "/".join(key.goal_position))
    return "; ".join(parts)


def explain_alone(
    out: Path,
    failures: Sequence[Mapping[str, Any]],
    variant: Mapping[str, Any],
    tasks: int,
    plan_seed: int,
) -> list[dict[str, Any]]:
    """The r-states of failed runs with no teacher of one building, task kind and seed, by
    running them again with the executor's ``on_step``: the building's tasks in order up to
    the last of them, with one executor (as the experiment ran them: the executor remembers
    the most similar r-state of each r-state key it met, so a run depends on the runs before
    it), the same noise, and the reproduction's learned DB as the runs found it (a run with no
    teacher stores nothing).

    Returns:
        per failure, in order: ``replayed`` (the run again took the same r-actions, step for
        step), ``success`` of the run again, and over its last :data:`LAST_STEPS` steps
        ``rstates``: one entry per r-state acted as (the robot's own, or the most similar known
        one it acted as), most steps first: ``rstate`` (:func:`rstate_text`), ``steps``,
        ``ractions`` (r-action -> steps), ``sources``, ``in_db``, ``in_qtable``.

    Raises:
        ValueError: the failures are not runs with no teacher of one building, kind and seed.
    """
    import tempfile

    from tsrrlca.control.executor import PolicyExecutor, load_run_json
    from tsrrlca.learning.policy import load_policy
    from tsrrlca.relational.trace_db import TraceDB, copy_db
    from tsrrlca.seeding import fresh_generator
    from tsrrlca.sim.mapfile import load_map
    from tsrrlca.traces.demonstrator import Demonstrator

    cells = {(f["policy"], f["building"], f["task"], int(f["seed"])) for f in failures}
    if len(cells) != 1 or next(iter(cells))[0] != "alone":
        raise ValueError(f"expected runs with no teacher of one building, kind and seed: {cells}")
    _, building, kind, seed = next(iter(cells))
    path = out / "buildings" / f"{building}.yaml"
    world = load_map(path)
    learned = rp.learning_dir(out, kind, "tsrrlca", seed)
    policy = load_policy(learned / "policy.json")
    wanted = {int(f["index"]) for f in failures}
    specs = rp.experiment_tasks(str(path), kind, tasks, plan_seed)[: max(wanted) + 1]
    noises = np.random.SeedSequence(
        seed, spawn_key=(rp.map_index(str(path)), rp.TASKS.index(kind))
    ).spawn(tasks)  # the experiment's noise of each task
    again: dict[int, tuple[Any, list[Any], dict[Any, bool]]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        copy_db(learned / "db", Path(tmp) / "db")
        prolog = rp.keyed_bridge(variant["key_elements"])
        with TraceDB(Path(tmp) / "db", prolog) as db:
            executor = PolicyExecutor(
                world,
                policy,
                db,
                prolog=prolog,
                options=rp.experiment_options(variant, kind, continuous=True),
                planner=Demonstrator(world).planner(),
            )
            for index, (spec, noise) in enumerate(zip(specs, noises, strict=False)):
                decisions: list[Any] = []
                result = executor.run(spec, fresh_generator(noise), on_step=_append(decisions))
                if index in wanted:
                    known = {d.key: executor.known(d.key) for d in decisions}
                    again[index] = (result, decisions, known)
    replays = []
    for failure in failures:
        result, decisions, known = again[int(failure["index"])]
        saved = load_run_json(out / failure["run"])["steps"]["discrete"]
        actions = [None if a is None else list(a) for a in result.discrete]
        replays.append(
            {
                "replayed": actions == saved,
                "success": bool(result.success),
                "rstates": _rstate_cells(decisions[-LAST_STEPS:], known, policy),
            }
        )
    return replays


def _append(decisions: list[Any]) -> Any:
    return lambda step, decision: decisions.append(decision)


def _rstate_cells(decisions: Sequence[Any], known: Mapping[Any, bool], policy: Any) -> list:
    cells: dict[Any, dict[str, Any]] = {}
    for decision in decisions:
        cell = cells.setdefault(
            decision.key,
            {
                "rstate": rstate_text(decision.key),
                "steps": 0,
                "ractions": {},
                "sources": {},
                "in_db": known[decision.key],
                "in_qtable": decision.key in policy.qtable,
            },
        )
        cell["steps"] += 1
        name = f"({decision.action[0]}, {decision.action[1]})"
        cell["ractions"][name] = cell["ractions"].get(name, 0) + 1
        source = str(decision.source)
        cell["sources"][source] = cell["sources"].get(source, 0) + 1
    return sorted(cells.values(), key=lambda c: -c["steps"])


def table(summary: Mapping[str, Any]) -> str:
    """The summary as Markdown: per task kind and policy, then per building."""
    lines = [
        "| task | policy | success | guidance per building | stuck requests, all runs "
        "| hits per run | steps never met | steps met only while learning |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for kind, per_policy in summary["policies"].items():
        for policy, p in per_policy.items():
            lines.append(
                f"| {kind} | {policy} | {p['successes']}/{p['runs']} ({p['success_rate']:.0%}) "
                f"| {p['guidance_per_building']:.1f} | {p['stuck']} | {p['hits_per_run']:.2f} "
                f"| {p['unknown_fraction']:.1%} | {p['learned_fraction']:.1%} |"
            )
    kinds = list(summary["policies"])
    head = " | ".join(f"{k} {p}" for k in kinds for p in LEARNED_POLICIES)
    lines += ["", f"| building | {head} | " + " | ".join(f"{k} guidance" for k in kinds) + " |"]
    lines.append("|---" * (1 + len(kinds) * (len(LEARNED_POLICIES) + 1)) + "|")
    for building, cells in summary["by_building"].items():
        counts = [
            "{}/{}".format(*cells.get(k, {}).get(p, [0, 0]))
            for k in kinds
            for p in LEARNED_POLICIES
        ]
        guidance = [f"{cells.get(k, {}).get('guidance', 0.0):.1f}" for k in kinds]
        lines.append(f"| {building} | " + " | ".join(counts + guidance) + " |")
    return "\n".join(lines)


def failures_text(summary: Mapping[str, Any]) -> str:
    """One line per failed run of a learned policy: where it ended and what it did over its
    last steps (with ``replay``, the r-states it acted as there)."""
    lines = []
    for f in summary["failures"]:
        top = ", ".join(f"{a} x{n}" for a, n in list(f["last_ractions"].items())[:3])
        line = (
            f"- {f['building']} {f['task']} task {f['index']} seed {f['seed']} {f['policy']}: "
            f"{f['steps']}/{f['step_limit']} steps, ended in {f['region']} ({f['place']}) "
            f"{f['to_go_m']:.1f} m from the {'goal' if f['task'] == 'navigate' else 'target'}, "
            f"{f['hits']} hits; last {LAST_STEPS} steps "
            f"{f['last_path_m']:.1f} m driven, {f['last_net_m']:.1f} m net, {top}; "
            f"{f['ending']}; the demonstrator took {f['demonstrator_steps']} steps"
        )
        replay = f.get("replay")
        if replay:
            states = "; ".join(f"[{c['rstate']}] x{c['steps']}" for c in replay["rstates"][:2])
            exact = "" if replay["replayed"] else " (replay differs)"
            line += f"; r-states{exact}: {states}"
        lines.append(line)
    return "\n".join(lines)


# ------------------------------------------------------------------------------ picture

#: Colours of the paths: the runs with no teacher by task kind, and failures by policy.
KIND_COLOURS = {"navigate": "#1f5fbf", "follow": "#2a9d4f"}
FAILURE_COLOURS = {"alone": "#d62020", "discrete": "#e07b00", "continuous": "#8a2be2"}


def draw_buildings(
    out: Path, buildings: Sequence[Path], rows: Sequence[Mapping[str, Any]], path: Path
) -> Path:
    """One picture of every building with the paths of its runs with no teacher (thin, by
    task kind) and of every failed run of a learned policy (thick, by policy, a cross where it
    ended); written atomically to ``path`` (PNG)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    from tsrrlca.control.executor import load_run_json
    from tsrrlca.sim.draw import draw_map
    from tsrrlca.sim.mapfile import load_map

    columns = min(3, len(buildings))
    lines = math.ceil(len(buildings) / columns)
    fig = Figure(figsize=(5.2 * columns, 3.9 * lines))
    FigureCanvasAgg(fig)
    for k, file in enumerate(buildings):
        ax = fig.add_subplot(lines, columns, k + 1)
        world = load_map(file)
        draw_map(ax, world, names=False)
        mine = [r for r in rows if r["building"] == file.stem]
        for row in mine:
            failed = row["policy"] in LEARNED_POLICIES and not row["success"]
            if row["policy"] != "alone" and not failed:
                continue
            xy = np.asarray(load_run_json(out / row["run"])["steps"]["pose"]).reshape(-1, 3)
            if failed:
                colour = FAILURE_COLOURS[row["policy"]]
                ax.plot(xy[:, 0], xy[:, 1], color=colour, linewidth=1.4, zorder=8)
                ax.plot(xy[-1, 0], xy[-1, 1], "x", color=colour, markersize=7, mew=2, zorder=9)
            else:
                ax.plot(
                    xy[:, 0], xy[:, 1], color=KIND_COLOURS[row["task"]], linewidth=0.6,
                    alpha=0.45, zorder=7,
                )  # fmt: skip
        alone = [r for r in mine if r["policy"] == "alone"]
        done = sum(1 for r in alone if r["success"])
        ax.set_title(f"{file.stem}: alone {done}/{len(alone)}", fontsize=9)
        ax.tick_params(labelsize=5)
        ax.set_xlabel("x (m)", fontsize=6)
        ax.set_ylabel("y (m)", fontsize=6)
    handles = [
        Line2D([], [], color=c, linewidth=1.0, label=f"{kind}, no teacher")
        for kind, c in KIND_COLOURS.items()
    ] + [
        Line2D([], [], color=c, linewidth=1.6, marker="x", label=f"failed: {policy}")
        for policy, c in FAILURE_COLOURS.items()
    ]
    across = min(len(handles), 2 * columns)
    below = math.ceil(len(handles) / across) * 0.3 / fig.get_figheight()  # the legend's share
    fig.legend(handles=handles, loc="lower center", ncol=across, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, below, 1, 0.98))
    return atomic_write(path, lambda fh: fig.savefig(fh, format="png", dpi=110))


# ------------------------------------------------------------------------------ command


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--run", type=Path, required=True, help="a reproduction's directory")
    parser.add_argument("--buildings", type=int, default=6, help="plans per plan seed")
    parser.add_argument(
        "--plan-seed", type=int, nargs="+", default=[9001], help="seeds of the plans"
    )
    parser.add_argument("--seeds", type=int, nargs="+", help="learning seeds (default: all)")
    parser.add_argument("--kinds", nargs="+", default=list(rp.TASKS), help="task kinds")
    parser.add_argument("--tasks", type=int, help="tasks per building and kind (default: RUN's)")
    parser.add_argument("--workers", type=int, default=2, help="worker processes")
    parser.add_argument(
        "--explain",
        action="store_true",
        help="run the failed runs with no teacher again to record their r-states",
    )
    parser.add_argument("-o", "--out", type=Path, required=True, help="output directory")
    args = parser.parse_args(argv)
    if args.buildings < 1 or (args.tasks is not None and args.tasks < 1):
        parser.error("--buildings and --tasks: expected at least 1")

    def status(done: int, total: int) -> None:
        print(f"\r{done}/{total} buildings, kinds and seeds", end="", file=sys.stderr, flush=True)

    try:
        summary = run_benchmark(
            args.run, args.out, args.buildings, args.plan_seed, seeds=args.seeds,
            kinds=args.kinds, tasks=args.tasks, workers=args.workers, explain=args.explain,
            status=status,
        )  # fmt: skip
    except TsrrlcaError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(file=sys.stderr)
    print(table(summary))
    failed = len(summary["failures"])
    print(f"\n{failed} failed runs of the learned policies ({args.out / 'summary.json'}):")
    print(failures_text(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())
