"""The reproduction report written from a small but complete results directory: real run files
(the demonstrator on Map 3, saved with ``save_run``), learning run directories, every section,
every figure a PNG on disk and inline in the HTML, the claims' verdicts, missing parts."""

from __future__ import annotations

import base64
import dataclasses
import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from curve_rows import curve_rows

from tsrrlca.cli import main
from tsrrlca.control.executor import RunResult, demonstrator_run, load_run_json, save_run
from tsrrlca.errors import TsrrlcaError
from tsrrlca.experiments.metrics import compute_claims, run_measures
from tsrrlca.experiments.report import load_results, render_markdown, write_report
from tsrrlca.learning.curves import write_curves
from tsrrlca.learning.episodes import draw_task
from tsrrlca.sim.mapfile import bundled_map
from tsrrlca.traces.demonstrator import Demonstrator
from tsrrlca.traces.recording import TaskSampler

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
SEEDS = [1, 2]
#: Offsets (m, along y) of each policy's path from the demonstrator's in the Map 3 runs.
OFFSETS = {"discrete": 0.1, "continuous": 0.05, "flat": 0.3}
SECTIONS = (
    "# TS-RRLCA reproduction report",
    "## The paper's claims",
    "## Behavioural cloning (Section 7.1)",
    "## Learning curves (Figure 7)",
    "## Trajectories (Figures 8 and 9)",
    "## Path quality and proximity (Figure 10)",
    "## Execution times (Figure 11)",
    "## Guidance (Table 3)",
    "## Path lengths and success rates",
    "## The flat baseline against TS-RRLCA",
    "## How these results were made",
    "## Definitions",
)


def _variant(demo: RunResult, policy: str) -> RunResult:
    """The demonstrator's run as another policy's: its path offset along y; the discrete run
    also 1.5 times slower and 1 point of penalty worse at every pose, the flat one failed."""
    poses = demo.poses + np.array([0.0, OFFSETS[policy], 0.0])
    times, penalty, success = demo.times, demo.penalty, demo.success
    if policy == "discrete":
        times, penalty = demo.times * 1.5, demo.penalty - 1.0
    if policy == "flat":
        success = False
    return dataclasses.replace(
        demo, mode=policy, poses=poses, times=times, penalty=penalty, success=success
    )


def _learning_run(root: Path, task: str, method: str, seed: int, successes: list) -> str:
    relative = f"learning/{task}-{method}-s{seed}"
    run = root / relative
    run.mkdir(parents=True)
    manifest = {"config": {"method": method, "task": task, "seed": seed}}
    (run / "manifest.json").write_text(json.dumps(manifest))
    rows = curve_rows(
        successes,
        q0=-300.0,
        q_step=40.0 * (2 if method == "tsrrlca" else 1),
        pairs=120 if method == "tsrrlca" else 480,
        states=60,
        seconds=1.0,
        guidance=False,
    )
    write_curves(run / "curves.csv", rows)
    return relative


def _synthetic_rows(map_name: str, task: str, seed: int) -> list[dict]:
    """Rows of two tasks on a map without run files: continuous better than discrete, guidance
    falling over the runs, the flat baseline failing on Map 2."""
    guidance = {"map1": [1, 0, 0, 0], "map2": [3, 1, 1, 0]}[map_name]
    rows = []
    for index in range(2):
        for k, policy in enumerate(("discrete", "continuous", "demonstrator", "flat")):
            continuous = policy == "continuous"
            rows.append(
                {
                    "map": map_name,
                    "task": task,
                    "index": index,
                    "seed": seed,
                    "policy": policy,
                    "success": not (policy == "flat" and map_name != "map1"),
                    "time_s": 40.0 + 10 * index - (8.0 if continuous else 0.0),
                    "path_length_m": 6.0 + index,
                    "penalty": -60.0 + (15.0 if continuous else 0.0),
                    "penalty_per_step": -0.8 + (0.2 if continuous else 0.0),
                    "hits": 0,
                    "guidance": guidance[2 * index + k] if k < 2 else 0,
                    "quadratic_error": {"discrete": 0.02, "continuous": 0.01}.get(policy, 0.05)
                    if policy != "demonstrator"
                    else 0.0,
                    "smoothness": 20.0 if policy == "discrete" else 5.0,
                    "manhattan_m": 5.0 + 3 * index,
                }
            )
    return rows


