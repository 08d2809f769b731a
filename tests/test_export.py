"""The readable Prolog policy: it chooses what the Q-table chooses on every r-state of the DB,
on the current frame too, is grouped by place, and loads in ``tsrrlca console``."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tsrrlca.errors import TsrrlcaError
from tsrrlca.learning.actions import ALL_RACTIONS, DemonstratedActions
from tsrrlca.learning.cloning import clone_traces, frame_scan
from tsrrlca.learning.export import PLACE_ORDER, export_policy, module_name
from tsrrlca.learning.policy import Policy, relational_representation, save_policy
from tsrrlca.learning.qtable import QTable
from tsrrlca.pipeline import observe
from tsrrlca.relational.prolog import bridge, key_to_prolog
from tsrrlca.relational.trace_db import TraceDB
from tsrrlca.sim.mapfile import bundled_map
from tsrrlca.traces.format import read_traces
from tsrrlca.traces.recording import record_traces


@pytest.fixture(scope="module")
def traces_and_db(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    root = tmp_path_factory.mktemp("export")
    record_traces(bundled_map("map1"), "navigate", 2, 11, root / "traces")
    clone_traces(root / "traces", root / "db")
    return root / "traces", root / "db"


@pytest.fixture(scope="module")
def policy(traces_and_db) -> Policy:
    """The DB's r-states with their r-actions, Q-values drawn so that the best one is often
    not the first offered; a few r-states get all 8 r-actions."""
    _traces, db = traces_and_db
    rng = np.random.default_rng(5)
    qtable = QTable(-1.0)
    with TraceDB(db) as opened:
        offered = DemonstratedActions.from_db(opened)
    for i, key in enumerate(offered):
        actions = ALL_RACTIONS if i % 7 == 0 else offered.offered(key)
        qtable.add(key, actions)
        for action in actions:
            qtable.set(key, action, float(rng.normal(0.0, 20.0)), int(rng.integers(0, 50)))
    return Policy(
        "tsrrlca",
        "navigate",
        qtable,
        {"db": str(db), "db_registers": 0, "db_rstates": len(offered), "seed": 0},
        {"alpha": 0.1, "gamma": 0.9, "epsilon": 0.1},
        relational_representation(bridge().settings()),
    )


@pytest.fixture(scope="module")
def exported(policy: Policy, tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("pl") / "nav_policy.pl"
    summary = export_policy(policy, path, bridge())
    assert summary.module == "nav_policy" and summary.rules == len(policy.qtable)
    bridge().load_files([path])
    return path


def test_the_rules_choose_what_the_qtable_chooses_on_every_db_rstate(
    policy: Policy, exported: Path, traces_and_db
) -> None:
    _traces, db = traces_and_db
    with TraceDB(db) as opened:
        keys = opened.rstate_keys()
    assert keys and set(keys) == set(policy.qtable.states())
    first_not_best = 0
    for key in keys:
        answer = bridge().query_once(
            "tsrrlca_bridge:key_py(_Key, PyKey),"
            " nav_policy:policy_for_key(_Key, go(G), turn(T), Q)",
            {"PyKey": key_to_prolog(key)},
        )
        assert answer["truth"] is True
        action, q = policy.qtable.best(key)
        assert (answer["G"], answer["T"]) == (action.go, action.turn)
        assert answer["Q"] == pytest.approx(q, abs=5e-4)
        first_not_best += next(iter(policy.qtable.values(key))) != action
    assert first_not_best > 0  # the check is not just "the first r-action offered"


def test_the_rules_read_the_current_frame(policy: Policy, exported: Path, traces_and_db) -> None:
    traces, _db = traces_and_db
    prolog = bridge()
    trace = read_traces(traces)[0]
    for j in (0, len(trace) // 2, len(trace) - 1):
        seen = observe(prolog, frame_scan(trace, j), float(trace.goal_distance[j]),
                       float(trace.goal_bearing[j]))  # fmt: skip
        prolog.rstate_raction(seen.facts)  # makes it the current frame
        answer = prolog.query_once("once(nav_policy:policy(go(G), turn(T), _Q))")
        action, _q = policy.qtable.best(seen.rstate.key)
        assert (answer["G"], answer["T"]) == (action.go, action.turn)


def test_the_file_is_documented_and_grouped_by_place(policy: Policy, exported: Path) -> None:
    text = exported.read_text()
    assert text.startswith("/** <module> A navigation policy learned by TS-RRLCA")
    assert ":- module(nav_policy," in text
    assert text.count("\npolicy(go(") == len(policy.qtable)
    heading = re.compile(r"^% (in-[a-z]+): (\d+) r-states?$", flags=re.MULTILINE)
    places = heading.findall(text)
    assert [p for p, _n in places] == sorted({p for p, _n in places}, key=PLACE_ORDER.index)
    sections = heading.split(text)[1:]  # place, count, text, place, count, text, ...
    for place, count, body in zip(sections[::3], sections[1::3], sections[2::3], strict=True):
        head = r"^policy\(go\(\w+\), turn\('?[\w-]+'?\), [-\d.e]+\) :-\n"
        rules = re.findall(head + r"    place\('([\w-]+)'\)", body, flags=re.MULTILINE)
        assert rules == [place] * int(count)
    kept = {
        spec.partition("@")[0]
        for spec in policy.representation["relational_settings"]["key_elements"]
    }
    for kind in ("doors", "walls", "corners", "obstacles"):
        in_bodies = f"    {kind}_detected(" in text
        assert in_bodies == (kind in kept), kind


def test_the_file_loads_in_the_console(exported: Path, traces_and_db, policy: Policy) -> None:
    _traces, db = traces_and_db
    query = "aggregate_all(count, (trace_db_rstate(K), policy_for_key(K, _, _, _)), N).\n"
    result = subprocess.run(
        [sys.executable, "-m", "tsrrlca.cli", "console", "--db", str(db), "--policy",
         str(exported)],
        input=query, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "consulted" in result.stdout
    assert f"N = {len(policy.qtable)}." in result.stdout


def test_export_policy_on_the_command_line(policy: Policy, tmp_path: Path, capsys) -> None:
    from tsrrlca.cli import main

    save_policy(policy, tmp_path / "policy.json")
    assert main(["export-policy", str(tmp_path), "-o", str(tmp_path / "p.pl")]) == 0
    assert f"wrote {len(policy.qtable)} rules" in capsys.readouterr().out
    assert (tmp_path / "p.pl").read_text().count("\npolicy(go(") == len(policy.qtable)


def test_grid_policies_are_not_rules(tmp_path: Path) -> None:
    qtable = QTable(-1.0)
    qtable.add(0, ALL_RACTIONS)
    with pytest.raises(TsrrlcaError, match="grid cells"):
        export_policy(Policy("rl", "navigate", qtable), tmp_path / "rl.pl", bridge())


@pytest.mark.parametrize(
    ("file", "module"),
    [("policy.pl", "policy"), ("nav-seed0.pl", "nav_seed0"), ("0nav.pl", "policy_0nav")],
)
def test_module_names_from_file_names(file: str, module: str) -> None:
    assert module_name(file) == module
