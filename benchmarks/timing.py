"""What every benchmark measures with: the fastest of repeated blocks, and a result row.

The machine is shared, so a block's time is mostly the benchmark plus whatever else ran; the
fastest of several blocks is the one least disturbed (as :mod:`timeit` advises), and the spread
between runs is left to the reader of several runs.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable


def block_seconds(block: Callable[[], object], calls: int, repeats: int) -> list[float]:
    """The time (s) per call of ``block`` in each of ``repeats`` blocks of ``calls`` calls,
    after one call to warm up."""
    block()
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        for _ in range(calls):
            block()
        times.append((time.perf_counter() - started) / calls)
    return times


def best_seconds(block: Callable[[], object], calls: int, repeats: int) -> float:
    """The time (s) per call of ``block`` in the fastest of :func:`block_seconds`' blocks."""
    return min(block_seconds(block, calls, repeats))


def row(benchmark: str, value: float, unit: str, note: str) -> dict:
    """One result row of ``benchmarks/run.py`` (``value`` must be a finite number)."""
    assert math.isfinite(value), f"{benchmark}: measured {value}"
    return {"benchmark": benchmark, "value": float(value), "unit": unit, "note": note}
