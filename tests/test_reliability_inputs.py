"""Hostile maps and traces: every size from a file has a bound, every message a bounded length,
and no bad input ends in a traceback, a crash or unbounded memory (docs/reliability.md).

The command-line cases run ``tsrrlca`` in a subprocess under an address-space cap and a time
limit, so that a regression shows as a failure, not as a machine out of memory."""

from __future__ import annotations

import json
import math
import resource
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
import yaml

from tsrrlca import PROJECT_ROOT
from tsrrlca.errors import MapError, TraceError
from tsrrlca.limits import MAX_NESTING, PERCEPTION_LASER_RANGE, nesting_depth, shown
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.mapfile import bundled_map, load_map, parse_map
from tsrrlca.traces.format import (
    Command,
    Odometry,
    SensorSetup,
    TraceRecorder,
    read_trace,
    write_trace,
)

#: Address space a command may use (bytes): Python, numpy, shapely and SWI-Prolog fit well.
MEMORY_CAP = 3 << 30
MAP1 = (PROJECT_ROOT / "maps" / "map1.yaml").read_text()


def run_capped(*args: str, timeout: float = 60.0) -> subprocess.CompletedProcess[str]:
    """``tsrrlca ARGS`` in a subprocess limited to :data:`MEMORY_CAP` bytes and ``timeout`` s."""

    def cap() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (MEMORY_CAP, MEMORY_CAP))

    return subprocess.run(
        [sys.executable, "-m", "tsrrlca.cli", *args],
        capture_output=True,
        text=True,
        errors="replace",
        timeout=timeout,
        preexec_fn=cap,
        cwd=PROJECT_ROOT,
    )


def assert_refused(result: subprocess.CompletedProcess[str], *words: str) -> None:
    """Exit 1, one short message holding ``words``, no traceback."""
    assert result.returncode == 1, (result.returncode, result.stderr[-2000:])
    assert "Traceback" not in result.stderr
    assert len(result.stderr) < 2_500, len(result.stderr)
    for word in words:
        assert word in result.stderr, result.stderr


# ------------------------------------------------------------------------------ messages


def test_shown_is_bounded_for_alias_bombs_huge_integers_and_deep_nesting() -> None:
    bomb: list = ["lol"]
    for _ in range(30):  # 2^30 leaves by reference: repr() would never finish
        bomb = [bomb, bomb]
    deep: list = []
    for _ in range(100_000):
        deep = [deep]
    assert len(shown(bomb)) <= 80
    assert len(shown(deep)) <= 80
    assert shown(10**400) == "an integer of about 401 digits"
    assert shown("abc") == "'abc'"
    assert nesting_depth(deep) == MAX_NESTING + 1
    assert nesting_depth(bomb) == 31  # each shared list once: linear, not 2^30
    assert nesting_depth({"a": [1, {"b": 2}]}) == 3


# ------------------------------------------------------------------------------ maps


def map_file(tmp_path: Path, text: str, name: str = "bad.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_yaml_alias_bomb_gets_a_short_message(tmp_path: Path) -> None:
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x]"]
    for k in range(1, 9):
        lines.append(f"a{k}: &a{k} [" + ", ".join([f"*a{k - 1}"] * 9) + "]")
    text = "\n".join(lines) + "\nformat: tsrrlca-map/1\nname: bomb\nsize: *a8\n"
    assert len(text) < 1_000
    result = run_capped("check-map", str(map_file(tmp_path, text)), timeout=30)
    assert_refused(result, "bad.yaml", "size")


def test_a_map_nested_twenty_thousand_deep_is_refused_without_a_traceback(tmp_path) -> None:
    text = MAP1 + "description: " + "[" * 20_000 + "]" * 20_000 + "\n"
    path = map_file(tmp_path, text)
    with pytest.raises(MapError, match="nested too deeply"):
        load_map(path)
    assert_refused(run_capped("check-map", str(path), timeout=30), "bad.yaml", "nested")


