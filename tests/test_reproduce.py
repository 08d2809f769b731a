"""`tsrrlca reproduce --quick`: every stage end to end; the same seed gives the same results."""

from __future__ import annotations

import json

import pytest

from tsrrlca.cli import main
from tsrrlca.errors import TsrrlcaError
from tsrrlca.experiments.reproduce import MAPS, POLICIES, SIZES, TASKS, ReproduceConfig, reproduce
from tsrrlca.relational.prolog import bridge


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce") / "quick"
    assert main(["reproduce", "--quick", "--workers", "2", "-o", str(out)]) == 0
    return out


def test_quick_reproduction_writes_every_stage(quick):
    size = SIZES["quick"]
    for task in TASKS:
        assert len(list((quick / "traces" / task).glob("*.npz"))) == size.traces
        assert (quick / "db" / task / "trace_db.journal").is_file()
        assert (quick / "baseline" / f"{task}.npz").is_file()
    results = json.loads((quick / "results.json").read_text())
    assert set(results) >= {"bc", "learning", "experiments", "table3", "claims"}
    assert set(results["learning"]["navigate"]) == {"tsrrlca", "rrl", "rl"}
    assert set(results["learning"]["follow"]) == {"tsrrlca", "rrl"}
    rows = results["experiments"]
    assert len(rows) == len(MAPS) * len(TASKS) * size.tasks_per_map * len(POLICIES)
    for row in rows:
        assert (quick / row["run"]).is_file()
        assert row["manhattan_m"] >= 2.0 or row["task"] == "follow"
    demonstrator = [r for r in rows if r["policy"] == "demonstrator"]
    assert all(r["quadratic_error"] == 0.0 for r in demonstrator)
    assert all(r["guidance"] == 0 for r in rows if r["policy"] in ("demonstrator", "flat", "alone"))
    guided = sum(r["guidance"] for r in rows if r["policy"] in ("discrete", "continuous"))
    assert guided == pytest.approx(sum(sum(m.values()) for m in results["table3"].values()))
    manifest = json.loads((quick / "manifest.json").read_text())
    assert manifest["command"][:2] == ["tsrrlca", "reproduce"]


def test_the_same_seed_gives_the_same_results(quick, tmp_path):
    # Run again, in one process instead of two workers: nothing may depend on either.
    again = reproduce(tmp_path / "again", ReproduceConfig(size="quick", workers=1))
    first = json.loads((quick / "results.json").read_text())
    assert again.results == first
    assert (tmp_path / "again" / "results.json").read_text() == (quick / "results.json").read_text()


def test_stages_already_done_are_not_redone(quick):
    before = {p: p.stat().st_mtime_ns for p in (quick / "learning").rglob("policy.json")}
    reproduce(quick, ReproduceConfig(size="quick", workers=1))
    after = {p: p.stat().st_mtime_ns for p in (quick / "learning").rglob("policy.json")}
    assert before == after


def test_a_variant_keys_every_stage_and_keeps_to_its_directory(quick, tmp_path):
    """--key-elements and --similar reach the DBs, the learners' evaluations and the
    experiments; the process's own key is restored; a directory refuses other settings."""
    before = bridge().settings()
    out = tmp_path / "variant"
    config = ReproduceConfig(
        size="quick",
        workers=1,
        setup="paper",
        key_elements=("doors", "walls@close"),
        similar=True,
    )
    reproduce(out, config)
    assert bridge().settings() == before
    for task in TASKS:
        assert json.loads((out / "db" / task / "key_elements.json").read_text()) == [
            "doors",
            "walls@close",
        ]
    learned = json.loads(
        (out / "learning" / "navigate-tsrrlca-s2010" / "manifest.json").read_text()
    )
    assert learned["config"]["eval_unknown"] == "similar"
    assert learned["config"]["goal_relation"] == "far"  # the paper's set-up
    rrl = json.loads((out / "learning" / "navigate-rrl-s2010" / "manifest.json").read_text())
    assert rrl["config"]["eval_unknown"] == "random"  # RRL has no DB to match in
    results = json.loads((out / "results.json").read_text())
    assert results["config"]["key_elements"] == ["doors", "walls@close"]
    assert results["config"]["similar"] is True
    assert results["config"]["setup"] == "paper"
    runs = [json.loads((out / r["run"]).read_text()) for r in results["experiments"]]
    similar = sum(
        r["summary"]["similar_steps"]
        for r in runs
        if r["mode"] != "demonstrator" and "similar_steps" in r["summary"]
    )
    assert similar > 0
    with pytest.raises(
        TsrrlcaError, match=r"other settings \(evaluate_on_layer, goal_relation, key_elements"
    ):
        reproduce(out, ReproduceConfig(size="quick", workers=1))
    with pytest.raises(TsrrlcaError, match="--key-elements"):
        ReproduceConfig(key_elements=("doors", "chairs"))
    with pytest.raises(TsrrlcaError, match="--setup: expected one of paper, tsrrlca"):
        ReproduceConfig(setup="mine")


