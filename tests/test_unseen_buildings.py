"""``benchmarks/unseen_buildings.py``: a reproduction's policies on generated buildings.

A tiny reproduction (two demonstrations on Map 1, 150 Q updates) runs on one small generated
building (the first plan of seed 156, 14.5 x 7.15 m when written), one navigation task; its
summary is checked against the runs' own JSON read back here, the building against the plan
generator, a second call against the first (nothing is run again), and a run with no teacher
run again against its saved steps.
"""

from __future__ import annotations

import importlib.util
import json
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pytest

from tsrrlca.errors import TsrrlcaError
from tsrrlca.experiments.reproduce import SETUPS, Size
from tsrrlca.learning.cloning import clone_traces
from tsrrlca.learning.flat_bc import FlatPolicy
from tsrrlca.learning.rq_learning import RQConfig, learn
from tsrrlca.relational.rstate import KEY_ELEMENTS
from tsrrlca.sim.floorplans import generated_buildings
from tsrrlca.sim.mapfile import bundled_map, load_map
from tsrrlca.traces.format import read_traces
from tsrrlca.traces.recording import record_traces

BENCHMARK = Path(__file__).resolve().parents[1] / "benchmarks" / "unseen_buildings.py"
PLAN_SEED = 156
SEED = 2010
SHORT = {"iterations": 150, "checkpoint_every": 150, "eval_every": 150, "eval_tasks": 1}


def load_benchmark():
    spec = importlib.util.spec_from_file_location("unseen_buildings", BENCHMARK)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


ub = load_benchmark()


