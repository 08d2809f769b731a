"""A transfer's directory and its commit point, ``DIR/progress.json``: ``transfer --resume``.

``tsrrlca transfer -o DIR`` runs, in a fixed order, every task with each policy mode and then
the demonstrator, all in ``DIR/db``, a copy of the trace DB in which the teacher's answers
accumulate from one run to the next. ``DIR/progress.json``, written atomically, is the one
commit point. It holds

1. from the start, before anything else is written: the settings (the map, policy and source
   DB by their hashes, the seed, the tasks, the modes, the options), the command, and no DB;
2. once ``DIR/db`` is copied: the DB's register count and the next frame of the guidance
   trace (``guidance-TEACHER-TASK-MAP``, the only trace a transfer writes to);
3. after each run's ``DIR/runs/II-MODE.json`` is written: that run, and the DB's state again.

``--resume`` reads it and refuses other settings; copies the DB again if the copy was never
committed; otherwise takes out of ``DIR/db`` the guidance registers from the last committed
next frame on (the run cut short taught them, and it is run again from its start) and checks
that the DB holds the committed number of registers. The finished runs are read back and the
others run. Each run's sensor noise comes from its own seed and the DB it starts from is the
one the finished runs left, so a resumed transfer writes the same runs, DB registers and
summary as one never interrupted, wall-clock times aside. A finished transfer
(``DIR/summary.json``) resumed writes its summary and pictures again.

>>> out = TransferDir(Path("out"), settings, plan, "guidance-auto-navigate-map2")  # doctest: +SKIP
>>> out.open(command, resume=True)            # checks the settings          # doctest: +SKIP
>>> out.prepare_db(source_db, prolog)         # the DB back at the last commit  # doctest: +SKIP
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from tsrrlca.atomic import atomic_write_json
from tsrrlca.control.executor import GuidanceEvent, RunResult, load_run_json, save_run
from tsrrlca.control.metrics import RunMetrics, Smoothness
from tsrrlca.errors import TsrrlcaError
from tsrrlca.learning.episodes import Task
from tsrrlca.limits import shown
from tsrrlca.relational.prolog import PrologBridge
from tsrrlca.relational.rstate import RActionKey, RStateKey
from tsrrlca.relational.trace_db import JOURNAL_NAME, TraceDB, copy_db
from tsrrlca.traces.format import creation_info, file_sha256

PROGRESS_NAME = "progress.json"
PROGRESS_FORMAT = "tsrrlca-transfer-progress"
PROGRESS_VERSION = 1
SUMMARY_NAME = "summary.json"


def journal_sha256(db_dir: Path) -> str | None:
    """The SHA-256 of a DB's journal (None for a DB that has none yet)."""
    journal = db_dir / JOURNAL_NAME
    return file_sha256(journal) if journal.is_file() else None


def run_file_name(task: int, mode: str) -> str:
    """``runs/II-MODE.json``'s name."""
    return f"{task:02d}-{mode}.json"


