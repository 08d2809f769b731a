"""Behavioural cloning: registers per frame, r-states as observe() gives them, counts, re-runs,
crashes, the command line."""

from __future__ import annotations

import dataclasses
import json
import shutil
import signal
import subprocess
import sys
import textwrap
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from tsrrlca.cli import main
from tsrrlca.errors import TraceError, TsrrlcaError
from tsrrlca.learning.cloning import (
    RECORD_NAME,
    CloneRecord,
    clone_trace,
    clone_traces,
    trace_id,
)
from tsrrlca.pipeline import observe
from tsrrlca.relational.prolog import bridge
from tsrrlca.relational.trace_db import Register, TraceDB
from tsrrlca.sim.mapfile import load_map, resolve_map_path
from tsrrlca.sim.sensors import Scan
from tsrrlca.traces.format import Trace, TraceTruth, read_traces, write_trace
from tsrrlca.traces.recording import record_traces

SEED = 2010


def map1_traces(tmp_path_factory: pytest.TempPathFactory, task: str, count: int) -> Path:
    """A fresh directory of ``count`` traces of ``task`` recorded on Map 1 (seed :data:`SEED`)."""
    out = tmp_path_factory.mktemp(task)
    path = resolve_map_path("map1")
    record_traces(load_map(path), task, count, SEED, out, map_file=path)
    return out


@pytest.fixture(scope="module")
def nav_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Three navigation traces recorded on Map 1."""
    return map1_traces(tmp_path_factory, "navigate", 3)


@pytest.fixture(scope="module")
def follow_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One following trace recorded on Map 1."""
    return map1_traces(tmp_path_factory, "follow", 1)


@pytest.fixture(scope="module")
def nav_traces(nav_dir: Path) -> list[Trace]:
    return read_traces(nav_dir)


@pytest.fixture(autouse=True)
def no_db_left_open():
    """Whatever a test does, it leaves no trace DB open in this process."""
    yield
    bridge().query_once("trace_db:trace_db_close")


def all_registers(db: TraceDB) -> list[Register]:
    """Every register of ``db``, through the DB's public look-ups."""
    return [r for key in db.rstate_keys() for r in db.registers(key)]


def scan_of(trace: Trace, j: int) -> Scan:
    """Frame ``j``'s readings as a Scan, built from the header's sensor set-up."""
    laser, sonar = trace.header.sensors.laser, trace.header.sensors.sonar
    frame = trace[j]
    return Scan(
        laser.angles, frame.laser_ranges, laser.max_range,
        sonar.angles, frame.sonar_ranges, sonar.max_range,
    )  # fmt: skip


def test_one_register_per_frame_with_trace_and_frame(nav_dir, nav_traces, tmp_path) -> None:
    calls = []
    summary = clone_traces(nav_dir, tmp_path / "db", progress=lambda *a: calls.append(a))
    total = sum(len(t) for t in nav_traces)
    with TraceDB(tmp_path / "db") as db:
        registers = all_registers(db)
        assert len(db) == total
    expected = {(trace_id(t), j) for t in nav_traces for j in range(len(t))}
    assert Counter((r.trace, r.frame) for r in registers) == Counter(expected)
    assert [t.source.stem for t in nav_traces] == ["navigate-000", "navigate-001", "navigate-002"]
    assert {r.trace.split("@")[0] for r in registers} == {t.source.stem for t in nav_traces}
    assert summary.frames == summary.frames_added == total
    assert summary.traces == 3 and len(summary.added) == 3
    assert [c[0] for c in calls] == list(range(1, total + 1))
    assert {c[1] for c in calls} == {total}


def test_register_is_what_observe_gives_for_the_frame(nav_traces, tmp_path) -> None:
    trace = nav_traces[0]
    clone_traces([trace], tmp_path / "db")
    with TraceDB(tmp_path / "db") as db:
        by_frame = {r.frame: r for r in all_registers(db)}
    prolog = bridge()
    for j in range(len(trace)):
        frame = trace[j]
        seen = observe(
            prolog,
            scan_of(trace, j),
            frame.goal_distance,
            frame.goal_bearing,
            frame.odometry.speed,
            frame.odometry.turn,
        )
        assert by_frame[j].rstate.canonical() == seen.rstate.canonical()
        assert by_frame[j].rstate.key == seen.rstate.key
        assert by_frame[j].raction == seen.raction


def test_ground_truth_is_not_read(nav_traces) -> None:
    trace = nav_traces[1]
    n = len(trace)
    scrambled = dataclasses.replace(
        trace,
        truth=TraceTruth(
            poses=np.full((n, 3), 7.0),
            goals=np.full((n, 2), -3.0),
            hits=np.ones(n, dtype=bool),
            commands=np.zeros((n, 2)),
            target_poses=None,
            target_path=None,
        ),
    )
    assert clone_trace(scrambled, "t") == clone_trace(trace, "t")


