"""Measures of the experiment runs, their aggregation over seeds and tasks, the claims' verdicts.

Everything here is computed from saved runs (the JSON of :func:`tsrrlca.control.executor.save_run`)
and from the rows of ``results.json``; nothing is simulated. ``docs/metrics.md`` defines each
measure and each claim's rule; the summary:

* **normalized quadratic error** (dimensionless): both paths resampled by arc length to
  :data:`QE_POINTS` points, the mean squared distance between corresponding points divided by
  the squared length of the demonstrator's (reference) path; None when the reference path has
  no length. ``L * sqrt(error)`` is the RMS deviation in metres.
* **proximity penalty** (:func:`tsrrlca.control.metrics.proximity_penalty`: -100 / -3 / -1 / 0
  from the robot's surface to the nearest wall or obstacle): summed over the poses of a run,
  and per pose.
* **execution time** (simulated s), **path length** (m), **hits** (steps), **guidance**
  (answered requests), **smoothness** (mean absolute change of the executed turn from one
  control step to the next, degrees per step), **task length** (m).
* **aggregation**: mean, sample standard deviation, min and max by (map, task, policy), over
  runs (seeds x tasks) and over the per-seed means. Quality measures are taken over the
  successful runs, counts and success over all runs.

Units: metres, seconds, degrees per step; penalties are <= 0 (closer to 0 is better).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tsrrlca.control.metrics import path_length, proximity_penalty, smoothness

#: Points each path is resampled to for the quadratic error.
QE_POINTS = 100
#: A reference path shorter than this (m) has no usable length: its error is None.
MIN_REFERENCE_LENGTH = 1e-6

#: Measures of a run that describe how well a task was performed (averaged over successes).
QUALITY_MEASURES = (
    "quadratic_error",
    "penalty",
    "penalty_per_step",
    "time_s",
    "path_length_m",
    "smoothness",
)
#: Measures averaged over every run, successful or not.
COUNT_MEASURES = ("hits", "guidance", "manhattan_m")
MEASURES = QUALITY_MEASURES + COUNT_MEASURES

#: The paper's acronyms (Figures 10-11) of (task, policy).
POLICY_TYPES: dict[tuple[str, str], str] = {
    ("navigate", "discrete"): "NPDA",
    ("navigate", "continuous"): "NPCA",
    ("follow", "discrete"): "FPDA",
    ("follow", "continuous"): "FPCA",
}
#: Order of the policies in one task's runs (guidance accumulates in this order).
RUN_ORDER = ("discrete", "continuous", "demonstrator", "flat")
#: The training map and the maps the policies never saw.
TRAINING_MAP = "map1"
UNSEEN_MAPS = ("map2", "map3")

# ------------------------------------------------------------------------------ paths


def resample_by_arc_length(path: np.ndarray, n: int = QE_POINTS) -> np.ndarray:
    """``(n, 2)`` points spaced evenly by arc length along the polyline ``path``.

    Args:
        path: ``(N, 2)`` positions (m), or ``(N, 3)`` poses (the heading is ignored).
        n: points wanted (>= 2); the first and last are the path's ends.

    A path of one point, or whose points all coincide, gives ``n`` copies of its first point.

    Raises:
        ValueError: an empty path, or ``n < 2``.
    """
    p = np.asarray(path, dtype=float)
    if p.ndim != 2 or p.shape[1] < 2 or len(p) == 0:
        raise ValueError(f"path: expected (N, 2) positions with N >= 1, got shape {p.shape}")
    if n < 2:
        raise ValueError(f"n: expected at least 2 points, got {n}")
    p = p[:, :2]
    step = np.linalg.norm(np.diff(p, axis=0), axis=1)
    keep = np.concatenate([[True], step > 0.0])  # repeated points would break the interpolation
    p = p[keep]
    s = np.concatenate([[0.0], np.cumsum(step[step > 0.0])])
    if len(p) == 1:
        return np.repeat(p, n, axis=0)
    targets = np.linspace(0.0, s[-1], n)
    return np.stack([np.interp(targets, s, p[:, 0]), np.interp(targets, s, p[:, 1])], axis=1)


def quadratic_error(path: np.ndarray, reference: np.ndarray, n: int = QE_POINTS) -> float | None:
    """The normalized quadratic error (dimensionless) of ``path`` against ``reference``.

    Both polylines are resampled by arc length to ``n`` points
    (:func:`resample_by_arc_length`); the error is the mean squared distance (m^2) between the
    i-th points of the two, divided by the squared length (m^2) of ``reference``. Identical
    paths give 0; a path offset by ``h`` from a straight reference of length ``L`` gives
    ``(h / L)^2``.

    Args:
        path: ``(N, 2)`` positions (m) the robot drove (``(N, 3)`` poses accepted).
        reference: ``(M, 2)`` positions (m) of the demonstrator's run of the same task.

    Returns:
        The error, or None when ``reference`` is shorter than :data:`MIN_REFERENCE_LENGTH`
        (a normalisation by zero length is undefined).
    """
    a = resample_by_arc_length(path, n)
    b = resample_by_arc_length(reference, n)
    length = path_length(np.asarray(reference, dtype=float)[:, :2])
    if length < MIN_REFERENCE_LENGTH:
        return None
    return float(np.mean(np.sum((a - b) ** 2, axis=1)) / length**2)


def rms_deviation(error: float, reference_length: float) -> float:
    """The RMS distance (m) between corresponding resampled points, from a normalized
    quadratic ``error`` and the reference path's length (m)."""
    return reference_length * math.sqrt(error)


