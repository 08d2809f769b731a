"""How close do continuous actions come to what the demonstrator did? Leave one trace out.

20 navigation and 20 following demonstrations are recorded on Map 1 (``tsrrlca record``,
for each of ``--seeds``, or read from ``--traces``) and every frame becomes a register
(``clone_trace``: perception and the Prolog r-state predicates). For each trace in turn, the
registers of the other 19 traces of its task are the DB; at every frame of the held-out trace
the discrete r-action is the one demonstrated there (what a policy that had learnt the
demonstration would choose), and each variant of :class:`LWROptions` makes it continuous.
The error is the difference from the speed (m/s) and turn (deg per step) the demonstrator
actually executed in that frame; the discrete action's own error is the baseline.

Usage (three recordings, seeds 0, 1 and 2, about three minutes)::

    .venv/bin/python benchmarks/compare_lwr.py [--seeds 0 1 2] [--traces DIR]
"""

from __future__ import annotations

import argparse
import math
import tempfile
from collections import defaultdict
from pathlib import Path

import numpy as np

from tsrrlca.control.lwr import (
    Combination,
    Kernel,
    LWROptions,
    Registers,
    RegisterSet,
    continuous_action,
    executed,
)
from tsrrlca.control.triangulation import Method, TriangulationOptions
from tsrrlca.learning.cloning import clone_trace
from tsrrlca.relational.prolog import bridge
from tsrrlca.relational.trace_db import Register
from tsrrlca.sim.mapfile import bundled_map
from tsrrlca.traces import read_trace
from tsrrlca.traces.recording import record_traces

TASKS = ("navigate", "follow")
VARIANTS: dict[str, LWROptions] = {
    "default (prior w0 = 0.25, same r-action, exact, Gaussian h = 1 m)": LWROptions(),
    "prior w0 = 0 (the registers alone)": LWROptions(prior_weight=0.0),
    "prior w0 = 1": LWROptions(prior_weight=1.0),
    "prior w0 = 4": LWROptions(prior_weight=4.0),
    "equal weights (h = 100 m) over triangulated registers": LWROptions(bandwidth=100.0),
    "all registers of the r-state": LWROptions(registers=Registers.ALL),
    "tricube kernel": LWROptions(kernel=Kernel.TRICUBE),
    "paper's triangulation (eq. 1-4)": LWROptions(
        triangulation=TriangulationOptions(method=Method.PAPER)
    ),
    "no baseline mismatch check": LWROptions(
        triangulation=TriangulationOptions(max_baseline_mismatch=math.inf)
    ),
    "all four element kinds": LWROptions(
        triangulation=TriangulationOptions(kinds=("doors", "corners", "walls", "obstacles"))
    ),
    "paper's sum (eq. 6-7), same r-action": LWROptions(combination=Combination.PAPER),
    "the paper literally (eq. 1-4, all registers, sum)": LWROptions.paper(),
}


def registers_by_trace(directory: Path, task: str) -> dict[str, list[Register]]:
    """Every frame of every ``task`` trace in ``directory`` as a register, by trace name."""
    prolog = bridge()
    out = {}
    for path in sorted(directory.glob(f"{task}-*.npz")):
        out[path.stem] = clone_trace(read_trace(path), path.stem, prolog)
    return out


def evaluate(by_trace: dict[str, list[Register]]) -> dict[str, dict[str, float]]:
    """Mean absolute speed and turn errors of each variant and of the discrete action."""
    errors: dict[str, list[tuple[float, float, bool, bool]]] = defaultdict(list)
    for held_out, frames in by_trace.items():
        db: dict[object, list[Register]] = defaultdict(list)
        for name, registers in by_trace.items():
            if name != held_out:
                for r in registers:
                    db[r.rstate.key].append(r)
        sets: dict[tuple[str, object], RegisterSet] = {}
        for frame in frames:
            demonstrated = (frame.raction.speed, frame.raction.turn_deg)
            discrete = executed(frame.raction)
            errors["discrete r-action (no LWR)"].append(
                (
                    abs(discrete[0] - demonstrated[0]),
                    abs(discrete[1] - demonstrated[1]),
                    False,
                    False,
                )
            )
            same_key = db.get(frame.rstate.key, [])
            for name, options in VARIANTS.items():
                cache = (str(options.triangulation.kinds), frame.rstate.key)
                if cache not in sets:
                    sets[cache] = RegisterSet.from_registers(same_key, options)
                action = continuous_action(frame.rstate, frame.raction, sets[cache], options)
                errors[name].append(
                    (
                        abs(action.speed - demonstrated[0]),
                        abs(action.turn_deg - demonstrated[1]),
                        action.n_used > 0,
                        action.clamped,
                    )
                )
    summary = {}
    for name, rows in errors.items():
        array = np.array(rows, dtype=float)
        summary[name] = {
            "speed": float(array[:, 0].mean()),
            "turn": float(array[:, 1].mean()),
            "used": float(array[:, 2].mean()),
            "clamped": float(array[:, 3].mean()),
            "frames": float(len(rows)),
        }
    return summary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--traces", type=Path, help="directory of navigate-*/follow-* traces (one set)"
    )
    parser.add_argument(
        "--seeds", type=int, nargs="+", default=[0, 1, 2], help="seeds of the recordings"
    )
    args = parser.parse_args()
    results: dict[str, list[dict[str, dict[str, float]]]] = defaultdict(list)
    frames: dict[str, list[int]] = defaultdict(list)
    with tempfile.TemporaryDirectory(prefix="tsrrlca-lwr-") as tmp:
        sets = [args.traces] if args.traces else []
        for seed in [] if args.traces else args.seeds:
            directory = Path(tmp) / f"seed-{seed}"
            for task in TASKS:
                record_traces(bundled_map("map1"), task, 20, seed, directory)
            sets.append(directory)
        for directory in sets:
            for task in TASKS:
                by_trace = registers_by_trace(directory, task)
                frames[task].append(sum(len(v) for v in by_trace.values()))
                results[task].append(evaluate(by_trace))
    for task in TASKS:
        runs = results[task]
        print(
            f"\n{task}: {len(runs)} recording(s) of 20 traces ({', '.join(map(str, frames[task]))}"
            " frames), leave one trace out; mean +- standard deviation over the recordings"
        )
        print(
            "| variant | speed error (m/s) | turn error (deg) | "
            "frames with registers used | clamped |"
        )
        print("|---|---|---|---|---|")
        for name in runs[0]:
            print(
                f"| {name} | {_cell(runs, name, 'speed', 3)} | {_cell(runs, name, 'turn', 2)} | "
                f"{_cell(runs, name, 'used', 0, True)} | {_cell(runs, name, 'clamped', 0, True)} |"
            )


def _cell(
    runs: list[dict[str, dict[str, float]]],
    name: str,
    field: str,
    digits: int,
    percent: bool = False,
) -> str:
    """Mean (and standard deviation when there are several runs) of one table cell."""
    values = np.array([run[name][field] for run in runs])
    scale = 100.0 if percent else 1.0
    text = f"{values.mean() * scale:.{digits}f}"
    if len(values) > 1:
        text += f" +- {values.std(ddof=1) * scale:.{digits}f}"
    return text + ("%" if percent else "")


if __name__ == "__main__":
    main()
