"""The trace DB from Python: registers of r-state/r-action pairs, held and indexed in Prolog.

The DB itself is ``prolog/trace_db.pl`` (format, indexing, journal, locking and recovery are
described there and in ``docs/trace-db.md``); :class:`TraceDB` opens one directory and
exchanges typed values with it, one Prolog call per batch.

>>> with TraceDB("runs/db") as db:                        # doctest: +SKIP
...     db.record([(facts, "nav01", 0), (facts2, "nav01", 1)])
...     db.ractions(facts_rstate)                         # {RActionKey('nil', 'right'): 1}
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Iterable
from dataclasses import dataclass, replace
from pathlib import Path
from types import TracebackType
from typing import ClassVar

from tsrrlca.errors import DatabaseError
from tsrrlca.limits import clipped
from tsrrlca.relational.prolog import (
    PrologBridge,
    bridge,
    frame_to_prolog,
    key_from_prolog,
    key_to_prolog,
    raction_from_prolog,
    raction_to_prolog,
    rstate_from_prolog,
    rstate_to_prolog,
)
from tsrrlca.relational.rstate import FrameFacts, RAction, RActionKey, RState, RStateKey

JOURNAL_NAME = "trace_db.journal"
LOCK_NAME = "lock"
#: The element predicates the DB's r-state keys were made of (JSON list), written on creation.
KEY_NAME = "key_elements.json"
#: How many keys' registers :meth:`TraceDB.registers` keeps as Python values (the oldest
#: read is dropped first).
REGISTERS_KEPT = 4096


@dataclass(frozen=True, slots=True)
class Register:
    """One register of the DB: frame ``frame`` of trace ``trace`` and its r-state/r-action."""

    rstate: RState
    raction: RAction
    trace: str
    frame: int


def _register_from_prolog(shape: tuple, key_elements: tuple[str, ...]) -> Register:
    py_rstate, py_raction, trace, frame = shape
    return Register(
        rstate_from_prolog(py_rstate, key_elements),
        raction_from_prolog(py_raction),
        str(trace),
        int(frame),
    )


def _key(of: RState | RStateKey, key_elements: tuple[str, ...]) -> RStateKey:
    """The key of ``of`` on ``key_elements`` (an RStateKey is taken as it is)."""
    if not isinstance(of, RState):
        return of
    return of.key if of.key_elements == key_elements else replace(of, key_elements=key_elements).key


def copy_db(source: str | Path, target: str | Path) -> None:
    """Copy the trace DB in directory ``source`` to directory ``target`` (created if
    needed): every file but its lock, contents only (a copy of a read-only DB is writable).

    Raises:
        DatabaseError: ``source`` holds no trace DB journal.
    """
    source, target = Path(source), Path(target)
    if not (source / JOURNAL_NAME).is_file():
        raise DatabaseError(f"{source}: no trace DB there (no {JOURNAL_NAME})")
    target.mkdir(parents=True, exist_ok=True)
    for item in source.iterdir():
        if item.is_file() and item.name != LOCK_NAME and not item.name.endswith(".part"):
            shutil.copyfile(item, target / item.name)


def keyed_as_db(path: str | Path, prolog: PrologBridge | None = None) -> PrologBridge:
    """``prolog`` (default: the process's bridge) keyed as the DB in directory ``path`` was
    built: on the key its journal records, or the ``key_elements.json`` of a DB of an older
    version; ``prolog`` itself where ``path`` holds no DB yet. For a command that runs a
    learned policy on a DB made by another process (a reproduction's set-up keys otherwise
    than the predicates' default).

    Raises:
        DatabaseError: the recorded key is not a list of key-element specifications (named).
    """
    from tsrrlca.relational.rstate import check_key_elements

    prolog = prolog or bridge()
    answer = prolog.query_once(
        "trace_db:trace_db_stored_key(Dir, Kinds)", {"Dir": os.path.abspath(path)}
    )
    if not answer["truth"]:
        if (Path(path) / KEY_NAME).is_file():
            raise DatabaseError(f"{Path(path) / KEY_NAME}: expected a JSON list of key elements")
        return prolog
    try:
        kinds = check_key_elements([str(k) for k in answer["Kinds"]])
    except ValueError as exc:
        raise DatabaseError(f"{path}: the DB's recorded key is not usable ({exc})") from None
    return prolog.keyed(kinds)


class TraceDB:
    """The trace DB in directory ``path``, opened (and created if needed) on construction,
    its registers keyed on ``key_elements`` (default: the bridge's
    :attr:`~tsrrlca.relational.prolog.PrologBridge.key_elements`).

    A new DB records that key in its journal; a DB that records another is refused
    (:class:`DatabaseError` naming both), since none of its registers could be found by a key
    made otherwise. One DB can be open per process, and one process can have a DB open at a
    time (a second one gets a :class:`DatabaseError` naming the first). A journal whose last
    line was cut short by a crash is repaired on opening (``recovered_bytes`` says how much
    was cut); any other damage raises :class:`DatabaseError` naming the file and line.
    """

    def __init__(
        self,
        path: str | Path,
        prolog: PrologBridge | None = None,
        key_elements: tuple[str, ...] | None = None,
    ) -> None:
        self.path = Path(path)
        self._prolog = prolog or bridge()
        #: The r-state key the registers are looked up by (the r-states read back carry it).
        self.keyed_on: tuple[str, ...] = self._prolog.key_or_default(key_elements)
        if self.path.exists() and not self.path.is_dir():
            raise DatabaseError(f"{self.path}: a trace DB is a directory, this is a file")
        self._lock_directory()
        try:
            answer = self._open_in_prolog()
        except BaseException:
            self._unlock_directory()
            raise
        #: Bytes of a half-written last journal line cut off when opening (0 if none).
        self.recovered_bytes: int = int(answer["Cut"])
        #: The journal line that was complete but lacked its newline, given one on opening
        #: (0 if none).
        self.repaired_line: int = int(answer["Line"])
        self._open = True
        #: The registers of each key read back so far, until a change through this object
        #: (every change of the DB in this process is made through it).
        self._registers_of: dict[RStateKey, tuple[Register, ...]] = {}
        self._write_key_elements()

    #: Directory locks this process holds: real path -> file descriptor.
    _directory_locks: ClassVar[dict[str, int]] = {}

    def _lock_directory(self) -> None:
        """Hold an exclusive ``flock`` on the DB directory itself, besides Prolog's lock file:
        deleting ``lock`` (or a copy of it) does not let a second writer in. The lock goes
        with the process, as the lock file's does."""
        import fcntl

        try:
            self.path.mkdir(parents=True, exist_ok=True)
            real = os.path.realpath(self.path)
            if real in TraceDB._directory_locks:
                return
            fd = os.open(real, os.O_RDONLY | os.O_DIRECTORY)
        except OSError as exc:
            raise DatabaseError(f"{self.path}: cannot open the trace DB ({exc.strerror})") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            raise DatabaseError(
                f"trace DB {self.path} is in use by {self._lock_holder()}; close it there first"
            ) from None
        TraceDB._directory_locks[real] = fd

    def _lock_holder(self) -> str:
        lock = self.path / LOCK_NAME
        try:
            return f"process {clipped(lock.read_text().strip(), 20)} (lock file {lock})"
        except OSError:
            return f"another process (its lock file {lock} was deleted)"

    def _unlock_directory(self) -> None:
        fd = TraceDB._directory_locks.pop(os.path.realpath(self.path), None)
        if fd is not None:
            os.close(fd)  # releases the flock

    def _open_in_prolog(self) -> dict:
        return self._prolog.query_once(
            "trace_db:trace_db_open(Dir, Kinds, _Recovery),"
            "( _Recovery = cut(Cut) -> Line = 0"
            "; _Recovery = newline(Line) -> Cut = 0"
            "; Cut = 0, Line = 0 )",
            # absolute: Prolog keeps its own working directory, which os.chdir does not move
            {"Dir": os.path.abspath(self.path), "Kinds": list(self.keyed_on)},
        )

    def _write_key_elements(self) -> None:
        """A copy of the key the journal records, as JSON, for readers of the directory
        (the journal's is the one ``trace_db_open/3`` checks)."""
        path = self.path / KEY_NAME
        kinds = self.key_elements()
        if kinds is not None and not path.exists():
            partial = path.with_suffix(".part")
            partial.write_text(json.dumps(list(kinds)) + "\n")
            os.replace(partial, path)

    @property
    def journal(self) -> Path:
        return self.path / JOURNAL_NAME

    def close(self) -> None:
        """Close the DB: its registers leave memory and the lock is released."""
        if self._open:
            self._prolog.query_once("trace_db:trace_db_close")
            self._open = False
            self._registers_of.clear()
            self._unlock_directory()

    def __enter__(self) -> TraceDB:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def _check_open(self) -> None:
        if not self._open:
            raise DatabaseError(f"trace DB {self.path} is closed")

    def record(self, frames: Iterable[tuple[FrameFacts, str, int]]) -> list[Register]:
        """Compute the r-state and r-action of each ``(facts, trace, frame)`` in Prolog and
        add them as registers, in one call; returns the registers added.

        Raises:
            DatabaseError: a frame of a trace that is already in the DB.
        """
        self._check_open()
        items = [(frame_to_prolog(facts), str(trace), int(frame)) for facts, trace, frame in frames]
        self._registers_of.clear()
        return [
            _register_from_prolog(r, self.keyed_on) for r in self._prolog.call("py_record", items)
        ]

    def add(self, registers: Iterable[Register]) -> None:
        """Add registers whose r-states and r-actions were computed already."""
        self._check_open()
        registers = list(registers)
        shapes = [
            (rstate_to_prolog(r.rstate), raction_to_prolog(r.raction), str(r.trace), int(r.frame))
            for r in registers
        ]
        try:
            self._prolog.call("py_add", shapes)
        finally:
            for r in registers:
                self._registers_of.pop(_key(r.rstate, self.keyed_on), None)

    def registers(self, of: RState | RStateKey) -> list[Register]:
        """All registers of the same r-state as ``of`` (an r-state, keyed on :attr:`keyed_on`
        whatever its own key, or a key), in the order they were added."""
        self._check_open()
        key = _key(of, self.keyed_on)
        registers = self._registers_of.get(key)
        if registers is None:
            shapes = self._prolog.call("py_registers", key_to_prolog(key))
            registers = tuple(_register_from_prolog(r, self.keyed_on) for r in shapes)
            if len(self._registers_of) >= REGISTERS_KEPT:
                self._registers_of.pop(next(iter(self._registers_of)))
            self._registers_of[key] = registers
        return list(registers)

    def ractions(self, of: RState | RStateKey) -> dict[RActionKey, int]:
        """The r-actions demonstrated in the r-state of ``of``, with how many registers each."""
        self._check_open()
        counts = self._prolog.call("py_ractions", key_to_prolog(_key(of, self.keyed_on)))
        return {RActionKey(str(go), str(turn)): int(n) for go, turn, n in counts}

    def rstate_keys(self) -> list[RStateKey]:
        """The keys of all r-states in the DB, in the order of their first register."""
        self._check_open()
        return [key_from_prolog(k) for k in self._prolog.call("py_rstate_keys")]

    def remove_trace(self, trace: str) -> None:
        """Remove every register of one trace (e.g. to record it again)."""
        self._check_open()
        self._registers_of.clear()
        self._prolog.query_once("trace_db:trace_db_remove_trace(Trace)", {"Trace": str(trace)})

    def remove_frames_from(self, prefix: str, first: int) -> int:
        """Remove the registers of every trace whose name starts with ``prefix`` from frame
        ``first`` on (a resumed run going back to its checkpoint); how many were removed."""
        return self._remove_frames("prefix", prefix, first)

    def next_frame(self, trace: str) -> int:
        """One past the highest frame number trace ``trace`` holds (0 for no register)."""
        self._check_open()
        return int(self._prolog.call("trace_db_next_frame", str(trace), module="trace_db"))

    def trace_sizes(self) -> dict[str, int]:
        """How many registers each trace has, for every trace with registers."""
        self._check_open()
        sizes = self._prolog.call("trace_db_trace_sizes", module="trace_db")
        return {str(trace): int(n) for trace, n in sizes}

    def remove_frames_of(self, trace: str, first: int) -> int:
        """Remove the registers of trace ``trace`` (that name exactly) from frame ``first``
        on (a resumed transfer going back to its last finished run); how many were removed."""
        return self._remove_frames("name", trace, first)

    def _remove_frames(self, match: str, name: str, first: int) -> int:
        self._check_open()
        self._registers_of.clear()
        answer = self._prolog.query_once(
            "trace_db:trace_db_remove_frames(Match, Name, First, N)",
            {"Match": match, "Name": str(name), "First": int(first)},
        )
        return int(answer["N"])

    def key_elements(self) -> tuple[str, ...] | None:
        """The r-state key the DB's registers were made with (its journal records it), or
        None for a DB of an older version that recorded none."""
        self._check_open()
        kinds = self._prolog.call("trace_db_key_elements", module="trace_db")
        return None if kinds == "none" else tuple(str(k) for k in kinds)

    def snapshot(self) -> None:
        """Write the DB's index beside its journal now (``trace_db.snapshot``), so that the
        next opening reads only what is added after it (done by itself on closing a DB of
        ``trace_db_snapshot_registers`` registers or more)."""
        self._check_open()
        self._prolog.query_once("trace_db:trace_db_snapshot")

    def __len__(self) -> int:
        self._check_open()
        return int(self._prolog.query_once("trace_db:trace_db_size(N)")["N"])
