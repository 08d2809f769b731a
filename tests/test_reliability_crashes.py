"""kill -9: the reproduction's workers end with it; a learning run killed at any point can be
resumed or restarted, its DB back at the checkpoint (docs/reliability.md)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest


def _alive(pid: int) -> bool:
    """The process exists and is not a zombie (read from Linux's /proc: the project's platform,
    which its bootstrap installs on)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] not in ("Z", "X")


def _children(pid: int) -> list[int]:
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                found.append(int(entry.name))
    return found


def test_kill_9_of_the_parent_ends_its_workers_and_resource_tracker(tmp_path: Path) -> None:
    (tmp_path / "slow_jobs.py").write_text(
        "import os, pathlib, time\n"
        "def nap(seconds, folder):\n"
        "    (pathlib.Path(folder) / str(os.getpid())).write_text('started')\n"
        "    time.sleep(seconds)\n"
    )
    program = textwrap.dedent(
        f"""
        import sys
        sys.path.insert(0, {str(tmp_path)!r})
        from slow_jobs import nap
        from tsrrlca.experiments.reproduce import run_jobs
        jobs = [(nap, (120, {str(tmp_path / "started")!r}))] * 2
        run_jobs(jobs, 2, None, lambda i, r: None)
        """
    )
    (tmp_path / "started").mkdir()
    parent = subprocess.Popen([sys.executable, "-c", program])
    helpers: list[int] = []
    try:
        deadline = time.monotonic() + 60
        while len(list((tmp_path / "started").iterdir())) < 2 and time.monotonic() < deadline:
            time.sleep(0.1)
        assert len(list((tmp_path / "started").iterdir())) == 2
        helpers += _children(parent.pid)  # the workers and the resource tracker
        assert len(helpers) >= 2
        parent.send_signal(signal.SIGKILL)
        parent.wait(timeout=10)
        deadline = time.monotonic() + 20
        while any(_alive(p) for p in helpers) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert not [p for p in helpers if _alive(p)]
    finally:
        parent.kill()
        for pid in helpers:
            if _alive(pid):
                os.kill(pid, signal.SIGKILL)


# ------------------------------------------------------------------------------ learn


def test_learn_killed_between_manifest_and_first_checkpoint_can_start_again(tmp_path) -> None:
    """kill -9 right after manifest.json, before checkpoint.json: the run starts again."""
    run = tmp_path / "run"
    program = textwrap.dedent(
        f"""
        import os, signal
        from tsrrlca.learning import curves
        def killed(*args, **kwargs):
            os.kill(os.getpid(), signal.SIGKILL)
        curves.RunDir.save = killed
        from tsrrlca.learning.rq_learning import RQConfig, learn
        config = RQConfig(method="rrl", seed=1, iterations=20, checkpoint_every=10,
                          eval_every=20, eval_tasks=1)
        learn(config, {str(run)!r})
        """
    )
    killed = subprocess.run([sys.executable, "-c", program], timeout=120, capture_output=True)
    assert killed.returncode == -signal.SIGKILL, killed.stderr[-2000:]
    assert (run / "manifest.json").is_file() and not (run / "checkpoint.json").exists()
    from tsrrlca.errors import TsrrlcaError
    from tsrrlca.learning.rq_learning import RQConfig, learn

    config = RQConfig(
        method="rrl", seed=1, iterations=20, checkpoint_every=10, eval_every=20, eval_tasks=1
    )
    with pytest.raises(TsrrlcaError, match="without --resume to start it again"):
        learn(config, run, resume=True)
    result = learn(config, run)  # no checkpoint: nothing was committed, so it starts over
    assert result.counters.iteration == 20 and (run / "checkpoint.json").is_file()


def test_a_read_only_db_is_copied_writable(tmp_path: Path) -> None:
    from tsrrlca.relational.trace_db import JOURNAL_NAME, copy_db

    source = tmp_path / "db"
    source.mkdir()
    (source / JOURNAL_NAME).write_text("created(1.0).\n")
    (source / JOURNAL_NAME).chmod(0o444)
    copy_db(source, tmp_path / "copy")
    assert os.access(tmp_path / "copy" / JOURNAL_NAME, os.W_OK)