def test_counts_and_reduction_from_the_registers(nav_dir, tmp_path) -> None:
    summary = clone_traces(nav_dir, tmp_path / "db")
    with TraceDB(tmp_path / "db") as db:
        registers = all_registers(db)
    rstates = {r.rstate.key for r in registers}
    pairs = {(r.rstate.key, r.raction.key) for r in registers}
    assert summary.frames == len(registers)
    assert summary.rstates == len(rstates)
    assert summary.pairs == len(pairs)
    assert summary.possible_pairs == 8 * len(rstates)
    assert summary.reduction == pytest.approx(1.0 - len(pairs) / (8 * len(rstates)))
    assert len(rstates) <= len(pairs) <= len(registers)


def test_cloning_again_adds_nothing(nav_dir, nav_traces, tmp_path) -> None:
    first = clone_traces(nav_dir, tmp_path / "db")
    again = clone_traces(nav_dir, tmp_path / "db")
    assert again.added == () and again.frames_added == 0
    assert sorted(again.skipped) == sorted(first.added)
    assert (again.frames, again.rstates, again.pairs) == (first.frames, first.rstates, first.pairs)
    # The same trace under another name has the same frames: not added either.
    copy = tmp_path / "copy"
    copy.mkdir()
    shutil.copy(nav_traces[0].source, copy / "renamed.npz")
    third = clone_traces(copy, tmp_path / "db")
    assert third.added == () and third.skipped == (trace_id(nav_traces[0]),)
    with TraceDB(tmp_path / "db") as db:
        assert len(db) == first.frames


def test_other_traces_need_append(nav_dir, follow_dir, tmp_path) -> None:
    nav = clone_traces(nav_dir, tmp_path / "db")
    with pytest.raises(TsrrlcaError, match=r"3 other trace\(s\).*--append"):
        clone_traces(follow_dir, tmp_path / "db")
    with TraceDB(tmp_path / "db") as db:
        assert len(db) == nav.frames
    both = clone_traces(follow_dir, tmp_path / "db", append=True)
    (follow,) = read_traces(follow_dir)
    assert both.frames == nav.frames + len(follow)
    assert both.traces == 4 and both.added == (trace_id(follow),)


