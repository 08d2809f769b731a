"""Learning-curve files, iterations to 90%, the summary over seeds and the plot."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib.image
import pytest
from curve_rows import curve_rows

from tsrrlca.cli import main
from tsrrlca.errors import TsrrlcaError
from tsrrlca.learning.curves import (
    CURVE_FIELDS,
    final_success,
    iterations_to,
    plot_curves,
    read_curves,
    read_run,
    summary_table,
    write_curves,
)


def make_run(root: Path, name: str, method: str, seed: int, successes: list) -> Path:
    run = root / name
    run.mkdir(parents=True)
    manifest = {"config": {"method": method, "task": "navigate", "seed": seed}}
    (run / "manifest.json").write_text(json.dumps(manifest))
    write_curves(run / "curves.csv", curve_rows(successes))
    return run


def test_curves_round_trip_with_empty_cells(tmp_path: Path) -> None:
    original = curve_rows([None, 0.3, None, 0.1 + 0.2])
    write_curves(tmp_path / "c.csv", original)
    assert read_curves(tmp_path / "c.csv") == original
    header = (tmp_path / "c.csv").read_text().splitlines()[0]
    assert header == ",".join(CURVE_FIELDS)


def test_bad_curve_files_are_named(tmp_path: Path) -> None:
    (tmp_path / "a.csv").write_text("iteration,success\n1,0.5\n")
    with pytest.raises(TsrrlcaError, match=r"a\.csv: expected the columns iteration, episodes"):
        read_curves(tmp_path / "a.csv")
    write_curves(tmp_path / "b.csv", curve_rows([0.5]))
    text = (tmp_path / "b.csv").read_text().replace(",0.5,", ",half,")
    (tmp_path / "b.csv").write_text(text)
    with pytest.raises(TsrrlcaError, match=r"b\.csv, line 2, column success: expected a number"):
        read_curves(tmp_path / "b.csv")
    with pytest.raises(TsrrlcaError, match="cannot read the learning curves"):
        read_curves(tmp_path / "none.csv")


def test_iterations_to_90_is_the_first_checkpoint_at_or_above() -> None:
    assert iterations_to(curve_rows([0.2, None, 0.9, 0.8, 1.0])) == 3000
    assert iterations_to(curve_rows([0.2, 0.89999, 0.5])) is None
    assert iterations_to(curve_rows([0.2, 0.6, 0.7]), threshold=0.6) == 2000
    assert final_success(curve_rows([0.2, 0.7, None])) == 0.7
    assert final_success(curve_rows([None])) is None


def test_the_summary_averages_seeds_that_all_reached(tmp_path: Path) -> None:
    runs = [
        read_run(make_run(tmp_path, "t0", "tsrrlca", 0, [0.5, 0.9, 1.0])),
        read_run(make_run(tmp_path, "t1", "tsrrlca", 1, [0.9, 0.9, 1.0])),
        read_run(make_run(tmp_path, "r0", "rrl", 0, [0.1, 0.9, 0.9])),
        read_run(make_run(tmp_path, "r1", "rrl", 1, [0.1, 0.2, 0.3])),
    ]
    table = {row["method"]: row for row in summary_table(runs)}
    assert table["tsrrlca"]["iterations_to_threshold"] == [2000, 1000]
    assert table["tsrrlca"]["mean_iterations_to_threshold"] == 1500.0
    assert table["rrl"]["iterations_to_threshold"] == [2000, None]
    assert table["rrl"]["mean_iterations_to_threshold"] is None  # one seed never reached it
    assert table["rrl"]["final_success"] == [0.9, 0.3]


def test_plot_curves_draws_a_picture(tmp_path: Path, capsys) -> None:
    runs = [
        make_run(tmp_path, "t0", "tsrrlca", 0, [0.5, 0.9, 1.0]),
        make_run(tmp_path, "t1", "tsrrlca", 1, [0.9, 0.9]),  # shorter: the band stops at 2000
        make_run(tmp_path, "l0", "rl", 0, [0.0, 0.0, 0.1]),
    ]
    out = tmp_path / "curves.png"
    code = main(["plot-curves", *map(str, runs), "-o", str(out), "--json"])
    assert code == 0
    printed = json.loads(capsys.readouterr().out)
    assert {m["method"] for m in printed["methods"]} == {"tsrrlca", "rl"}
    image = matplotlib.image.imread(out)
    assert image.shape[0] > 300 and image.shape[1] > 600
    assert image.std() > 0.01  # not a blank canvas
    with pytest.raises(TsrrlcaError, match="no runs"):
        plot_curves([], tmp_path / "x.png")


def test_a_run_without_a_manifest_is_named(tmp_path: Path) -> None:
    with pytest.raises(TsrrlcaError, match=r"manifest\.json: cannot read the run manifest"):
        read_run(tmp_path)
