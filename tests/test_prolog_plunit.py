"""The plunit tests of prolog/*.plt, run by the SWI-Prolog the bridge embeds, one file each."""

from __future__ import annotations

import subprocess

import pytest

from tsrrlca import PROLOG_DIR
from tsrrlca.relational.prolog import find_swipl

PLUNIT_FILES = sorted(PROLOG_DIR.glob("*.plt"))


def test_every_module_with_predicates_has_tests() -> None:
    tested = {p.stem for p in PLUNIT_FILES}
    assert {"discretization", "rstate", "trace_db"} <= tested


@pytest.mark.parametrize("plt", PLUNIT_FILES, ids=lambda p: p.name)
def test_plunit(plt) -> None:
    result = subprocess.run(
        [str(find_swipl().swipl), "-q", "-g", "run_tests", "-t", "halt", str(plt)],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=PROLOG_DIR,
    )
    report = result.stdout + result.stderr
    assert result.returncode == 0, report
    assert "FAILED" not in report
    assert "Warning" not in report.replace("Warning: trace DB journal", ""), report