# ------------------------------------------------------------------------------ one run


def run_positions(run: Mapping[str, Any]) -> np.ndarray:
    """``(N + 1, 2)`` true positions (m) of a saved run's poses."""
    return np.asarray(run["steps"]["pose"], dtype=float).reshape(-1, 3)[:, :2]


def task_length(task: Mapping[str, Any]) -> float:
    """The distance a task covers (m), as the experiments choose it: navigation, the Manhattan
    distance from the start to the goal; following, the length of the target's path."""
    if task["kind"] == "navigate":
        (x0, y0), (x1, y1) = task["start"][:2], task["goal"]
        return abs(x1 - x0) + abs(y1 - y0)
    return path_length(np.asarray(task["target_path"], dtype=float))


def run_measures(
    run: Mapping[str, Any], reference: Mapping[str, Any] | None = None
) -> dict[str, Any]:
    """The measures of one saved run (``results.json``'s experiment fields).

    Args:
        run: a run's JSON (:func:`tsrrlca.control.executor.load_run_json`).
        reference: the demonstrator's run of the same task; None leaves
            ``quadratic_error`` None (the demonstrator's own run: pass itself, giving 0).

    Returns:
        ``success``, ``time_s`` (simulated s from the first to the last pose),
        ``path_length_m``, ``penalty`` (sum over the poses, <= 0), ``penalty_per_step``
        (mean over the poses), ``hits``, ``guidance`` (answered requests), ``steps``,
        ``quadratic_error``, ``smoothness`` (degrees per step), ``manhattan_m``
        (:func:`task_length`).
    """
    steps = run["steps"]
    xy = run_positions(run)
    times = np.asarray(steps["time"], dtype=float)
    if steps.get("penalty") is not None:
        penalties = np.asarray(steps["penalty"], dtype=float)
    else:
        penalties = proximity_penalty(np.asarray(steps["clearance"], dtype=float))
    executed = np.asarray(steps["executed"], dtype=float).reshape(-1, 2)
    error = None
    if reference is not None:
        error = quadratic_error(xy, run_positions(reference))
    return {
        "success": bool(run["summary"]["success"]),
        "time_s": float(times[-1] - times[0]) if len(times) else 0.0,
        "path_length_m": path_length(xy),
        "penalty": float(penalties.sum()),
        "penalty_per_step": float(penalties.mean()) if len(penalties) else 0.0,
        "hits": int(np.count_nonzero(steps["hit"])),
        "guidance": sum(
            1
            for g in run.get("guidance", [])
            if g.get("raction") is not None and not g.get("continued", False)
        ),
        "stuck": sum(
            1
            for g in run.get("guidance", [])
            if g.get("reason") == "stuck" and not g.get("continued", False)
        ),
        "taught": sum(1 for g in run.get("guidance", []) if g.get("raction") is not None),
        "unknown_fraction": (
            float(1.0 - np.mean(np.asarray(steps["known"], dtype=bool)))
            if steps.get("known")
            else 0.0
        ),
        "learned_fraction": (
            float(np.mean([s == "learned" for s in steps["source"]]))
            if steps.get("source")
            else 0.0
        ),
        "steps": len(steps["hit"]),
        "quadratic_error": error,
        "smoothness": smoothness(executed[:, 0], executed[:, 1]).turn_change_deg,
        "manhattan_m": task_length(run["task"]),
    }