def test_a_four_hundred_digit_integer_is_refused_by_name(tmp_path: Path) -> None:
    text = MAP1.replace("size: [15.0, 9.0]", "size: [1" + "0" * 400 + ", 9.0]")
    path = map_file(tmp_path, text)
    with pytest.raises(MapError, match=r"bad\.yaml: size\[0\]: .*about 401 digits"):
        load_map(path)
    assert_refused(run_capped("check-map", str(path), timeout=30), "size[0]")


def test_exponents_without_a_dot_or_sign_are_numbers_and_merge_keys_merge() -> None:
    # YAML 1.1 reads 1.5e1 as text; a user means fifteen
    same = parse_map(MAP1.replace("size: [15.0, 9.0]", "size: [1.5e1, 9e0]"))
    assert (same.width, same.height) == (15.0, 9.0)
    with pytest.raises(MapError, match=r"size: 3e\+08 x 9 m; expected at most 200 m"):
        parse_map(MAP1.replace("size: [15.0, 9.0]", "size: [3.0e8, 9.0]"))
    doc = yaml.safe_load(MAP1)
    size = doc.pop("size")
    text = yaml.safe_dump(doc) + "<<: {size: " + json.dumps(size) + "}\n"
    assert parse_map(text).width == 15.0  # a merge key, not a syntax error
    text = MAP1.replace(
        "{name: office_1,       label: room,", "{name: office_1, <<: &room {label: room},"
    ).replace("{name: office_2,       label: room,", "{name: office_2, <<: *room,")
    merged, plain = parse_map(text).regions, parse_map(MAP1).regions
    assert [(r.name, r.place) for r in merged] == [(r.name, r.place) for r in plain]


def test_unhashable_keys_are_refused_by_line() -> None:
    with pytest.raises(MapError, match="line 1: a key must be text or a number"):
        parse_map("? [a, b]\n: 1\n")


def test_a_huge_building_is_refused_before_anything_is_drawn(tmp_path: Path) -> None:
    text = """\
format: tsrrlca-map/1
name: long
size: [8.0, 100000.0]
walls:
  - [[0, 0], [8, 0], [8, 100000], [0, 100000], [0, 0]]
regions:
  - {name: hall, label: corridor, rect: [0, 0, 8, 100000]}
"""
    path = map_file(tmp_path, text)
    for command in ("check-map", "show-map"):
        args = [command, str(path)] + (
            ["-o", str(tmp_path / "m.png")] if command == "show-map" else []
        )
        assert_refused(run_capped(*args, timeout=60), "bad.yaml", "size", "at most")


def test_many_collinear_walls_and_a_huge_file_are_refused_quickly(tmp_path: Path) -> None:
    walls = "\n".join(f"  - [{i * 1e-3:.4f}, 0, {i * 1e-3 + 5:.4f}, 0]" for i in range(9_000))
    text = "format: tsrrlca-map/1\nname: lines\nsize: [10, 10]\nwalls:\n" + walls + "\n"
    text += "regions:\n  - {name: a, label: room, rect: [0, 0, 10, 10]}\n"
    assert 200_000 < len(text) < 1 << 20
    path = map_file(tmp_path, text)
    with pytest.raises(MapError, match=r"walls.*items; expected at most 2000"):
        load_map(path)
    big = map_file(tmp_path, text * 6, "big.yaml")
    assert_refused(run_capped("check-map", str(big), timeout=30), "big.yaml", "larger than")


def test_a_non_utf8_map_and_a_non_utf8_file_name_get_clean_messages(tmp_path: Path) -> None:
    path = tmp_path / "latin.yaml"
    path.write_bytes(MAP1.encode("utf-8").replace(b"map1", b"map\xe91", 1))
    with pytest.raises(MapError, match=r"latin\.yaml: byte \d+: not UTF-8"):
        load_map(path)
    odd = tmp_path / "odd\udcff.yaml"  # a file name that is not UTF-8 (surrogate-escaped)
    odd.write_text(MAP1)
    result = run_capped("check-map", str(odd), timeout=30)
    assert result.returncode == 2 and "not valid UTF-8" in result.stderr
    assert "Traceback" not in result.stderr


