"""The trace DB at scale: a million registers opened, queried and appended to.

Real r-states first: 2 navigation and 2 following demonstrations on Map 1 (seed 2010) are
cloned into a small DB, and its registers are the shapes. A synthetic register takes place,
goal, walls and the r-action of one real register, doors and corners of a second and
obstacles of a third (so the keys spread as over many buildings' demonstrations, every
element a real one); traces are 1,000 frames long. DBs of 1,000 and 1,000,000 registers
(``--quick``: 1,000 and 20,000) are built through :meth:`TraceDB.add`, 5,000 a call, and
closed (which writes the snapshot of the large one).

Then a fresh process (so that its peak memory is the DB's) opens each DB and measures:

- opening (snapshot + the journal lines after it, or the whole journal for a small DB);
- the r-actions of one r-state (stage 1's question, ``py_ractions`` through janus), median
  over random r-states of the DB, and its ratio at the large DB to the small one;
- adding one register (:meth:`TraceDB.add`, journal line flushed), median;
- peak resident memory of that process.

Crash safety at that size: a process adds 20 registers one by one to the large DB and is
killed with SIGKILL; the next opening must find every one of them.  The look-up and add rows
are also given as a ratio to one simulated scan (laser + sonars on Map 1) timed in this run.
"""

from __future__ import annotations

import json
import resource
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from tsrrlca.learning.cloning import clone_traces
from tsrrlca.relational.prolog import bridge
from tsrrlca.relational.trace_db import Register, TraceDB
from tsrrlca.sim.mapfile import bundled_map, load_map, resolve_map_path
from tsrrlca.sim.world import World
from tsrrlca.traces.recording import record_traces

SEED = 2010
FRAMES_PER_TRACE = 1000
BATCH = 5000

# Run in a fresh process: open the DB (argv[1]), time look-ups and adds, print JSON.
MEASURE = textwrap.dedent(
    """
    import json, resource, statistics, sys, time
    import numpy as np
    from tsrrlca.relational.prolog import bridge, key_to_prolog
    from tsrrlca.relational.trace_db import TraceDB

    prolog = bridge()
    start = time.perf_counter()
    db = TraceDB(sys.argv[1], prolog)
    opened = time.perf_counter() - start
    size = len(db)
    rng = np.random.default_rng(int(sys.argv[2]))
    keys = db.rstate_keys()
    probes = [key_to_prolog(keys[i]) for i in rng.integers(0, len(keys), size=400)]
    prolog.call("py_ractions", probes[0])
    blocks = []
    for b in range(20):
        t0 = time.perf_counter()
        for key in probes[b * 20:(b + 1) * 20]:
            prolog.call("py_ractions", key)
        blocks.append((time.perf_counter() - t0) / 20 * 1e6)
    lookup = statistics.median(blocks)
    registers = db.registers(keys[0])[:1]
    adds = []
    for n in range(int(sys.argv[3])):
        register = registers[0].__class__(registers[0].rstate, registers[0].raction,
                                          "measured-adds", n)
        t0 = time.perf_counter()
        db.add([register])
        adds.append((time.perf_counter() - t0) * 1e6)
    add = statistics.median(adds) if adds else 0.0
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    db.close()
    print(json.dumps({"open": opened, "size": size, "keys": len(keys), "lookup": lookup,
                      "add": add, "rss_mb": rss}))
    """
)

# Add 20 registers one by one to the DB (argv[1]), say so, and wait to be killed.
KILLED = textwrap.dedent(
    """
    import sys, time
    from tsrrlca.relational.trace_db import TraceDB
    db = TraceDB(sys.argv[1])
    first = db.registers(db.rstate_keys()[0])[0]
    for n in range(20):
        db.add([first.__class__(first.rstate, first.raction, "killed", n)])
    print("added", flush=True)
    time.sleep(300)
    """
)


def real_registers(root: Path) -> list[Register]:
    """Every register of 2 + 2 demonstrations on Map 1, cloned into a DB under ``root``."""
    path = resolve_map_path("map1")
    map_ = load_map(path)
    for task, count in (("navigate", 2), ("follow", 2)):
        record_traces(map_, task, count, SEED, root / "traces" / task, map_file=path)
        clone_traces(root / "traces" / task, root / "real" / task)
    registers = []
    for task in ("navigate", "follow"):
        with TraceDB(root / "real" / task) as db:
            for key in db.rstate_keys():
                registers += db.registers(key)
    return registers


def synthetic(real: list[Register], first: int, n: int, rng: np.random.Generator) -> list[Register]:
    """Registers ``first`` to ``first + n - 1``, each mixed from three real ones (see the
    module docstring)."""
    picks = rng.integers(0, len(real), size=(n, 3))
    out = []
    for i, (a, b, c) in enumerate(picks, start=first):
        base, doors, obstacles = real[a].rstate, real[b].rstate, real[c].rstate
        rstate = replace(
            base, doors=doors.doors, corners=doors.corners, obstacles=obstacles.obstacles
        )
        trace = f"synthetic-{i // FRAMES_PER_TRACE:05d}"
        out.append(Register(rstate, real[a].raction, trace, i % FRAMES_PER_TRACE))
    return out


