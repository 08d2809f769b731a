"""Learning curves: one CSV row per checkpoint of a run, and the plot of several runs.

``RUN/curves.csv`` has one row every ``checkpoint_every`` iterations (1,000 by default, as the
paper's Figure 7), with the columns of :data:`CURVE_FIELDS`:

| column | meaning |
|---|---|
| ``iteration`` | Q updates so far (one per control step) |
| ``episodes`` | learning episodes begun so far |
| ``accumulated_q`` | the sum of all Q-values in the table (the paper's "accumulated Q-values") |
| ``mean_q`` | ``accumulated_q / pairs`` |
| ``pairs``, ``states`` | state/action pairs and states the table holds |
| ``success`` | greedy success on the held-out tasks (empty when not evaluated at this row) |
| ``hits_per_task`` | mean hits per held-out task under the greedy policy |
| ``unknown_fraction`` | fraction of evaluation steps in states the policy does not hold |
| ``eval_steps`` | control steps the evaluation took |
| ``guidance`` | r-states so far for which the teacher gave the r-action (TS-RRLCA) |
| ``unknown_rstates`` | r-states so far that the DB did not hold when met (TS-RRLCA) |
| ``wall_time`` | seconds since the run began (resumed runs: summed over sessions) |

:func:`plot_curves` draws runs together: accumulated Q and greedy success against iterations,
one line per method and task; with several seeds the line is the mean and the band spans the
lowest to the highest seed, over the checkpoints all of them reached.
"""

from __future__ import annotations

import csv
import io
import json
import os
import shutil
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from tsrrlca.atomic import atomic_write_json, atomic_write_text, read_json_object
from tsrrlca.errors import TsrrlcaError
from tsrrlca.learning.policy import POLICY_NAME, Policy, save_policy

CURVES_NAME = "curves.csv"
MANIFEST_NAME = "manifest.json"

CURVE_FIELDS = (
    "iteration",
    "episodes",
    "accumulated_q",
    "mean_q",
    "pairs",
    "states",
    "success",
    "hits_per_task",
    "unknown_fraction",
    "eval_steps",
    "guidance",
    "unknown_rstates",
    "wall_time",
)
_INT_FIELDS = {"iteration", "episodes", "pairs", "states", "eval_steps", "guidance"}
_INT_FIELDS |= {"unknown_rstates"}

#: Colours and names of the methods in the plots.
METHOD_STYLE = {
    "tsrrlca": ("tab:blue", "TS-RRLCA"),
    "rrl": ("tab:orange", "RRL"),
    "rl": ("tab:green", "RL"),
}


def write_curves(path: str | os.PathLike[str], rows: Sequence[dict[str, Any]]) -> Path:
    """Write the rows (dicts keyed by :data:`CURVE_FIELDS`; None for empty) atomically."""
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=CURVE_FIELDS, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: _cell(row.get(k)) for k in CURVE_FIELDS})
    return atomic_write_text(path, out.getvalue())


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    return str(value)


