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
        "import os, time\n"
        "def nap(seconds):\n"
        "    print('worker', os.getpid(), flush=True)\n"
        "    time.sleep(seconds)\n"
    )
    program = textwrap.dedent(
        f"""
        import sys
        sys.path.insert(0, {str(tmp_path)!r})
        from slow_jobs import nap
        from tsrrlca.experiments.reproduce import run_jobs
        run_jobs([(nap, (120,)), (nap, (120,))], 2, None, lambda i, r: None)
        """
    )
    parent = subprocess.Popen([sys.executable, "-c", program], stdout=subprocess.PIPE, text=True)
    helpers: list[int] = []
    try:
        started = [parent.stdout.readline() for _ in range(2)]
        assert all(line.startswith("worker") for line in started), started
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