def test_resuming_takes_out_guidance_the_checkpoint_never_counted(tmp_path: Path) -> None:
    from tsrrlca.relational.prolog import bridge
    from tsrrlca.relational.rstate import FrameFacts
    from tsrrlca.relational.trace_db import TraceDB
    from tsrrlca.sim.geometry import Pose
    from tsrrlca.vocabulary import Landmark, Place

    facts = FrameFacts(
        (Landmark(1.0, 10.0, 2.0, "w"),), Place.ROOM, Pose(0.0, 0.0, 0.0), (5.0, 0.0), 0.5, 0.0
    )
    try:
        with TraceDB(tmp_path / "db") as db:
            db.record([(facts, "demo", 0)])
            db.record([(facts, "guidance-tsrrlca-seed1-s0", n) for n in range(5)])
            db.record([(facts, "guidance-tsrrlca-seed1-s1", n) for n in range(5, 8)])
            db.record([(facts, "guidance-tsrrlca-seed10-s0", n) for n in range(8)])
            # the checkpoint counted 4 guidance registers: frames 4 on are from after it
            assert db.remove_frames_from("guidance-tsrrlca-seed1-s", 4) == 4
            assert len(db) == 1 + 4 + 8
    finally:
        bridge().query_once("trace_db:trace_db_close")


# ------------------------------------------------------------------------------ transfer

#: A short transfer on Map 3 with a policy that holds no r-state and an empty DB: the teacher
#: is asked every few steps, so a kill often falls after pairs the run cut short taught.
TRANSFER = ["transfer", "--map", "map3", "--task", "navigate", "--tasks", "3", "--max-steps",
            "15", "-o", "out"]  # fmt: skip

#: Run ``tsrrlca transfer`` (argv[3:]) in a process that kills itself with SIGKILL at a point
#: (argv[1]): after the N-th (argv[2]) pair taught and written to the DB ("taught"), or just
#: before the N-th write of progress.json ("commit": the run's file written, not committed).
KILLING_TRANSFER = textwrap.dedent(
    """
    import os, signal, sys
    from tsrrlca.cli import main
    from tsrrlca.control.transfer_dir import TransferDir
    from tsrrlca.relational.trace_db import TraceDB
    point, n = sys.argv[1], int(sys.argv[2])
    calls = 0
    def killing(original, before):
        def call(*args, **kwargs):
            global calls
            calls += 1
            if before and calls == n:
                os.kill(os.getpid(), signal.SIGKILL)
            answer = original(*args, **kwargs)
            if not before and calls == n:
                os.kill(os.getpid(), signal.SIGKILL)
            return answer
        return call
    if point == "taught":
        TraceDB.add = killing(TraceDB.add, before=False)
    else:
        TransferDir._write = killing(TransferDir._write, before=True)
    sys.exit(main(sys.argv[3:]))
    """
)


@pytest.fixture
def transfer_setup(tmp_path: Path) -> list[str]:
    """An empty DB and a policy holding no r-state; the transfer's arguments."""
    from tsrrlca.learning.policy import Policy, relational_representation, save_policy
    from tsrrlca.learning.qtable import QTable
    from tsrrlca.relational.prolog import bridge
    from tsrrlca.relational.trace_db import TraceDB

    TraceDB(tmp_path / "db").close()
    representation = relational_representation(bridge().settings())
    policy = Policy("tsrrlca", "navigate", QTable(), representation=representation)
    save_policy(policy, tmp_path / "nav.json")
    return [*TRANSFER, "--policy", str(tmp_path / "nav.json"), "--db", str(tmp_path / "db")]