def test_an_unexpected_exception_is_one_line_not_a_traceback(monkeypatch, capsys) -> None:
    import tsrrlca.sim.commands as commands
    from tsrrlca.cli import main

    def boom(_args):
        raise RuntimeError("x" * 100_000)

    parser_args = ["check-map", "map1"]
    monkeypatch.setattr(commands, "_check_map", boom, raising=False)
    import argparse

    original = argparse.ArgumentParser.parse_args

    def parse(self, argv=None, namespace=None):
        args = original(self, argv, namespace)
        args.func = boom
        return args

    monkeypatch.setattr(argparse.ArgumentParser, "parse_args", parse)
    assert main(parser_args) == 2
    err = capsys.readouterr().err
    assert err.startswith("tsrrlca check-map: internal error: RuntimeError: xxx")
    assert len(err) < 500


# ------------------------------------------------------------------------------ traces


def make_trace(
    frames: int = 3, sensors: SensorSetup | None = None, map_name: str = "map1", map_sha256=""
):
    sensors = sensors or SensorSetup()
    recorder = TraceRecorder("navigate", sensors)
    rng = np.random.default_rng(0)
    for j in range(frames):
        recorder.add(
            time=0.5 * j,
            laser_ranges=rng.uniform(0.5, sensors.laser.max_range, sensors.laser.beams),
            sonar_ranges=rng.uniform(0.5, 6.0, len(sensors.sonar.angles_deg)),
            odometry=Odometry(0.3, 0.0),
            pose=Pose(2.0 + 0.15 * j, 2.0, 0.0),
            goal=(9.0, 2.0),
            hit=False,
            command=Command(0.3, 0.0),
        )
    return recorder.build(map_name=map_name, map_file="", map_sha256=map_sha256)


def edited(tmp_path: Path, name: str, header_change=None, arrays_change=None) -> Path:
    """A valid trace file, its header and arrays edited, written without validation."""
    path = write_trace(make_trace(), tmp_path / "good.npz")
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    header = json.loads(arrays["header"].tobytes().decode())
    if header_change is not None:
        header_change(header)
    if arrays_change is not None:
        arrays_change(arrays)
    text = header if isinstance(header, str) else json.dumps(header)
    arrays["header"] = np.frombuffer(text.encode(), dtype=np.uint8)
    out = tmp_path / name
    np.savez_compressed(out, **arrays)
    return out


def laser(header: dict, **values) -> None:
    header["sensors"]["laser"].update(values)


@pytest.mark.parametrize(
    ("field", "change", "words"),
    [
        ("max_range 1e6", lambda h: laser(h, max_range=1e6), "sensors.laser.max_range"),
        ("max_range 1e308", lambda h: laser(h, max_range=1e308), "sensors.laser.max_range"),
        ("max_range NaN", lambda h: laser(h, max_range=math.nan), "sensors.laser.max_range"),
        ("beams 1e9", lambda h: laser(h, beams=10**9), "sensors.laser.beams"),
        ("beams text", lambda h: laser(h, beams="many"), "sensors.laser.beams"),
        (
            "control period 0",
            lambda h: h["sensors"].update(control_period=0),
            "sensors.control_period",
        ),
        (
            "sonar count",
            lambda h: h["sensors"]["sonar"].update(angles_deg=[0.0] * 1000),
            "sensors.sonar.angles_deg",
        ),
        ("frame count", lambda h: h.update(frame_count=10**400), "'frame_count'"),
        ("map", lambda h: h.update(map={"name": [[[]]] * 5, "file": "", "sha256": ""}), "'map'"),
    ],
)
def test_sizes_and_ranges_in_a_trace_header_are_bounded(tmp_path, field, change, words) -> None:
    path = edited(tmp_path, "bad.npz", header_change=change)
    with pytest.raises(TraceError) as info:
        read_trace(path)
    message = str(info.value)
    assert str(path) in message and words in message, message
    assert len(message) < 400