# ------------------------------------------------------------------------------ aggregation


@dataclass(frozen=True)
class Stats:
    """Mean and spread of some values.

    Attributes:
        n: values (None values are not counted).
        mean, std, min, max: of the values; ``std`` is the sample standard deviation
            (``ddof = 1``), 0 for a single value; all None when ``n == 0``.
    """

    n: int
    mean: float | None = None
    std: float | None = None
    min: float | None = None
    max: float | None = None

    def to_json(self) -> dict[str, Any]:
        return {"n": self.n, "mean": self.mean, "std": self.std, "min": self.min, "max": self.max}


def describe(values: Iterable[float | None]) -> Stats:
    """:class:`Stats` of ``values``, leaving out None and NaN."""
    v = np.array(
        [float(x) for x in values if x is not None and not math.isnan(float(x))], dtype=float
    )
    if len(v) == 0:
        return Stats(0)
    std = float(v.std(ddof=1)) if len(v) > 1 else 0.0
    return Stats(len(v), float(v.mean()), std, float(v.min()), float(v.max()))


Row = Mapping[str, Any]


def group_rows(rows: Iterable[Row], by: Sequence[str]) -> dict[tuple, list[Row]]:
    """Rows grouped by the values of the fields ``by``, groups in sorted key order."""
    groups: dict[tuple, list[Row]] = {}
    for row in rows:
        groups.setdefault(tuple(row.get(k) for k in by), []).append(row)
    return dict(sorted(groups.items(), key=lambda item: tuple(str(v) for v in item[0])))


@dataclass
class GroupSummary:
    """The runs of one group (e.g. one map, task and policy), aggregated.

    Attributes:
        key: the grouping fields and their values.
        runs, successes: runs in the group and how many succeeded.
        success_rate: ``successes / runs``.
        seeds: the seeds present.
        success_by_seed: success rate of each seed's runs.
        measures: :class:`Stats` of each measure over the runs (quality measures over the
            successful runs only, see :data:`QUALITY_MEASURES`).
        seed_measures: :class:`Stats` over seeds of each seed's mean of the measure.
    """

    key: dict[str, Any]
    runs: int
    successes: int
    success_rate: float
    seeds: list[int]
    success_by_seed: dict[int, float]
    measures: dict[str, Stats] = field(default_factory=dict)
    seed_measures: dict[str, Stats] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return {
            **self.key,
            "runs": self.runs,
            "successes": self.successes,
            "success_rate": self.success_rate,
            "seeds": self.seeds,
            "success_by_seed": {str(k): v for k, v in self.success_by_seed.items()},
            "measures": {k: s.to_json() for k, s in self.measures.items()},
            "seed_measures": {k: s.to_json() for k, s in self.seed_measures.items()},
        }


