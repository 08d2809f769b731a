"""kill -9: the reproduction's workers end with it; a learning run killed at any point can be
resumed or restarted, its DB back at the checkpoint (docs/reliability.md)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest


def _alive(pid: int) -> bool:
    """The process exists and is not a zombie."""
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


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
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
    from tsrrlca.learning.rq_learning import copy_db
    from tsrrlca.relational.trace_db import JOURNAL_NAME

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