def example_results(tmp_dir: Path) -> dict:
    """A small but complete results directory in ``tmp_dir``: ``results.json``, ``manifest.json``,
    run JSONs of two short Map 3 tasks (the demonstrator's real runs and offset copies as the
    other policies), and learning run directories (RL left out, as ``--quick`` does). Maps 1-2
    have rows without run files. Returns the results."""
    world = bundled_map("map3")
    demonstrator = Demonstrator(world)
    sampler = TaskSampler(world, demonstrator.planner())
    rng = np.random.default_rng(3)
    drawn = [draw_task(sampler, kind, rng) for kind in ("navigate", "follow") * 2]
    tasks = [drawn[2], drawn[3]]
    rows: list[dict] = []
    for task in tasks:
        demo = demonstrator_run(world, task, np.random.default_rng(1), demonstrator=demonstrator)
        paths = {"demonstrator": save_run(demo, tmp_dir / "runs" / f"map3-{task.kind}-demo.json")}
        for policy in OFFSETS:
            name = f"map3-{task.kind}-{policy}.json"
            paths[policy] = save_run(_variant(demo, policy), tmp_dir / "runs" / name)
        reference = load_run_json(paths["demonstrator"])
        for seed in SEEDS:
            for index, policy in enumerate(("discrete", "continuous", "demonstrator", "flat")):
                row = run_measures(load_run_json(paths[policy]), reference)
                row.update(
                    map="map3",
                    task=task.kind,
                    index=0,
                    seed=seed,
                    policy=policy,
                    run=paths[policy].relative_to(tmp_dir).as_posix(),
                )
                # guidance as a run on an unseen map would have it (the file has none)
                row["guidance"] = 6 if index == 0 else (2 if index == 1 else 0)
                rows.append(row)
    for map_name in ("map1", "map2"):
        for task in ("navigate", "follow"):
            for seed in SEEDS:
                rows += _synthetic_rows(map_name, task, seed)
    learning = {
        "navigate": {
            "tsrrlca": [[0.2, 0.9, 1.0], [0.5, 0.95, 0.9]],
            "rrl": [[0.0, 0.3, 0.9], [0.1, 0.2, 0.6]],
        },
        "follow": {"tsrrlca": [[0.4, 0.9, 1.0], [0.9, 1.0, 1.0]], "rrl": [[0.1, 0.2, 0.5]] * 2},
    }
    learned: dict = {}
    for task, methods in learning.items():
        for method, per_seed in methods.items():
            entry = learned.setdefault(task, {}).setdefault(
                method,
                {"runs": [], "iterations_to_90": [], "final_success": [], "iterations": 3000},
            )
            for seed, successes in zip(SEEDS, per_seed, strict=True):
                entry["runs"].append(_learning_run(tmp_dir, task, method, seed, successes))
                reached = [1000 * (i + 1) for i, s in enumerate(successes) if s >= 0.9]
                entry["iterations_to_90"].append(reached[0] if reached else None)
                entry["final_success"].append(successes[-1])
    table3: dict = {}
    for row in rows:
        if row["policy"] in ("discrete", "continuous"):
            per_map = table3.setdefault(row["task"], {})
            per_map[row["map"]] = per_map.get(row["map"], 0) + row["guidance"] / len(SEEDS)
    results = {
        "config": {"size": "quick", "seed": 1, "workers": 1},
        "seeds": SEEDS,
        "bc": {
            "navigate": {
                "frames": 918,
                "rstates": 246,
                "pairs": 363,
                "possible_pairs": 1968,
                "reduction": 1 - 363 / 1968,
            },
            "follow": {
                "frames": 1362,
                "rstates": 164,
                "pairs": 268,
                "possible_pairs": 1312,
                "reduction": 1 - 268 / 1312,
            },
        },
        "learning": learned,
        "experiments": rows,
        "table3": table3,
    }
    results["claims"] = compute_claims(results)
    (tmp_dir / "results.json").write_text(json.dumps(results, indent=1))
    manifest = {
        "command": ["tsrrlca", "reproduce", "--quick", "-o", "out"],
        "revision": "0123456789abcdef0123456789abcdef01234567",
        "machine": {"cpu": "test cpu", "cores": 2},
        "wall_time_s": 3725.0,
        "stage_seconds": {"learning": 3000.0, "experiments": 725.0},
    }
    (tmp_dir / "manifest.json").write_text(json.dumps(manifest))
    return results


