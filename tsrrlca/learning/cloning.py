"""Behavioural cloning (Algorithm 1 of the paper): every frame of every trace becomes a register.

For each frame ``j`` of each trace ``i`` the stored laser and sonar readings are turned into
natural landmarks and the robot's place, the Prolog predicates give the r-state (with the goal
as the robot perceived it: the frame's stored distance and bearing) and, from the frame's
odometry, the r-action; the pair is added to the trace DB together with the trace id and the
frame number. All of that is :func:`tsrrlca.pipeline.observe`, one Prolog call per frame; the
registers of a trace are written in one batch (:meth:`TraceDB.add`). The frames' ground truth
(``frame.truth``) is never read.

>>> summary = clone_traces("runs/traces/nav", "runs/nav.db")     # doctest: +SKIP
>>> summary.frames, summary.rstates, summary.pairs, f"{summary.reduction:.0%}"
(918, 246, 363, '82%')

Trace ids
    ``NAME@DIGEST``: the file name without ``.npz`` and the first 12 hex digits of the SHA-256
    of the frames (:func:`frames_digest`: the columns cloning reads, with their shapes and
    types). The same demonstration saved twice, or copied under another name, has the same
    digest and is cloned once.

The clone record, ``DB/cloned.jsonl``
    Beside the DB's journal, one JSON object per line: ``begin`` (with where the trace came
    from: file, digest, task, map and its hash, seed, draw) before a trace's registers are
    written, ``done`` after, ``removed`` when an interrupted clone's registers were taken out.
    Each line is flushed and synced before the next step. A trace counts as in the DB when
    the DB holds one register for each of its frames and no clone of it was interrupted.

Crash safety
    A trace whose ``begin`` has no ``done`` was cut short: the next :func:`clone_traces` on
    that DB removes its registers and (if it is among the traces given) clones it again, so
    re-running the same command finishes the job. Between the crash and that re-run the DB can
    hold at most the registers of the one trace that was being written.

Existing DBs
    Cloning a set into a DB that holds only traces of the same set (a re-run, or a run that
    was interrupted) adds what is missing and skips the rest. A DB that also holds other
    traces is refused unless ``append=True`` (``tsrrlca clone --append``), so that, say,
    following traces are not mixed into a navigation DB by accident.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import os
import time
from collections import Counter
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from tsrrlca.errors import DatabaseError, TraceError, TsrrlcaError
from tsrrlca.limits import PERCEPTION_LASER_RANGE, clipped, shown
from tsrrlca.perception import PlaceClassifier
from tsrrlca.pipeline import observe
from tsrrlca.relational.prolog import PrologBridge
from tsrrlca.relational.prolog import bridge as default_bridge
from tsrrlca.relational.trace_db import Register, TraceDB
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.mapfile import load_map, resolve_map_path
from tsrrlca.sim.sensors import Scan
from tsrrlca.traces.demonstrator import Demonstrator
from tsrrlca.traces.format import FRAME_ARRAYS, TRACE_SUFFIX, Trace, read_trace, trace_files
from tsrrlca.traces.route import GoalRelation, GoalView

#: The r-actions the paper counts per r-state for its RRL baseline (Section 6): a state-action
#: space of r-states x 8.
ACTIONS_PER_RSTATE = 8
#: File name of the clone record inside the DB directory.
RECORD_NAME = "cloned.jsonl"
#: Hex digits of the frames' SHA-256 kept in a trace id.
DIGEST_DIGITS = 12

#: What :func:`clone_traces` takes: a directory or trace file, a trace, or several of them.
TraceSource = str | os.PathLike[str] | Trace | Iterable[Trace | str | os.PathLike[str]]
#: ``progress(frames_done, frames_total, trace_id)``, called after every frame cloned.
Progress = Callable[[int, int, str], None]

# The columns of a trace that cloning reads, in the order they are hashed: every per-frame
# array of the file (the ground truth is not read).
_CLONED_COLUMNS = FRAME_ARRAYS


# --------------------------------------------------------------------------- trace ids


def frames_digest(trace: Trace) -> str:
    """Hex SHA-256 of what cloning reads from ``trace``: its task, laser and sonar set-up and
    the columns time, laser and sonar ranges, odometry and goal, each with shape and dtype."""
    digest = hashlib.sha256()
    setup = {"task": trace.task, "sensors": trace.header.sensors.to_json()}
    digest.update(json.dumps(setup, sort_keys=True).encode("utf-8"))
    for name in _CLONED_COLUMNS:
        column = np.ascontiguousarray(getattr(trace, name))
        digest.update(f"{name}{column.shape}{column.dtype.str}".encode())
        digest.update(column.tobytes())
    return digest.hexdigest()


def trace_id(trace: Trace, digest: str | None = None) -> str:
    """``NAME@DIGEST``: the trace file's name without its suffix (the task if the trace has no
    file) and the first :data:`DIGEST_DIGITS` hex digits of :func:`frames_digest`."""
    name = trace.source.stem if trace.source is not None else trace.task
    return f"{name}@{(digest or frames_digest(trace))[:DIGEST_DIGITS]}"


def id_digest(trace: str) -> str:
    """The digest part of a trace id (empty for a trace not named ``NAME@DIGEST``)."""
    _name, at, digest = trace.rpartition("@")
    return digest if at else ""


# --------------------------------------------------------------------------- one trace


def frame_scan(trace: Trace, j: int) -> Scan:
    """The laser and sonar readings of frame ``j`` of ``trace`` as a :class:`Scan` (robot
    frame; angles and ranges from the trace header's sensor set-up). A laser reaching further
    than :data:`~tsrrlca.limits.PERCEPTION_LASER_RANGE` (8 m, the paper's) is read as that one:
    its longer readings become no echo."""
    sensors = trace.header.sensors
    ranges, top = trace.laser_ranges[j], sensors.laser.max_range
    if top > PERCEPTION_LASER_RANGE:  # a longer-reaching laser, read as the paper's 8 m one
        ranges, top = np.minimum(ranges, PERCEPTION_LASER_RANGE), PERCEPTION_LASER_RANGE
    return Scan(
        laser_angles=trace.laser_angles,
        laser_ranges=ranges,
        laser_max_range=top,
        sonar_angles=trace.sonar_angles,
        sonar_ranges=trace.sonar_ranges[j],
        sonar_max_range=sensors.sonar.max_range,
    )


def trace_goal(
    trace: Trace, relation: GoalRelation, views: dict[str, GoalView] | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The goal the robot relates to in every frame of ``trace``: distance (m) and bearing
    (rad, robot frame), each ``(N,)``.

    Under ``far``, and for following under ``route``, the trace's own goal columns. Under
    ``route`` and ``trail`` a navigation trace's frames relate to the sub-goal on the route from
    the robot's localised pose to the trace's goal, on the map the trace was recorded on
    (``views`` caches one :class:`GoalView` per map file); under ``trail`` a following trace's
    frames relate to the latest of the target's true positions so far in sight. A drive
    imported from a real log (:mod:`tsrrlca.traces.real_logs`) has no map: its goal columns
    already hold a point ahead on its own path, and every relation reads them.

    Raises:
        TraceError: the trace's map cannot be found or loaded.
    """
    task = trace.header.task
    if relation is GoalRelation.FAR or (task != "navigate" and relation is GoalRelation.ROUTE):
        return trace.goal_distance, trace.goal_bearing
    if trace.header.demonstrator.get("kind") == "log":  # a real drive: its goal is its own
        return trace.goal_distance, trace.goal_bearing
    if task != "navigate" and trace.truth.target_poses is None:
        raise TraceError(
            f"{trace.source or trace.task}: the trail goal relation needs the target's true "
            "poses (column truth_target_pose), which this following trace lacks"
        )
    views = {} if views is None else views
    where = trace.header.map_file or trace.header.map_name
    view = views.get(where)
    if view is None:
        try:
            building = load_map(resolve_map_path(where))
        except (TsrrlcaError, OSError) as exc:
            raise TraceError(
                f"{trace.source or trace.task}: header field 'map': the route goal relation "
                f"needs the map the trace was recorded on: {exc}"
            ) from None
        view = views[where] = GoalView(GoalRelation.TRAIL, planner=Demonstrator(building).planner())
    poses, goals = trace.truth.poses, trace.truth.goals  # the robot's localisation
    targets = trace.truth.target_poses
    polar = [
        view.polar(
            Pose(*poses[j]),
            (float(goals[j, 0]), float(goals[j, 1])),
            task,
            None if targets is None else targets[: j + 1, :2],
        )
        for j in range(len(trace))
    ]
    out = np.array(polar, dtype=float).reshape(-1, 2)
    return out[:, 0], out[:, 1]


def clone_trace(
    trace: Trace,
    trace_name: str,
    bridge: PrologBridge | None = None,
    *,
    classifier: PlaceClassifier | None = None,
    on_frame: Callable[[int], None] | None = None,
    goal_relation: GoalRelation = GoalRelation.FAR,
    views: dict[str, GoalView] | None = None,
) -> list[Register]:
    """The register of every frame of ``trace``, in frame order (nothing is written).

    Each frame goes through :func:`tsrrlca.pipeline.observe` with its stored readings, goal
    distance (m) and bearing (rad) (:func:`trace_goal` under ``goal_relation``) and odometry
    (m/s, rad): one Prolog call per frame.

    Args:
        trace: the demonstration.
        trace_name: the trace id the registers carry.
        bridge: the Prolog bridge (default: the process's).
        classifier: the place classifier (default: perception's, trained on Map 1).
        on_frame: called with the frame number after each frame.
        goal_relation: the goal the r-states relate to (the far goal, or the route's sub-goal).
        views: cache of the maps' goal views, shared between traces.
    """
    prolog = bridge or default_bridge()
    distances, bearings = trace_goal(trace, goal_relation, views)
    registers = []
    for j in range(len(trace)):
        scan = frame_scan(trace, j)
        try:
            seen = observe(
                prolog,
                scan,
                float(distances[j]),
                float(bearings[j]),
                float(trace.odometry_speed[j]),
                float(trace.odometry_turn[j]),
                classifier=classifier,
            )
        except TsrrlcaError as exc:
            where = trace.source or trace_name
            raise TraceError(f"{where}: frame {j}: {clipped(str(exc), 300)}") from None
        registers.append(Register(seen.rstate, seen.raction, trace_name, j))
        if on_frame is not None:
            on_frame(j)
    return registers


# --------------------------------------------------------------------------- counting


@dataclass(frozen=True)
class PairCounts:
    """What a trace DB holds: registers (frames), distinct r-states and r-state/r-action pairs."""

    frames: int
    rstates: int
    pairs: int
    traces: int

    @property
    def possible_pairs(self) -> int:
        """``rstates * 8``: every r-action in every r-state, the RRL baseline's space."""
        return self.rstates * ACTIONS_PER_RSTATE

    @property
    def reduction(self) -> float:
        """``1 - pairs / (rstates * 8)`` (the paper's "around 75%"); 0.0 for an empty DB."""
        return reduction(self.pairs, self.rstates)


def reduction(pairs: int, rstates: int, actions: int = ACTIONS_PER_RSTATE) -> float:
    """The fraction of the state-action space behavioural cloning leaves out:
    ``1 - pairs / (rstates * actions)``; 0.0 when there are no r-states."""
    if rstates <= 0:
        return 0.0
    return 1.0 - pairs / (rstates * actions)


def count_pairs(db: TraceDB, bridge: PrologBridge | None = None) -> PairCounts:
    """Registers, distinct r-states, distinct r-state/r-action pairs and traces in ``db``."""
    keys = db.rstate_keys()
    pairs = sum(len(db.ractions(key)) for key in keys)
    return PairCounts(len(db), len(keys), pairs, len(registers_per_trace(bridge)))


def registers_per_trace(bridge: PrologBridge | None = None) -> Counter[str]:
    """How many registers each trace has in the open trace DB."""
    prolog = bridge or default_bridge()
    sizes = prolog.call("trace_db_trace_sizes", module="trace_db")  # one query, one pair a trace
    return Counter({str(trace): int(n) for trace, n in sizes})


# --------------------------------------------------------------------------- the clone record


@dataclass
class CloneRecord:
    """The clone record of a DB directory (``DB/cloned.jsonl``, see the module docstring).

    ``state`` maps each trace id to the last event recorded for it: ``begin``, ``done`` or
    ``removed``. A last line cut short by a crash is removed when the record is read.
    """

    path: Path
    state: dict[str, str] = field(default_factory=dict)
    cut_bytes: int = 0
    #: The goal relation each trace was cloned with (``far`` for records that predate it).
    relations: dict[str, str] = field(default_factory=dict)
    #: Where each trace came from: file, map name and hash, sensor set-up (``begin`` entries).
    origins: dict[str, dict[str, Any]] = field(default_factory=dict)

    @classmethod
    def read(cls, db_dir: Path) -> CloneRecord:
        """The record in ``db_dir`` (empty if there is none).

        Raises:
            DatabaseError: a line (other than a half-written last one) is not a record entry.
        """
        record = cls(Path(db_dir) / RECORD_NAME)
        if not record.path.exists():
            return record
        record.cut_bytes = _cut_partial_line(record.path)
        text = record.path.read_text(encoding="utf-8")
        for number, line in enumerate(text.splitlines(), start=1):
            try:
                entry = json.loads(line)
                event, trace = entry["event"], entry["trace"]
            except (json.JSONDecodeError, KeyError, TypeError):
                raise DatabaseError(
                    f"clone record {record.path}, line {number}: expected a JSON object with "
                    f"'event' and 'trace', got {line[:80]!r}"
                ) from None
            if event not in ("begin", "done", "removed"):
                raise DatabaseError(
                    f"clone record {record.path}, line {number}: field 'event': expected "
                    f"begin, done or removed, got {event!r}"
                )
            record.state[str(trace)] = event
            if event == "begin":
                record.relations[str(trace)] = str(entry.get("goal_relation", GoalRelation.FAR))
                record.origins[str(trace)] = {
                    k: entry.get(k) for k in ("file", "map", "map_sha256", "sensors")
                }
        return record

    def goal_relation(self) -> GoalRelation | None:
        """The goal relation of the traces the DB holds (None for an empty record).

        Raises:
            DatabaseError: traces were cloned with different goal relations.
        """
        held = {
            self.relations.get(t, GoalRelation.FAR.value)
            for t, e in self.state.items()
            if e == "done"
        }
        if len(held) > 1:
            raise DatabaseError(
                f"clone record {self.path}: traces cloned with different goal relations "
                f"({', '.join(sorted(held))}); clone them into separate DBs"
            )
        return GoalRelation(held.pop()) if held else None

    def write(self, event: str, trace: str, **details: Any) -> None:
        """Append one entry and sync it to disk before returning."""
        entry = {"event": event, "trace": trace, "utc": _utc_now(), **details}
        with open(self.path, "a", encoding="utf-8") as out:
            out.write(json.dumps(entry) + "\n")
            out.flush()
            os.fsync(out.fileno())
        self.state[trace] = event

    def interrupted(self) -> list[str]:
        """Traces whose clone began and did not finish."""
        return [trace for trace, event in self.state.items() if event == "begin"]


def _cut_partial_line(path: Path) -> int:
    """Cut a last line without its newline off ``path``; the number of bytes cut."""
    data = path.read_bytes()
    if not data or data.endswith(b"\n"):
        return 0
    keep = data.rfind(b"\n") + 1
    with open(path, "r+b") as out:
        out.truncate(keep)
        out.flush()
        os.fsync(out.fileno())
    return len(data) - keep


def _utc_now() -> str:
    return _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def _provenance(trace: Trace, digest: str) -> dict[str, Any]:
    header = trace.header
    return {
        "file": None if trace.source is None else str(trace.source.resolve()),
        "frames_sha256": digest,
        "frames": len(trace),
        "task": header.task,
        "map": header.map_name,
        "map_sha256": header.map_sha256,
        "sensors": header.sensors.to_json(),
        "seed": header.seed,
        "draw": header.demonstrator.get("draw"),
    }


# --------------------------------------------------------------------------- origins


def sensors_text(sensors: dict[str, Any] | None) -> str:
    """A sensor set-up (``SensorSetup.to_json()``) in a few words."""
    if not isinstance(sensors, dict):
        return "unknown"
    laser, sonar = sensors.get("laser") or {}, sensors.get("sonar") or {}
    return (
        f"{laser.get('beams')} laser beams to {laser.get('max_range')} m, "
        f"{len(sonar.get('angles_deg') or [])} sonars, control period "
        f"{sensors.get('control_period')} s"
    )


def check_origins(
    traces: list[Trace],
    ids: list[str],
    record: CloneRecord,
    in_db: Counter[str],
    *,
    mixed_sensors: bool = False,
) -> list[str]:
    """Refuse traces whose sensor set-up differs from one another's or from the DB's traces'
    (with ``mixed_sensors``, warn instead); return a warning for each trace recorded on another
    map (name or file hash) than the first trace of the DB or of this clone, and for each whose
    map file changed since recording.

    Raises:
        TraceError: two sensor set-ups (the r-states of a 90-beam laser with no sonars are
            not those of the 181-beam laser with four) and not ``mixed_sensors``.
    """
    known = [
        (f"trace DB trace {t}", o)
        for t, o in record.origins.items()
        if in_db.get(t) and record.state.get(t) == "done" and o.get("sensors") is not None
    ]
    given = [
        (
            str(t.source or name),
            {"map": t.header.map_name, "map_sha256": t.header.map_sha256, "file": t.header.map_file,
             "sensors": t.header.sensors.to_json()},
        )
        for t, name in zip(traces, ids, strict=True)
    ]  # fmt: skip
    everything = known + given
    if not everything:
        return []
    first_name, first = everything[0]
    warnings = []
    for name, origin in everything[1:]:
        if origin["sensors"] != first["sensors"]:
            if mixed_sensors:
                warnings.append(
                    f"{name}: sensors {sensors_text(origin['sensors'])}, {first_name}: "
                    f"{sensors_text(first['sensors'])}; mixed in one DB as asked (each trace's "
                    "set-up is in the clone record)"
                )
                continue
            raise TraceError(
                f"{name}: header field 'sensors': {sensors_text(origin['sensors'])}, but "
                f"{first_name} has {sensors_text(first['sensors'])}; a trace DB holds traces of "
                "one sensor set-up: clone these into another DB, or mix them with "
                "--mixed-sensors"
            )
    for name, origin in everything[1:]:
        if (origin.get("map"), origin.get("map_sha256")) != (
            first.get("map"),
            first.get("map_sha256"),
        ):
            warnings.append(
                f"{name}: recorded on map {shown(origin.get('map'))} (sha256 "
                f"{str(origin.get('map_sha256'))[:12] or 'none'}), {first_name} on map "
                f"{shown(first.get('map'))} (sha256 {str(first.get('map_sha256'))[:12] or 'none'})"
            )  # fmt: skip
    hashes: dict[str, str | None] = {}
    for trace in traces:
        header = trace.header
        if not header.map_sha256 or not header.map_file:
            continue
        if header.map_file not in hashes:
            hashes[header.map_file] = _map_file_hash(header.map_file)
        now = hashes[header.map_file]
        if now is not None and now != header.map_sha256:
            warnings.append(
                f"{trace.source or header.map_name}: header field 'map': the map file "
                f"{header.map_file} changed since the trace was recorded (sha256 "
                f"{header.map_sha256[:12]} then, {now[:12]} now)"
            )
    return warnings


def trace_maps(record: CloneRecord) -> list[dict[str, Any]]:
    """The maps the DB's cloned traces were recorded on, from its clone record: one
    ``{"map", "map_sha256", "traces"}`` per map name and file hash, most traces first (None
    for a record that predates either field)."""
    counts = Counter(
        (origin.get("map"), origin.get("map_sha256") or None)
        for trace, origin in record.origins.items()
        if record.state.get(trace) == "done"
    )
    return [
        {"map": name, "map_sha256": sha, "traces": n}
        for (name, sha), n in sorted(counts.items(), key=lambda item: (-item[1], str(item[0])))
    ]


def other_map_notes(maps: list[dict[str, Any]], name: str, sha256: str) -> list[str]:
    """A note for each entry of :func:`trace_maps` other than map ``name`` with file hash
    ``sha256``: learning there from demonstrations of another building (or of another version
    of its file) is legitimate, policies transfer, but a user should know it happens."""
    notes = []
    for entry in maps:
        traces = f"{entry['traces']} trace{'s' if entry['traces'] != 1 else ''}"
        if entry["map"] is None:
            continue  # a record from before maps were recorded: nothing to compare
        if entry["map"] != name:
            notes.append(
                f"--map {shown(name)}: the DB holds {traces} recorded on map "
                f"{shown(entry['map'])} (sha256 {str(entry['map_sha256'] or 'none')[:12]}); the "
                f"policy learns on {shown(name)} from demonstrations of another building"
            )
        elif entry["map_sha256"] is not None and entry["map_sha256"] != sha256:
            notes.append(
                f"--map {shown(name)}: the DB holds {traces} recorded on another version of "
                f"the map file (sha256 {entry['map_sha256'][:12]} then, {sha256[:12]} now)"
            )
    return notes


def _map_file_hash(spec: str) -> str | None:
    """SHA-256 of the map file a trace names (None when it is not there any more)."""
    from tsrrlca.traces.format import file_sha256

    try:
        path = Path(spec)
        return file_sha256(path) if path.is_file() else None
    except (OSError, ValueError):
        return None


# --------------------------------------------------------------------------- the clone


@dataclass(frozen=True)
class CloneSummary(PairCounts):
    """What :func:`clone_traces` did, and what the DB holds afterwards.

    The counts of :class:`PairCounts` (``frames``, ``rstates``, ``pairs``, ``traces``, the
    ``possible_pairs`` and the ``reduction``) are the whole DB's; the other fields this run's.
    """

    db: Path
    added: tuple[str, ...]
    frames_added: int
    skipped: tuple[str, ...]
    repaired: tuple[str, ...]
    seconds: float
    #: What the traces disagree on that a user should know (another map, a changed map file).
    warnings: tuple[str, ...] = ()

    @property
    def frames_per_second(self) -> float:
        """Frames cloned per second of this run (0.0 if none was)."""
        return self.frames_added / self.seconds if self.seconds > 0 else 0.0

    def to_json(self) -> dict[str, Any]:
        """The summary as ``tsrrlca clone --json`` prints it."""
        return {
            "frames": self.frames,
            "rstates": self.rstates,
            "pairs": self.pairs,
            "reduction": self.reduction,
            "possible_pairs": self.possible_pairs,
            "ractions_per_rstate": self.pairs / self.rstates if self.rstates else 0.0,
            "traces": self.traces,
            "db": str(self.db),
            "warnings": list(self.warnings),
            "run": {
                "traces_added": list(self.added),
                "frames_added": self.frames_added,
                "traces_skipped": list(self.skipped),
                "traces_repaired": list(self.repaired),
                "seconds": self.seconds,
                "frames_per_second": self.frames_per_second,
            },
        }


def load_traces(traces_or_dir: TraceSource) -> list[Trace]:
    """The traces to clone: a directory's trace files (sorted by name), or the given traces
    and trace files (directories among them are expanded).

    Raises:
        TraceError: a bad or missing trace file or directory (named), or no traces at all.
    """
    if isinstance(traces_or_dir, (str, os.PathLike, Trace)):
        items: list[Trace | str | os.PathLike[str]] = [traces_or_dir]
    else:
        items = list(traces_or_dir)
    traces: list[Trace] = []
    for item in items:
        if isinstance(item, Trace):
            traces.append(item)
            continue
        path = Path(item)
        if path.is_dir():
            files = trace_files(path)
            if not files:
                raise TraceError(f"{path}: no trace files (*{TRACE_SUFFIX}) in this directory")
            traces.extend(read_trace(f) for f in files)
        elif not path.exists():
            raise TraceError(f"{path}: no such directory of traces or trace file")
        elif path.suffix == TRACE_SUFFIX:
            traces.append(read_trace(path))
        else:
            raise TraceError(f"{path}: not a directory of traces or a trace file")
    if not traces:
        raise TraceError("no traces to clone")
    return traces


def clone_traces(
    traces_or_dir: TraceSource,
    db: TraceDB | str | os.PathLike[str],
    bridge: PrologBridge | None = None,
    progress: Progress | None = None,
    *,
    append: bool = False,
    classifier: PlaceClassifier | None = None,
    goal_relation: GoalRelation | str = GoalRelation.FAR,
    mixed_sensors: bool = False,
) -> CloneSummary:
    """Algorithm 1: add the r-state/r-action pair of every frame of every trace to ``db``.

    Args:
        traces_or_dir: a directory of trace files, or traces and trace files.
        db: an open :class:`TraceDB`, or the directory of one (opened, created if needed,
            and closed again).
        bridge: the Prolog bridge (default: the process's).
        progress: ``progress(frames_done, frames_total, trace_id)`` after every frame.
        append: allow a DB that already holds traces not among these.
        classifier: the place classifier (default: perception's, trained on Map 1).
        goal_relation: the goal navigation r-states relate to (:mod:`tsrrlca.traces.route`);
            a DB holds traces of one relation only, and its clone record says which.
        mixed_sensors: allow traces of different sensor set-ups in one DB (a real robot's
            drives beside the simulator's demonstrations: the r-states are relations, not
            readings, but a laser-only frame never shows what the back sonars would), with a
            warning; the clone record keeps each trace's set-up.

    Traces already in the DB are skipped; an interrupted clone is repaired first (module
    docstring). Every trace is read and checked before the DB is touched.

    Raises:
        TraceError: a bad trace file or directory (named), or no traces.
        TsrrlcaError: the DB holds other traces and ``append`` is false.
        DatabaseError: the DB cannot be opened or its clone record is damaged.
    """
    prolog = bridge or default_bridge()
    relation = GoalRelation.parse(str(goal_relation))
    traces = load_traces(traces_or_dir)
    if isinstance(db, TraceDB):
        return _clone_into(
            traces, db, prolog, progress, append, classifier, relation, mixed_sensors
        )
    with TraceDB(db, prolog=prolog) as opened:
        return _clone_into(
            traces, opened, prolog, progress, append, classifier, relation, mixed_sensors
        )


def _clone_into(
    traces: list[Trace],
    db: TraceDB,
    prolog: PrologBridge,
    progress: Progress | None,
    append: bool,
    classifier: PlaceClassifier | None,
    relation: GoalRelation,
    mixed_sensors: bool = False,
) -> CloneSummary:
    digests = [frames_digest(t) for t in traces]
    ids = [trace_id(t, d) for t, d in zip(traces, digests, strict=True)]
    record = CloneRecord.read(db.path)
    held = record.goal_relation()
    if held is not None and held is not relation:
        raise TsrrlcaError(
            f"trace DB {db.path}: its traces were cloned with the goal relation {held.value}, "
            f"not {relation.value}; clone into a new DB (--goal-relation {held.value} to add here)"
        )
    in_db = registers_per_trace(prolog)
    warnings = check_origins(traces, ids, record, in_db, mixed_sensors=mixed_sensors)
    interrupted = record.interrupted()
    present = {id_digest(t): t for t in in_db if id_digest(t) and t not in interrupted}

    todo: list[tuple[Trace, str, str]] = []
    skipped, stale = [], []
    seen: set[str] = set()
    for trace, digest, name in zip(traces, digests, ids, strict=True):
        short = digest[:DIGEST_DIGITS]
        if short in seen:
            skipped.append(name)
            continue
        seen.add(short)
        have = present.get(short)
        if have is not None and in_db[have] == len(trace):
            skipped.append(have)
            continue
        if have is not None:  # some but not all of its frames: take them out, clone again
            stale.append(have)
        todo.append((trace, digest, name))
    others = sorted(t for t in in_db if id_digest(t) not in seen)
    if todo and others and not append:
        raise TsrrlcaError(
            f"trace DB {db.path} already holds {sum(in_db[t] for t in others)} registers of "
            f"{len(others)} other trace(s) (e.g. {others[0]}); use --append (clone_traces: "
            "append=True) to add these traces to them, or clone into a new DB"
        )

    repaired = []
    for name in interrupted:
        if in_db.get(name):
            db.remove_trace(name)
            repaired.append(name)
        record.write("removed", name)
    for name in stale:
        db.remove_trace(name)
        repaired.append(name)

    total = sum(len(trace) for trace, _, _ in todo)
    done_frames = 0
    started = time.perf_counter()
    added = []
    views: dict[str, GoalView] = {}
    for trace, digest, name in todo:

        def on_frame(_j: int, name: str = name) -> None:
            nonlocal done_frames
            done_frames += 1
            if progress is not None:
                progress(done_frames, total, name)

        record.write("begin", name, goal_relation=relation.value, **_provenance(trace, digest))
        registers = clone_trace(
            trace,
            name,
            prolog,
            classifier=classifier,
            on_frame=on_frame,
            goal_relation=relation,
            views=views,
        )
        db.add(registers)
        record.write("done", name, frames=len(registers))
        added.append(name)
    seconds = time.perf_counter() - started

    counts = count_pairs(db, prolog)
    return CloneSummary(
        db=db.path,
        frames=counts.frames,
        rstates=counts.rstates,
        pairs=counts.pairs,
        traces=counts.traces,
        added=tuple(added),
        frames_added=total,
        skipped=tuple(skipped),
        repaired=tuple(repaired),
        seconds=seconds,
        warnings=tuple(warnings),
    )