def test_a_header_of_deeply_nested_json_is_refused(tmp_path: Path) -> None:
    def nest(header: dict) -> None:
        header["outcome"] = {"deep": json.loads("[" * 200 + "]" * 200)}

    with pytest.raises(TraceError, match="nested more than 50 levels"):
        read_trace(edited(tmp_path, "deep.npz", header_change=nest))
    path = edited(tmp_path, "deeper.npz")
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    text = arrays["header"].tobytes().decode()
    text = text[:-1] + ', "x": ' + "[" * 100_000 + "]" * 100_000 + "}"
    arrays["header"] = np.frombuffer(text.encode(), dtype=np.uint8)
    np.savez(path, **arrays)
    with pytest.raises(TraceError, match="nested more than 50 levels"):
        read_trace(path)


@pytest.mark.parametrize(
    ("column", "value", "words"),
    [
        ("goal_distance", -1.0, "'goal_distance', frame 1: -1"),
        ("goal_bearing", 50.0, "'goal_bearing', frame 1: 50"),
        ("odometry_turn", 1e9, "'odometry_turn', frame 1: 1e+09"),
        ("time", -5.0, "'time'"),
    ],
)
def test_frame_values_out_of_bounds_are_refused_by_frame(tmp_path, column, value, words) -> None:
    def change(arrays: dict) -> None:
        arrays[column] = arrays[column].copy()
        arrays[column][1 if column != "time" else 0] = value

    with pytest.raises(TraceError, match=r"bad\.npz") as info:
        read_trace(edited(tmp_path, "bad.npz", arrays_change=change))
    assert words in str(info.value)


def test_a_member_claiming_a_huge_array_is_refused_before_it_is_read(tmp_path: Path) -> None:
    path = edited(tmp_path, "claim.npz")
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    out = tmp_path / "huge.npz"
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, array in arrays.items():
            with archive.open(f"{name}.npy", "w") as fh:
                if name == "laser_ranges":  # a header claiming 3 x 10^9 floats, little data
                    header = {"descr": "<f8", "fortran_order": False, "shape": (3, 10**9)}
                    np.lib.format.write_array_header_1_0(fh, header)
                    fh.write(b"\0" * 1000)
                else:
                    np.lib.format.write_array(fh, array, allow_pickle=False)
    with pytest.raises(TraceError, match=r"'laser_ranges': expected shape \(3, 181\)"):
        read_trace(out)


def test_an_archive_member_that_inflates_to_gigabytes_is_not_read(tmp_path: Path) -> None:
    """3.5 MB on disk, 3.4 GiB inflated: refused by its declared shape, within a memory cap."""
    path = edited(tmp_path, "good2.npz")
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    out = tmp_path / "bomb.npz"
    chunk = b"\0" * (1 << 24)
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as archive:
        for name, array in arrays.items():
            with archive.open(f"{name}.npy", "w", force_zip64=True) as fh:
                if name == "laser_ranges":
                    header = {"descr": "<f4", "fortran_order": False, "shape": (3, 300_000_000)}
                    np.lib.format.write_array_header_1_0(fh, header)
                    for _ in range(64):  # 1 GiB of zeros, a few MB compressed
                        fh.write(chunk)
                else:
                    np.lib.format.write_array(fh, array, allow_pickle=False)
    assert out.stat().st_size < 8 << 20
    result = run_capped("trace-info", str(out), timeout=60)
    assert_refused(result, "bomb.npz", "laser_ranges")


def test_a_long_reaching_laser_is_legal_and_perceived_as_the_papers_8_m_one() -> None:
    sensors = SensorSetup(laser=SensorSetup().laser.__class__(max_range=82.0))
    trace = make_trace(sensors=sensors)
    trace.laser_ranges[0, :10] = 50.0
    from tsrrlca.learning.cloning import frame_scan

    scan = frame_scan(trace, 0)
    assert scan.laser_max_range == PERCEPTION_LASER_RANGE
    assert scan.laser_ranges.max() <= PERCEPTION_LASER_RANGE
    assert (scan.laser_ranges[:10] == PERCEPTION_LASER_RANGE).all()