def summarise(
    rows: Sequence[Row],
    key: dict[str, Any] | None = None,
    measures: Sequence[str] = MEASURES,
    *,
    successful_only: bool = True,
) -> GroupSummary:
    """Aggregate ``rows`` (one group). With ``successful_only``, the measures in
    :data:`QUALITY_MEASURES` are taken over the successful rows only."""
    seeds = sorted({int(r["seed"]) for r in rows if r.get("seed") is not None})
    successes = sum(1 for r in rows if r.get("success"))
    by_seed = {s: [r for r in rows if r.get("seed") == s] for s in seeds}
    summary = GroupSummary(
        key=dict(key or {}),
        runs=len(rows),
        successes=successes,
        success_rate=successes / len(rows) if rows else 0.0,
        seeds=seeds,
        success_by_seed={
            s: sum(1 for r in g if r.get("success")) / len(g) for s, g in by_seed.items()
        },
    )
    for name in measures:
        quality = successful_only and name in QUALITY_MEASURES

        def picked(group: Sequence[Row], quality: bool = quality) -> list[Row]:
            return [r for r in group if r.get("success")] if quality else list(group)

        def values(group: Sequence[Row], name: str = name) -> list[Any]:
            return [r.get(name) for r in group]

        summary.measures[name] = describe(values(picked(rows)))
        summary.seed_measures[name] = describe(
            describe(values(picked(g))).mean for g in by_seed.values()
        )
    return summary


def aggregate(
    rows: Iterable[Row],
    by: Sequence[str] = ("map", "task", "policy"),
    measures: Sequence[str] = MEASURES,
    *,
    successful_only: bool = True,
) -> list[GroupSummary]:
    """One :class:`GroupSummary` per distinct value of the fields ``by`` (in sorted order)."""
    return [
        summarise(group, dict(zip(by, key, strict=True)), measures, successful_only=successful_only)
        for key, group in group_rows(rows, by).items()
    ]


def policy_type(task: str, policy: str) -> str:
    """The paper's acronym of a task and policy (NPDA, NPCA, FPDA, FPCA), or e.g.
    ``navigate/flat`` for the others."""
    return POLICY_TYPES.get((task, policy), f"{task}/{policy}")


def run_key(row: Row) -> tuple[Any, Any, Any, Any]:
    """What identifies a task run by several policies: (map, task, index, seed)."""
    return row.get("map"), row.get("task"), row.get("index"), row.get("seed")


def paired(
    rows: Iterable[Row],
    first: str = "discrete",
    second: str = "continuous",
    *,
    both_successful: bool = True,
) -> list[tuple[Row, Row]]:
    """Pairs of rows of policies ``first`` and ``second`` on the same task (map, task, index,
    seed), in task order; with ``both_successful`` only pairs where both succeeded."""
    by_policy: dict[str, dict[tuple, Row]] = {first: {}, second: {}}
    for row in rows:
        if row.get("policy") in by_policy:
            by_policy[row["policy"]][run_key(row)] = row
    pairs = []
    for key in sorted(by_policy[first], key=lambda k: tuple(str(v) for v in k)):
        other = by_policy[second].get(key)
        if other is None:
            continue
        a = by_policy[first][key]
        if both_successful and not (a.get("success") and other.get("success")):
            continue
        pairs.append((a, other))
    return pairs


def run_order(row: Row) -> tuple[Any, int]:
    """Sort key of a map's runs in the order they were made: task index, then the policy in
    :data:`RUN_ORDER`."""
    policy = row.get("policy")
    return row.get("index", 0), RUN_ORDER.index(policy) if policy in RUN_ORDER else len(RUN_ORDER)


def guidance_sequence(rows: Iterable[Row], map_name: str, task: str, seed: int) -> list[int]:
    """Guidance requests of each TS-RRLCA run (discrete and continuous) of one map, task kind
    and seed, in the order the runs were made (:func:`run_order`)."""
    picked = [
        r
        for r in rows
        if r.get("map") == map_name
        and r.get("task") == task
        and r.get("seed") == seed
        and r.get("policy") in ("discrete", "continuous")
    ]
    return [int(r.get("guidance") or 0) for r in sorted(picked, key=run_order)]


def guidance_totals(rows: Iterable[Row]) -> dict[tuple[str, str], dict[int, int]]:
    """Guidance requests summed over the TS-RRLCA runs (discrete and continuous) of each
    (task, map), per seed: the paper's Table 3 for each seed."""
    totals: dict[tuple[str, str], dict[int, int]] = {}
    for row in rows:
        if row.get("policy") not in ("discrete", "continuous"):
            continue
        per_seed = totals.setdefault((row["task"], row["map"]), {})
        seed = int(row.get("seed", 0))
        per_seed[seed] = per_seed.get(seed, 0) + int(row.get("guidance") or 0)
    return dict(sorted(totals.items()))


