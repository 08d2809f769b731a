"""One decision of a running policy, from the scan to the command, on real frames of Map 1.

A DB is cloned from navigation traces recorded on Map 1 (seed 2010); every frame of those traces
is then decided again as a running robot decides it, and each part is timed separately:

- r-state: perception of the frame's laser and sonars, then the r-state predicates in Prolog
  (the two steps of :func:`tsrrlca.pipeline.observe`, one janus call), timed apart;
- DB look-up: the registers of the r-state from the trace DB (one janus call) and their
  :class:`~tsrrlca.control.lwr.RegisterSet`, paid on the first visit of an r-state only: the
  executor keeps the set per r-state (and the DB its registers as Python values), so a frame
  in an r-state met before takes it from there;
- triangulation and LWR: :func:`~tsrrlca.control.lwr.continuous_action` on that set;
- the whole decision of the continuous policy as a running robot meets it (the three
  together, the DB look-up on first visits), the same on the first visits alone, and the
  discrete decision (r-state and the policy's look-up).

Each row is the median (or the 95th percentile, or the largest) over the frames, each frame
decided once, in the order of the traces: figures per decision, as the robot meets them, on a
shared machine. The control period is 0.5 s. One simulated scan of Map 1 is timed beside each
frame's decision (under the same load, once each), and the decision and its parts are also
given as ratios to the median scan (the goal: a whole decision in at most 2 scans).

``python benchmarks/bench_decision.py --profile`` prints a profile of the decisions instead
(cProfile, the functions with the most time of their own, and the share of each layer).
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from tsrrlca.control.lwr import LWROptions, RegisterSet, continuous_action
from tsrrlca.learning.actions import demonstrated_order
from tsrrlca.learning.cloning import clone_traces, frame_scan
from tsrrlca.perception import perceive
from tsrrlca.pipeline import frame_facts
from tsrrlca.relational.prolog import bridge
from tsrrlca.relational.trace_db import TraceDB
from tsrrlca.sim.mapfile import load_map, resolve_map_path
from tsrrlca.sim.world import World
from tsrrlca.traces.format import read_traces
from tsrrlca.traces.recording import record_traces

SEED = 2010
CONTROL_PERIOD_MS = 500.0

#: The clock of every timing here: the thread's CPU time, so that the time the process waits
#: for a core on a shared machine is not counted (the load still slows what runs).
CLOCK = time.thread_time


def run(quick: bool, profiler=None) -> list[dict]:
    """The rows; with a ``cProfile.Profile``, it profiles the frames' decisions only."""
    traces_count = 2 if quick else 20
    prolog = bridge()
    path = resolve_map_path("map1")
    with tempfile.TemporaryDirectory(prefix="bench-decision-") as tmp:
        out = Path(tmp)
        record_traces(load_map(path), "navigate", traces_count, SEED, out / "traces", map_file=path)
        clone_traces(out / "traces", out / "db", prolog)
        traces = read_traces(out / "traces")
        options = LWROptions()
        parts: dict[str, list[float]] = {
            k: [] for k in ("scan", "perception", "rstate", "db", "lwr", "discrete", "first")
        }
        world = World(load_map(path), rng=np.random.default_rng(SEED))
        world.reset(world.map.starts[sorted(world.map.starts)[0]])
        registers_seen: list[int] = []
        sets: dict = {}  # the RegisterSet of each r-state met, as the executor keeps them
        with TraceDB(out / "db", prolog) as db:
            policy = {key: demonstrated_order(db.ractions(key))[0] for key in db.rstate_keys()}
            for trace in traces:
                for j in range(len(trace)):
                    scan = frame_scan(trace, j)
                    started = CLOCK()
                    world.scan()  # one simulated scan beside each decision, the same load
                    parts["scan"].append(CLOCK() - started)
                    if profiler is not None:
                        profiler.enable()
                    t0 = CLOCK()
                    percept = perceive(scan)  # pipeline.observe's two steps
                    tp = CLOCK()
                    facts = frame_facts(percept, trace.goal_distance[j], trace.goal_bearing[j])
                    rstate, _ = prolog.rstate_raction(facts)
                    t1 = CLOCK()
                    action = policy.get(rstate.key)
                    t2 = CLOCK()
                    if action is None:
                        if profiler is not None:
                            profiler.disable()
                        continue
                    registers = sets.get(rstate.key)
                    first = registers is None
                    if first:
                        registers = RegisterSet.from_registers(db.registers(rstate.key), options)
                        sets[rstate.key] = registers
                    t3 = CLOCK()
                    continuous_action(rstate, action, registers, options)
                    t4 = CLOCK()
                    if profiler is not None:
                        profiler.disable()
                    parts["perception"].append(tp - t0)
                    parts["rstate"].append(t1 - t0)
                    parts["discrete"].append(t2 - t0)
                    parts["db"].append(t3 - t2)
                    parts["lwr"].append(t4 - t3)
                    parts["first"].append(float(first))
                    registers_seen.append(len(registers))
        frames = len(parts["rstate"])
    first_visit = np.array(parts.pop("first"), dtype=bool)
    ms = {k: np.array(v) * 1e3 for k, v in parts.items()}
    scan_ms = float(np.median(ms["scan"]))
    total = ms["rstate"] + ms["db"] + ms["lwr"]
    where = (
        f"{frames} frames of {traces_count} Map 1 navigation traces (seed {SEED}) against their "
        f"own DB, {int(first_visit.sum())} of them first visits of their r-state; registers "
        f"per r-state median {np.median(registers_seen):.0f}, max {max(registers_seen)}"
    )
    rows = [
        _row("continuous decision, median", float(np.median(total)), "ms", where),
        _row(
            "continuous decision, 95th percentile",
            float(np.percentile(total, 95)),
            "ms",
            "scan to command: r-state + DB look-up (first visits) + triangulation and LWR",
        ),
        _row("continuous decision, largest", float(total.max()), "ms", "over the same frames"),
        _row(
            "continuous decision, share of the control period (95th percentile)",
            float(np.percentile(total, 95) / CONTROL_PERIOD_MS * 100.0),
            "%",
            "of 0.5 s",
        ),
        _row(
            "continuous decision on a first visit, median",
            float(np.median(total[first_visit])),
            "ms",
            "the frames whose r-state had not been met before: its registers read and prepared",
        ),
        _row(
            "r-state (perception + Prolog), median",
            float(np.median(ms["rstate"])),
            "ms",
            "tsrrlca.pipeline.observe: landmarks, place, one janus call",
        ),
        _row(
            "DB look-up + RegisterSet on a first visit, median",
            float(np.median(ms["db"][first_visit])),
            "ms",
            "TraceDB.registers of the r-state and its RegisterSet",
        ),
        _row(
            "triangulation + LWR, median",
            float(np.median(ms["lwr"])),
            "ms",
            "continuous_action on the prepared RegisterSet, default options",
        ),
        _row(
            "discrete decision, median",
            float(np.median(ms["discrete"])),
            "ms",
            "r-state + the policy's look-up",
        ),
        _row(
            "one simulated scan (laser + sonars), Map 1, median",
            scan_ms,
            "ms",
            "one World.scan beside each frame's decision, timed as the decisions",
        ),
        _row(
            "continuous decision / one scan, medians",
            float(np.median(total)) / scan_ms,
            "x",
            "goal: at most 2",
        ),
        _row(
            "continuous decision on a first visit / one scan, medians",
            float(np.median(total[first_visit])) / scan_ms,
            "x",
            "",
        ),
    ]
    for name, label, frames_of in (
        ("perception", "perception (landmarks + place)", None),
        ("rstate", "r-state (perception + Prolog)", None),
        ("db", "DB look-up + RegisterSet on a first visit", first_visit),
        ("lwr", "triangulation + LWR", None),
    ):
        values = ms[name] if frames_of is None else ms[name][frames_of]
        rows.append(
            _row(f"{label} / one scan, median", float(np.median(values)) / scan_ms, "x", "")
        )
    rows.append(
        _row(
            "Prolog r-state + r-action / one scan, median",
            float(np.median(ms["rstate"] - ms["perception"])) / scan_ms,
            "x",
            "frame facts and the janus call",
        )
    )
    return rows