class TransferDir:
    """The directory ``path`` of one transfer (see the module docstring).

    Args:
        path: ``-o DIR``.
        settings: what the runs depend on (JSON values); a resume must give the same.
        plan: every run in order, ``(task index, mode)``.
        trace: the guidance trace the runs teach into.
    """

    def __init__(
        self, path: Path, settings: dict[str, Any], plan: Sequence[tuple[int, str]], trace: str
    ) -> None:
        self.path = Path(path)
        self.settings = json.loads(json.dumps(settings))  # as it reads back from the file
        self.plan = list(plan)
        self.trace = trace
        self.progress = self.path / PROGRESS_NAME
        self.db = self.path / "db"
        self.runs = self.path / "runs"
        self.summary = self.path / SUMMARY_NAME
        self.data: dict[str, Any] = {}
        #: Guidance registers taken out of the DB by :meth:`prepare_db` (a resume).
        self.removed = 0

    # ------------------------------------------------------------------ opening
    def open(self, command: list[str], *, resume: bool) -> None:
        """Start the transfer, or (``resume``) read and check its progress.

        Raises:
            TsrrlcaError: a new transfer into a directory that holds one (or a DB), or a
                resume of none, of a damaged progress file or with other settings.
        """
        if resume:
            self.data = self._read()
            self._check_settings(self.data["settings"])
            self.data["resumed"].append(creation_info(command))
        else:
            self._refuse_existing()
            self.data = {
                "format": PROGRESS_FORMAT,
                "version": PROGRESS_VERSION,
                "settings": self.settings,
                "command": list(command),
                "created": creation_info(command),
                "resumed": [],
                "guidance_trace": self.trace,
                "db": None,
                "done": [],
            }
        self.runs.mkdir(parents=True, exist_ok=True)
        for leftover in [*self.path.glob(".*.part"), *self.runs.glob(".*.part")]:
            leftover.unlink(missing_ok=True)  # an atomic write cut short
        self._write()

    def _refuse_existing(self) -> None:
        if self.progress.exists():
            if self.summary.exists():
                raise TsrrlcaError(
                    f"-o {self.path}: holds a transfer already; choose a new directory"
                )
            done = self._read()["done"]
            raise TsrrlcaError(
                f"-o {self.path}: holds an interrupted transfer ({len(done)} of "
                f"{len(self.plan)} runs finished); add --resume to go on with it, or choose a "
                "new directory"
            )
        if self.summary.exists() or self.db.exists():
            raise TsrrlcaError(f"-o {self.path}: holds a transfer already; choose a new directory")

    @property
    def command(self) -> list[str]:
        """The command that started the transfer (what every run and the summary record)."""
        return list(self.data["command"])

    # ------------------------------------------------------------------ the DB
    def prepare_db(self, source: Path, prolog: PrologBridge) -> None:
        """Bring ``DIR/db`` to the last commit: copy ``source`` if no copy was committed,
        else take out the guidance registers taught after the last commit.

        Raises:
            TsrrlcaError: the source DB changed before its copy was committed, or the copy
                does not hold the committed number of registers once the taught ones are out.
        """
        if self.data["db"] is None:
            started = self.data["settings"].get("db_journal_sha256")
            if journal_sha256(source) != started:
                raise TsrrlcaError(
                    f"--db {source}: its journal changed since this transfer started (sha256 "
                    f"{str(started)[:12]}); resume with that DB, or choose a new directory"
                )
            if self.db.exists():
                shutil.rmtree(self.db)  # a copy cut short
            copy_db(source, self.db)
            with TraceDB(self.db, prolog) as db:
                self.data["db"] = self._db_state(db)
            self._write()
            return
        state = self.data["done"][-1] if self.data["done"] else self.data["db"]
        with TraceDB(self.db, prolog) as db:
            self.removed = db.remove_frames_of(self.trace, state["next_frame"])
            if len(db) != state["registers"]:
                raise TsrrlcaError(
                    f"{self.db}: holds {len(db)} registers once the {self.removed} taught after "
                    f"the last finished run are out, but {self.progress} committed "
                    f"{state['registers']}; something else wrote to it: start a new transfer"
                )

    def _db_state(self, db: TraceDB) -> dict[str, int]:
        return {"registers": len(db), "next_frame": db.next_frame(self.trace)}

    # ------------------------------------------------------------------ runs
    def finished(self) -> int:
        """How many runs of the plan are committed (the first ones)."""
        return len(self.data["done"])

    def load(self, task: int, mode: str) -> RunResult:
        """A committed run, read back.

        Raises:
            TsrrlcaError: its file is missing or not a complete run.
        """
        path = self.runs / run_file_name(task, mode)
        return run_from_json(load_run_json(path), path)

    def commit(self, task: int, result: RunResult, db: TraceDB) -> None:
        """Write a finished run, then commit it with the DB's state (``db`` still open)."""
        if (task, result.mode) != self.plan[self.finished()]:
            raise AssertionError(f"run {task} {result.mode} committed out of order")
        save_run(result, self.runs / run_file_name(task, result.mode))
        self.data["done"].append(
            {"task": task, "mode": result.mode, "file": f"runs/{run_file_name(task, result.mode)}",
             **self._db_state(db)}
        )  # fmt: skip
        self._write()

    # ------------------------------------------------------------------ the file
    def _write(self) -> None:
        atomic_write_json(self.progress, self.data)

    def _read(self) -> dict[str, Any]:
        path = self.progress
        if not path.is_file():
            raise TsrrlcaError(
                f"--resume: {self.path} holds no transfer to resume (no {PROGRESS_NAME})"
            )
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
            raise TsrrlcaError(f"{path}: cannot read the transfer's progress ({exc})") from None

        def bad(field: str, expected: str, value: Any) -> TsrrlcaError:
            return TsrrlcaError(f"{path}: field '{field}': expected {expected}, got {shown(value)}")

        if not isinstance(data, dict) or data.get("format") != PROGRESS_FORMAT:
            got = data.get("format") if isinstance(data, dict) else data
            raise bad("format", repr(PROGRESS_FORMAT), got)
        if data.get("version") != PROGRESS_VERSION:
            raise bad("version", str(PROGRESS_VERSION), data.get("version"))
        for name, kind, what in (
            ("settings", dict, "an object"),
            ("command", list, "a list"),
            ("resumed", list, "a list"),
            ("done", list, "a list"),
            ("guidance_trace", str, "a trace name"),
        ):
            if not isinstance(data.get(name), kind):
                raise bad(name, what, data.get(name))
        if data["guidance_trace"] != self.trace:
            raise bad("guidance_trace", repr(self.trace), data["guidance_trace"])
        states = [] if data.get("db") is None else [("db", data["db"])]
        if len(data["done"]) > len(self.plan):
            raise bad("done", f"at most {len(self.plan)} runs", f"{len(data['done'])} runs")
        for i, entry in enumerate(data["done"]):
            task, mode = self.plan[i]
            if not isinstance(entry, dict) or (entry.get("task"), entry.get("mode")) != (
                task,
                mode,
            ):
                raise bad(f"done[{i}]", f"task {task} with mode {mode}", entry)
            states.append((f"done[{i}]", entry))
        if data["done"] and data.get("db") is None:
            raise bad("db", "the DB's state once copied (runs are committed)", None)
        for where, state in states:
            for key in ("registers", "next_frame"):
                value = state.get(key) if isinstance(state, dict) else None
                if not isinstance(value, int) or isinstance(value, bool) or value < 0:
                    raise bad(f"{where}.{key}", "a count of 0 or more", value)
        return data

    def _check_settings(self, saved: dict[str, Any]) -> None:
        # The source DB matters only until its copy is committed (prepare_db checks it then).
        for name in sorted((set(saved) | set(self.settings)) - {"db_journal_sha256"}):
            if saved.get(name) != self.settings.get(name):
                changed = " (the file changed since)" if name.endswith("sha256") else ""
                raise TsrrlcaError(
                    f"--resume: {self.progress}: field 'settings.{name}': the transfer was "
                    f"started with {shown(saved.get(name))}, this command gives "
                    f"{shown(self.settings.get(name))}{changed}; resume with the options it "
                    "was started with, or choose a new directory"
                )