# ------------------------------------------------------------------------------ claims

#: Greedy success that counts as an acceptable policy (Figure 7's comparison).
LEARNED_THRESHOLD = 0.9
#: "Around 75%": the mean reduction over the two tasks must lie in this range.
REDUCTION_RANGE = (0.65, 0.85)
#: Success rate each task kind must reach on each unseen map for the policy to transfer.
TRANSFER_SUCCESS = 0.9

#: The paper's figures used in the claims and the report.
PAPER = {
    "bc": {
        "navigate": {"pairs": 934, "possible_pairs": 5240, "rstates": 655},
        "follow": {"pairs": 1406, "possible_pairs": 3149, "rstates": None},
    },
    "table3": {
        "navigate": {"map1": 2, "map2": 6, "map3": 14},
        "follow": {"map1": 7, "map2": 15, "map3": 27},
    },
    "rl_pairs": 17280,
}


def _claim(claim: str, paper: str, ours: str, held: bool | None) -> dict[str, Any]:
    return {"claim": claim, "paper": paper, "ours": ours, "held": held}


def _iterations_text(values: Sequence[int | None]) -> str:
    return ", ".join("never" if v is None else f"{v:,}" for v in values)


def median_iterations(values: Sequence[int | None]) -> float:
    """Median over seeds of the iterations to :data:`LEARNED_THRESHOLD`, a seed that never
    reached it counting as infinitely many (so the median is infinite when half never did)."""
    v = np.array([math.inf if x is None else float(x) for x in values], dtype=float)
    return float(np.median(v)) if len(v) else math.nan


def _fmt_iterations(value: float) -> str:
    return "never" if math.isinf(value) else f"{value:,.0f}"


def learning_claim(
    results: Mapping[str, Any], task: str, faster: str, slower: str, paper: str
) -> dict[str, Any]:
    """Method ``faster`` reaches :data:`LEARNED_THRESHOLD` greedy success in fewer iterations
    than ``slower`` on ``task``: the median over seeds (never = infinity) is strictly smaller.
    Not held when neither ever reached it; None when either method was not run."""
    names = {"tsrrlca": "TS-RRLCA", "rrl": "RRL", "rl": "RL"}
    claim = (
        f"{names[faster]} reaches {LEARNED_THRESHOLD:.0%} greedy success in fewer iterations "
        f"than {names[slower]} ({task})"
    )
    learning = results.get("learning", {}).get(task, {})
    missing = [m for m in (faster, slower) if not learning.get(m, {}).get("iterations_to_90")]
    if missing:
        return _claim(claim, paper, f"{', '.join(names[m] for m in missing)} not run", None)
    a = learning[faster]["iterations_to_90"]
    b = learning[slower]["iterations_to_90"]
    ma, mb = median_iterations(a), median_iterations(b)
    ours = (
        f"median {names[faster]} {_fmt_iterations(ma)} ({_iterations_text(a)}) vs "
        f"{names[slower]} {_fmt_iterations(mb)} ({_iterations_text(b)}) iterations over "
        f"{len(a)} seed(s)"
    )
    return _claim(claim, paper, ours, bool(ma < mb))


def bc_claim(results: Mapping[str, Any]) -> dict[str, Any]:
    """Behavioural cloning reduces the r-state/r-action space by around 75%: the mean of the
    tasks' reductions lies in :data:`REDUCTION_RANGE`. None without cloning figures."""
    claim = "Behavioural cloning reduces the state-action space by around 75%"
    paper = "around 75% (82.2%: 934 of 5,240 navigation; 55.4%: 1,406 of 3,149 following)"
    bc = results.get("bc") or {}
    values = {t: bc[t]["reduction"] for t in ("navigate", "follow") if t in bc}
    if not values:
        return _claim(claim, paper, "no cloning figures", None)
    mean = float(np.mean(list(values.values())))
    parts = [f"{v:.1%} {t}" for t, v in values.items()]
    ours = f"mean {mean:.1%} ({'; '.join(parts)})"
    lo, hi = REDUCTION_RANGE
    return _claim(claim, paper, ours, bool(lo <= mean <= hi))


