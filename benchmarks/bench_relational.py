"""The relational layer: one frame -> r-state through Prolog, and trace DB look-ups.

Rows:

- the 15 landmarks of the paper's Table 1 -> r-state and r-action through the janus bridge
  (assert the frame's facts, evaluate the predicates in Prolog, return typed values), the
  Prolog call alone, the plain-Python reference, and the ratio bridge / reference;
- trace DB look-ups of one r-state (10 registers each) in DBs of 1k and 100k registers:
  all its registers as Python values (stage 2), read from Prolog and read again (the DB keeps
  them), and the demonstrated r-actions (stage 1);
- reopening the large DB (its snapshot and the journal lines after it).

``bench_trace_db.py`` has the DB at a million registers.
"""

from __future__ import annotations

import itertools
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from timing import block_seconds

from tsrrlca.relational import reference
from tsrrlca.relational.prolog import bridge, frame_to_prolog, key_to_prolog
from tsrrlca.relational.rstate import (
    Distance,
    Element,
    Go,
    Orientation,
    RAction,
    RState,
    Turn,
    WallElement,
    WallLength,
)
from tsrrlca.relational.trace_db import Register, TraceDB, _register_from_prolog
from tsrrlca.vocabulary import Place

REGISTERS_PER_RSTATE = 10


def median_us(fn: Callable[[], object], calls: int, blocks: int) -> float:
    """Median over ``blocks`` of the mean time of one call (µs) in a block of ``calls``."""
    return statistics.median(block_seconds(fn, calls, blocks)) * 1e6


def interleaved_ratio(
    first: Callable[[], object], second: Callable[[], object], calls: int, pairs: int
) -> float:
    """Median over ``pairs`` of (CPU time of a block of ``first``) / (CPU time of the block
    of ``second`` run right after it), both on this thread's clock (janus runs Prolog on the
    calling thread): a ratio that other work on a shared machine, which takes the core away
    from either block, moves less than the ratio of two medians of wall-clock blocks."""

    def cpu_block(block: Callable[[], object]) -> float:
        block()
        started = time.thread_time()
        for _ in range(calls):
            block()
        return time.thread_time() - started

    ratios = [cpu_block(first) / cpu_block(second) for _ in range(pairs)]
    return statistics.median(ratios)


