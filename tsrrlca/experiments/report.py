"""The reproduction report: ``DIR/report.md`` and ``DIR/report.html`` from ``DIR/results.json``.

A script that only reads saved runs: :func:`write_report` reads the results and the files they
name (run JSONs under ``DIR``, learning run directories); it simulates nothing and learns
nothing. Each figure and table stands beside the paper's value or claim, with the mean and
spread over the seeds and tasks, and the verdict of each claim
(:func:`tsrrlca.experiments.metrics.compute_claims`; the rules are in ``docs/metrics.md``).

The Markdown links the figures in ``DIR/figures/*.png``; the HTML holds them inline (base64
PNG), so it is one self-contained file. Parts missing from the results (RL skipped by
``--quick``, no flat baseline, a run file that cannot be read) are said to be missing; a run
file that cannot be read is listed under "Problems" and the rest of the report is written.

    tsrrlca report DIR          # re-draw the report of a finished reproduction
"""

from __future__ import annotations

import argparse
import base64
import html
import json
import re
import shlex
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from tsrrlca.atomic import read_json_object
from tsrrlca.errors import TsrrlcaError

if TYPE_CHECKING:
    from tsrrlca.experiments.metrics import Stats
    from tsrrlca.learning.curves import RunCurves

__all__ = ["load_results", "register", "write_report"]


RESULTS_NAME = "results.json"
MANIFEST_NAME = "manifest.json"
REPORT_MD = "report.md"
REPORT_HTML = "report.html"
FIGURES_DIR = "figures"
#: Manifest fields the report shows when results.json does not hold them.
MANIFEST_FIELDS = ("command", "revision", "machine", "wall_time_s", "stage_seconds")
VERDICTS = {True: "held", False: "did not hold", None: "not decided"}
TASK_NAMES = {"navigate": "navigation", "follow": "following"}
TASKS = tuple(TASK_NAMES)
#: Where ``reproduce --with-paper`` puts the paper's set-up, inside the reproduction.
PAPER_SETUP_DIR = "paper"
METHOD_NAMES = {"tsrrlca": "TS-RRLCA", "rrl": "RRL", "rl": "RL"}
#: Number format of each measure.
FORMATS = {
    "quadratic_error": ".3g",
    "penalty": ".1f",
    "penalty_per_step": ".2f",
    "time_s": ".1f",
    "path_length_m": ".2f",
    "smoothness": ".1f",
    "hits": ".2f",
    "guidance": ".2f",
    "manhattan_m": ".1f",
}

# ------------------------------------------------------------------------------ blocks


@dataclass
class Heading:
    level: int
    text: str


@dataclass
class Para:
    """A paragraph; ``**bold**`` and ```code``` are the only inline markup."""

    text: str


@dataclass
class Bullets:
    items: list[str]


@dataclass
class Code:
    text: str


@dataclass
class Table:
    header: list[str]
    rows: list[list[str]]


@dataclass
class Image:
    """A figure: ``path`` relative to the report's directory."""

    path: str
    caption: str


Block = Heading | Para | Bullets | Code | Table | Image


def _md_cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def render_markdown(blocks: Sequence[Block]) -> str:
    """The blocks as GitHub-flavoured Markdown."""
    out: list[str] = []
    for block in blocks:
        if isinstance(block, Heading):
            out.append(f"{'#' * block.level} {block.text}")
        elif isinstance(block, Para):
            out.append(block.text)
        elif isinstance(block, Bullets):
            out.append("\n".join(f"- {item}" for item in block.items))
        elif isinstance(block, Code):
            out.append(f"```\n{block.text}\n```")
        elif isinstance(block, Table):
            lines = [
                "| " + " | ".join(_md_cell(h) for h in block.header) + " |",
                "|" + "|".join("---" for _ in block.header) + "|",
            ]
            lines += ["| " + " | ".join(_md_cell(c) for c in row) + " |" for row in block.rows]
            out.append("\n".join(lines))
        elif isinstance(block, Image):
            out.append(f"![{block.caption}]({block.path})\n\n*{block.caption}*")
    return "\n\n".join(out) + "\n"


def _inline_html(text: str) -> str:
    escaped = html.escape(text, quote=False)
    escaped = re.sub(r"`([^`]+)`", r"<code>\1</code>", escaped)
    return re.sub(r"\*\*([^*]+)\*\*", r"<strong>\1</strong>", escaped)


_STYLE = """
body { font-family: system-ui, sans-serif; max-width: 1150px; margin: 2em auto; padding: 0 1em;
       color: #222; line-height: 1.45; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.88em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: left; vertical-align: top; }
th { background: #f0f0f0; }
figure { margin: 1em 0; }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #444; }
code, pre { background: #f6f6f6; }
pre { padding: 0.6em; overflow-x: auto; font-size: 0.85em; }
"""