def continuous_claim(
    rows: Sequence[Row],
    measure: str,
    better: Callable[[float, float], bool],
    claim: str,
    paper: str,
    unit: str,
) -> dict[str, Any]:
    """On the tasks both the discrete and the continuous policy completed (:func:`paired`),
    the continuous policy's mean of ``measure`` is ``better`` than the discrete one's, in every
    task kind that has such pairs. None when there are no pairs."""
    pairs = [
        (a, b) for a, b in paired(rows) if a.get(measure) is not None and b.get(measure) is not None
    ]
    if not pairs:
        return _claim(claim, paper, "no task completed by both policies", None)
    parts, verdicts = [], []
    for task in ("navigate", "follow"):
        these = [(a, b) for a, b in pairs if a.get("task") == task]
        if not these:
            continue
        d = float(np.mean([a[measure] for a, _ in these]))
        c = float(np.mean([b[measure] for _, b in these]))
        verdicts.append(better(c, d))
        pairs_text = f"{len(these)} pair{'s' if len(these) != 1 else ''}"
        parts.append(f"{task}: continuous {c:.4g} vs discrete {d:.4g}{unit} ({pairs_text})")
    return _claim(claim, paper, "; ".join(parts), all(verdicts))


def transfer_claim(rows: Sequence[Row]) -> dict[str, Any]:
    """The policies transfer to the unseen maps: on each of :data:`UNSEEN_MAPS` and each task
    kind, the TS-RRLCA runs (discrete and continuous, all seeds) succeed at least
    :data:`TRANSFER_SUCCESS` of the time. None when no unseen map was run."""
    claim = (
        f"Policies learned on Map 1 complete the tasks on Maps 2 and 3 "
        f"(success >= {TRANSFER_SUCCESS:.0%})"
    )
    paper = "all 80 runs on Maps 2 and 3 completed (with guidance)"
    picked = [
        r
        for r in rows
        if r.get("map") in UNSEEN_MAPS and r.get("policy") in ("discrete", "continuous")
    ]
    if not picked:
        return _claim(claim, paper, "no runs on Maps 2 and 3", None)
    parts, verdicts = [], []
    for (map_name, task), group in group_rows(picked, ("map", "task")).items():
        rate = sum(1 for r in group if r.get("success")) / len(group)
        verdicts.append(rate >= TRANSFER_SUCCESS)
        parts.append(f"{map_name} {task} {rate:.0%} of {len(group)}")
    return _claim(claim, paper, "; ".join(parts), all(verdicts))


def table3_means(results: Mapping[str, Any]) -> dict[str, dict[str, float]]:
    """Guidance per task kind and map, mean over seeds of the totals of
    :func:`guidance_totals`; from ``results["table3"]`` when there are no experiment rows."""
    rows = results.get("experiments") or []
    totals = guidance_totals(rows)
    if not totals:
        return {
            t: {m: float(v) for m, v in maps.items()}
            for t, maps in (results.get("table3") or {}).items()
        }
    means: dict[str, dict[str, float]] = {}
    for (task, map_name), per_seed in totals.items():
        means.setdefault(task, {})[map_name] = float(np.mean(list(per_seed.values())))
    return means


def guidance_unseen_claim(results: Mapping[str, Any]) -> dict[str, Any]:
    """The robot asks for guidance more on the unseen maps than on the training map: for each
    task kind, the mean guidance (:func:`table3_means`) on Map 1 is strictly below that on
    Map 2 and on Map 3. None without those three figures for any task kind."""
    claim = "The robot asks for guidance more often on the unseen Maps 2 and 3 than on Map 1"
    paper = "navigation 2 / 6 / 14, following 7 / 15 / 27 (Maps 1 / 2 / 3)"
    means = table3_means(results)
    parts, verdicts = [], []
    for task in ("navigate", "follow"):
        m = means.get(task, {})
        if not all(k in m for k in (TRAINING_MAP, *UNSEEN_MAPS)):
            continue
        verdicts.append(all(m[TRAINING_MAP] < m[u] for u in UNSEEN_MAPS))
        parts.append(f"{task} " + " / ".join(f"{m[k]:g}" for k in (TRAINING_MAP, *UNSEEN_MAPS)))
    if not verdicts:
        return _claim(claim, paper, "no guidance figures for Maps 1-3", None)
    return _claim(claim, paper, "; ".join(parts) + " (mean over seeds)", all(verdicts))