def numbered_rstate(n: int, rng: np.random.Generator) -> RState:
    """An r-state of its own key for each n < 19,840: place and three door descriptions vary
    (doors are in the default key, every one), the numbers are random."""
    combos = _COMBOS
    place = list(Place)[n % 4]
    pairs = [_PAIRS[i] for i in combos[(n // 4) % len(combos)]]
    doors = tuple(
        Element(o, d, float(round(rng.uniform(-180, 180), 2)), float(round(rng.uniform(0, 6), 2)))
        for o, d in pairs
    )
    wall = WallElement(Orientation.FRONT, Distance.NEAR, WallLength.MEDIUM, 3.5, 2.2)
    return RState(place, doors, (wall,), (), (), (Orientation.RIGHT, Distance.FAR), False)


_PAIRS = list(itertools.product(Orientation, Distance))
_COMBOS = list(itertools.combinations(range(len(_PAIRS)), 3))


def fill(db: TraceDB, registers: int, rng: np.random.Generator) -> list[RState]:
    """Add ``registers`` registers, REGISTERS_PER_RSTATE per r-state; return the r-states."""
    rstates = [numbered_rstate(n, rng) for n in range(registers // REGISTERS_PER_RSTATE)]
    action = RAction(Go.FRONT, 0.48, Turn.SLIGHT_LEFT, 12.5)
    batch = []
    frame = 0
    for _ in range(REGISTERS_PER_RSTATE):
        for rstate in rstates:
            batch.append(Register(rstate, action, "bench", frame))
            frame += 1
            if len(batch) == 5000:
                db.add(batch)
                batch = []
    db.add(batch)
    return rstates


def lookup_rows(size: int, quick: bool) -> list[dict]:
    rng = np.random.default_rng(size)
    prolog = bridge()
    rows = []
    with tempfile.TemporaryDirectory(prefix="tsrrlca-bench-db-") as tmp:
        path = Path(tmp) / "db"
        with TraceDB(path) as db:
            rstates = fill(db, size, rng)
            probes = [rstates[i] for i in rng.integers(0, len(rstates), size=50)]
            keys = [key_to_prolog(s.key) for s in probes]
            probe = iter(itertools.cycle(probes))
            key = iter(itertools.cycle(keys))
            calls, blocks = (20, 5) if quick else (200, 15)
            first_us = median_us(
                lambda: [
                    _register_from_prolog(r, db.keyed_on)
                    for r in prolog.call("py_registers", next(key))
                ],
                calls,
                blocks,
            )
            registers_us = median_us(lambda: db.registers(next(probe)), calls, blocks)
            ractions_us = median_us(lambda: prolog.call("py_ractions", next(key)), calls, blocks)
            assert len({s.key for s in rstates}) == len(rstates)  # one key each
            assert len(db.registers(probes[0])) == REGISTERS_PER_RSTATE
        note = (
            f"{size:,} registers, {size // REGISTERS_PER_RSTATE:,} r-states; "
            f"{REGISTERS_PER_RSTATE} registers returned"
        )
        rows.append(
            {
                "benchmark": f"trace DB: all registers of one r-state, {size:,} registers",
                "value": round(first_us, 1),
                "unit": "us",
                "note": note + " as Python RState/RAction values, read from Prolog (what "
                "TraceDB.registers does the first time it is asked for a key)",
            }
        )
        rows.append(
            {
                "benchmark": f"trace DB: all registers of one r-state again, {size:,} registers",
                "value": round(registers_us, 1),
                "unit": "us",
                "note": note + "; TraceDB.registers of a key read before (kept until a change)",
            }
        )
        rows.append(
            {
                "benchmark": f"trace DB: r-actions of one r-state, {size:,} registers",
                "value": round(ractions_us, 1),
                "unit": "us",
                "note": note + "; counts per r-action (stage 1's question)",
            }
        )
        if size >= 10_000:
            start = time.perf_counter()
            TraceDB(path).close()
            rows.append(
                {
                    "benchmark": f"trace DB: reopen {size:,} registers",
                    "value": round(time.perf_counter() - start, 2),
                    "unit": "s",
                    "note": "the snapshot written on closing, then the journal lines after it",
                }
            )
    return rows


def run(quick: bool) -> list[dict]:
    facts = reference.table_1_frame()
    prolog = bridge()
    shape = frame_to_prolog(facts)
    calls, blocks = (200, 5) if quick else (2000, 15)
    bridge_us = median_us(lambda: prolog.rstate_raction(facts), calls, blocks)
    call_us = median_us(lambda: prolog.call("py_rstate_raction", shape), calls, blocks)
    reference_us = median_us(
        lambda: (reference.rstate(facts), reference.raction(facts)), calls, blocks
    )
    ratio = interleaved_ratio(
        lambda: prolog.rstate_raction(facts),
        lambda: (reference.rstate(facts), reference.raction(facts)),
        calls,
        blocks * 2,
    )
    rows = [
        {
            "benchmark": "15 landmarks -> r-state + r-action, through Prolog",
            "value": round(bridge_us, 1),
            "unit": "us",
            "note": "Table 1 frame: one janus call (assert facts, evaluate, return) + typed values",
        },
        {
            "benchmark": "15 landmarks -> r-state + r-action, the janus call alone",
            "value": round(call_us, 1),
            "unit": "us",
            "note": "py_rstate_raction/2 on the frame's tuple shape, no Python dataclasses",
        },
        {
            "benchmark": "15 landmarks -> r-state + r-action, plain-Python reference",
            "value": round(reference_us, 1),
            "unit": "us",
            "note": "tsrrlca.relational.reference, same arithmetic",
        },
        {
            "benchmark": "Prolog bridge / Python reference",
            "value": round(ratio, 2),
            "unit": "x",
            "note": "median over pairs of blocks run back to back, thread CPU time (the same "
            f"load on both); the two wall-clock medians above give {bridge_us / reference_us:.2f}",
        },
    ]
    for size in (1_000, 10_000) if quick else (1_000, 100_000):
        rows += lookup_rows(size, quick)
    return rows
