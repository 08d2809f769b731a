"""Run the benchmarks and record them with the machine they ran on.

Every module ``benchmarks/bench_NAME.py`` exposes ``run(quick: bool) -> list[dict]``, each row
``{"benchmark": str, "value": float, "unit": str, "note": str}``. This script finds them, runs
them (all, or those named with ``--only``), prints one table and writes ``benchmarks/results.json``:
the entries of the benchmarks run now replace their earlier ones, the others are kept, and each
entry carries the machine, the versions, the git revision and the command that produced it.

Usage::

    .venv/bin/python benchmarks/run.py [--quick] [--only NAME ...] [--output FILE]
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import subprocess
import sys
import time
from datetime import UTC, datetime
from pathlib import Path
from types import ModuleType
from typing import Any

from rich.console import Console
from rich.table import Table

from tsrrlca.machine import machine_info

BENCH_DIR = Path(__file__).resolve().parent
RESULTS_FILE = BENCH_DIR / "results.json"
PREFIX = "bench_"
ROW_FIELDS = {"benchmark": str, "value": float, "unit": str, "note": str}


def discover(directory: Path = BENCH_DIR) -> dict[str, Path]:
    """``{NAME: path}`` of the ``bench_NAME.py`` modules in ``directory``, sorted by name."""
    found = sorted(directory.glob(f"{PREFIX}*.py"))
    return {path.stem.removeprefix(PREFIX): path for path in found}


def load_module(name: str, path: Path) -> ModuleType:
    """Import the benchmark module at ``path`` under the name ``benchmarks.bench_NAME``, with
    its directory importable (the benchmarks share :mod:`timing`)."""
    if str(path.parent) not in sys.path:
        sys.path.insert(0, str(path.parent))
    spec = importlib.util.spec_from_file_location(f"benchmarks.{PREFIX}{name}", path)
    if spec is None or spec.loader is None:
        raise ImportError(f"{path}: cannot be imported as a module")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    if not callable(getattr(module, "run", None)):
        raise TypeError(f"{path}: expected a function run(quick: bool) -> list[dict]")
    return module


def check_rows(name: str, rows: Any) -> list[dict[str, Any]]:
    """The rows a benchmark returned, checked against :data:`ROW_FIELDS`, values as floats."""
    if not isinstance(rows, list) or not rows:
        raise TypeError(f"bench_{name}.run: expected a non-empty list of rows, got {rows!r}")
    checked = []
    for i, row in enumerate(rows):
        if not isinstance(row, dict) or set(row) != set(ROW_FIELDS):
            raise TypeError(
                f"bench_{name}.run: row {i}: expected exactly the keys {sorted(ROW_FIELDS)}, "
                f"got {row!r}"
            )
        if not isinstance(row["value"], int | float):
            raise TypeError(f"bench_{name}.run: row {i}: value must be a number, got {row!r}")
        checked.append({key: kind(row[key]) for key, kind in ROW_FIELDS.items()})
    return checked


def git_revision() -> str | None:
    """The checkout's commit (with ``+changes`` if the tree differs), or None outside git."""
    try:
        head = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=BENCH_DIR, capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=BENCH_DIR,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None
    return head + ("+changes" if dirty else "")


def run_one(name: str, path: Path, quick: bool) -> dict[str, Any]:
    """Run one benchmark module; its entry for ``results.json``."""
    module = load_module(name, path)
    started = time.perf_counter()
    rows = check_rows(name, module.run(quick))
    return {
        "rows": rows,
        "quick": quick,
        "seconds": round(time.perf_counter() - started, 2),
        "finished": datetime.now(UTC).isoformat(timespec="seconds"),
        "command": " ".join([Path(sys.executable).name, *sys.argv]),
        "git": git_revision(),
        "machine": machine_info(),
    }


def merge_results(path: Path, entries: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """The contents of ``path`` (if any) with ``entries`` replacing the same benchmarks."""
    previous: dict[str, Any] = {}
    if path.exists():
        try:
            previous = json.loads(path.read_text(encoding="utf-8")).get("benchmarks", {})
        except (json.JSONDecodeError, AttributeError):
            previous = {}
    return {"benchmarks": dict(sorted({**previous, **entries}.items()))}


def results_table(entries: dict[str, dict[str, Any]]) -> Table:
    table = Table(title="tsrrlca benchmarks")
    for column, justify in (("module", "left"), ("benchmark", "left"), ("value", "right")):
        table.add_column(column, justify=justify)
    table.add_column("unit")
    table.add_column("note", overflow="fold")
    for name, entry in entries.items():
        for row in entry["rows"]:
            table.add_row(name, row["benchmark"], f"{row['value']:.4g}", row["unit"], row["note"])
    return table


def parse_args(argv: list[str] | None, available: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="short runs (a smoke test)")
    parser.add_argument(
        "--only",
        action="append",
        metavar="NAME",
        choices=available,
        help=f"run only this benchmark (repeatable): {', '.join(available)}",
    )
    parser.add_argument("--output", type=Path, default=RESULTS_FILE, help="the results file")
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    modules = discover()
    args = parse_args(argv, list(modules))
    names = args.only or list(modules)
    console = Console()
    entries = {}
    for name in names:
        console.print(f"running bench_{name} ({'quick' if args.quick else 'full'}) ...")
        entries[name] = run_one(name, modules[name], args.quick)
    console.print(results_table(entries))
    machine = next(iter(entries.values()))["machine"] if entries else machine_info()
    console.print(
        f"{machine['cpu']}, {machine['cores']} cores ({machine['usable_cores']} usable), "
        f"Python {machine['python']}, "
        + ", ".join(f"{k} {v}" for k, v in machine["packages"].items())
    )
    merged = merge_results(args.output, entries)
    args.output.write_text(json.dumps(merged, indent=2) + "\n", encoding="utf-8")
    console.print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