def guidance_decreases_claim(rows: Sequence[Row]) -> dict[str, Any]:
    """Guidance decreases as the experiments go on in a new map: for each unseen map and task
    kind that had any guidance, the requests per metre of task in the second half of the runs
    (in the order they were made, :func:`run_order`, summed over seeds) are strictly fewer than
    in the first half. Per metre, because a map's tasks are made in order of length (2 m first,
    18 m last): a raw count would compare short tasks with long ones. A run without a task
    length counts as 1 m. None when no run on an unseen map asked for guidance."""
    claim = "Guidance requests decrease as experiments accumulate in a new map"
    paper = "as the number of experiments increased, the number of unseen r-states was reduced"
    parts, verdicts = [], []
    for map_name in UNSEEN_MAPS:
        for task in ("navigate", "follow"):
            runs: dict[int, list[Row]] = {}
            for r in rows:
                if (
                    r.get("map") == map_name
                    and r.get("task") == task
                    and r.get("seed") is not None
                    and r.get("policy") in ("discrete", "continuous")
                ):
                    runs.setdefault(int(r["seed"]), []).append(r)
            asked = [0, 0]
            metres = [0.0, 0.0]
            for seed_runs in runs.values():
                ordered = sorted(seed_runs, key=run_order)
                half = len(ordered) // 2
                for k, part in enumerate((ordered[:half], ordered[len(ordered) - half :])):
                    asked[k] += sum(int(r.get("guidance") or 0) for r in part)
                    metres[k] += sum(float(r.get("manhattan_m") or 1.0) for r in part)
            if sum(asked) == 0:
                continue
            first, second = (a / m if m > 0 else 0.0 for a, m in zip(asked, metres, strict=True))
            verdicts.append(second < first)
            parts.append(
                f"{map_name} {task}: {asked[0]} over {metres[0]:.0f} m then {asked[1]} over "
                f"{metres[1]:.0f} m ({first:.2f} then {second:.2f} per m)"
            )
    if not verdicts:
        return _claim(claim, paper, "no guidance on Maps 2 and 3", None)
    return _claim(claim, paper, "; ".join(parts) + " (first half, second half)", all(verdicts))


def flat_claim(rows: Sequence[Row]) -> dict[str, Any]:
    """The relational policy transfers better than the flat baseline: on the unseen maps the
    continuous TS-RRLCA policy's success rate (all tasks and seeds) is strictly above the flat
    baseline's. None without flat runs on the unseen maps."""
    claim = (
        "TS-RRLCA (continuous) succeeds more often than flat behavioural cloning on the unseen maps"
    )
    paper = "not in the paper: the project's baseline"
    unseen = [r for r in rows if r.get("map") in UNSEEN_MAPS]
    rates = {}
    for policy in ("continuous", "flat"):
        group = [r for r in unseen if r.get("policy") == policy]
        if group:
            rates[policy] = (sum(1 for r in group if r.get("success")) / len(group), len(group))
    if len(rates) < 2:
        return _claim(claim, paper, "no flat or continuous runs on Maps 2 and 3", None)
    (c, nc), (f, nf) = rates["continuous"], rates["flat"]
    ours = f"continuous {c:.0%} of {nc} vs flat {f:.0%} of {nf}"
    return _claim(claim, paper, ours, bool(c > f))