@pytest.fixture(scope="module")
def example(tmp_path_factory) -> tuple[Path, dict]:
    root = tmp_path_factory.mktemp("reproduction")
    return root, example_results(root)


@pytest.fixture(scope="module")
def written(example) -> tuple[Path, str, str]:
    root, _ = example
    md, page = write_report(root, load_results(root))
    return root, md.read_text(), page.read_text()


def _images(markdown: str) -> list[str]:
    return re.findall(r"!\[[^\]]*\]\(([^)]+)\)", markdown)


def test_the_report_has_every_section(written) -> None:
    _, md, _ = written
    lines = md.splitlines()
    for heading in SECTIONS:
        assert heading in lines, heading
    assert "Problems" not in md


def test_every_figure_is_a_png_linked_from_the_markdown(written) -> None:
    root, md, _ = written
    images = _images(md)
    names = {Path(p).name for p in images}
    assert {
        "fig7a-learning-navigation.png",
        "fig7b-learning-following.png",
        "fig8-9-trajectories-map3.png",
        "fig10-quality-penalty.png",
        "fig11-execution-times.png",
        "guidance-over-runs.png",
        "flat-baseline.png",
    } <= names
    for relative in images:
        assert relative.startswith("figures/")
        assert (root / relative).read_bytes()[:8] == PNG_MAGIC
    # Maps 1 and 2 have no run files: no trajectories, and the report says so
    assert "fig8-9-trajectories-map1.png" not in names
    assert "Map 1 (training): no saved runs to draw." in md


