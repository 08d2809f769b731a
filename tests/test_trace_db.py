"""The trace DB: registers in and out, persistence across crashes, damaged journals, locking."""

from __future__ import annotations

import inspect
import json
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from db_holder import held_db

from tsrrlca.errors import DatabaseError
from tsrrlca.relational.prolog import bridge
from tsrrlca.relational.rstate import KEY_ELEMENTS, FrameFacts, RActionKey
from tsrrlca.relational.trace_db import Register, TraceDB
from tsrrlca.sim.geometry import Pose
from tsrrlca.vocabulary import Landmark, Place


def frame(n: int) -> FrameFacts:
    """Frame ``n``: one wall 1 + n/100 m ahead; all such frames are the same r-state."""
    wall = Landmark(1.0 + 0.01 * n, 10.0, 2.0, "w")
    return FrameFacts((wall,), Place.ROOM, Pose(0.0, 0.0, 0.0), (5.0, 0.0), 0.5, -2.0 * (n % 3))


# What a child process runs before its own code: the imports and frame() above.
CHILD_PRELUDE = (
    "from tsrrlca.relational.rstate import FrameFacts\n"
    "from tsrrlca.sim.geometry import Pose\n"
    "from tsrrlca.vocabulary import Landmark, Place\n" + inspect.getsource(frame)
)


@pytest.fixture
def db_dir(tmp_path: Path) -> Path:
    return tmp_path / "db"


@pytest.fixture(autouse=True)
def no_db_left_open():
    """Whatever a test does, it leaves no trace DB open in this process."""
    yield
    bridge().query_once("trace_db:trace_db_close")