def alone_claim(rows: Sequence[Row]) -> dict[str, Any]:
    """With no teacher at all, the continuous policy completes at least 80% of the tasks on
    each of the unseen maps and task kinds (the ``alone`` runs), and under 10% of its steps
    there fall in r-states never met (neither in the DB nor met while learning; the share
    met only while learning is reported beside it). None without alone runs on the unseen
    maps."""
    claim = (
        "With no teacher at all the continuous policy completes >= 80% of the tasks on Maps 2 "
        "and 3, under 10% of its steps in r-states never met"
    )
    paper = "not in the paper: its robot always had its user"
    parts, verdicts = [], []
    for map_name in UNSEEN_MAPS:
        for task in ("navigate", "follow"):
            group = [
                r
                for r in rows
                if r.get("map") == map_name and r.get("task") == task and r.get("policy") == "alone"
            ]
            if not group:
                continue
            rate = sum(1 for r in group if r.get("success")) / len(group)
            unknown = float(np.mean([float(r.get("unknown_fraction") or 0.0) for r in group]))
            learned = float(np.mean([float(r.get("learned_fraction") or 0.0) for r in group]))
            verdicts.append(rate >= 0.8 and unknown < 0.1)
            parts.append(
                f"{map_name} {task} {rate:.0%} ({unknown:.0%} of steps never met, "
                f"{learned:.0%} met only while learning)"
            )
    if not verdicts:
        return _claim(claim, paper, "no runs without a teacher on Maps 2 and 3", None)
    return _claim(claim, paper, "; ".join(parts), all(verdicts))


def hits_claim(rows: Sequence[Row]) -> dict[str, Any]:
    """The continuous policy's runs with the teacher on call hit something less than 0.5
    times per run on average, over every map. None without continuous runs."""
    claim = "The continuous policy hits something less than 0.5 times per run"
    paper = "not stated; the paper's robot completed its runs"
    group = [r for r in rows if r.get("policy") == "continuous"]
    if not group:
        return _claim(claim, paper, "no continuous runs", None)
    mean = float(np.mean([float(r.get("hits") or 0) for r in group]))
    return _claim(claim, paper, f"{mean:.2f} hits per run over {len(group)} runs", mean < 0.5)


def compute_claims(results: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """The verdict on each of the paper's claims (rules in each function's docstring and in
    ``docs/metrics.md``): ``{name: {"claim", "paper", "ours", "held": True | False | None}}``,
    None meaning that the results hold nothing to decide it with."""
    rows = list(results.get("experiments") or [])
    return {
        "learning_navigate_tsrrlca_rrl": learning_claim(
            results,
            "navigate",
            "tsrrlca",
            "rrl",
            "the iterations for an acceptable navigation policy are very low for TS-RRLCA "
            "compared with RRL (Figure 7(a))",
        ),
        "learning_navigate_rrl_rl": learning_claim(
            results,
            "navigate",
            "rrl",
            "rl",
            "RL needs significantly more iterations than TS-RRLCA and RRL (Figure 7(a))",
        ),
        "learning_follow_tsrrlca_rrl": learning_claim(
            results,
            "follow",
            "tsrrlca",
            "rrl",
            "TS-RRLCA needs far fewer iterations than RRL for following (Figure 7(b))",
        ),
        "bc_reduction": bc_claim(results),
        "continuous_quadratic_error": continuous_claim(
            rows,
            "quadratic_error",
            lambda c, d: c < d,
            "Continuous actions follow the demonstrator's path more closely (lower quadratic "
            "error)",
            "quadratic error lower for NPCA/FPCA than NPDA/FPDA (Figure 10(a))",
            "",
        ),
        "continuous_penalty": continuous_claim(
            rows,
            "penalty",
            lambda c, d: c > d,
            "Continuous actions keep farther from walls and obstacles (penalty closer to 0)",
            "penalty lower for continuous than discrete actions (Figure 10(b))",
            "",
        ),
        "continuous_faster": continuous_claim(
            rows,
            "time_s",
            lambda c, d: c < d,
            "Continuous actions complete the tasks faster",
            "continuous actions policies execute faster paths (Figure 11)",
            " s",
        ),
        "transfer": transfer_claim(rows),
        "guidance_unseen_maps": guidance_unseen_claim(results),
        "guidance_decreases": guidance_decreases_claim(rows),
        "flat_baseline": flat_claim(rows),
        "alone": alone_claim(rows),
        "hits": hits_claim(rows),
    }