def test_interrupted_trace_is_removed_and_cloned_again(nav_dir, nav_traces, tmp_path) -> None:
    """The state a crash while a trace's registers are written leaves: its ``begin`` in the
    clone record and only some of its registers in the DB."""
    db_dir = tmp_path / "db"
    cut = nav_traces[2]
    name = trace_id(cut)
    half = clone_trace(cut, name)[: len(cut) // 2]
    with TraceDB(db_dir) as db:
        CloneRecord.read(db_dir).write("begin", name, frames=len(cut))
        db.add(half)
    with open(db_dir / RECORD_NAME, "a") as record:
        record.write('{"event": "done", "trace": "navi')  # a record line cut short
    summary = clone_traces(nav_dir, db_dir)
    assert summary.repaired == (name,)
    assert summary.frames == sum(len(t) for t in nav_traces)
    with TraceDB(db_dir) as db:
        frames = Counter((r.trace, r.frame) for r in all_registers(db))
    assert set(frames.values()) == {1}
    assert sum(1 for t, _ in frames if t == name) == len(cut)
    assert CloneRecord.read(db_dir).state == {trace_id(t): "done" for t in nav_traces}


#: ``tsrrlca clone`` (argv[2:]) in a process that kills itself with SIGKILL just after the
#: ``begin`` of the N-th trace (argv[1]) is synced to the clone record: the traces before it
#: committed, it under way.
KILLING_CLONE = textwrap.dedent(
    """
    import os, signal, sys
    from tsrrlca.cli import main
    from tsrrlca.learning.cloning import CloneRecord
    n, begun = int(sys.argv[1]), 0
    write = CloneRecord.write
    def killing(self, event, *args, **kwargs):
        global begun
        write(self, event, *args, **kwargs)
        begun += event == "begin"
        if begun == n:
            os.kill(os.getpid(), signal.SIGKILL)
    CloneRecord.write = killing
    sys.exit(main(sys.argv[2:]))
    """
)


def test_killed_clone_leaves_whole_traces_and_rerun_completes(nav_dir, follow_dir, tmp_path):
    """kill -9 once the first of four traces is committed, while the second is cloned: the DB
    holds whole traces only, and a re-run skips the committed one and completes the DB."""
    db_dir, traces = tmp_path / "db", tmp_path / "traces"
    traces.mkdir()
    for source in [*nav_dir.glob("*.npz"), *follow_dir.glob("*.npz")]:
        shutil.copy(source, traces / source.name)
    command = ["clone", str(traces), "-o", str(db_dir)]
    killed = subprocess.run(
        [sys.executable, "-c", KILLING_CLONE, "2", *command, "--quiet"],
        capture_output=True,
        timeout=120,
    )
    assert killed.returncode == -signal.SIGKILL, killed.stderr[-2000:]
    lengths = {trace_id(t): len(t) for t in read_traces(traces)}
    record = CloneRecord.read(db_dir).state
    (committed,) = [t for t, event in record.items() if event == "done"]
    (cut,) = [t for t, event in record.items() if event == "begin"]
    with TraceDB(db_dir) as db:
        per_trace = Counter(r.trace for r in all_registers(db))
    assert per_trace == {committed: lengths[committed]} and cut in lengths and len(lengths) == 4

    cli = [sys.executable, "-m", "tsrrlca.cli", *command, "--json"]
    rerun = subprocess.run(cli, capture_output=True, text=True, timeout=120)
    assert rerun.returncode == 0, rerun.stderr
    summary = json.loads(rerun.stdout)
    assert summary["frames"] == sum(lengths.values())
    assert summary["run"]["traces_skipped"] == [committed]
    with TraceDB(db_dir) as db:
        frames = Counter((r.trace, r.frame) for r in all_registers(db))
    assert frames == Counter((t, j) for t, n in lengths.items() for j in range(n))


def test_json_output(nav_dir, tmp_path, capsys) -> None:
    assert main(["clone", str(nav_dir), "-o", str(tmp_path / "db"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    with TraceDB(tmp_path / "db") as db:
        registers = all_registers(db)
    rstates = {r.rstate.key for r in registers}
    pairs = {(r.rstate.key, r.raction.key) for r in registers}
    assert out["frames"] == len(registers)
    assert out["rstates"] == len(rstates)
    assert out["pairs"] == len(pairs)
    assert out["reduction"] == pytest.approx(1.0 - len(pairs) / (8 * len(rstates)))
    assert out["run"]["frames_added"] == len(registers)


def test_text_output(nav_dir, tmp_path, capsys) -> None:
    assert main(["clone", str(nav_dir), "-o", str(tmp_path / "db"), "--quiet"]) == 0
    captured = capsys.readouterr()
    assert captured.err == ""
    with TraceDB(tmp_path / "db") as db:
        registers = all_registers(db)
    rstates = {r.rstate.key for r in registers}
    pairs = {(r.rstate.key, r.raction.key) for r in registers}
    assert f"frames (registers)       {len(registers):,}\n" in captured.out
    assert f"r-states                 {len(rstates):,}\n" in captured.out
    assert f"r-state/r-action pairs   {len(pairs):,} of {8 * len(rstates):,}" in captured.out


@pytest.mark.parametrize("kind", ["empty", "missing"])
def test_empty_or_missing_dir_fails(kind, tmp_path, capsys) -> None:
    traces = tmp_path / "traces"
    if kind == "empty":
        traces.mkdir()
    assert main(["clone", str(traces), "-o", str(tmp_path / "db")]) == 1
    err = capsys.readouterr().err
    assert str(traces) in err
    assert not (tmp_path / "db").exists()


def test_bad_trace_file_named_before_the_db_is_touched(nav_traces, tmp_path) -> None:
    traces = tmp_path / "traces"
    write_trace(nav_traces[0], traces / "navigate-000.npz")
    (traces / "navigate-001.npz").write_bytes(b"not a zip archive")
    with pytest.raises(TraceError, match=r"navigate-001\.npz"):
        clone_traces(traces, tmp_path / "db")
    assert not (tmp_path / "db").exists()


def test_route_relation_relates_each_frame_to_a_subgoal_in_reach(nav_traces) -> None:
    from tsrrlca.learning.cloning import trace_goal
    from tsrrlca.traces.route import LOOKAHEAD, GoalRelation

    trace = nav_traces[0]
    far = trace_goal(trace, GoalRelation.FAR)
    assert far[0] is trace.goal_distance and far[1] is trace.goal_bearing
    distance, bearing = trace_goal(trace, GoalRelation.ROUTE)
    assert distance.shape == bearing.shape == (len(trace),)
    # never farther than the goal itself, and never beyond the lookahead unless it is the goal
    assert np.all(distance <= trace.goal_distance + 1e-9)
    assert np.all((distance <= LOOKAHEAD + 0.2) | np.isclose(distance, trace.goal_distance))
    # the demonstrator ends at the goal: there the sub-goal is the goal
    np.testing.assert_allclose(distance[-1], trace.goal_distance[-1], atol=1e-9)
    np.testing.assert_allclose(bearing[-1], trace.goal_bearing[-1], atol=1e-9)
    assert np.any(distance < trace.goal_distance - 0.5)  # somewhere a nearer sub-goal


def test_following_traces_keep_the_target_under_the_route_relation(follow_dir) -> None:
    from tsrrlca.learning.cloning import trace_goal
    from tsrrlca.traces.route import GoalRelation

    trace = read_traces(follow_dir)[0]
    distance, bearing = trace_goal(trace, GoalRelation.ROUTE)
    assert distance is trace.goal_distance and bearing is trace.goal_bearing


def test_a_db_holds_one_goal_relation(nav_dir, tmp_path) -> None:
    db = tmp_path / "db"
    clone_traces(nav_dir, db, goal_relation="route")
    assert CloneRecord.read(db).goal_relation().value == "route"
    with pytest.raises(TsrrlcaError, match="cloned with the goal relation route, not far"):
        clone_traces(nav_dir, db, goal_relation="far")
    with pytest.raises(TsrrlcaError, match="--goal-relation: expected one of far, route"):
        clone_traces(nav_dir, tmp_path / "other", goal_relation="nearest")
