"""A trace DB held open by another process, for the tests of the DB's lock."""

from __future__ import annotations

import contextlib
import signal
import subprocess
import sys
import textwrap
from collections.abc import Iterator
from pathlib import Path

HOLDER = textwrap.dedent(
    """
    import sys, time
    from tsrrlca.relational.rstate import FrameFacts
    from tsrrlca.relational.trace_db import TraceDB
    from tsrrlca.sim.geometry import Pose
    from tsrrlca.vocabulary import Place
    db = TraceDB(sys.argv[1])
    empty = FrameFacts((), Place.ROOM, Pose(0.0, 0.0, 0.0), (5.0, 0.0))
    db.record([(empty, "holder", n) for n in range(int(sys.argv[2]))])
    print("open", flush=True)
    time.sleep(120)
    """
)


@contextlib.contextmanager
def held_db(db_dir: Path, registers: int = 0) -> Iterator[subprocess.Popen]:
    """A Python process that opens (or creates) the trace DB in ``db_dir``, records
    ``registers`` frames of trace ``holder`` into it and holds it open for the block; then
    it is killed, as a crash would end it, and waited for."""
    holder = subprocess.Popen(
        [sys.executable, "-c", HOLDER, str(db_dir), str(registers)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout is not None and holder.stderr is not None
        assert holder.stdout.readline().strip() == "open", holder.stderr.read()
        yield holder
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait(timeout=30)