def test_the_bundled_maps_are_far_inside_the_bounds() -> None:
    for name in ("map1", "map2", "map3", "val1", "val2"):
        world = bundled_map(name)
        assert world.width * world.height < 1_000


# ------------------------------------------------------------------------------ silent acceptance


def test_a_db_refuses_another_sensor_set_up_and_warns_of_another_map(tmp_path: Path) -> None:
    from tsrrlca.learning.cloning import clone_traces
    from tsrrlca.relational.prolog import bridge
    from tsrrlca.sim.sensors import LaserConfig, SonarConfig

    narrow = SensorSetup(laser=LaserConfig(beams=90), sonar=SonarConfig(angles_deg=()))
    try:
        with pytest.raises(TraceError, match=r"sensors.*90 laser beams.*0 sonars.*181 laser"):
            clone_traces([make_trace(), make_trace(sensors=narrow)], tmp_path / "db")
        summary = clone_traces(
            [make_trace(), make_trace(frames=4, map_name="map2")], tmp_path / "db2"
        )
        assert len(summary.warnings) == 1 and "recorded on map 'map2'" in summary.warnings[0]
        assert summary.frames == 7
        with pytest.raises(TraceError, match="one sensor set-up"):  # nor later, into that DB
            clone_traces([make_trace(frames=2, sensors=narrow)], tmp_path / "db2", append=True)
    finally:
        bridge().query_once("trace_db:trace_db_close")


def test_learning_on_another_map_than_the_dbs_traces_warns_and_is_recorded(
    tmp_path: Path, capsys
) -> None:
    """Policies transfer, so learning on another building than the demonstrations' goes on;
    but it is said on stderr and recorded in the run's manifest, as is a changed map file."""
    from tsrrlca.cli import main
    from tsrrlca.learning.cloning import clone_traces
    from tsrrlca.relational.prolog import bridge
    from tsrrlca.sim.mapfile import resolve_map_path
    from tsrrlca.traces.format import file_sha256

    map1 = file_sha256(resolve_map_path("map1"))
    traces = [
        make_trace(map_sha256=map1),
        make_trace(frames=4, map_sha256=map1),
        make_trace(frames=5, map_sha256="0" * 64),  # map1's file as it was once
    ]
    try:
        clone_traces(traces, tmp_path / "db")
    finally:
        bridge().query_once("trace_db:trace_db_close")
    capsys.readouterr()

    def learn(map_name: str) -> tuple[list[str], dict]:
        run = tmp_path / f"run-{map_name}"
        args = ["learn", "--db", str(tmp_path / "db"), "--map", map_name, "--iterations", "4",
                "--checkpoint-every", "4", "--eval-every", "4", "--eval-tasks", "1", "-o",
                str(run), "--quiet"]  # fmt: skip
        assert main(args) == 0
        err = capsys.readouterr().err
        warnings = [line for line in err.splitlines() if line.startswith("tsrrlca learn: warn")]
        return warnings, json.loads((run / "manifest.json").read_text())

    warnings, manifest = learn("map2")
    assert warnings == [f"tsrrlca learn: warning: {note}" for note in manifest["warnings"]]
    assert len(warnings) == 2
    assert "--map 'map2': the DB holds 2 traces recorded on map 'map1'" in warnings[0]
    assert "from demonstrations of another building" in warnings[0]
    assert "1 trace recorded on map 'map1' (sha256 000000000000)" in warnings[1]
    assert manifest["db"]["trace_maps"] == [
        {"map": "map1", "map_sha256": map1, "traces": 2},
        {"map": "map1", "map_sha256": "0" * 64, "traces": 1},
    ]
    warnings, manifest = learn("map1")  # the demonstrations' map: only the old file is named
    assert len(warnings) == 1 and manifest["warnings"] == [warnings[0].split("warning: ", 1)[1]]
    old_file = "1 trace recorded on another version of the map file (sha256 000000000000 then"
    assert old_file in warnings[0]