# ------------------------------------------------------------------------------ saved runs


def run_from_json(data: dict[str, Any], path: str | Path = "run") -> RunResult:
    """A :class:`RunResult` from its JSON (``RunResult.to_json()``, as :func:`save_run` wrote
    it): the same run, so that its summary, its picture and its JSON again are the same.

    Raises:
        TsrrlcaError: a field is missing or of the wrong kind (named, with ``path``).
    """
    try:
        summary, steps, metrics = data["summary"], data["steps"], data["metrics"]
        target = steps["target"]

        def array(name: str, dtype: Any, width: int | None = None) -> np.ndarray:
            values = np.asarray(steps[name], dtype=dtype)
            return values.reshape(-1, width) if width is not None else values

        return RunResult(
            map=str(data["map"]),
            task=Task.from_json(data["task"]),
            mode=str(data["mode"]),
            success=bool(summary["success"]),
            steps=int(summary["steps"]),
            step_limit=int(summary["step_limit"]),
            poses=array("pose", float, 3),
            times=array("time", float),
            discrete=[None if a is None else RActionKey(*a) for a in steps["discrete"]],
            commands=array("command", float, 2),
            executed=array("executed", float, 2),
            hits=array("hit", bool),
            clearance=array("clearance", float),
            penalty=array("penalty", float),
            sources=[str(s) for s in steps["source"]],
            known=array("known", bool),
            decision_seconds=array("decision_seconds", float),
            registers_used=array("registers_used", int),
            guidance=[_guidance_from_json(g) for g in data["guidance"]],
            metrics=RunMetrics(**{**metrics, "smoothness": Smoothness(**metrics["smoothness"])}),
            target=None if target is None else np.asarray(target, dtype=float).reshape(-1, 2),
            info=dict(data["info"]),
            shared=array("shared", int),
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise TsrrlcaError(
            f"{path}: not a complete run ({type(exc).__name__}: {shown(str(exc))})"
        ) from None


def _guidance_from_json(data: dict[str, Any]) -> GuidanceEvent:
    register = data["register"]
    return GuidanceEvent(
        step=int(data["step"]),
        key=RStateKey(**{name: _tuples(value) for name, value in data["rstate"].items()}),
        action=None if data["raction"] is None else RActionKey(*data["raction"]),
        trace=None if register is None else str(register[0]),
        frame=None if register is None else int(register[1]),
        seconds=float(data["seconds"]),
        reason=str(data["reason"]),
        continued=bool(data["continued"]),
    )


def _tuples(value: Any) -> Any:
    return tuple(_tuples(v) for v in value) if isinstance(value, list) else value
