"""Files a user can write run no code; opening a DB keeps every complete register; a deleted
lock file lets no second writer in (docs/reliability.md)."""

from __future__ import annotations

import ast
import pickle
from pathlib import Path

import numpy as np
import pytest
from db_holder import held_db

from tsrrlca import PROJECT_ROOT
from tsrrlca.errors import DatabaseError, TsrrlcaError
from tsrrlca.learning.flat_bc import FlatPolicy
from tsrrlca.relational.prolog import bridge
from tsrrlca.relational.rstate import FrameFacts
from tsrrlca.relational.trace_db import JOURNAL_NAME, LOCK_NAME, TraceDB
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.world import SimConfig
from tsrrlca.vocabulary import Landmark, Place

# ------------------------------------------------------------------------------ no code from data


class _Planted:
    """Unpickling this runs code: it writes a marker file."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (Path.write_text, (self.marker, "ran"))


def test_a_planted_pickle_as_the_flat_baseline_runs_no_code(tmp_path: Path) -> None:
    marker = tmp_path / "ran.txt"
    planted = tmp_path / "baseline" / "navigate.npz"
    planted.parent.mkdir()
    planted.write_bytes(pickle.dumps({"format": "tsrrlca-flat-bc/1", "policy": _Planted(marker)}))
    with pytest.raises(TsrrlcaError, match=r"navigate\.npz: not a flat"):
        FlatPolicy.load(planted)
    assert not marker.exists()


def test_the_flat_baseline_is_stored_as_data_and_checked(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    features, commands = rng.normal(size=(40, 25)), rng.normal(size=(40, 2)) * 0.1
    policy = FlatPolicy.fit_samples(features, commands, 5, SimConfig())
    path = policy.save(tmp_path / "flat.npz")
    with np.load(path, allow_pickle=False) as data:  # plain arrays: loads without pickle
        assert sorted(data.files) == ["commands", "features", "header"]
    again = FlatPolicy.load(path)
    laser, sonar = np.full(181, 3.0), np.full(4, 2.0)
    assert again.command(laser, sonar, 2.0, 0.3) == policy.command(laser, sonar, 2.0, 0.3)
    bad = tmp_path / "bad.npz"
    np.savez(bad, header=np.frombuffer(b'{"format": "tsrrlca-flat-bc/2"}', np.uint8),
             features=features, commands=commands[:-1])  # fmt: skip
    with pytest.raises(TsrrlcaError, match=r"bad\.npz: field 'commands': expected shape"):
        FlatPolicy.load(bad)


#: Calls that run code from a file's content (pickle and its kin).
_UNSAFE = {
    ("pickle", "load"),
    ("pickle", "loads"),
    ("pickle", "Unpickler"),
    ("joblib", "load"),
    ("dill", "load"),
    ("cloudpickle", "load"),
    ("marshal", "load"),
    ("marshal", "loads"),
    ("shelve", "open"),
    ("torch", "load"),
}


def test_no_module_unpickles_or_loads_numpy_pickles() -> None:
    offences = []
    for path in sorted((PROJECT_ROOT / "tsrrlca").rglob("*.py")) + sorted(
        (PROJECT_ROOT / "benchmarks").rglob("*.py")
    ):
        tree = ast.parse(path.read_text(), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module in ("pickle", "dill", "joblib"):
                offences.append(f"{path}:{node.lineno}: from {node.module} import")
            if not isinstance(node, ast.Call):
                continue
            func = node.func
            named = isinstance(func, ast.Attribute) and isinstance(func.value, ast.Name)
            if named and (func.value.id, func.attr) in _UNSAFE:
                offences.append(f"{path}:{node.lineno}: {func.value.id}.{func.attr}")
            for keyword in node.keywords:
                if keyword.arg == "allow_pickle" and not (
                    isinstance(keyword.value, ast.Constant) and keyword.value.value is False
                ):
                    offences.append(f"{path}:{node.lineno}: allow_pickle not False")
            if (
                isinstance(func, ast.Attribute)
                and func.attr == "load"
                and _is_name(func.value, "yaml")
            ):
                loader = {k.arg: k.value for k in node.keywords}.get("Loader")
                name = getattr(loader, "id", getattr(loader, "attr", ""))
                if "Safe" not in name and "Strict" not in name:
                    offences.append(f"{path}:{node.lineno}: yaml.load without a safe loader")
    assert not offences, offences


def _is_name(node: ast.AST, name: str) -> bool:
    return isinstance(node, ast.Name) and node.id == name


# ------------------------------------------------------------------------------ the journal


def frame(n: int) -> FrameFacts:
    wall = Landmark(1.0 + 0.01 * n, 10.0, 2.0, "w")
    return FrameFacts((wall,), Place.ROOM, Pose(0.0, 0.0, 0.0), (5.0, 0.0), 0.5, 0.0)


@pytest.fixture(autouse=True)
def no_db_left_open():
    yield
    bridge().query_once("trace_db:trace_db_close")


def test_a_complete_last_register_without_its_newline_is_kept(tmp_path: Path, capfd) -> None:
    with TraceDB(tmp_path / "db") as db:
        db.record([(frame(n), "taught", n) for n in range(3)])
    journal = tmp_path / "db" / JOURNAL_NAME
    text = journal.read_bytes()
    lines = text.count(b"\n")
    journal.write_bytes(text[:-1])  # the last register whole, its newline lost
    with TraceDB(tmp_path / "db") as db:
        assert len(db) == 3
        assert db.recovered_bytes == 0
        assert db.repaired_line == lines
    assert journal.read_bytes() == text
    err = capfd.readouterr().err
    assert f"(line {lines}) is a complete entry" in err and "added the newline" in err


def test_a_torn_last_line_is_cut_and_the_warning_says_what(tmp_path: Path, capfd) -> None:
    with TraceDB(tmp_path / "db") as db:
        db.record([(frame(n), "taught", n) for n in range(3)])
    journal = tmp_path / "db" / JOURNAL_NAME
    text = journal.read_bytes()
    last = text[:-1].rfind(b"\n") + 1
    journal.write_bytes(text[:-3])  # the closing ")." of the last register lost too
    with TraceDB(tmp_path / "db") as db:
        assert len(db) == 2
        assert db.recovered_bytes == len(text) - 3 - last
        assert db.repaired_line == 0
    assert journal.read_bytes() == text[:last]
    assert "not a complete entry" in capfd.readouterr().err


# ------------------------------------------------------------------------------ the lock


def test_deleting_the_lock_file_lets_no_second_writer_in(tmp_path: Path) -> None:
    db_dir = tmp_path / "db"
    with held_db(db_dir):
        (db_dir / LOCK_NAME).unlink()
        with pytest.raises(DatabaseError, match=r"in use by another process .*was deleted"):
            TraceDB(db_dir)
    with TraceDB(db_dir) as db:  # the lock went with the process
        assert len(db) == 0