def build(path: Path, real: list[Register], n: int, seed: int) -> float:
    """Build a DB of ``n`` synthetic registers at ``path``; seconds it took (with closing)."""
    rng = np.random.default_rng(seed)
    start = time.perf_counter()
    with TraceDB(path) as db:
        for first in range(0, n, BATCH):
            db.add(synthetic(real, first, min(BATCH, n - first), rng))
    return time.perf_counter() - start


def measure(path: Path, seed: int, adds: int) -> dict:
    """The figures of a fresh process that opens the DB at ``path`` (see MEASURE)."""
    done = subprocess.run(
        [sys.executable, "-c", MEASURE, str(path), str(seed), str(adds)],
        capture_output=True,
        text=True,
        timeout=1800,
        check=False,
    )
    if done.returncode != 0:
        raise RuntimeError(f"measuring {path} failed:\n{done.stderr[-3000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def killed_writer(path: Path) -> None:
    """Run KILLED on ``path`` and kill it with SIGKILL once it has added its registers."""
    writer = subprocess.Popen(
        [sys.executable, "-c", KILLED, str(path)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = writer.stdout.readline().strip() if writer.stdout else ""
        if line != "added":
            raise RuntimeError(f"the killed writer failed: {writer.stderr.read()[-3000:]}")
    finally:
        writer.send_signal(signal.SIGKILL)
        writer.wait(timeout=60)


def one_scan_us(repeats: int = 5, calls: int = 400) -> float:
    """The fastest block's mean time of one simulated scan (laser + sonars) on Map 1 (µs)."""
    world_map = bundled_map("map1")
    world = World(world_map, rng=np.random.default_rng(0))
    world.reset(world_map.starts[sorted(world_map.starts)[0]])
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            world.scan()
        best = min(best, (time.perf_counter() - start) / calls)
    return best * 1e6


def _row(benchmark: str, value: float, unit: str, note: str) -> dict:
    return {"benchmark": benchmark, "value": round(value, 2), "unit": unit, "note": note}


def run(quick: bool) -> list[dict]:
    small, large = 1_000, 20_000 if quick else 1_000_000
    bridge()
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench-trace-db-") as tmp:
        root = Path(tmp)
        real = real_registers(root)
        shapes = f"mixed from {len(real)} real registers of 4 Map 1 demonstrations"
        built = {
            size: build(root / f"db-{size}", real, size, SEED + size) for size in (small, large)
        }
        figures = {size: measure(root / f"db-{size}", SEED, 50) for size in (small, large)}
        killed_writer(root / f"db-{large}")
        after_kill = measure(root / f"db-{large}", SEED + 1, 0)
        builder_rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        journal_mb = (root / f"db-{large}" / "trace_db.journal").stat().st_size / 1e6
    scan = one_scan_us()
    big, little = figures[large], figures[small]
    where = f"{large:,} registers, {big['keys']:,} r-states ({shapes})"
    rows.append(
        _row(
            f"trace DB: build {large:,} registers",
            built[large],
            "s",
            f"TraceDB.add, {BATCH:,} a call, then closing (snapshot); {journal_mb:,.0f} MB journal",
        )
    )
    rows.append(
        _row(
            f"trace DB: open {large:,} registers",
            big["open"],
            "s",
            f"fresh process; snapshot + journal lines after it; {where}",
        )
    )
    rows.append(
        _row(
            f"trace DB: open {small:,} registers",
            little["open"],
            "s",
            "fresh process; the whole journal checked and indexed (no snapshot)",
        )
    )
    for size, fig in ((small, little), (large, big)):
        rows.append(
            _row(
                f"trace DB: r-actions of one r-state, {size:,} registers",
                fig["lookup"],
                "us",
                f"py_ractions through janus, median of 20 blocks of 20 random r-states "
                f"of {fig['keys']:,}",
            )
        )
    rows.append(
        _row(
            f"trace DB: r-actions look-up at {large:,} / at {small:,}",
            big["lookup"] / little["lookup"],
            "x",
            "ratio of the two medians above",
        )
    )
    rows.append(
        _row(
            f"trace DB: add one register, {large:,} registers",
            big["add"],
            "us",
            "TraceDB.add of one register (checked, journal line written and flushed, "
            "indexed), median of 50",
        )
    )
    rows.append(
        _row(
            "one simulated scan (laser + sonars), Map 1",
            scan,
            "us",
            "the fastest of 5 blocks of 400, this run",
        )
    )
    rows.append(
        _row(
            f"trace DB: r-actions look-up at {large:,} / one scan",
            big["lookup"] / scan,
            "x",
            "same run",
        )
    )
    rows.append(
        _row(
            f"trace DB: add one register at {large:,} / one scan",
            big["add"] / scan,
            "x",
            "same run",
        )
    )
    rows.append(
        _row(
            f"trace DB: peak memory of a process with {large:,} registers open",
            big["rss_mb"],
            "MB",
            "ru_maxrss of the measuring process (Python + Prolog + the DB's index)",
        )
    )
    rows.append(
        _row(
            f"trace DB: peak memory of the process that built {large:,} registers",
            builder_rss,
            "MB",
            "ru_maxrss of the benchmark process (both builds, the real DBs)",
        )
    )
    kept = after_kill["size"] - big["size"] - 50
    rows.append(
        _row(
            f"trace DB: registers kept after kill -9 at {large:,}",
            kept,
            "registers",
            f"20 added one by one, then SIGKILL; reopened in {after_kill['open']:.2f} s, "
            f"{after_kill['size']:,} registers in all",
        )
    )
    return rows
