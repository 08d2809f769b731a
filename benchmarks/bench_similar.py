"""The most similar r-state at 100,000 registers: from the description index and by the scan.

The DB is built as ``bench_trace_db.py`` builds its own (synthetic registers mixed from the
real registers of 4 Map 1 demonstrations, traces of 1,000 frames): 100,000 registers
(``--quick``: 10,000).  Queries are r-states the DB does not hold: a real register's place,
goal and walls with the doors and corners of another and the obstacles of a third, drawn
afresh (so most of them are new shapes).  Rows, each the median over the queries of one
``similar:py_most_similar/3`` call through janus (minimum shared 1):

- the index (``similar:most_similar_rstate/4``), after a first query per context has made it;
- the scan of every shape of the context (``similar:most_similar_rstate_scan/4``);
- the first query of a context (the index made from the DB's shapes);
- one simulated scan (laser + sonars, Map 1) in the same run, and the index / one scan.

Every query's two answers are compared (the run stops if they differ).
"""

from __future__ import annotations

import importlib.util
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from tsrrlca.relational.prolog import bridge, rstate_to_prolog
from tsrrlca.relational.trace_db import TraceDB

SCAN = (
    "similar:py_rstate(PyRState, _RState),"
    "( similar:most_similar_rstate_scan(_RState, 1, _Key, _Shared)"
    " -> tsrrlca_bridge:key_py(_Key, _PyKey), Answer = _PyKey-_Shared"
    " ; Answer = none )"
)


def _trace_db_bench():
    path = Path(__file__).with_name("bench_trace_db.py")
    spec = importlib.util.spec_from_file_location("benchmarks.bench_trace_db", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def run(quick: bool) -> list[dict]:
    tdb = _trace_db_bench()
    size = 10_000 if quick else 100_000
    queries = 30 if quick else 200
    prolog = bridge()
    rng = np.random.default_rng(15)
    with tempfile.TemporaryDirectory(prefix="bench-similar-") as tmp:
        root = Path(tmp)
        real = tdb.real_registers(root)
        build_s = tdb.build(root / "db", real, size, 1)
        with TraceDB(root / "db", prolog) as db:
            asked = [r.rstate for r in tdb.synthetic(real, 0, queries, rng)]
            shapes = [rstate_to_prolog(r) for r in asked]
            first: list[float] = []
            seen: set = set()
            indexed, scanned = [], []
            for shape, rstate in zip(shapes, asked, strict=True):
                context = (rstate.place, rstate.goal_position, rstate.goal_reached)
                t0 = time.perf_counter()
                got = prolog.call("py_most_similar", shape, 1, module="similar")
                t1 = time.perf_counter()
                (first if context not in seen else indexed).append(t1 - t0)
                seen.add(context)
                t2 = time.perf_counter()
                expected = prolog.query_once(SCAN, {"PyRState": shape})["Answer"]
                t3 = time.perf_counter()
                scanned.append(t3 - t2)
                if (got == "none") != (expected == "none") or (
                    got != "none" and tuple(got) != tuple(expected)
                ):
                    raise RuntimeError(f"index and scan differ on {rstate}: {got} / {expected}")
            keys = len(db.rstate_keys())
    scan_us = tdb.one_scan_us()
    median_index = statistics.median(indexed) * 1e6
    where = (
        f"{size:,} registers ({keys:,} r-state keys, built in {build_s:.0f} s), "
        f"{queries} new r-states"
    )
    return [
        _row("most similar r-state from the index, median", median_index, "us", where),
        _row(
            "most similar r-state by the scan of the context's shapes, median",
            statistics.median(scanned) * 1e6,
            "us",
            "most_similar_rstate_scan/4, the same queries and answers",
        ),
        _row(
            "first query of a context (its index made), median",
            statistics.median(first) * 1e6 if first else float("nan"),
            "us",
            f"{len(first)} contexts",
        ),
        _row("one simulated scan (laser + sonars), Map 1", scan_us, "us", "same run"),
        _row("most similar from the index / one scan", median_index / scan_us, "x", "goal 2 ms"),
    ]


def _row(benchmark: str, value: float, unit: str, note: str) -> dict:
    return {"benchmark": benchmark, "value": round(value, 2), "unit": unit, "note": note}