def profile(quick: bool = True) -> None:
    """cProfile of :func:`run`'s decisions (the frames only, not the DB's making; a first run
    unprofiled): the functions with the most time of their own, and the share of each part of
    the project."""
    import cProfile
    import pstats

    run(quick)  # once unprofiled: numba's cache and the imports loaded
    profiler = cProfile.Profile()
    run(quick, profiler)
    stats = pstats.Stats(profiler)
    stats.sort_stats("tottime").print_stats(25)
    layers: dict[str, float] = {}
    for (path, _, function), (_, _, own, _, _) in stats.stats.items():  # type: ignore[attr-defined]
        if function == "<built-in method time.thread_time>":
            continue  # the benchmark's own clock, read between the parts
        layer = next(
            (f"tsrrlca.{name}" for name in LAYERS if f"tsrrlca/{name}/" in path),
            "Prolog (janus calls)" if "janus" in function or "janus" in path else "other",
        )
        layers[layer] = layers.get(layer, 0.0) + own
    total = sum(layers.values())
    for layer, own in sorted(layers.items(), key=lambda item: -item[1]):
        print(f"{layer:28s} {own * 1e3:8.1f} ms  {100.0 * own / total:5.1f}%")


#: The project's packages a profile's functions are counted under (others are "other":
#: numpy, the standard library, numba's dispatch).
LAYERS = ("perception", "relational", "control", "sim", "learning", "traces")


def _row(benchmark: str, value: float, unit: str, note: str) -> dict:
    return {"benchmark": benchmark, "value": round(value, 3), "unit": unit, "note": note}


if __name__ == "__main__":
    import sys

    if "--profile" in sys.argv[1:]:
        profile(quick="--full" not in sys.argv[1:])
    else:
        for row in run(quick=True):
            print(f"{row['benchmark']}: {row['value']} {row['unit']} ({row['note']})")