def read_curves(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The rows of a curves file: ints, floats, and None for empty cells.

    Raises:
        TsrrlcaError: missing file, other columns, or a cell that is not a number (named).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise TsrrlcaError(f"{path}: cannot read the learning curves ({exc.strerror})") from None
    reader = csv.DictReader(io.StringIO(text))
    if tuple(reader.fieldnames or ()) != CURVE_FIELDS:
        raise TsrrlcaError(
            f"{path}: expected the columns {', '.join(CURVE_FIELDS)}, got "
            f"{', '.join(reader.fieldnames or ())}"
        )
    rows = []
    for line, raw in enumerate(reader, start=2):
        row: dict[str, Any] = {}
        for name in CURVE_FIELDS:
            cell = raw[name]
            if cell == "":
                row[name] = None
                continue
            try:
                row[name] = int(cell) if name in _INT_FIELDS else float(cell)
            except ValueError:
                raise TsrrlcaError(
                    f"{path}, line {line}, column {name}: expected a number, got {cell!r}"
                ) from None
        rows.append(row)
    return rows


def iterations_to(rows: Sequence[dict[str, Any]], threshold: float = 0.9) -> int | None:
    """The first checkpoint's iteration at which greedy success was at least ``threshold``,
    or None if it never was."""
    for row in rows:
        if row.get("success") is not None and row["success"] >= threshold - 1e-12:
            return int(row["iteration"])
    return None


def final_success(rows: Sequence[dict[str, Any]]) -> float | None:
    """The last evaluated greedy success."""
    for row in reversed(rows):
        if row.get("success") is not None:
            return float(row["success"])
    return None


@dataclass
class RunCurves:
    """The curves of one run and what it was."""

    path: Path
    method: str
    task: str
    seed: int
    rows: list[dict[str, Any]]


def read_run(run: str | os.PathLike[str]) -> RunCurves:
    """The manifest's method, task and seed, and the curves of run directory ``run``."""
    run = Path(run)
    manifest_file = run / MANIFEST_NAME
    try:
        manifest = json.loads(manifest_file.read_text(encoding="utf-8"))
        config = manifest["config"]
        method, task, seed = str(config["method"]), str(config["task"]), int(config["seed"])
    except OSError as exc:
        raise TsrrlcaError(
            f"{manifest_file}: cannot read the run manifest ({exc.strerror})"
        ) from None
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
        raise TsrrlcaError(
            f"{manifest_file}: expected a run manifest with config.method, config.task and "
            f"config.seed ({exc})"
        ) from None
    return RunCurves(run, method, task, seed, read_curves(run / CURVES_NAME))


def _group(runs: Sequence[RunCurves]) -> dict[tuple[str, str], list[RunCurves]]:
    groups: dict[tuple[str, str], list[RunCurves]] = {}
    for run in runs:
        groups.setdefault((run.method, run.task), []).append(run)
    return groups


def _common(runs: list[RunCurves], column: str) -> tuple[np.ndarray, np.ndarray]:
    """Iterations that every run has a value of ``column`` at, and the ``(runs, points)``
    values there."""
    series = []
    for run in runs:
        series.append({r["iteration"]: r[column] for r in run.rows if r.get(column) is not None})
    common = sorted(set.intersection(*(set(s) for s in series))) if series else []
    x = np.array(common, dtype=float)
    y = np.array([[s[i] for i in common] for s in series], dtype=float).reshape(len(series), -1)
    return x, y


def summary_table(runs: Sequence[RunCurves], threshold: float = 0.9) -> list[dict[str, Any]]:
    """Per method and task: seeds, iterations run, iterations to ``threshold`` per seed and
    their mean (None when a seed never reached it), final success per seed."""
    table = []
    for (method, task), group in _group(runs).items():
        reached = [iterations_to(r.rows, threshold) for r in group]
        done = [r.rows[-1]["iteration"] if r.rows else 0 for r in group]
        finals = [final_success(r.rows) for r in group]
        hit = [k for k in reached if k is not None]
        table.append(
            {
                "method": method,
                "task": task,
                "seeds": [r.seed for r in group],
                "iterations": done,
                "iterations_to_threshold": reached,
                "mean_iterations_to_threshold": (
                    float(np.mean(hit)) if hit and len(hit) == len(reached) else None
                ),
                "final_success": finals,
            }
        )
    return table


def plot_curves(
    runs: Sequence[RunCurves],
    out: str | os.PathLike[str],
    *,
    title: str | None = None,
    threshold: float = 0.9,
    xscale: str = "linear",
) -> Path:
    """Draw accumulated Q and greedy success against iterations for ``runs`` into ``out``
    (PNG), one line per method and task, mean and min-max band over seeds; ``xscale``
    ``symlog`` spreads runs of very different lengths (linear up to 1,000 iterations)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not runs:
        raise TsrrlcaError("plot-curves: no runs given")
    if xscale not in ("linear", "symlog"):
        raise TsrrlcaError(f"--xscale: expected linear or symlog, got {xscale!r}")
    fig, (ax_q, ax_s) = plt.subplots(1, 2, figsize=(12, 4.5))
    tasks = {r.task for r in runs}
    for (method, task), group in sorted(_group(runs).items()):
        colour, name = METHOD_STYLE.get(method, ("black", method))
        label = name if len(tasks) == 1 else f"{name} ({task})"
        dash = "-" if task == "navigate" else "--"
        label += f", {len(group)} seed{'s' if len(group) > 1 else ''}"
        for ax, column in ((ax_q, "accumulated_q"), (ax_s, "success")):
            x, y = _common(group, column)
            if len(x) == 0:
                continue
            ax.plot(x, y.mean(axis=0), dash, color=colour, label=label, lw=1.6)
            if len(group) > 1:
                ax.fill_between(x, y.min(axis=0), y.max(axis=0), color=colour, alpha=0.18, lw=0)
    ax_q.set_yscale("symlog", linthresh=100.0)
    ax_q.set_xlabel("iterations (Q updates)")
    ax_q.set_ylabel("accumulated Q-values (sum over the table)")
    ax_q.set_title("Accumulated Q")
    ax_s.axhline(threshold, color="grey", lw=0.8, ls=":")
    ax_s.set_ylim(-0.03, 1.03)
    ax_s.set_xlabel("iterations (Q updates)")
    ax_s.set_ylabel("greedy success on held-out tasks")
    ax_s.set_title("Greedy success")
    for ax in (ax_q, ax_s):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
        if xscale == "symlog":
            ax.set_xscale("symlog", linthresh=1000.0, linscale=0.4)
            ax.set_xlim(left=0.0)
            top = int(np.floor(np.log10(max(ax.get_xlim()[1], 1000.0))))
            ax.set_xticks([0.0] + [10.0**k for k in range(3, top + 1)])
        else:
            ax.ticklabel_format(axis="x", style="sci", scilimits=(0, 4))
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


# ---------------------------------------------------------------------- run directories

CHECKPOINT_NAME = "checkpoint.json"
HELDOUT_NAME = "heldout.json"


class RunDir:
    """The files of one learning run in directory :attr:`path`.

    ``manifest.json`` (what reproduces the run: configuration, command line, git revision,
    seed, DB, map, held-out tasks, timings), ``curves.csv``, ``policy.json``, ``heldout.json``
    (the held-out tasks and their step limits) and ``checkpoint.json`` (everything needed to
    go on: the Q-table, counters and generator states, written in one atomic file so that it
    never disagrees with itself).
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        self.manifest = self.path / MANIFEST_NAME
        self.curves = self.path / CURVES_NAME
        self.checkpoint = self.path / CHECKPOINT_NAME
        self.heldout = self.path / HELDOUT_NAME
        #: The run's own copy of the trace DB (TS-RRLCA adds guided pairs to it).
        self.db = self.path / "db"

    def prepare(self, resume: bool) -> None:
        """Create the directory; refuse to overwrite a run unless resuming one.

        Raises:
            TsrrlcaError: a new run into a directory that holds a run, or resuming where
                there is no checkpoint.
        """
        if resume:
            if not self.checkpoint.is_file():
                started = (
                    " (its start was cut short before the first checkpoint: run the "
                    "same command without --resume to start it again)"
                    if self.manifest.exists()
                    else ""
                )
                raise TsrrlcaError(
                    f"--resume: {self.path} holds no {CHECKPOINT_NAME} to go on from{started}"
                )
            return
        if self.checkpoint.exists():
            raise TsrrlcaError(
                f"-o {self.path}: already holds a run; give another directory or --resume it"
            )
        # No checkpoint: nothing was committed (a run killed before its first checkpoint).
        # What its start left is removed and the run starts again.
        for leftover in (self.manifest, self.heldout, self.curves, self.path / POLICY_NAME):
            leftover.unlink(missing_ok=True)
        if self.db.is_dir():
            shutil.rmtree(self.db)
        self.path.mkdir(parents=True, exist_ok=True)

    def read_json(self, path: Path) -> dict[str, Any]:
        return read_json_object(path)

    def write_json(self, path: Path, data: dict[str, Any]) -> None:
        atomic_write_json(path, data)

    def save(self, rows: Sequence[dict[str, Any]], policy: Policy, state: dict[str, Any]) -> None:
        """A checkpoint: the curves, the policy, and ``checkpoint.json`` holding ``state``
        (counters, generator states) with the policy, each file written atomically."""
        write_curves(self.curves, list(rows))
        save_policy(policy, self.path / POLICY_NAME)
        self.write_json(self.checkpoint, {**state, "policy": policy.to_json()})


def check_resumable(saved: dict[str, Any], config: dict[str, Any], where: Path) -> None:
    """Raise TsrrlcaError naming every setting (other than ``iterations``) in which
    ``config`` differs from the run's saved configuration."""
    differ = [
        f"{name} ({saved.get(name)!r} in the run, {value!r} now)"
        for name, value in config.items()
        if name != "iterations" and saved.get(name) != value
    ]
    if differ:
        raise TsrrlcaError(
            f"--resume {where}: the run was learnt with other settings: {'; '.join(differ)}"
        )