def test_the_default_is_the_projects_set_up_everywhere(quick) -> None:
    default = json.loads((quick / "results.json").read_text())
    config = default["config"]
    assert config["setup"] == "tsrrlca"
    assert config["key_elements"] == ["doors@close", "walls@hit", "obstacles@hit"]
    assert config["similar"] is True and config["goal_relation"] == "trail"
    assert config["safety"] == "steer"
    learned = json.loads(
        (quick / "learning" / "navigate-tsrrlca-s2010" / "manifest.json").read_text()
    )["config"]
    assert learned["goal_relation"] == "trail" and learned["unknown"] == "similar"
    assert learned["safety"] == "off"  # the layer runs under the policies, not the learner
    assert learned["min_updates"] == 1000
    assert (learned["progress_reward"], learned["step_reward"]) == (4.0, -1.0)
    rrl = json.loads((quick / "learning" / "navigate-rrl-s2010" / "manifest.json").read_text())[
        "config"
    ]
    # the baselines learn with the same relation and rewards, without the DB's help
    assert rrl["goal_relation"] == "trail" and rrl["min_updates"] == 0
    assert (rrl["progress_reward"], rrl["step_reward"]) == (4.0, -1.0)
    rl = json.loads((quick / "learning" / "navigate-rl-s2010" / "manifest.json").read_text())
    assert (rl["config"]["progress_reward"], rl["config"]["step_reward"]) == (4.0, -1.0)
    alone = [r for r in default["experiments"] if r["policy"] == "alone"]
    assert len(alone) == len(MAPS) * len(TASKS) * SIZES["quick"].tasks_per_map
    for row in alone:
        run = json.loads((quick / row["run"]).read_text())
        assert run["info"]["teacher"] is None and run["mode"] == "continuous"
        assert run["info"]["safety"] == "steer" and run["info"]["learned"] is True
    assert config["stuck"] is True and config["learned_rstates"] is True
    for row in default["experiments"]:
        run = json.loads((quick / row["run"]).read_text())
        if row["policy"] in ("discrete", "continuous"):  # asking when stuck, with the teacher
            assert run["info"]["stuck"] is not None
        if row["policy"] in ("continuous", "alone"):  # navigation: all the r-state's registers
            registers = "all" if row["task"] == "navigate" else "same-raction"
            assert run["info"]["lwr"]["registers"] == registers
            assert run["info"]["hold_turn"] == 0


def test_a_variant_names_the_registers_of_each_task() -> None:
    from tsrrlca.experiments.reproduce import lwr_registers

    assert [lwr_registers({}, t) for t in TASKS] == ["same-raction"] * 2
    assert [lwr_registers({"lwr_registers": "all"}, t) for t in TASKS] == ["all"] * 2
    per_task = {"lwr_registers": {"navigate": "all"}}
    assert [lwr_registers(per_task, t) for t in ("navigate", "follow")] == ["all", "same-raction"]


def test_stage_one_is_evaluated_on_the_layer_the_policies_run_on(quick) -> None:
    """The project's set-up learns with no safety layer and runs its policies on ``steer``:
    its curves evaluate the greedy policy on ``steer`` (the last point is the final policy
    through it, evaluated again here), and each run's final policy is measured once more as
    it learned, with no layer."""
    from tsrrlca.learning.run_evaluation import evaluate_run

    learning = json.loads((quick / "results.json").read_text())["learning"]
    assert "final_success_as_learned" not in learning["navigate"]["rl"]  # the grid: no layer
    for task in TASKS:
        for method in ("tsrrlca", "rrl"):
            entry = learning[task][method]
            assert "final_success_on_layer" not in entry  # the curve is on the layer
            assert len(entry["final_success_as_learned"]) == len(entry["runs"])
    entry = learning["follow"]["tsrrlca"]
    run = quick / entry["runs"][0]
    config = json.loads((run / "manifest.json").read_text())["config"]
    assert (config["safety"], config["eval_safety"]) == ("off", "steer")
    on_layer = evaluate_run(str(run), unknown="similar", safety="steer")
    assert on_layer["success"] == entry["final_success"][0]
    assert evaluate_run(str(run), unknown="similar")["success"] == on_layer["success"]
    saved = json.loads((run / "on_layer.json").read_text())
    assert saved == {"safety": "off", "unknown": "similar", "success": saved["success"]}
    as_learned = evaluate_run(str(run), unknown="similar", safety="off")
    assert as_learned["success"] == entry["final_success_as_learned"][0]


def test_the_claims_are_computed_without_the_report_module(tmp_path, monkeypatch) -> None:
    """results.json's claims come from the measures themselves, not through the report: with
    the report module unimportable (blocked here) they are still every claim, never ``{}``."""
    import sys

    from tsrrlca.experiments.metrics import compute_claims
    from tsrrlca.experiments.reproduce import assemble_results

    monkeypatch.setitem(sys.modules, "tsrrlca.experiments.report", None)
    bc = {"navigate": {"reduction": 0.8}, "follow": {"reduction": 0.7}}
    results = assemble_results(tmp_path, ReproduceConfig(size="quick"), SIZES["quick"], [1], bc,
                               [], [])  # fmt: skip
    claims = results.pop("claims")
    assert claims == compute_claims(results) and "bc_reduction" in claims
