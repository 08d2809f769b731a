"""Trace files: round trip, the reader's validation, and atomic writing."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tsrrlca.errors import TraceError
from tsrrlca.sim.geometry import Pose
from tsrrlca.traces.format import (
    TRACE_VERSION,
    Command,
    Odometry,
    SensorSetup,
    Trace,
    TraceRecorder,
    goal_in_robot_frame,
    read_header,
    read_trace,
    read_traces,
    trace_files,
    write_trace,
)


def make_trace(task: str = "navigate", frames: int = 5, seed: int = 0) -> Trace:
    """A synthetic trace: the robot drives along +x at 0.4 m/s, turning 0.1 rad per frame."""
    rng = np.random.default_rng(seed)
    sensors = SensorSetup()
    recorder = TraceRecorder(task, sensors)
    for j in range(frames):
        pose = Pose(1.0 + 0.2 * j, 2.0, 0.1 * j)
        target = Pose(pose.x + 1.2, 2.0, 0.0) if task == "follow" else None
        goal = (target.x, target.y) if target is not None else (9.0, 2.0)
        recorder.add(
            time=0.5 * j,
            laser_ranges=rng.uniform(0.0, 8.0, sensors.laser.beams),
            sonar_ranges=rng.uniform(0.0, 6.0, len(sensors.sonar.angles_deg)),
            odometry=Odometry(0.4, 0.1),
            pose=pose,
            goal=goal,
            hit=(j == 2),
            command=Command(0.4, 0.1),
            target_pose=target,
        )
    return recorder.build(
        map_name="box",
        map_file="maps/box.yaml",
        map_sha256="ab" * 32,
        seed=seed,
        demonstrator={"kind": "planner", "style": {"cruise_speed": np.float64(0.4)}},
        task_spec={"goal": (9.0, 2.0)},
        outcome={"reached": True, "duration": 0.5 * frames},
        target_path=np.array([[2.2, 2.0], [6.0, 2.0]]) if task == "follow" else None,
    )


def rewrite(path: Path, out: Path, change) -> Path:
    """Copy the trace file ``path`` to ``out`` after ``change(arrays, header)`` edited it."""
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    header = json.loads(arrays["header"].tobytes().decode())
    change(arrays, header)
    if header is not None:
        arrays["header"] = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    np.savez(out, **arrays)
    return out


@pytest.fixture
def trace_file(tmp_path: Path) -> Path:
    return write_trace(make_trace(), tmp_path / "t.npz")


# --------------------------------------------------------------------------- round trip


@pytest.mark.parametrize("task", ["navigate", "follow"])
def test_round_trip_keeps_every_column(tmp_path: Path, task: str) -> None:
    trace = make_trace(task)
    back = read_trace(write_trace(trace, tmp_path / f"{task}.npz"))
    for name, column in trace.columns().items():
        np.testing.assert_array_equal(back.columns()[name], column, err_msg=name)
    assert back.header.to_json() == trace.header.to_json()
    assert back.laser_ranges.dtype == np.float32 and back.laser_ranges.shape == (5, 181)
    assert back.sonar_ranges.shape == (5, 4)
    assert back.source == tmp_path / f"{task}.npz"


def test_frame_separates_readings_from_truth(trace_file: Path) -> None:
    frame = read_trace(trace_file)[3]
    assert frame.index == 3 and frame.time == 1.5
    assert frame.odometry == Odometry(0.4, 0.1)
    assert frame.truth.pose == Pose(1.0 + 0.2 * 3, 2.0, 0.1 * 3)
    assert frame.truth.goal == (9.0, 2.0) and frame.truth.target_pose is None
    assert frame.truth.command == Command(0.4, 0.1)
    # Goal 7.4 m straight along +x from a robot heading 0.3 rad: bearing -0.3 rad.
    assert frame.goal_distance == pytest.approx(7.4)
    assert frame.goal_bearing == pytest.approx(-0.3)
    assert not hasattr(frame, "pose"), "the true pose must be reached only through frame.truth"


def test_frames_iterate_in_order_and_hits_are_kept(trace_file: Path) -> None:
    trace = read_trace(trace_file)
    assert [f.index for f in trace] == [0, 1, 2, 3, 4]
    assert [f.truth.hit for f in trace] == [False, False, True, False, False]
    assert trace[-1].index == 4
    with pytest.raises(IndexError):
        trace[5]


def test_header_is_self_describing(trace_file: Path) -> None:
    with np.load(trace_file) as data:
        header = json.loads(data["header"].tobytes().decode("utf-8"))
    assert header["format"] == "tsrrlca-trace" and header["version"] == TRACE_VERSION
    assert header["sensors"]["laser"] == {
        "beams": 181,
        "fov": math.pi,
        "max_range": 8.0,
        "noise_std": 0.01,
        "angles": "linspace(-fov/2, fov/2, beams), robot frame, rad",
    }
    assert header["sensors"]["sonar"]["angles_deg"] == [-170.0, -150.0, 150.0, 170.0]
    assert header["map"] == {"name": "box", "file": "maps/box.yaml", "sha256": "ab" * 32}
    assert header["seed"] == 0 and header["frame_count"] == 5
    assert header["demonstrator"]["style"]["cruise_speed"] == 0.4
    assert {"utc", "tsrrlca_version"} <= set(header["created"])
    assert read_header(trace_file).frame_count == 5


def test_goal_in_robot_frame_by_hand() -> None:
    # Goal at (1, 1) from the origin heading +y: distance sqrt 2, 45 degrees to the right.
    d, b = goal_in_robot_frame(Pose(0.0, 0.0, math.pi / 2), (1.0, 1.0))
    assert d == pytest.approx(math.sqrt(2.0))
    assert b == pytest.approx(-math.pi / 4)
    # Straight behind: bearing wraps to -pi.
    assert goal_in_robot_frame(Pose(0.0, 0.0, 0.0), (-2.0, 0.0))[1] == pytest.approx(-math.pi)


@settings(max_examples=25, deadline=None)
@given(
    speeds=st.lists(st.floats(-0.7, 0.7), min_size=1, max_size=8),
    xs=st.floats(0.3, 14.7),
    theta=st.floats(-3.14, 3.14),
)
def test_any_finite_frames_round_trip(
    tmp_path_factory: pytest.TempPathFactory, speeds: list[float], xs: float, theta: float
) -> None:
    recorder = TraceRecorder("navigate", SensorSetup())
    for j, v in enumerate(speeds):
        recorder.add(
            time=0.5 * j,
            laser_ranges=np.full(181, 8.0),
            sonar_ranges=np.full(4, 6.0),
            odometry=Odometry(v, -v),
            pose=Pose(xs, 1.0, theta),
            goal=(xs + 1.0, 1.0),
            hit=False,
            command=Command(v, -v),
        )
    trace = recorder.build(map_name="m")
    back = read_trace(write_trace(trace, tmp_path_factory.mktemp("h") / "h.npz"))
    np.testing.assert_array_equal(back.odometry_speed, np.array(speeds))
    np.testing.assert_array_equal(back.truth.poses[:, 2], theta)


# --------------------------------------------------------------------------- validation


def expect_error(path: Path, *words: str) -> None:
    with pytest.raises(TraceError) as info:
        read_trace(path)
    message = str(info.value)
    assert str(path) in message
    for word in words:
        assert word in message, message


def test_wrong_version_is_refused(trace_file: Path, tmp_path: Path) -> None:
    bad = rewrite(trace_file, tmp_path / "v.npz", lambda a, h: h.update(version=99))
    expect_error(bad, "'version'", "99")


def test_missing_column_is_named(trace_file: Path, tmp_path: Path) -> None:
    bad = rewrite(trace_file, tmp_path / "m.npz", lambda a, h: a.pop("odometry_turn"))
    expect_error(bad, "'odometry_turn'", "missing")


def test_missing_header_field_is_named(trace_file: Path, tmp_path: Path) -> None:
    bad = rewrite(trace_file, tmp_path / "h.npz", lambda a, h: h.pop("sensors"))
    expect_error(bad, "'sensors'", "missing")


def test_wrong_shape_is_named(trace_file: Path, tmp_path: Path) -> None:
    bad = rewrite(
        trace_file,
        tmp_path / "s.npz",
        lambda a, h: a.update(laser_ranges=a["laser_ranges"][:, :90]),
    )
    expect_error(bad, "'laser_ranges'", "(5, 181)", "(5, 90)")


def test_wrong_dtype_is_named(trace_file: Path, tmp_path: Path) -> None:
    bad = rewrite(
        trace_file, tmp_path / "d.npz", lambda a, h: a.update(truth_hit=a["truth_hit"].astype(int))
    )
    expect_error(bad, "'truth_hit'", "bool")


def test_non_finite_pose_is_refused(trace_file: Path, tmp_path: Path) -> None:
    def poison(arrays: dict, header: dict) -> None:
        poses = arrays["truth_pose"].copy()
        poses[3, 1] = np.nan
        arrays["truth_pose"] = poses

    expect_error(rewrite(trace_file, tmp_path / "n.npz", poison), "'truth_pose'", "frame 3")


def test_frame_count_mismatch_is_refused(trace_file: Path, tmp_path: Path) -> None:
    bad = rewrite(trace_file, tmp_path / "c.npz", lambda a, h: h.update(frame_count=6))
    expect_error(bad, "rows but header frame_count is 6")


def test_out_of_range_laser_is_refused(trace_file: Path, tmp_path: Path) -> None:
    bad = rewrite(
        trace_file, tmp_path / "r.npz", lambda a, h: a.update(laser_ranges=a["laser_ranges"] + 9)
    )
    expect_error(bad, "'laser_ranges'", "[0, 8.0]")


def test_unknown_task_and_format_are_refused(trace_file: Path, tmp_path: Path) -> None:
    expect_error(
        rewrite(trace_file, tmp_path / "t.npz", lambda a, h: h.update(task="dance")),
        "'task'",
        "dance",
    )
    expect_error(
        rewrite(trace_file, tmp_path / "f.npz", lambda a, h: h.update(format="x")), "'format'"
    )


def test_not_a_trace_at_all(tmp_path: Path) -> None:
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"this is not a zip archive")
    expect_error(junk, "not a trace file")
    expect_error(tmp_path / "absent.npz", "no such trace file")
    bare = tmp_path / "bare.npz"
    np.savez(bare, other=np.zeros(3))
    expect_error(bare, "'header'", "missing")


def test_write_refuses_inconsistent_trace(tmp_path: Path) -> None:
    with pytest.raises(TraceError, match=r"\.npz"):
        write_trace(make_trace(), tmp_path / "t.trace")


# --------------------------------------------------------------------------- atomic writes


def test_failed_write_leaves_old_trace_and_no_temporary(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    target = write_trace(make_trace(frames=3), tmp_path / "t.npz")
    before = target.read_bytes()

    real_write = np.lib.format.write_array
    calls = {"n": 0}

    def crash_midway(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 4:
            raise OSError("disk unplugged")
        return real_write(*args, **kwargs)

    monkeypatch.setattr(np.lib.format, "write_array", crash_midway)
    with pytest.raises(OSError, match="unplugged"):
        write_trace(make_trace(frames=7), target)
    assert calls["n"] == 4, "the crash happened after some columns were written"
    assert target.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.npz"]


def test_killed_writer_leaves_whole_trace_or_none(tmp_path: Path) -> None:
    """A writer process killed (os._exit, no clean-up) in the middle of writing leaves no file
    under the target name, and the reader's directory listing ignores the leftover."""
    script = textwrap.dedent(
        f"""
        import os, sys
        import numpy as np
        sys.path.insert(0, {str(Path(__file__).parent)!r})
        from test_trace_format import make_trace
        from tsrrlca.traces.format import write_trace
        real = np.lib.format.write_array
        count = [0]
        def die(*a, **k):
            count[0] += 1
            if count[0] == 5:
                os._exit(9)
            return real(*a, **k)
        np.lib.format.write_array = die
        write_trace(make_trace(frames=40), {str(tmp_path / "new.npz")!r})
        """
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert done.returncode == 9, done.stderr
    names = sorted(p.name for p in tmp_path.iterdir())
    assert "new.npz" not in names
    assert len(names) == 1 and names[0].endswith(".part"), names
    assert trace_files(tmp_path) == []
    assert read_traces(tmp_path) == []
    # A complete trace written afterwards under the same name is readable.
    write_trace(make_trace(), tmp_path / "new.npz")
    assert len(read_trace(tmp_path / "new.npz")) == 5
    os.remove(tmp_path / names[0])


def test_git_revision_of_a_checkout_and_of_a_linked_worktree(tmp_path: Path) -> None:
    """The revision is read from the files git writes: a loose ref, a packed ref, and a
    worktree whose ``.git`` file points into the main checkout's git directory."""
    from tsrrlca.traces.format import _git_revision

    main, linked = tmp_path / "main", tmp_path / "linked"
    (main / ".git" / "refs" / "heads").mkdir(parents=True)
    (main / ".git" / "HEAD").write_text("ref: refs/heads/main\n")
    (main / ".git" / "refs" / "heads" / "main").write_text("a" * 40 + "\n")
    (main / ".git" / "packed-refs").write_text("# pack-refs\n" + "b" * 40 + " refs/heads/side\n")
    assert _git_revision(main) == "a" * 40
    own = main / ".git" / "worktrees" / "linked"
    own.mkdir(parents=True)
    (own / "HEAD").write_text("ref: refs/heads/side\n")
    (own / "commondir").write_text("../..\n")
    linked.mkdir()
    (linked / ".git").write_text(f"gitdir: {own}\n")
    assert _git_revision(linked) == "b" * 40
    (own / "HEAD").write_text("c" * 40 + "\n")  # a detached HEAD
    assert _git_revision(linked) == "c" * 40
    assert _git_revision(tmp_path / "nowhere") is None