def _tsrrlca(cwd: Path, argv: list[str], kill: tuple[str, int] | None = None, after=None):
    """``tsrrlca ARGV`` in a subprocess in ``cwd``; killed at a point (``kill``) or after
    ``after`` seconds."""
    point, n = kill or ("none", 0)
    command = [sys.executable, "-c", KILLING_TRANSFER, point, str(n), *argv]
    process = subprocess.Popen(command, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        _, err = process.communicate(timeout=after if after is not None else 120)
    except subprocess.TimeoutExpired:
        process.send_signal(signal.SIGKILL)
        _, err = process.communicate(timeout=30)
    return process.returncode, err.decode(errors="replace")


def _transfer_results(out: Path) -> dict:
    """Everything a transfer leaves that a seed fixes: the summary, the runs without their
    wall-clock times, and the DB's registers in order."""
    from tsrrlca.relational.trace_db import TraceDB

    runs = {}
    for path in sorted((out / "runs").glob("*.json")):
        run = json.loads(path.read_text())
        run["steps"].pop("decision_seconds")
        for event in run["guidance"]:
            event.pop("seconds")
        run["summary"] = {k: v for k, v in run["summary"].items() if "decision_ms" not in k}
        runs[path.name] = run
    with TraceDB(out / "db") as db:
        registers = [
            (r.trace, r.frame, r.raction.key) for key in db.rstate_keys() for r in db.registers(key)
        ]
    return {"summary": json.loads((out / "summary.json").read_text()), "runs": runs,
            "registers": registers}  # fmt: skip


def _committed_and_held(out: Path) -> tuple[int, int]:
    """The registers the last commit of ``out/progress.json`` counts, and the DB holds."""
    from tsrrlca.relational.trace_db import TraceDB

    progress = json.loads((out / "progress.json").read_text())
    state = progress["done"][-1] if progress["done"] else progress["db"]
    with TraceDB(out / "db") as db:
        return state["registers"], len(db)


def test_transfer_killed_at_any_moment_resumes_to_the_same_results(
    transfer_setup: list[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """kill -9 after a pair was taught mid-run, between a run's file and its commit, and at a
    moment drawn at random: each --resume brings the DB back to the last finished run, and
    the end is what an uninterrupted transfer with the same seed gives."""
    import random

    from tsrrlca.cli import main
    from tsrrlca.relational.prolog import bridge

    whole, cut = tmp_path / "whole", tmp_path / "cut"
    whole.mkdir(), cut.mkdir()
    started = time.monotonic()
    code, err = _tsrrlca(whole, transfer_setup)
    assert code == 0, err[-2000:]
    duration = time.monotonic() - started
    expected = _transfer_results(whole / "out")
    bridge().query_once("trace_db:trace_db_close")
    assert expected["summary"]["guidance"] >= 20  # the teacher is asked in every run

    # 1. mid-run, right after the 14th taught pair was written (the 2nd task's discrete run)
    code, _ = _tsrrlca(cut, transfer_setup, kill=("taught", 14))
    assert code == -signal.SIGKILL
    committed, held = _committed_and_held(cut / "out")
    assert held > committed  # pairs of the run cut short are in the DB
    code, err = _tsrrlca(cut, transfer_setup)
    assert code == 1 and "add --resume" in err
    # 2. resumed, and killed between the next run's file and its commit
    code, _ = _tsrrlca(cut, [*transfer_setup, "--resume"], kill=("commit", 3))
    assert code == -signal.SIGKILL
    progress = json.loads((cut / "out" / "progress.json").read_text())
    assert len(progress["done"]) == 4 and (cut / "out/runs/01-continuous.json").exists()
    # 3. resumed, and killed at a moment nobody chose
    moment = random.uniform(0.2, 1.0) * duration
    code, err = _tsrrlca(cut, [*transfer_setup, "--resume"], after=moment)
    assert code in (0, -signal.SIGKILL), f"killed after {moment:.2f} s: {err[-2000:]}"
    # 4. resumed to the end, in this process
    monkeypatch.chdir(cut)
    assert main([*transfer_setup, "--resume", "--json"]) == 0
    got = _transfer_results(cut / "out")
    bridge().query_once("trace_db:trace_db_close")
    assert got["registers"] == expected["registers"], f"killed after {moment:.2f} s"
    assert got["runs"] == expected["runs"]
    assert got["summary"] == expected["summary"]
    progress = json.loads((cut / "out" / "progress.json").read_text())
    # the third process may have died before it read progress.json
    assert len(progress["resumed"]) in (2, 3) and len(progress["done"]) == 9