def render_html(blocks: Sequence[Block], root: Path, title: str) -> str:
    """The blocks as one self-contained HTML page, images inline as base64 PNG (read from
    ``root / image.path``)."""
    out = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{html.escape(title)}</title><style>{_STYLE}</style></head><body>",
    ]
    for block in blocks:
        if isinstance(block, Heading):
            out.append(f"<h{block.level}>{_inline_html(block.text)}</h{block.level}>")
        elif isinstance(block, Para):
            out.append(f"<p>{_inline_html(block.text)}</p>")
        elif isinstance(block, Bullets):
            items = "".join(f"<li>{_inline_html(i)}</li>" for i in block.items)
            out.append(f"<ul>{items}</ul>")
        elif isinstance(block, Code):
            out.append(f"<pre>{html.escape(block.text)}</pre>")
        elif isinstance(block, Table):
            head = "".join(f"<th>{_inline_html(h)}</th>" for h in block.header)
            body = "".join(
                "<tr>" + "".join(f"<td>{_inline_html(c)}</td>" for c in row) + "</tr>"
                for row in block.rows
            )
            out.append(f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")
        elif isinstance(block, Image):
            data = base64.b64encode((root / block.path).read_bytes()).decode("ascii")
            alt = html.escape(block.caption)
            out.append(
                f'<figure><img src="data:image/png;base64,{data}" alt="{alt}">'
                f"<figcaption>{_inline_html(block.caption)}</figcaption></figure>"
            )
    out.append("</body></html>")
    return "\n".join(out) + "\n"


# ------------------------------------------------------------------------------ formatting


def fmt_stats(stats: Stats, spec: str = ".3g") -> str:
    """``mean ± std [min, max]`` (the mean alone for one value, an em dash for none)."""
    if stats.n == 0 or stats.mean is None:
        return "—"
    if stats.n == 1:
        return f"{stats.mean:{spec}}"
    return f"{stats.mean:{spec}} ± {stats.std:{spec}} [{stats.min:{spec}}, {stats.max:{spec}}]"


def fmt_seconds(seconds: float) -> str:
    """``3725`` -> ``1 h 2 min 5 s``."""
    s = round(float(seconds))
    h, rest = divmod(s, 3600)
    m, s = divmod(rest, 60)
    parts = [f"{h} h"] if h else []
    parts += [f"{m} min"] if h or m else []
    return " ".join([*parts, f"{s} s"])


#: A learning run's final policy measured again through the layer its curve did not use
#: (:func:`tsrrlca.experiments.reproduce.other_layer_success`), by results.json field.
OTHER_LAYER = {
    "final_success_on_layer": "on the set-up's safety layer",
    "final_success_as_learned": "as learned, with no safety layer",
}


def _other_layer(entry: dict[str, Any]) -> str:
    """The learning table's cell for the final policy through the other layer, per seed."""
    for measure, where in OTHER_LAYER.items():
        if entry.get(measure):
            return f"{', '.join(f'{v:.2f}' for v in entry[measure])} ({where})"
    return "-"


def _pct(value: float | None) -> str:
    return "—" if value is None else f"{value:.1%}"


def _int(value: Any) -> str:
    return "—" if value is None else f"{int(value):,}"


# ------------------------------------------------------------------------------ reading


def load_results(directory: str | Path) -> dict[str, Any]:
    """``DIR/results.json``, with the fields of ``DIR/manifest.json`` (command, revision,
    machine, wall time) that it does not hold itself.

    Raises:
        TsrrlcaError: no readable results file (named).
    """
    directory = Path(directory)
    path = directory / RESULTS_NAME
    results = read_json_object(path, "the results")
    manifest_path = directory / MANIFEST_NAME
    if manifest_path.is_file():
        try:
            manifest = json.loads(manifest_path.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as exc:
            raise TsrrlcaError(f"{manifest_path}: cannot read the manifest ({exc})") from None
        for name in MANIFEST_FIELDS:
            if name in manifest and name not in results:
                results[name] = manifest[name]
    return results


@dataclass
class _Context:
    """What the sections share: the directory, the results, the runs read, the problems."""

    root: Path
    results: Mapping[str, Any]
    rows: list[dict[str, Any]]
    claims: dict[str, dict[str, Any]]
    problems: list[str] = field(default_factory=list)
    _runs: dict[str, dict[str, Any] | None] = field(default_factory=dict)

    def run(self, relative: str | None) -> dict[str, Any] | None:
        """The run JSON ``root / relative`` (None, with a problem noted, if unreadable)."""
        from tsrrlca.control.executor import load_run_json

        if not relative:
            return None
        if relative not in self._runs:
            try:
                self._runs[relative] = load_run_json(self.root / relative)
            except TsrrlcaError as exc:
                self.problems.append(str(exc))
                self._runs[relative] = None
        return self._runs[relative]

    def figure(self, name: str) -> Path:
        return self.root / FIGURES_DIR / name

    def verdict(self, name: str) -> list[Block]:
        claim = self.claims.get(name)
        if claim is None:
            return []
        held = VERDICTS[claim.get("held")]
        return [
            Para(
                f"**Claim:** {claim['claim']}. **Paper:** {claim['paper']}. "
                f"**Ours:** {claim['ours']}. **Verdict: {held}.**"
            )
        ]


def _figure_block(ctx: _Context, path: Path, caption: str) -> Image:
    return Image(path.relative_to(ctx.root).as_posix(), caption)


# ------------------------------------------------------------------------------ sections


def _intro(ctx: _Context) -> list[Block]:
    from tsrrlca.experiments import figures

    rows = ctx.rows
    seeds = ctx.results.get("seeds") or sorted({r["seed"] for r in rows if "seed" in r})
    counts = {p: sum(1 for r in rows if r.get("policy") == p) for p in figures.PATH_STYLE}
    policy_runs = counts["discrete"] + counts["continuous"]
    tasks = {(r.get("map"), r.get("task"), r.get("index")) for r in rows}
    text = (
        f"Reproduction of Zaragoza & Morales (2010), Section 7. {len(tasks)} tasks "
        f"({len({t[0] for t in tasks})} maps), {policy_runs} runs of the TS-RRLCA policies "
        f"(discrete and continuous) over {len(seeds)} seed(s) ({', '.join(map(str, seeds))}), "
        f"and on the same tasks {counts['demonstrator']} runs of the demonstrator (the reference "
        f"path) and {counts['flat']} of the flat baseline. The paper made 120 runs: 10 "
        "navigation and 10 following tasks on each of Maps 1-3, each with the discrete and "
        "the continuous policy, once."
    )
    blocks: list[Block] = [Heading(1, "TS-RRLCA reproduction report"), Para(text)]
    config = ctx.results.get("config") or {}
    if config.get("setup") == "paper":
        blocks.append(Para("Set-up: the paper's method as written (`--setup paper`)."))
    elif config.get("setup") is not None:
        blocks.append(
            Para(
                "Set-up: the project's (`--setup tsrrlca`): navigation r-states relate to the "
                f"next sub-goal on the route (goal relation `{config.get('goal_relation')}`), "
                "unknown r-states act as the most similar known one, learning adds a progress "
                f"reward of {config.get('progress_reward')} per metre and a step reward of "
                f"{config.get('step_reward')}, and the greedy choice keeps the demonstrated "
                f"r-action below {config.get('min_updates')} updates. "
                + (
                    "Following relates to the latest point of the target's trail in sight. "
                    if config.get("goal_relation") == "trail"
                    else ""
                )
                + (
                    f"The policies and the flat baseline run on the `{config['safety']}` "
                    "safety layer (the demonstrator without it), and the flat baseline sees "
                    "the goal the r-states relate to. "
                    if config.get("safety", "off") != "off"
                    else ""
                )
                + "`alone` rows are the continuous policy with no teacher at all. Why: the "
                "project's `docs/ablation.md`."
            )
        )
    blocks.append(
        Para(
            "Spreads are `mean ± standard deviation [min, max]` over all runs of a group "
            "(seeds x tasks); quality measures (quadratic error, penalty, time, path length, "
            "smoothness) are over the runs that completed their task, counts and success over "
            "every run. Definitions are at the end of this report."
        )
    )
    return blocks


def _provenance(ctx: _Context) -> list[Block]:
    r = ctx.results
    items = []
    command = r.get("command")
    if command:
        items.append(f"command: `{shlex.join(str(c) for c in command)}`")
    items.append(f"revision: `{r.get('revision', 'not recorded')}`")
    items.append(f"seeds: {', '.join(map(str, r.get('seeds', []))) or 'not recorded'}")
    config = r.get("config") or {}
    if config.get("key_elements") is not None:
        items.append(f"r-state key: `{', '.join(config['key_elements'])}`")
    if config.get("similar"):
        items.append(
            "unknown r-states act as the most similar known one, in the held-out evaluations "
            "and before asking for guidance (not the paper's method)"
        )
    if r.get("wall_time_s") is not None:
        items.append(f"wall time: {fmt_seconds(r['wall_time_s'])} ({r['wall_time_s']:.0f} s)")
    machine = r.get("machine") or {}
    if machine:
        described = (
            f"{k} {', '.join(f'{n} {v}' for n, v in value.items())}"
            if isinstance(value, dict)
            else f"{k} {value}"
            for k, value in machine.items()
        )
        items.append("machine: " + "; ".join(described))
    blocks: list[Block] = [Heading(2, "How these results were made"), Bullets(items)]
    stages = r.get("stage_seconds") or {}
    if stages:
        blocks.append(
            Table(["stage", "wall time"], [[k, fmt_seconds(v)] for k, v in stages.items()])
        )
    if r.get("config"):
        blocks.append(Para("Configuration (as recorded in `results.json`):"))
        blocks.append(Code(json.dumps(r["config"], indent=1, sort_keys=True)))
    return blocks


def _claims_section(ctx: _Context, stored: bool) -> list[Block]:
    rows = [
        [c["claim"], c["paper"], c["ours"], f"**{VERDICTS[c.get('held')]}**"]
        for c in ctx.claims.values()
    ]
    where = (
        "the verdicts recorded in `results.json`"
        if stored
        else "verdicts computed by the report from the results (results.json holds none)"
    )
    return [
        Heading(2, "The paper's claims"),
        Para(
            f"Each claim with the paper's figure, ours and whether it held: {where}. The rule "
            "behind each verdict is given in the project's `docs/metrics.md`; *not decided* "
            "means that these results hold nothing to decide it with."
        ),
        Table(["claim", "paper", "ours", "verdict"], rows),
    ]


def _setups_section(ctx: _Context, paper: Mapping[str, Any]) -> list[Block]:
    """This set-up beside the paper's (``DIR/paper``, made by ``reproduce --with-paper``)."""
    from tsrrlca.experiments.metrics import aggregate, compute_claims

    theirs = {**compute_claims(paper), **(paper.get("claims") or {})}
    rows = []
    for name, claim in ctx.claims.items():
        other = theirs.get(name, {})
        rows.append(
            [
                claim["claim"],
                claim["paper"],
                f"{claim['ours']} (**{VERDICTS[claim.get('held')]}**)",
                f"{other.get('ours', '-')} (**{VERDICTS[other.get('held')]}**)",
            ]
        )
    blocks: list[Block] = [
        Heading(2, "Beside the paper's set-up"),
        Para(
            "The same reproduction (size, seeds, demonstrations, tasks and noise) with the "
            "paper's method as written (`tsrrlca reproduce --paper`, in `paper/`): the far goal "
            "in the r-state, the teacher asked only in unknown r-states, the plain greedy "
            "choice and the paper's rewards. The project's set-up is explained in "
            "`docs/ablation.md`."
        ),
        Table(["claim", "paper", "tsrrlca (this run)", "paper's set-up"], rows),
    ]
    learning, on_layer = [], []
    for task in TASKS:
        ours = ((ctx.results.get("learning") or {}).get(task) or {}).get("tsrrlca") or {}
        them = ((paper.get("learning") or {}).get(task) or {}).get("tsrrlca") or {}
        learning.append(
            [
                TASK_NAMES.get(task, task),
                ", ".join(_pct(v) for v in ours.get("final_success", [])),
                ", ".join(_pct(v) for v in them.get("final_success", [])),
            ]
        )
        for measure, where in OTHER_LAYER.items():
            if ours.get(measure):
                on_layer.append(
                    [
                        f"{TASK_NAMES.get(task, task)}, {where}",
                        ", ".join(_pct(v) for v in ours[measure]),
                        "-",
                    ]
                )
    blocks.append(
        Table(
            ["stage 1, final greedy success on held-out Map 1 tasks", "tsrrlca", "paper's set-up"],
            learning + on_layer,
        )
    )
    measures = ("hits", "guidance")
    mine = {
        tuple(g.key.values()): g for g in aggregate(ctx.rows, ("map", "task", "policy"), measures)
    }
    their_rows = list(paper.get("experiments") or [])
    other = {
        tuple(g.key.values()): g for g in aggregate(their_rows, ("map", "task", "policy"), measures)
    }
    table = []
    for key in sorted(mine.keys() | other.keys()):
        if key[2] not in ("discrete", "continuous", "alone"):
            continue
        cells = []
        for groups in (mine, other):
            g = groups.get(key)
            cells.append(
                "-"
                if g is None
                else f"{g.success_rate:.0%}, {g.measures['hits'].mean or 0:.1f} hits, "
                f"{g.measures['guidance'].mean or 0:.1f} guidance"
            )
        table.append([key[0], TASK_NAMES.get(key[1], key[1]), key[2], *cells])
    blocks.append(
        Para(
            "Success, hits and guidance requests per run (means over tasks and seeds); `alone` "
            "is the continuous policy with no teacher at all."
        )
    )
    blocks.append(Table(["map", "task", "policy", "tsrrlca", "paper's set-up"], table))
    return blocks


def _bc_section(ctx: _Context) -> list[Block]:
    from tsrrlca.experiments.metrics import PAPER

    blocks: list[Block] = [Heading(2, "Behavioural cloning (Section 7.1)")]
    bc = ctx.results.get("bc") or {}
    if not bc:
        return [*blocks, Para("No cloning figures in these results.")]
    paper = PAPER["bc"]

    def ours(task: str, key: str) -> str:
        value = bc.get(task, {}).get(key)
        if value is None:
            return "—"
        return _pct(value) if key == "reduction" else _int(value)

    def paper_cell(task: str, key: str) -> str:
        p = paper[task]
        if key == "reduction":
            return _pct(1.0 - p["pairs"] / p["possible_pairs"])
        if key == "frames":
            return "—"
        return _int(p.get(key))

    rows = []
    for key, name in (
        ("frames", "frames (registers)"),
        ("rstates", "r-states"),
        ("pairs", "r-state/r-action pairs (TS-RRLCA)"),
        ("possible_pairs", "all pairs (RRL: r-states x 8)"),
        ("reduction", "reduction"),
    ):
        rows.append(
            [
                name,
                paper_cell("navigate", key),
                ours("navigate", key),
                paper_cell("follow", key),
                ours("follow", key),
            ]
        )
    blocks.append(
        Table(
            ["", "paper, navigation", "ours, navigation", "paper, following", "ours, following"],
            rows,
        )
    )
    blocks.append(
        Para(
            "The paper's 655 navigation r-states are all those the training map can be divided "
            "into; ours are the r-states met in the traces, so the reduction "
            "`1 - pairs / (r-states x 8)` is at most 87.5%. The paper's RL baseline has "
            f"{PAPER['rl_pairs']:,} state-action pairs (2,160 cells of 25 cm x 8 actions)."
        )
    )
    return blocks + ctx.verdict("bc_reduction")


def _learning_runs(ctx: _Context, entry: Mapping[str, Any]) -> list[RunCurves]:
    from tsrrlca.learning.curves import read_run

    runs = []
    for relative in entry.get("runs", []):
        try:
            runs.append(read_run(ctx.root / relative))
        except TsrrlcaError as exc:
            ctx.problems.append(str(exc))
    return runs


def _learning_section(ctx: _Context) -> list[Block]:
    import numpy as np

    from tsrrlca.experiments import figures
    from tsrrlca.experiments.metrics import describe, median_iterations
    from tsrrlca.learning.curves import final_success, iterations_to

    blocks: list[Block] = [Heading(2, "Learning curves (Figure 7)")]
    learning = ctx.results.get("learning") or {}
    if not learning:
        return [*blocks, Para("No learning runs in these results.")]
    blocks.append(
        Para(
            "Accumulated Q-values (the sum over the Q-table) and greedy success on held-out "
            "tasks, every checkpoint of each run; the line is the mean over seeds, the band "
            "spans the lowest to the highest seed. The paper shows accumulated Q every 1,000 "
            "iterations and states that TS-RRLCA needs very few iterations compared with RRL, "
            "and far fewer than RL. The curves run the greedy policy through the safety layer "
            "the set-up's held-out evaluations use: the one its experiments run the policies "
            "on where the set-up says so (the project's set-up: `steer`; learning itself runs "
            "without it), else the learning's own. Where the learning's and the experiments' "
            "layers differ, the table also gives each run's final policy on the same tasks and "
            "noise through the other one (`tsrrlca evaluate RUN --safety LAYER`)."
        )
    )
    table: list[list[str]] = []
    captions = {
        "navigate": ("fig7a-learning-navigation.png", "Figure 7(a): navigation"),
        "follow": ("fig7b-learning-following.png", "Figure 7(b): following"),
    }
    for task in ("navigate", "follow"):
        methods = learning.get(task) or {}
        all_runs: list[RunCurves] = []
        for method in ("tsrrlca", "rrl", "rl"):
            entry = methods.get(method)
            if not entry:
                if task == "navigate" or method != "rl":
                    table.append([TASK_NAMES[task], METHOD_NAMES[method], "not run"] + [""] * 5)
                continue
            runs = _learning_runs(ctx, entry)
            all_runs += runs
            reached = entry.get("iterations_to_90") or [iterations_to(r.rows) for r in runs]
            finals = entry.get("final_success") or [final_success(r.rows) for r in runs]
            done = [r.rows[-1]["iteration"] for r in runs if r.rows]
            pairs = [r.rows[-1]["pairs"] for r in runs if r.rows and r.rows[-1].get("pairs")]
            seeds = [str(r.seed) for r in runs] or [str(s) for s in ctx.results.get("seeds", [])]
            median = median_iterations(reached)
            table.append(
                [
                    TASK_NAMES[task],
                    METHOD_NAMES[method],
                    ", ".join(seeds),
                    ", ".join(f"{d:,}" for d in done) or _int(entry.get("iterations")),
                    ", ".join("never" if v is None else f"{v:,}" for v in reached)
                    + (f" (median {'never' if np.isinf(median) else f'{median:,.0f}'})"),
                    fmt_stats(describe(finals), ".2f"),
                    _other_layer(entry),
                    fmt_stats(describe(pairs), ".0f"),
                ]
            )
        if all_runs:
            name, title = captions[task]
            path = figures.learning_figure(all_runs, ctx.figure(name), title=title)
            present = {r.method for r in all_runs}
            methods_drawn = [METHOD_NAMES[m] for m in METHOD_NAMES if m in present]
            blocks.append(
                _figure_block(
                    ctx,
                    path,
                    f"{title} — {', '.join(methods_drawn)}: accumulated Q (left, symmetric log "
                    "scale) and greedy success (right) against iterations.",
                )
            )
    blocks.append(
        Table(
            [
                "task",
                "method",
                "seeds",
                "iterations run",
                "iterations to 90% greedy success",
                "final greedy success",
                "the same through the other layer (per seed)",
                "Q-table pairs at the end",
            ],
            table,
        )
    )
    for name in (
        "learning_navigate_tsrrlca_rrl",
        "learning_navigate_rrl_rl",
        "learning_follow_tsrrlca_rrl",
    ):
        blocks += ctx.verdict(name)
    return blocks


def _pick_task(ctx: _Context, map_name: str, task: str) -> dict[str, dict[str, Any]] | None:
    """The rows of one task to draw: the first seed's longest task that the discrete and the
    continuous policy both completed (else its longest task), by policy."""
    rows = [r for r in ctx.rows if r.get("map") == map_name and r.get("task") == task]
    if not rows:
        return None
    seed = min(r["seed"] for r in rows if "seed" in r)
    by_index: dict[Any, dict[str, dict[str, Any]]] = {}
    for r in rows:
        if r.get("seed") == seed and r.get("run"):
            by_index.setdefault(r.get("index"), {})[r["policy"]] = r
    usable = {i: p for i, p in by_index.items() if "demonstrator" in p or "discrete" in p}
    if not usable:
        return None

    def completed(p: Mapping[str, Mapping[str, Any]]) -> bool:
        return all(p.get(k, {}).get("success") for k in ("discrete", "continuous"))

    def length(p: Mapping[str, Mapping[str, Any]]) -> float:
        return max(float(r.get("manhattan_m") or 0.0) for r in p.values())

    done = [p for p in usable.values() if completed(p)]
    return max(done or usable.values(), key=length)


def _panel(ctx: _Context, task: str, picked: Mapping[str, Mapping[str, Any]]) -> Any:
    import numpy as np

    from tsrrlca.experiments import figures
    from tsrrlca.experiments.metrics import run_positions

    paths, outcomes = {}, {}
    start = goal = target = None
    for policy in ("demonstrator", "discrete", "continuous", "flat"):
        row = picked.get(policy)
        run = ctx.run(row.get("run")) if row else None
        if run is None:
            continue
        paths[policy] = run_positions(run)
        time_s = float(run["steps"]["time"][-1] - run["steps"]["time"][0])
        outcomes[policy] = f"{'reached' if run['summary']['success'] else 'failed'}, {time_s:.0f} s"
        spec = run.get("task") or {}
        if spec.get("start") is not None:
            start = (float(spec["start"][0]), float(spec["start"][1]))
        if spec.get("goal") is not None:
            goal = (float(spec["goal"][0]), float(spec["goal"][1]))
        if target is None and run["steps"].get("target") is not None:
            target = np.asarray(run["steps"]["target"], dtype=float)
    if not paths:
        return None
    row = next(iter(picked.values()))
    title = (
        f"{TASK_NAMES[task]} task {row.get('index')} ({float(row.get('manhattan_m') or 0):.1f} m), "
        f"seed {row.get('seed')}"
    )
    return figures.TrajectoryPanel(title, paths, outcomes, start, goal, target)


def _trajectory_section(ctx: _Context) -> list[Block]:
    from tsrrlca.experiments import figures
    from tsrrlca.sim.mapfile import bundled_map

    blocks: list[Block] = [
        Heading(2, "Trajectories (Figures 8 and 9)"),
        Para(
            "Per map, one navigation and one following task: the paths of the discrete and the "
            "continuous policy, of the demonstrator on the same task (the paper's 'task "
            "performed by user'), and of the flat baseline. The task drawn is the first seed's "
            "longest task that both policies completed. The paper shows Map 1 navigation and "
            "Map 2 following (Figure 8) and both tasks on Map 3 (Figure 9)."
        ),
    ]
    maps = sorted({r["map"] for r in ctx.rows if r.get("map")})
    drawn = 0
    for map_name in maps:
        panels = []
        for task in ("navigate", "follow"):
            picked = _pick_task(ctx, map_name, task)
            panel = _panel(ctx, task, picked) if picked else None
            if panel is not None:
                panels.append(panel)
        if not panels:
            blocks.append(Para(f"{figures.map_label(map_name)}: no saved runs to draw."))
            continue
        try:
            world = bundled_map(map_name)
        except TsrrlcaError as exc:
            ctx.problems.append(f"{map_name}: the paths are drawn without the map ({exc})")
            world = None
        paper = "Figure 9" if map_name == "map3" else "Figure 8"
        title = f"{figures.map_label(map_name)}: paths of the policies and the demonstrator"
        path = figures.trajectory_figure(
            world, panels, ctx.figure(f"fig8-9-trajectories-{map_name}.png"), title=title
        )
        caption = (
            f"{title} ({paper} of the paper). "
            + "; ".join(p.title for p in panels)
            + ". Squares mark where each run ended."
        )
        blocks.append(_figure_block(ctx, path, caption))
        drawn += 1
    if not drawn and not maps:
        blocks.append(Para("No experiments in these results."))
    return blocks


def _ordered(groups: Sequence[Any]) -> list[Any]:
    """Groups by map, then navigation before following, then the policies in run order."""
    tasks = ("navigate", "follow")
    policies = ("discrete", "continuous", "demonstrator", "flat")

    def rank(value: Any, order: Sequence[str]) -> int:
        return order.index(value) if value in order else len(order)

    return sorted(
        groups,
        key=lambda g: (
            str(g.key.get("map")),
            rank(g.key.get("task"), tasks),
            rank(g.key.get("policy"), policies),
        ),
    )


def _measure_table(
    rows: Sequence[Mapping[str, Any]], measures: Sequence[str], policies: Sequence[str]
) -> Table:
    from tsrrlca.experiments import figures
    from tsrrlca.experiments.metrics import POLICY_TYPES, aggregate, policy_type

    picked = [r for r in rows if r.get("policy") in policies]
    table = []
    for group in _ordered(aggregate(picked, ("map", "task", "policy"), measures)):
        key = group.key
        table.append(
            [
                figures.map_label(key["map"]),
                policy_type(key["task"], key["policy"])
                if (key["task"], key["policy"]) in POLICY_TYPES
                else f"{TASK_NAMES.get(key['task'], key['task'])} {key['policy']}",
                f"{group.successes} of {group.runs}",
                *(fmt_stats(group.measures[m], FORMATS.get(m, ".3g")) for m in measures),
            ]
        )
    header = ["map", "policy", "completed"] + [figures.MEASURE_LABELS[m] for m in measures]
    return Table(header, table)


def _quality_section(ctx: _Context) -> list[Block]:
    from tsrrlca.experiments import figures

    blocks: list[Block] = [Heading(2, "Path quality and proximity (Figure 10)")]
    rows = [r for r in ctx.rows if r.get("policy") in ("discrete", "continuous", "demonstrator")]
    if not rows:
        return [*blocks, Para("No experiments in these results.")]
    blocks.append(
        Para(
            "NPDA / NPCA: navigation policy with discrete / continuous actions; FPDA / FPCA: "
            "following. (a) the normalized quadratic error between the robot's path and the "
            "demonstrator's path of the same task; (b) the proximity penalty (-100 closer than "
            "0.3 m to a wall or obstacle, -3 within 0.3-1.0 m, -1 within 1.0-2.0 m, from the "
            "robot's surface) summed over the run's poses, as the paper reports it; (c) the "
            "same per pose. The paper's Figure 10 is for the real robot (our Map 3) and states "
            "that both are lower with continuous actions."
        )
    )
    path = figures.policy_bars_figure(
        rows,
        ("quadratic_error", "penalty", "penalty_per_step"),
        ctx.figure("fig10-quality-penalty.png"),
        title="Figure 10: quality of the completed tasks per policy type and map",
        panel_titles=(
            "(a) quadratic error",
            "(b) proximity penalty per run",
            "(c) proximity penalty per pose",
        ),
    )
    blocks.append(
        _figure_block(
            ctx,
            path,
            "Figure 10: bars are means over the completed runs, error bars one standard "
            "deviation, dots single runs.",
        )
    )
    blocks.append(
        _measure_table(
            rows,
            ("quadratic_error", "penalty", "penalty_per_step"),
            ("discrete", "continuous", "demonstrator"),
        )
    )
    return blocks + ctx.verdict("continuous_quadratic_error") + ctx.verdict("continuous_penalty")


def _time_section(ctx: _Context) -> list[Block]:
    from tsrrlca.experiments import figures

    blocks: list[Block] = [Heading(2, "Execution times (Figure 11)")]
    rows = [r for r in ctx.rows if r.get("policy") in ("discrete", "continuous", "demonstrator")]
    if not rows:
        return [*blocks, Para("No experiments in these results.")]
    path = figures.policy_bars_figure(
        rows,
        ("time_s",),
        ctx.figure("fig11-execution-times.png"),
        title="Figure 11: execution times of the completed tasks",
        series=figures.PAPER_SERIES + figures.DEMONSTRATOR_SERIES,
    )
    blocks.append(
        _figure_block(
            ctx,
            path,
            "Figure 11: simulated seconds from start to task completed, mean over the completed "
            "runs (error bars one standard deviation, dots single runs); hatched: the "
            "demonstrator on the same tasks. The paper states that continuous actions execute "
            "faster paths than discrete ones.",
        )
    )
    blocks.append(_measure_table(rows, ("time_s",), ("discrete", "continuous", "demonstrator")))
    return blocks + ctx.verdict("continuous_faster")


def _guidance_section(ctx: _Context) -> list[Block]:
    import numpy as np

    from tsrrlca.experiments import figures
    from tsrrlca.experiments.metrics import PAPER, describe, guidance_totals

    blocks: list[Block] = [Heading(2, "Guidance (Table 3)")]
    totals = guidance_totals(ctx.rows)
    table3 = ctx.results.get("table3") or {}
    if not totals and not table3:
        return [*blocks, Para("No guidance figures in these results.")]
    blocks.append(
        Para(
            "Times the robot asked for guidance in an r-state its trace DB did not hold, "
            "summed over a map's runs of both policies (the teacher's answer is stored and the "
            "r-state is known from then on). Ours: the mean over seeds, with the range over "
            "seeds in brackets; the paper's beside it."
        )
    )
    maps = ("map1", "map2", "map3")
    rows = []
    for task in ("navigate", "follow"):
        cells, total = [], []
        for map_name in maps:
            per_seed = totals.get((task, map_name))
            if per_seed:
                values = list(per_seed.values())
                s = describe(values)
                total.append(np.array(values, dtype=float))
                cell = f"{s.mean:g}" + (f" [{s.min:g}, {s.max:g}]" if s.min != s.max else "")
            elif map_name in table3.get(task, {}):
                cell = f"{table3[task][map_name]:g}"
                total.append(np.array([table3[task][map_name]], dtype=float))
            else:
                cell = "—"
            cells.append(f"{cell} (paper {PAPER['table3'][task][map_name]})")
        paper_total = sum(PAPER["table3"][task].values())
        ours_total = (
            f"{float(np.mean(np.sum(total, axis=0))):g}"
            if total and len({len(t) for t in total}) == 1
            else "—"
        )
        rows.append([TASK_NAMES[task], *cells, f"{ours_total} (paper {paper_total})"])
    blocks.append(Table(["policy type", "Map 1", "Map 2", "Map 3", "total"], rows))
    if totals:
        path = figures.guidance_order_figure(
            ctx.rows,
            ctx.figure("guidance-over-runs.png"),
            title="Guidance requests accumulated over the runs on each map",
        )
        blocks.append(
            _figure_block(
                ctx,
                path,
                "Guidance requests so far against the runs on each map in the order they were "
                "made (mean over seeds, band: lowest to highest seed). A flattening curve is "
                "the paper's 'as the number of experiments increased, the number of unseen "
                "r-states was reduced'.",
            )
        )
    return blocks + ctx.verdict("guidance_unseen_maps") + ctx.verdict("guidance_decreases")


def _success_section(ctx: _Context) -> list[Block]:
    from tsrrlca.experiments import figures
    from tsrrlca.experiments.metrics import aggregate

    blocks: list[Block] = [Heading(2, "Path lengths and success rates")]
    if not ctx.rows:
        return [*blocks, Para("No experiments in these results.")]
    measures = ("path_length_m", "manhattan_m", "hits", "smoothness", "guidance")
    table = []
    for group in _ordered(aggregate(ctx.rows, ("map", "task", "policy"), measures)):
        key = group.key
        per_seed = ", ".join(f"{v:.0%}" for v in group.success_by_seed.values())
        table.append(
            [
                figures.map_label(key["map"]),
                TASK_NAMES.get(key["task"], key["task"]),
                key["policy"],
                f"{group.success_rate:.0%} of {group.runs}"
                + (f" (per seed {per_seed})" if len(group.success_by_seed) > 1 else ""),
                *(fmt_stats(group.measures[m], FORMATS[m]) for m in measures),
            ]
        )
    blocks.append(
        Para(
            "Success: navigation, the robot's centre within 0.5 m of the goal; following, the "
            "target at the end of its path and the robot within 0.5 m of it; both within the "
            "step limit. Path length over the completed runs; task length (navigation: the "
            "Manhattan distance start-goal, the paper's 2-18 m; following: the target's path), "
            "hits, smoothness and guidance over every run."
        )
    )
    blocks.append(
        Table(
            [
                "map",
                "task",
                "policy",
                "success",
                "path length (m)",
                "task length (m)",
                "hits per run",
                "smoothness (deg/step)",
                "guidance per run",
            ],
            table,
        )
    )
    return blocks + ctx.verdict("transfer")


def _flat_section(ctx: _Context) -> list[Block]:
    from tsrrlca.experiments import figures
    from tsrrlca.experiments.metrics import TRAINING_MAP, UNSEEN_MAPS, summarise

    blocks: list[Block] = [Heading(2, "The flat baseline against TS-RRLCA")]
    flat = [r for r in ctx.rows if r.get("policy") == "flat"]
    if not flat:
        return [*blocks, Para("No flat-baseline runs in these results.")]
    rows = [r for r in ctx.rows if r.get("policy") in ("flat", "discrete", "continuous")]
    blocks.append(
        Para(
            "The flat baseline is behavioural cloning without relations: k-nearest-neighbour "
            "regression of the demonstrated speed and turn on the raw laser (pooled), sonar and "
            "goal readings, fitted on the same Map 1 traces, with no r-states, no learning and "
            "no guidance; its goal is the one the set-up's r-states relate to, and it runs on "
            "the set-up's safety layer. It is not in the paper; it shows what the relational "
            "representation adds, on the training map and on the maps never seen."
        )
    )
    path = figures.flat_figure(
        rows,
        ctx.figure("flat-baseline.png"),
        title="Flat behavioural cloning against the TS-RRLCA policies",
    )
    blocks.append(
        _figure_block(
            ctx,
            path,
            "Success rate over every run; quadratic error and penalty per run over the "
            "completed runs (n/a: none completed).",
        )
    )
    table = []
    for where, maps in (("Map 1 (training)", (TRAINING_MAP,)), ("Maps 2-3 (unseen)", UNSEEN_MAPS)):
        for task in ("navigate", "follow"):
            for policy in ("flat", "discrete", "continuous"):
                group = [
                    r
                    for r in rows
                    if r.get("map") in maps and r.get("task") == task and r.get("policy") == policy
                ]
                if not group:
                    continue
                s = summarise(group, measures=("quadratic_error", "penalty"))
                table.append(
                    [
                        where,
                        TASK_NAMES[task],
                        policy,
                        f"{s.success_rate:.0%} of {s.runs}",
                        fmt_stats(s.measures["quadratic_error"], FORMATS["quadratic_error"]),
                        fmt_stats(s.measures["penalty"], FORMATS["penalty"]),
                    ]
                )
    blocks.append(
        Table(["maps", "task", "policy", "success", "quadratic error", "penalty per run"], table)
    )
    return blocks + ctx.verdict("flat_baseline")


def _definitions() -> list[Block]:
    return [
        Heading(2, "Definitions"),
        Bullets(
            [
                "**normalized quadratic error** (dimensionless): the robot's path and the "
                "demonstrator's path of the same task are each resampled to 100 points evenly "
                "spaced by arc length; the mean squared distance between corresponding points "
                "divided by the squared length of the demonstrator's path. An offset of h along "
                "a straight path of length L gives (h/L)²; L·√error is the RMS deviation (m).",
                "**proximity penalty**: each pose scores -100 when the robot's surface is within "
                "0.3 m of a wall or obstacle, -3 within 0.3-1.0 m, -1 within 1.0-2.0 m, 0 "
                "beyond; per run the sum over its poses (the paper's), per pose the mean.",
                "**execution time**: simulated seconds (0.5 s control steps) from the first to "
                "the last pose of the run.",
                "**path length**: the length (m) of the polyline through the robot's true "
                "positions.",
                "**smoothness**: the mean absolute change of the executed turn between "
                "consecutive control steps (degrees per step); 0 for a steady curve.",
                "**guidance**: requests the teacher answered in r-states the DB did not hold.",
                "**iterations to 90%**: the first learning checkpoint whose greedy success on "
                "the held-out tasks is at least 0.9; *never* if none was; the median over seeds "
                "counts *never* as infinitely many.",
            ]
        ),
    ]


# ------------------------------------------------------------------------------ the report


def build_report(out_dir: Path, results: Mapping[str, Any]) -> list[Block]:
    """The report's blocks; the figures are written into ``out_dir / figures`` on the way."""
    from tsrrlca.experiments.metrics import compute_claims

    stored = results.get("claims") or {}
    claims = {**compute_claims(results), **stored}
    ctx = _Context(Path(out_dir), results, list(results.get("experiments") or []), claims)
    blocks = _intro(ctx)
    blocks += _claims_section(ctx, bool(stored))
    beside = Path(out_dir) / PAPER_SETUP_DIR / "results.json"
    if beside.is_file() and (results.get("config") or {}).get("setup") != "paper":
        blocks += _setups_section(ctx, load_results(beside.parent))
    for section in (
        _bc_section,
        _learning_section,
        _trajectory_section,
        _quality_section,
        _time_section,
        _guidance_section,
        _success_section,
        _flat_section,
    ):
        blocks += section(ctx)
    blocks += _provenance(ctx)
    blocks += _definitions()
    if ctx.problems:
        blocks += [Heading(2, "Problems"), Bullets(sorted(set(ctx.problems)))]
    return blocks


def write_report(out_dir: Path, results: dict) -> tuple[Path, Path]:
    """Write ``out_dir/report.md`` and ``out_dir/report.html`` (and ``out_dir/figures/*.png``)
    from ``results`` (the contents of ``out_dir/results.json``, optionally with the manifest's
    command, revision, machine and wall time) and the files it names relative to ``out_dir``.
    Returns the two paths."""
    from tsrrlca.atomic import atomic_write_text

    out_dir = Path(out_dir)
    blocks = build_report(out_dir, results)
    md = atomic_write_text(out_dir / REPORT_MD, render_markdown(blocks))
    page = render_html(blocks, out_dir, "TS-RRLCA reproduction report")
    written = md, atomic_write_text(out_dir / REPORT_HTML, page)
    for path in written:
        path.chmod(0o644)  # a report is for reading by others (the atomic write makes it 0600)
    return written


# ------------------------------------------------------------------------------ the command


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "report",
        help="write DIR/report.md and DIR/report.html from a reproduction's DIR/results.json",
        description=(
            "Read DIR/results.json (and DIR/manifest.json) and the runs it names, and write "
            "DIR/report.md, DIR/report.html (figures inline) and DIR/figures/*.png. Nothing is "
            "simulated."
        ),
    )
    parser.add_argument("directory", type=Path, metavar="DIR", help="a reproduction's directory")
    parser.set_defaults(func=_report)


def _report(args: argparse.Namespace) -> int:
    results = load_results(args.directory)
    for path in write_report(args.directory, results):
        print(f"wrote {path}")
    return 0