def test_the_html_holds_the_figures_inline(written) -> None:
    root, md, page = written
    inline = re.findall(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', page)
    assert len(inline) == len(_images(md))
    for data, relative in zip(inline, _images(md), strict=True):
        assert base64.b64decode(data) == (root / relative).read_bytes()
    assert 'src="figures/' not in page
    for name in ("report.md", "report.html"):
        assert (root / name).stat().st_mode & 0o777 == 0o644
    assert page.startswith("<!DOCTYPE html>") and page.rstrip().endswith("</html>")
    assert "<h2>Guidance (Table 3)</h2>" in page


def test_the_paper_values_stand_beside_ours(written) -> None:
    _, md, _ = written
    # Table 3: navigation ours (mean over seeds) with the paper's 2 / 6 / 14
    assert "| navigation | 1 (paper 2) | 5 (paper 6) | 8 (paper 14) | 14 (paper 22) |" in md
    assert "(paper 7)" in md and "(paper 27)" in md and "(paper 49)" in md
    # behavioural cloning
    assert "| r-state/r-action pairs (TS-RRLCA) | 934 | 363 | 1,406 | 268 |" in md
    assert "| reduction | 82.2% | 81.6% | 55.4% | 79.6% |" in md
    # learning: iterations to 90% per seed and RL not run
    assert "2,000, 2,000 (median 2,000)" in md
    assert "| navigation | RL | not run |" in md
    # the provenance
    assert "`tsrrlca reproduce --quick -o out`" in md
    assert "0123456789abcdef0123456789abcdef01234567" in md
    assert "1 h 2 min 5 s" in md and "test cpu" in md


def test_the_claims_are_shown_with_their_verdicts(example, written) -> None:
    _, results = example
    _, md, _ = written
    claims = results["claims"]
    for claim in claims.values():
        assert claim["claim"] in md
    held = {name: c["held"] for name, c in claims.items()}
    assert held == {
        "learning_navigate_tsrrlca_rrl": True,  # 2,000 vs 3,000 and never: median 2,000 < inf
        "learning_navigate_rrl_rl": None,  # RL not run
        "learning_follow_tsrrlca_rrl": True,
        "bc_reduction": True,  # (81.6% + 79.6%) / 2 in 65-85%
        "continuous_quadratic_error": True,  # Map 3: (0.05 / L)^2 < (0.1 / L)^2
        "continuous_penalty": True,
        "continuous_faster": True,
        "transfer": True,
        "guidance_unseen_maps": True,
        "guidance_decreases": True,
        "flat_baseline": True,  # the flat runs fail on Maps 2 and 3
        "alone": None,  # no runs without a teacher in this example
        "hits": True,  # the offset copies of the demonstrator never touch anything
    }
    assert md.count("**Verdict: held.**") >= 8
    assert "**Verdict: not decided.**" in md


def test_the_map3_quadratic_errors_are_the_offsets_over_the_length(example) -> None:
    root, results = example
    for row in results["experiments"]:
        if row["map"] != "map3" or row["policy"] not in OFFSETS:
            continue
        reference = load_run_json(root / row["run"].replace(row["policy"], "demo"))
        length = run_measures(reference)["path_length_m"]
        assert row["quadratic_error"] == pytest.approx((OFFSETS[row["policy"]] / length) ** 2)


def test_missing_parts_and_unreadable_runs_are_said(example, tmp_path) -> None:
    root, results = example
    shutil.copytree(root / "runs", tmp_path / "runs")
    (tmp_path / "runs" / "map3-navigate-flat.json").write_text("{}")
    partial = {
        "seeds": SEEDS,
        "experiments": [r for r in results["experiments"] if r["map"] == "map3"],
    }
    md_path, html_path = write_report(tmp_path, partial)
    md = md_path.read_text()
    assert "No cloning figures in these results." in md
    assert "No learning runs in these results." in md
    assert "## Problems" in md and "map3-navigate-flat.json" in md
    assert "field 'format'" in md
    assert html_path.read_text().count("data:image/png;base64,") == len(_images(md))
    # nothing at all: every section says so
    md = render_markdown_of(tmp_path / "empty", {})
    assert "No experiments in these results." in md
    assert "No flat-baseline runs in these results." in md
    assert "No guidance figures in these results." in md


def render_markdown_of(directory: Path, results: dict) -> str:
    directory.mkdir()
    md, _ = write_report(directory, results)
    return md.read_text()


def test_the_report_command_reads_the_directory(example, tmp_path, capsys) -> None:
    root, results = example
    target = tmp_path / "copy"
    target.mkdir()
    shutil.copy(root / "manifest.json", target)
    (target / "results.json").write_text(json.dumps({"bc": results["bc"], "seeds": SEEDS}))
    assert main(["report", str(target)]) == 0
    out = capsys.readouterr().out
    assert f"wrote {target / 'report.md'}" in out and f"wrote {target / 'report.html'}" in out
    md = (target / "report.md").read_text()
    assert "| reduction | 82.2% | 81.6% | 55.4% | 79.6% |" in md
    assert "`tsrrlca reproduce --quick -o out`" in md  # from the manifest beside the results
    assert main(["report", str(tmp_path / "none")]) == 1
    assert "results.json: cannot read the results" in capsys.readouterr().err


def test_bad_results_files_are_named(tmp_path) -> None:
    (tmp_path / "results.json").write_text("[1, 2")
    with pytest.raises(TsrrlcaError, match=r"results\.json: not JSON \(line 1"):
        load_results(tmp_path)
    (tmp_path / "results.json").write_text("[1, 2]")
    with pytest.raises(TsrrlcaError, match="expected a JSON object"):
        load_results(tmp_path)


def test_markdown_tables_escape_their_cells() -> None:
    from tsrrlca.experiments.report import Table

    text = render_markdown([Table(["a", "b"], [["x | y", "1\n2"]])])
    assert text == "| a | b |\n|---|---|\n| x \\| y | 1 2 |\n"
