"""The ``record``, ``trace-info`` and ``plot-traces`` sub-commands."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tsrrlca.cli import main
from tsrrlca.traces.format import read_trace, read_traces


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("record")
    code = main(
        ["record", "--map", "map1", "--task", "follow", "--traces", "3", "--seed", "11",
         "-o", str(out), "--plot", str(out / "follow.png")]
    )  # fmt: skip
    assert code == 0
    return out


def test_record_writes_the_traces_a_summary_and_a_picture(recorded: Path) -> None:
    names = sorted(p.name for p in recorded.iterdir())
    assert names == [
        "follow-000.npz",
        "follow-001.npz",
        "follow-002.npz",
        "follow-record.json",
        "follow.png",
    ]
    traces = read_traces(recorded)
    assert [t.header.task for t in traces] == ["follow"] * 3
    assert all(t.header.seed == 11 and t.header.map_name == "map1" for t in traces)
    assert traces[0].header.map_file == "maps/map1.yaml"
    command = traces[0].header.created["command"]
    assert command[:6] == ["tsrrlca", "record", "--map", "map1", "--task", "follow"]
    assert "--seed" in command and command[command.index("--seed") + 1] == "11"
    summary = json.loads((recorded / "follow-record.json").read_text())
    assert summary["traces"] == 3 and summary["seed"] == 11
    assert summary["frames"] == sum(len(t) for t in traces)
    assert [d["file"] for d in summary["draws"] if d["file"]] == names[:3]
    assert (recorded / "follow.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_record_prints_frames_time_and_failures(tmp_path: Path, capsys) -> None:
    assert main(["record", "--map", "map1", "--task", "navigate", "--traces", "1",
                 "-o", str(tmp_path)]) == 0  # fmt: skip
    out = capsys.readouterr().out
    frames = len(read_trace(tmp_path / "navigate-000.npz"))
    assert f"wrote 1 navigate traces to {tmp_path}: {frames} frames" in out
    assert "s simulated" in out and "failed draw(s) not written" in out


def test_record_refuses_to_mix_with_older_traces(recorded: Path, capsys) -> None:
    args = ["record", "--map", "map1", "--task", "follow", "--traces", "1", "-o", str(recorded)]
    assert main(args) == 1
    assert "--force" in capsys.readouterr().err
    assert len(read_traces(recorded)) == 3


def test_record_rejects_bad_arguments(tmp_path: Path, capsys) -> None:
    assert main(["record", "--map", "nowhere", "--task", "navigate", "-o", str(tmp_path)]) == 1
    assert "nowhere" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_info:
        main(["record", "--map", "map1", "--task", "navigate", "--traces", "0",
              "-o", str(tmp_path)])  # fmt: skip
    assert exit_info.value.code == 2
    assert "argument --traces: expected a positive integer, got 0" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_trace_info_summarises_and_validates(recorded: Path, tmp_path: Path, capsys) -> None:
    assert main(["trace-info", str(recorded)]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 3
    assert "follow on map1" in lines[0] and "181 laser beams" in lines[0]
    assert "0 hit frame(s)" in lines[0] and "format v1" in lines[0]
    assert main(["trace-info", "--json", str(recorded / "follow-000.npz")]) == 0
    header = json.loads(capsys.readouterr().out)
    assert header["format"] == "tsrrlca-trace" and header["task"] == "follow"
    broken = tmp_path / "broken.npz"
    broken.write_bytes(b"PK\x03\x04 cut short")
    assert main(["trace-info", str(broken)]) == 1
    assert str(broken) in capsys.readouterr().err


def test_plot_traces_reads_the_map_from_the_headers(recorded: Path, tmp_path: Path) -> None:
    out = tmp_path / "p.png"
    assert main(["plot-traces", str(recorded), "-o", str(out)]) == 0
    assert out.stat().st_size > 10_000
    assert main(["plot-traces", str(recorded), "-o", str(tmp_path / "p.jpg")]) == 1