def child(code: str, *args: str) -> subprocess.Popen:
    """A Python process running ``code`` after :data:`CHILD_PRELUDE`, reporting on stdout."""
    program = CHILD_PRELUDE + textwrap.dedent(code)
    return subprocess.Popen(
        [sys.executable, "-c", program, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def test_record_and_look_up(db_dir: Path) -> None:
    with TraceDB(db_dir) as db:
        added = db.record([(frame(0), "nav01", 0), (frame(1), "nav01", 1), (frame(3), "nav02", 0)])
        assert len(db) == 3
        assert [r.frame for r in added] == [0, 1, 0]
        same = db.registers(added[0].rstate)
        assert same == added  # 1.00 m, 1.01 m and 1.03 m are all the same r-state
        assert db.ractions(added[0].rstate.key) == {
            RActionKey("front", "nil"): 3,
        }
        assert db.rstate_keys() == [added[0].rstate.key]
        assert db.recovered_bytes == 0


def test_registers_keep_the_numbers(db_dir: Path) -> None:
    with TraceDB(db_dir) as db:
        (register,) = db.record([(frame(7), "nav01", 7)])
    assert register.rstate.walls[0].distance_m == 1.07
    assert register.raction.turn_deg == -2.0
    assert register.trace == "nav01"


def test_add_computed_registers(db_dir: Path) -> None:
    rstate, raction = bridge().rstate_raction(frame(0))
    with TraceDB(db_dir) as db:
        db.add([Register(rstate, raction, "guided", 3)])
        assert db.registers(rstate) == [Register(rstate, raction, "guided", 3)]


def test_duplicate_frame_is_refused_and_nothing_added(db_dir: Path) -> None:
    with TraceDB(db_dir) as db:
        db.record([(frame(0), "nav01", 0)])
        with pytest.raises(DatabaseError, match="frame 0 of trace nav01"):
            db.record([(frame(1), "nav01", 1), (frame(2), "nav01", 0)])
        assert len(db) == 1


def test_remove_trace(db_dir: Path) -> None:
    with TraceDB(db_dir) as db:
        db.record([(frame(0), "a", 0), (frame(1), "b", 0)])
        db.remove_trace("a")
        assert [r.trace for r in db.registers(frame_rstate(0))] == ["b"]


def frame_rstate(n: int):
    return bridge().rstate(frame(n))


def test_registers_read_back_follow_every_change(db_dir: Path) -> None:
    """The registers of a key are kept as Python values once read; each add, record and
    removal shows in the next read, and a list handed out is the caller's own."""
    rstate, raction = bridge().rstate_raction(frame(0))
    with TraceDB(db_dir) as db:
        db.record([(frame(0), "a", 0), (frame(1), "b", 0)])
        first = db.registers(rstate)
        assert [(r.trace, r.frame) for r in first] == [("a", 0), ("b", 0)]
        first.clear()
        assert len(db.registers(rstate)) == 2
        db.add([Register(rstate, raction, "guided", 0)])
        assert [r.trace for r in db.registers(rstate)] == ["a", "b", "guided"]
        db.record([(frame(2), "c", 0)])
        assert [r.trace for r in db.registers(rstate)] == ["a", "b", "guided", "c"]
        db.remove_trace("b")
        assert [r.trace for r in db.registers(rstate.key)] == ["a", "guided", "c"]
        db.record([(frame(3), "c", 1), (frame(4), "c", 2)])
        assert db.remove_frames_of("c", 1) == 2
        assert [(r.trace, r.frame) for r in db.registers(rstate)] == [
            ("a", 0),
            ("guided", 0),
            ("c", 0),
        ]
        assert db.remove_frames_from("gui", 0) == 1
        assert [r.trace for r in db.registers(rstate)] == ["a", "c"]
    with TraceDB(db_dir) as db:
        assert [r.trace for r in db.registers(rstate)] == ["a", "c"]


def test_reopen(db_dir: Path) -> None:
    with TraceDB(db_dir) as db:
        added = db.record([(frame(n), "nav01", n) for n in range(5)])
    with TraceDB(db_dir) as db:
        assert db.registers(added[0].rstate) == added


def test_closed_db_refuses_work(db_dir: Path) -> None:
    db = TraceDB(db_dir)
    db.close()
    with pytest.raises(DatabaseError, match="closed"):
        len(db)


def test_one_open_db_per_process(tmp_path: Path) -> None:
    with TraceDB(tmp_path / "one"), pytest.raises(DatabaseError, match="already open"):
        TraceDB(tmp_path / "two")


def test_a_file_is_not_a_db(tmp_path: Path) -> None:
    (tmp_path / "file").write_text("x")
    with pytest.raises(DatabaseError, match="directory"):
        TraceDB(tmp_path / "file")


def test_registers_survive_sigkill(db_dir: Path) -> None:
    writer = child(
        """
        import sys, time
        from tsrrlca.relational.trace_db import TraceDB
        db = TraceDB(sys.argv[1])
        for n in range(40):
            db.record([(frame(n), "killed", n)])
        print("written", flush=True)
        time.sleep(120)
        """,
        str(db_dir),
    )
    try:
        assert writer.stdout.readline().strip() == "written", writer.stderr.read()
    finally:
        writer.send_signal(signal.SIGKILL)
        writer.wait(timeout=30)
    assert writer.returncode == -signal.SIGKILL
    with TraceDB(db_dir) as db:
        assert len(db) == 40
        assert db.recovered_bytes == 0
        assert sorted(r.frame for r in db.registers(frame_rstate(0))) == list(range(40))


def test_half_written_last_line_is_cut(db_dir: Path, capfd: pytest.CaptureFixture) -> None:
    with TraceDB(db_dir) as db:
        db.record([(frame(0), "nav01", 0), (frame(1), "nav01", 1)])
    with (db_dir / "trace_db.journal").open("a") as journal:
        journal.write("assert(register(123,(place('in-ro")
    with TraceDB(db_dir) as db:
        assert db.recovered_bytes == len("assert(register(123,(place('in-ro")
        assert len(db) == 2
        db.record([(frame(2), "nav01", 2)])
    assert "half-written line" in capfd.readouterr().err
    with TraceDB(db_dir) as db:
        assert len(db) == 3


def test_corrupt_journal_names_file_and_line(db_dir: Path) -> None:
    with TraceDB(db_dir) as db:
        db.record([(frame(0), "nav01", 0), (frame(1), "nav01", 1)])
    journal = db_dir / "trace_db.journal"
    lines = journal.read_text().splitlines(keepends=True)
    assert lines[1].startswith("key_elements(")  # line 1 is created/1, line 2 the key
    lines[2] = lines[2].replace("register(", "register(x y ", 1)
    journal.write_text("".join(lines))
    with pytest.raises(DatabaseError) as error:
        TraceDB(db_dir)
    message = str(error.value)
    assert f"{journal.resolve()}, line 3" in message
    assert "syntax error" in message
    assert "not loaded" in message


def test_tampered_register_is_rejected(db_dir: Path) -> None:
    with TraceDB(db_dir) as db:
        db.record([(frame(0), "nav01", 0)])
    journal = db_dir / "trace_db.journal"
    text = journal.read_text()
    tampered = text.replace("place('in-room')", "place('in-corridor')", 1)
    assert tampered != text
    journal.write_text(tampered)
    with pytest.raises(DatabaseError, match="line 3: the stored key is not the key"):
        TraceDB(db_dir)


def test_second_process_gets_a_clear_error(db_dir: Path) -> None:
    with (
        held_db(db_dir, registers=1) as holder,
        pytest.raises(DatabaseError, match=f"in use by process {holder.pid}"),
    ):
        TraceDB(db_dir)
    with TraceDB(db_dir) as db:  # the lock went with the process
        assert len(db) == 1


def test_two_writers_one_after_the_other(db_dir: Path) -> None:
    code = """
        import sys
        from tsrrlca.relational.trace_db import TraceDB
        with TraceDB(sys.argv[1]) as db:
            db.record([(frame(n), sys.argv[2], n) for n in range(10)])
        print("done", flush=True)
        """
    for trace in ("first", "second"):
        writer = child(code, str(db_dir), trace)
        out, err = writer.communicate(timeout=60)
        assert writer.returncode == 0 and out.strip() == "done", err
    with TraceDB(db_dir) as db:
        assert len(db) == 20


def test_a_db_keeps_the_key_it_was_built_with(db_dir: Path) -> None:
    with TraceDB(db_dir) as db:
        db.record([(frame(0), "nav01", 0)])
    assert json.loads((db_dir / "key_elements.json").read_text()) == list(KEY_ELEMENTS)
    with pytest.raises(
        DatabaseError,
        match=r"made of \[doors,'walls@hit','obstacles@hit'\].*key on \[doors,walls\]",
    ):
        TraceDB(db_dir, bridge().keyed(("doors", "walls")))
    with TraceDB(db_dir) as db:  # the refused open released the DB
        assert len(db) == 1


def test_a_db_of_the_older_version_is_keyed_by_its_json_file(db_dir: Path) -> None:
    # Before the journal recorded its key, key_elements.json beside it did: a DB of that
    # version opens under its key and is refused under another.
    with TraceDB(db_dir) as db:
        db.record([(frame(0), "nav01", 0)])
    journal = db_dir / "trace_db.journal"
    lines = journal.read_text().splitlines(keepends=True)
    journal.write_text("".join(line for line in lines if not line.startswith("key_elements(")))
    for stale in db_dir.glob("trace_db.snapshot*"):
        stale.unlink()
    with TraceDB(db_dir) as db:
        assert len(db) == 1
    with pytest.raises(DatabaseError, match=r"key on \[doors,walls\]"):
        TraceDB(db_dir, key_elements=("doors", "walls"))


def test_a_command_can_key_itself_as_a_db_was_built(db_dir: Path) -> None:
    from tsrrlca.relational.trace_db import keyed_as_db

    prolog = bridge()
    near = ("doors@close", "walls@hit", "obstacles@hit")
    assert near != KEY_ELEMENTS
    with TraceDB(db_dir, key_elements=near) as db:
        db.record([(frame(0), "nav01", 0)])
    with pytest.raises(DatabaseError, match="made of"):
        TraceDB(db_dir, prolog)
    keyed = keyed_as_db(db_dir, prolog)
    assert keyed.key_elements == near
    assert prolog.key_elements == KEY_ELEMENTS  # the process's bridge keeps its own key
    with TraceDB(db_dir, keyed) as db:  # no longer refused
        assert len(db) == 1
        assert keyed.rstate(frame(0)).key_elements == near
    assert keyed_as_db(db_dir.parent / "nowhere", keyed) is keyed
    journal = db_dir / "trace_db.journal"
    journal.write_text(journal.read_text().replace("key_elements([", "key_elements([chairs,"))
    with pytest.raises(DatabaseError, match=r"recorded key is not usable"):
        keyed_as_db(db_dir, prolog)


def test_a_db_opened_with_its_own_key_whatever_the_bridge_keys_on(db_dir: Path) -> None:
    """The key is a value: a DB opened with a key records it, is refused under another and
    gives back r-states keyed on it, while the bridge keeps its own."""
    near = ("doors@close", "walls@hit", "obstacles@hit")
    prolog = bridge()
    with TraceDB(db_dir, prolog, key_elements=near) as db:
        assert db.keyed_on == near
        [added] = db.record([(frame(0), "nav01", 0)])
        assert added.rstate.key_elements == near
        assert db.key_elements() == near
        mine = prolog.rstate(frame(0))  # keyed on the bridge's default
        assert mine.key_elements == KEY_ELEMENTS
        # a look-up by an r-state keys it on the DB's key
        assert [r.frame for r in db.registers(mine)] == [0]
        assert db.registers(mine)[0].rstate.key_elements == near
    assert prolog.key_elements == KEY_ELEMENTS
    with pytest.raises(DatabaseError, match=r"made of \['doors@close'.*key on \[doors,"):
        TraceDB(db_dir, prolog)
    with TraceDB(db_dir, prolog, key_elements=near) as db:
        assert len(db) == 1