@pytest.fixture(scope="module")
def reproduction(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A reproduction's directory with what the benchmark reads: the set-up, one navigation
    policy with its DB, and the flat baseline."""
    root = tmp_path_factory.mktemp("unseen") / "run"
    traces = root / "traces" / "navigate"
    record_traces(bundled_map("map1"), "navigate", 2, 5, traces)
    clone_traces(traces, root / "db" / "navigate")
    learn(
        RQConfig(seed=SEED, **SHORT),
        root / "learning" / f"navigate-tsrrlca-s{SEED}",
        root / "db" / "navigate",
    )
    FlatPolicy.fit(read_traces(traces)).save(root / "baseline" / "navigate.npz")
    size = Size(traces=2, seeds=1, iterations={"tsrrlca": 150}, eval_every=150, eval_tasks=1,
                tasks_per_map=1)  # fmt: skip
    setup = {**SETUPS["tsrrlca"], "key_elements": list(KEY_ELEMENTS), "goal_relation": "far"}
    settings = {"size": asdict(size), "seed": SEED, "setup": "tsrrlca", **setup}
    (root / "settings.json").write_text(json.dumps(settings))
    return root


@pytest.fixture(scope="module")
def benchmark(reproduction: Path) -> tuple[Path, dict]:
    out = reproduction.parent / "out"
    summary = ub.run_benchmark(reproduction, out, 1, [PLAN_SEED], kinds=["navigate"], workers=1)
    return out, summary


def saved_runs(out: Path) -> dict[str, list[dict]]:
    """Every run's JSON under ``out``, by policy (the file names end in the policy)."""
    runs: dict[str, list[dict]] = {}
    for path in sorted((out / "experiments").glob("*/runs/*.json")):
        runs.setdefault(path.stem.split("-", 1)[1], []).append(json.loads(path.read_text()))
    return runs


def test_the_building_is_the_generators_plan(benchmark) -> None:
    out, summary = benchmark
    assert summary["buildings"] == [f"plan{PLAN_SEED}-00"]
    world = load_map(out / "buildings" / f"plan{PLAN_SEED}-00.yaml")
    plan = generated_buildings(1, PLAN_SEED)[0]
    assert (world.width, world.height) == (plan.width, plan.height)
    np.testing.assert_array_equal(world.walls, plan.walls)
    np.testing.assert_array_equal([d.jambs for d in world.doors], [d.jambs for d in plan.doors])
    assert [(r.name, r.place) for r in world.regions] == [(r.name, r.place) for r in plan.regions]
    np.testing.assert_array_equal(world.segments, plan.segments)


def test_the_summary_is_what_the_runs_say(benchmark) -> None:
    out, summary = benchmark
    runs = saved_runs(out)
    assert set(runs) == set(ub.POLICIES)
    policies = summary["policies"]["navigate"]
    for policy, group in runs.items():
        figures = policies[policy]
        assert figures["runs"] == len(group) == 1
        assert figures["successes"] == sum(r["summary"]["success"] for r in group)
        answered = [
            g for r in group for g in r["guidance"]
            if g["raction"] is not None and not g["continued"]
        ]  # fmt: skip
        assert figures["guidance"] == len(answered)
        assert figures["stuck"] == sum(1 for g in answered if g["reason"] == "stuck")
        assert figures["hits_per_run"] == pytest.approx(
            np.mean([sum(r["steps"]["hit"]) for r in group])
        )
        never = [1.0 - np.mean(r["steps"]["known"]) if r["steps"]["known"] else 0.0 for r in group]
        assert figures["unknown_fraction"] == pytest.approx(np.mean(never))
    for policy in ("alone", "demonstrator", "flat"):
        assert policies[policy]["guidance"] == 0  # nobody on call
    assert sorted(f["policy"] for f in summary["failures"]) == sorted(
        p for p in ub.LEARNED_POLICIES if not runs[p][0]["summary"]["success"]
    )
    saved = json.loads((out / "summary.json").read_text())
    assert saved["policies"] == summary["policies"]
    assert len(saved["rows"]) == len(ub.POLICIES)
    assert (out / "buildings.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_table_has_a_line_per_policy_and_building(benchmark) -> None:
    _, summary = benchmark
    text = ub.table(summary)
    for policy in ub.POLICIES:
        assert f"| navigate | {policy} |" in text
    assert f"| plan{PLAN_SEED}-00 |" in text


def test_a_finished_building_is_not_run_again(benchmark, reproduction) -> None:
    out, summary = benchmark
    files = sorted((out / "experiments").rglob("*.json"))
    before = {p: p.stat().st_mtime_ns for p in files}
    again = ub.run_benchmark(
        reproduction, out, 1, [PLAN_SEED], kinds=["navigate"], workers=1, draw=False
    )
    assert {p: p.stat().st_mtime_ns for p in files} == before
    assert again["policies"] == summary["policies"]


def test_the_set_up_is_read_and_checked(reproduction, tmp_path) -> None:
    variant, size, seeds = ub.read_setup(reproduction)
    assert seeds == [SEED] and size.tasks_per_map == 1
    assert variant["safety"] == "steer" and variant["key_elements"] == list(KEY_ELEMENTS)
    broken = tmp_path / "broken"
    broken.mkdir()
    with pytest.raises(TsrrlcaError, match=r"settings\.json: no such file"):
        ub.read_setup(broken)
    settings = json.loads((reproduction / "settings.json").read_text())
    for field, value in (("safety", "fast"), ("stuck", "yes"), ("key_elements", ["nowhere"])):
        (broken / "settings.json").write_text(json.dumps({**settings, field: value}))
        with pytest.raises(TsrrlcaError, match=rf"settings\.json: field '{field}': expected"):
            ub.read_setup(broken)
    (broken / "settings.json").write_text(json.dumps(settings))
    with pytest.raises(TsrrlcaError, match=r"policy\.json: no such file"):
        ub.run_benchmark(broken, tmp_path / "out", 1, [PLAN_SEED], kinds=["navigate"])


def test_a_run_with_no_teacher_runs_again_step_for_step(benchmark, reproduction) -> None:
    out, summary = benchmark
    row = next(r for r in summary["rows"] if r["policy"] == "alone")
    variant, _, _ = ub.read_setup(reproduction)
    (replay,) = ub.explain_alone(out, [row], variant, 1, PLAN_SEED)
    saved = json.loads((out / row["run"]).read_text())
    assert replay["replayed"] and replay["success"] == saved["summary"]["success"]
    tail = saved["steps"]["discrete"][-ub.LAST_STEPS :]
    assert sum(c["steps"] for c in replay["rstates"]) == len(tail)
    counted = {}
    for cell in replay["rstates"]:
        for action, n in cell["ractions"].items():
            counted[action] = counted.get(action, 0) + n
    assert counted == {f"({a}, {b})": tail.count([a, b]) for a, b in tail}
    with pytest.raises(ValueError, match="expected runs with no teacher"):
        ub.explain_alone(out, [{**row, "policy": "discrete"}], variant, 1, PLAN_SEED)


def test_a_failed_run_is_told_by_how_it_ended(benchmark, tmp_path) -> None:
    # A saved run made to end turning left and right on one spot, and one made to end driving
    # straight east at 0.25 m per step: the record says where and how each ended.
    out, summary = benchmark
    row = next(r for r in summary["rows"] if r["policy"] == "alone")
    run = json.loads((out / row["run"]).read_text())
    steps, last = run["steps"], ub.LAST_STEPS
    n = len(steps["hit"])
    assert n > last
    x0, y0, _ = steps["pose"][-last - 1]
    made = {**run, "steps": dict(steps)}
    made["steps"]["pose"] = steps["pose"][: -last - 1] + [[x0, y0, 0.0]] * (last + 1)
    made["steps"]["discrete"] = steps["discrete"][: n - last] + [
        ["nil", "left"],
        ["nil", "right"],
    ] * (last // 2)
    (tmp_path / "runs").mkdir()
    (tmp_path / "runs" / "made.json").write_text(json.dumps(made))
    worlds = {row["building"]: load_map(out / "buildings" / f"{row['building']}.yaml")}
    made_row = {**row, "run": "runs/made.json"}
    failure = ub.failure_record(made_row, tmp_path, worlds, {"steps": 77})
    assert failure["ending"] == "turning on the spot"
    assert failure["last_path_m"] == 0.0 and failure["last_net_m"] == 0.0
    assert failure["last_ractions"] == {"(nil, left)": last // 2, "(nil, right)": last // 2}
    assert failure["end"] == [x0, y0, 0.0] and failure["demonstrator_steps"] == 77
    assert failure["region"] == worlds[row["building"]].region_at(x0, y0).name
    east = [[x0 + 0.25 * k, y0, 0.0] for k in range(last + 1)]
    made["steps"]["pose"] = steps["pose"][: -last - 1] + east
    made["steps"]["discrete"] = steps["discrete"][: n - last] + [["front", "nil"]] * last
    (tmp_path / "runs" / "made.json").write_text(json.dumps(made))
    failure = ub.failure_record(made_row, tmp_path, worlds)
    assert failure["ending"] == "out of time, moving"
    assert failure["last_path_m"] == pytest.approx(0.25 * last)
    assert failure["last_net_m"] == pytest.approx(0.25 * last)
    assert failure["demonstrator_steps"] is None
