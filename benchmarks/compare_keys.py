"""How the r-state key's granularity shapes the trace DB, transfer and learning.

For each candidate ``key_elements`` setting this records nothing new: it reads demonstrations
(20 on Map 1, 5 on each of Maps 2 and 3; recorded once into ``--work``), computes every frame's
r-state once, and keys it under each setting. It reports the r-states and r-state/r-action
pairs of the Map 1 demonstrations and the share of the Map 2 and Map 3 frames whose r-state
the Map 1 demonstrations hold. With ``--learn N``, it also learns N TS-RRLCA iterations on Map 1
for each setting and seed and reports the greedy policy's held-out success, hits and unknown
fraction, with unknown r-states answered at random, by the most similar known r-state and by
the automatic teacher (``tsrrlca evaluate``). Runs already learned in ``--work`` are reused.

    python benchmarks/compare_keys.py --task navigate --work /tmp/keys [--learn 6000 --seeds 2]

Prints a Markdown table. Figures in ``docs/relational.md``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import subprocess
import sys
from pathlib import Path

from tsrrlca.learning.cloning import clone_trace
from tsrrlca.relational.prolog import bridge
from tsrrlca.sim.mapfile import bundled_map
from tsrrlca.traces.format import read_trace, trace_files
from tsrrlca.traces.recording import record_traces

#: Candidate keys, by the name the table gives them.
KEYS = {
    "every element kind": ("doors", "walls", "corners", "obstacles"),
    "place, doors, goal": ("doors",),
    "place, doors, walls and obstacles at hit, goal (default)": (
        "doors",
        "walls@hit",
        "obstacles@hit",
    ),
    "place, doors, walls within 1.5 m, goal": ("doors", "walls@close"),
    "place, doors, walls and obstacles within 1.5 m, goal": (
        "doors",
        "walls@close",
        "obstacles@close",
    ),
    "place, goal": (),
}
#: Demonstrations: (map, traces, seed).
DEMONSTRATIONS = (("map1", 20, 2010), ("map2", 5, 7), ("map3", 5, 7))


def rstates(work: Path, task: str) -> dict[str, list]:
    """Every frame's r-state and r-action key, per map (recording the traces if needed)."""
    prolog = bridge()
    out: dict[str, list] = {}
    for name, count, seed in DEMONSTRATIONS:
        where = work / task / name
        if not where.is_dir() or not trace_files(where):
            record_traces(bundled_map(name), task, count, seed, where)
        pairs = []
        for path in trace_files(where):
            for register in clone_trace(read_trace(path), path.stem, prolog):
                pairs.append((register.rstate, register.raction.key))
        out[name] = pairs
    return out


def table_rows(frames: dict[str, list]) -> list[dict]:
    rows = []
    for label, kinds in KEYS.items():
        keyed = {
            name: [(dataclasses.replace(r, key_elements=kinds).key, a) for r, a in pairs]
            for name, pairs in frames.items()
        }
        known = {k for k, _ in keyed["map1"]}
        shares = {
            name: sum(k in known for k, _ in keyed[name]) / len(keyed[name])
            for name in ("map2", "map3")
        }
        rows.append(
            {
                "key": label,
                "key_elements": list(kinds),
                "rstates": len(known),
                "pairs": len(set(keyed["map1"])),
                "share_map2": round(shares["map2"], 2),
                "share_map3": round(shares["map3"], 2),
            }
        )
    return rows


def learning_rows(work: Path, task: str, iterations: int, seeds: int) -> list[dict]:
    """Clone and learn under each key in a process of its own (the key is a process setting)."""
    rows = []
    for label, kinds in KEYS.items():
        if not kinds or kinds == KEYS["every element kind"]:
            continue
        for seed in range(seeds):
            run = work / task / "learn" / f"{'-'.join(kinds).replace('@', '_')}-s{seed}"
            code = LEARN_SCRIPT.format(
                kinds=tuple(kinds),
                traces=str(work / task / "map1"),
                db=str(run.parent / f"{run.name}.db"),
                run=str(run),
                task=task,
                iterations=iterations,
                seed=seed,
            )
            result = subprocess.run(
                [sys.executable, "-c", code], capture_output=True, text=True, check=True
            )
            rows.append({"key": label, "seed": seed, **json.loads(result.stdout.splitlines()[-1])})
    return rows


LEARN_SCRIPT = """
import json, shutil
from pathlib import Path
from tsrrlca.relational.prolog import bridge
prolog = bridge().keyed({kinds})
from tsrrlca.learning.cloning import clone_traces
from tsrrlca.learning.rq_learning import RQConfig, learn
from tsrrlca.learning.evaluate_commands import evaluate_run
db, run = Path({db!r}), Path({run!r})
manifest = run / "manifest.json"
done = manifest.is_file() and "result" in json.loads(manifest.read_text())
if not done or json.loads(manifest.read_text())["config"]["iterations"] != {iterations}:
    shutil.rmtree(db, ignore_errors=True); shutil.rmtree(run, ignore_errors=True)
    clone_traces({traces!r}, db, prolog)
    learn(RQConfig(method="tsrrlca", task={task!r}, iterations={iterations}, seed={seed},
                   eval_tasks=6), run, db, bridge=prolog)
out = {{}}
for unknown in ("random", "similar", "teacher"):
    r = evaluate_run(str(run), unknown)
    out[unknown] = {{k: round(r[k], 3) for k in ("success", "hits_per_task", "unknown_fraction")}}
out["states"] = json.loads((run / "manifest.json").read_text())["result"]["states"]
print(json.dumps(out))
"""


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--task", choices=("navigate", "follow"), default="navigate")
    parser.add_argument("--work", type=Path, required=True, help="directory for traces and runs")
    parser.add_argument("--learn", type=int, default=0, help="learning iterations (0: none)")
    parser.add_argument("--seeds", type=int, default=2, help="learning seeds")
    args = parser.parse_args()
    rows = table_rows(rstates(args.work, args.task))
    print(
        f"| key ({args.task}) | r-states in the Map 1 traces | pairs | Map 2 / Map 3 frames known |"
    )
    print("|---|---|---|---|")
    for row in rows:
        print(
            f"| {row['key']} | {row['rstates']} | {row['pairs']} | "
            f"{row['share_map2']:.2f} / {row['share_map3']:.2f} |"
        )
    if args.learn:
        learned = learning_rows(args.work, args.task, args.learn, args.seeds)
        by_key: dict[str, list] = {}
        for row in learned:
            by_key.setdefault(row["key"], []).append(row)
        print()
        print(
            f"| key ({args.task}, {args.learn} iterations, {args.seeds} seeds) | r-states met | "
            "success (random / similar / teacher at unknown) | hits per task (random / similar "
            "/ teacher) | unknown fraction |"
        )
        print("|---|---|---|---|---|")
        for label, runs in by_key.items():

            def mean(path: tuple[str, str], rs: list = runs) -> float:
                return sum(r[path[0]][path[1]] for r in rs) / len(rs)

            print(
                f"| {label} | {sum(r['states'] for r in runs) / len(runs):.0f} | "
                f"{mean(('random', 'success')):.2f} / {mean(('similar', 'success')):.2f} / "
                f"{mean(('teacher', 'success')):.2f} | "
                f"{mean(('random', 'hits_per_task')):.1f} / "
                f"{mean(('similar', 'hits_per_task')):.1f} / "
                f"{mean(('teacher', 'hits_per_task')):.1f} | "
                f"{mean(('random', 'unknown_fraction')):.2f} |"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
