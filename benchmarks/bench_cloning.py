"""Behavioural cloning throughput: trace frames -> registers of the trace DB.

Records training traces on Map 1 into a temporary directory (20 navigation + 20 following, the
paper's sets, seed 2010; ``--quick``: 2 + 1) and clones each set into a fresh trace DB with
:func:`tsrrlca.learning.cloning.clone_traces`. Every frame is perceived (landmarks, place),
described by the Prolog predicates in one bridge call, and each trace's registers are written in
one batch.

Rows, for each task:

- frames per second of the cloning loop (perception + Prolog + DB batches);
- seconds for the whole ``clone_traces`` call on the set: reading and hashing the trace files,
  cloning, and counting r-states and pairs in the DB.

Both are the fastest of ``repeats`` runs (each into a new DB), the run least disturbed by other
work on the machine.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from tsrrlca.learning.cloning import clone_traces
from tsrrlca.relational.prolog import bridge
from tsrrlca.sim.mapfile import load_map, resolve_map_path
from tsrrlca.traces.recording import record_traces

SEED = 2010
TASK_NAMES = {"navigate": "navigation", "follow": "following"}


def _clone_set(traces: Path, root: Path, repeats: int) -> tuple[float, float, int, int]:
    """Fastest loop and whole-call times (s) of ``repeats`` clones, frames and traces."""
    loop, whole = [], []
    for n in range(repeats):
        started = time.perf_counter()
        summary = clone_traces(traces, root / f"{traces.name}-{n}.db")
        whole.append(time.perf_counter() - started)
        loop.append(summary.seconds)
    return min(loop), min(whole), summary.frames_added, len(summary.added)


def run(quick: bool) -> list[dict]:
    """Clone a recorded set of each task; quick=True records 2 + 1 traces and clones once."""
    counts = {"navigate": 2, "follow": 1} if quick else {"navigate": 20, "follow": 20}
    repeats = 1 if quick else 3
    map_path = resolve_map_path("map1")
    map_ = load_map(map_path)
    bridge()  # start Prolog before timing
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench-cloning-") as tmp:
        root = Path(tmp)
        for task, count in counts.items():
            traces = root / task
            record_traces(map_, task, count, SEED, traces, map_file=map_path)
            loop, whole, frames, cloned = _clone_set(traces, root, repeats)
            where = f"{cloned} {TASK_NAMES[task]} traces, {frames} frames, Map 1, seed {SEED}"
            rows.append(
                {
                    "benchmark": f"clone {TASK_NAMES[task]} traces",
                    "value": frames / loop,
                    "unit": "frames/s",
                    "note": f"{where}; perception + 1 Prolog call per frame + 1 DB batch per "
                    f"trace; fastest of {repeats}",
                }
            )
            rows.append(
                {
                    "benchmark": f"clone_traces on {cloned} {TASK_NAMES[task]} traces",
                    "value": whole,
                    "unit": "s",
                    "note": f"{where}; read + hash files, clone into a new DB, count pairs; "
                    f"fastest of {repeats}",
                }
            )
    return rows
