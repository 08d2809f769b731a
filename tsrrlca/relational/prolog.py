"""The bridge to SWI-Prolog: the one module of tsrrlca that imports ``janus_swi``.

Before importing janus it finds a suitable SWI-Prolog (>= 9.1.12), in this order:

1. ``$TSRRLCA_SWIPL``, the path of a ``swipl`` binary;
2. the file ``<sys.prefix>/tsrrlca-swipl`` written by ``python3 -m tsrrlca.bootstrap setup``;
3. ``swipl`` on PATH, if new enough.

It then sets ``SWI_HOME_DIR`` to that installation's home (from ``swipl
--dump-runtime-variables``) and puts its ``bin`` first on PATH, so that an older ``swipl``
earlier on PATH cannot make the embedded Prolog start with the wrong home (which aborts the
whole process with "incompatible VM-signature").

:func:`bridge` returns the process's :class:`PrologBridge`: SWI-Prolog with every file of
``prolog/`` loaded once (a syntax error or warning in them raises :class:`PrologError` naming
file and line). It evaluates the r-state and r-action of a frame in one call, and turns
Prolog exceptions into :class:`~tsrrlca.errors.PrologError` (or
:class:`~tsrrlca.errors.DatabaseError` for the trace DB) carrying Prolog's message. Values
always travel as data (janus' input dict or call arguments), never inside query text.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import os
import re
import shutil
import subprocess
import sys
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tsrrlca import PROLOG_DIR
from tsrrlca.errors import DatabaseError, PrologError
from tsrrlca.relational.rstate import (
    DISTANCES,
    GOS,
    KEY_ELEMENTS,
    ORIENTATIONS,
    PLACES,
    TURNS,
    WALL_LENGTHS,
    Element,
    FrameFacts,
    RAction,
    RelationalSettings,
    RState,
    RStateKey,
    WallElement,
    check_key_elements,
)

SWIPL_ENV = "TSRRLCA_SWIPL"
RECORD_NAME = "tsrrlca-swipl"
MIN_VERSION = (9, 1, 12)
SETUP_HINT = "run: python3 -m tsrrlca.bootstrap setup"
BRIDGE_MODULE = "tsrrlca_bridge"


@dataclass(frozen=True)
class SwiProlog:
    """One SWI-Prolog installation: its ``swipl``, its home directory and its version."""

    swipl: Path
    home: Path
    version: tuple[int, int, int]


def runtime_variables(swipl: str | Path) -> dict[str, str] | None:
    """``swipl --dump-runtime-variables`` as a dict, or None if that ``swipl`` does not run.

    ``SWI_HOME_DIR`` is removed from its environment: a home left there for another
    installation would make even this ``swipl`` fail to start.
    """
    env = {k: v for k, v in os.environ.items() if k != "SWI_HOME_DIR"}
    try:
        out = subprocess.run(
            [str(swipl), "--dump-runtime-variables"],
            capture_output=True,
            text=True,
            timeout=30,
            check=False,
            env=env,
        ).stdout
    except (OSError, subprocess.TimeoutExpired):
        return None
    found = dict(re.findall(r'^(\w+)="(.*)";$', out, flags=re.MULTILINE))
    return found if "PLBASE" in found and "PLVERSION" in found else None


def inspect_swipl(swipl: str | Path) -> SwiProlog | None:
    """The installation of ``swipl``, or None if it does not run or says no version."""
    variables = runtime_variables(swipl)
    if variables is None or not variables["PLVERSION"].isdigit():
        return None
    v = int(variables["PLVERSION"])
    return SwiProlog(Path(swipl), Path(variables["PLBASE"]), (v // 10000, v // 100 % 100, v % 100))


def _version_text(version: tuple[int, int, int]) -> str:
    return ".".join(map(str, version))


def find_swipl(
    environ: dict[str, str] | None = None,
    record: Path | None = None,
    path: str | None = None,
) -> SwiProlog:
    """The SWI-Prolog to embed (see the module docstring for the order of the search).

    Args:
        environ: the environment to read ``TSRRLCA_SWIPL`` from (default ``os.environ``).
        record: the bootstrap's record file (default ``<sys.prefix>/tsrrlca-swipl``).
        path: the search path for ``swipl`` (default ``$PATH``).

    Raises:
        PrologError: ``TSRRLCA_SWIPL`` names no usable SWI-Prolog, or none is found.
    """
    environ = os.environ if environ is None else environ
    record = Path(sys.prefix) / RECORD_NAME if record is None else record
    tried = []
    configured = environ.get(SWIPL_ENV)
    if configured:
        found = inspect_swipl(configured)
        if found is None or found.version < MIN_VERSION:
            what = "does not run" if found is None else f"is {_version_text(found.version)}"
            raise PrologError(
                f"{SWIPL_ENV}={configured}: expected SWI-Prolog >= "
                f"{_version_text(MIN_VERSION)}, but it {what}; unset it or {SETUP_HINT}"
            )
        return found
    if record.is_file():
        recorded = record.read_text(encoding="utf-8").strip()
        found = inspect_swipl(recorded) if recorded else None
        if found is not None and found.version >= MIN_VERSION:
            return found
        tried.append(f"{record} names {recorded or 'nothing'}, which is not usable")
    on_path = shutil.which("swipl", path=path if path is not None else environ.get("PATH"))
    if on_path:
        found = inspect_swipl(on_path)
        if found is not None and found.version >= MIN_VERSION:
            return found
        version = "unknown version" if found is None else _version_text(found.version)
        tried.append(f"swipl on PATH ({on_path}) is {version}")
    else:
        tried.append("no swipl on PATH")
    raise PrologError(
        f"no SWI-Prolog >= {_version_text(MIN_VERSION)} found ({'; '.join(tried)}); {SETUP_HINT}"
    )


@functools.cache
def _janus() -> Any:
    """Import janus_swi once, after pointing the environment at the right SWI-Prolog."""
    if "janus_swi" not in sys.modules:
        swi = find_swipl()
        os.environ["SWI_HOME_DIR"] = str(swi.home)
        os.environ["PATH"] = f"{swi.swipl.parent}{os.pathsep}{os.environ.get('PATH', '')}"
    try:
        import janus_swi
    except ImportError as exc:
        raise PrologError(f"cannot import janus_swi ({exc}); {SETUP_HINT}") from exc
    return janus_swi


# The load check, as fixed text (the file names come in through the inputs dict): while the
# files load, every error and warning message is recorded, with the source location.
_LOAD_GOAL = (
    "setup_call_cleanup("
    " asserta((user:message_hook(_T, _Kind, _Lines) :-"
    "   memberchk(_Kind, [error, warning]),"
    "   ( source_location(_F, _L) -> _Where = _F-_L ; _Where = unknown ),"
    "   recordz(tsrrlca_load, m(_Kind, _Where, _Lines))), _Ref),"
    " load_files(Files, [if(not_loaded)]),"
    " erase(_Ref)),"
    "findall(_Kind2-_Where2-_Text,"
    " ( recorded(tsrrlca_load, m(_Kind2, _Where2, _Lines2), _Rec), erase(_Rec),"
    "   with_output_to(string(_Text),"
    "     print_message_lines(current_output, '', _Lines2)) ),"
    " Problems)"
)


class PrologBridge:
    """SWI-Prolog, embedded through janus, with ``prolog/`` loaded.

    There is one Prolog engine per process; use :func:`bridge` rather than constructing this.
    """

    def __init__(self, prolog_dir: Path = PROLOG_DIR) -> None:
        self._janus = _janus()
        self.prolog_dir = Path(prolog_dir)
        files = sorted(self.prolog_dir.glob("*.pl"))
        if not files:
            raise PrologError(f"{self.prolog_dir}: no Prolog files (*.pl) to load")
        self.load_files(files)
        self._key_elements: tuple[str, ...] = tuple(self.call("py_default_key_elements"))

    @property
    def key_elements(self) -> tuple[str, ...]:
        """The r-state key (the element predicates that make it) of the r-states this bridge
        computes and of the trace DBs opened through it, unless a call is given its own.

        A value fixed when the bridge is made: :func:`bridge`'s is Prolog's default
        (``rstate:key_elements``, an interactive session's key), and :meth:`keyed` gives a
        bridge with another. Nothing changes it afterwards, so code handed a bridge knows
        the key its r-states have."""
        return self._key_elements

    def keyed(self, key_elements: Sequence[str]) -> PrologBridge:
        """This bridge with its r-states keyed on ``key_elements``: the same Prolog engine
        and settings, another key (this bridge itself when the key is its own).

        Raises:
            ValueError: an entry of ``key_elements`` is not a key-element specification.
        """
        kinds = check_key_elements(tuple(key_elements))
        if kinds == self._key_elements:
            return self
        other = copy.copy(self)
        other._key_elements = kinds
        return other

    # ------------------------------------------------------------------ calling Prolog

    def load_files(self, files: Sequence[str | Path]) -> None:
        """Load Prolog files, raising PrologError if any of them gives an error or warning."""
        paths = [str(Path(f).resolve()) for f in files]
        for p in paths:
            if not Path(p).is_file():
                raise PrologError(f"{p}: no such Prolog file")
        answer = self.query_once(_LOAD_GOAL, {"Files": paths})
        problems = answer["Problems"]
        if problems:
            lines = []
            for (kind, where), text in problems:
                place = f"{where[0]}:{where[1]}" if isinstance(where, tuple) else "?"
                lines.append(f"{place}: {kind}: {' '.join(text.split())}")
            raise PrologError("Prolog files do not load cleanly:\n" + "\n".join(lines))

    def query_once(self, goal: str, inputs: dict[str, Any] | None = None) -> dict[str, Any]:
        """``janus.query_once`` with Prolog exceptions turned into our errors.

        ``goal`` must be fixed text; every value goes in through ``inputs``.
        """
        try:
            return self._janus.query_once(goal, dict(inputs or {}))
        except self._janus.PrologError as exc:
            raise self._error(exc) from None

    def query(self, goal: str, inputs: dict[str, Any] | None = None) -> Iterator[dict[str, Any]]:
        """All answers of ``goal`` (see :meth:`query_once`)."""
        try:
            with self._janus.query(goal, dict(inputs or {})) as answers:
                yield from answers
        except self._janus.PrologError as exc:
            raise self._error(exc) from None

    def call(self, predicate: str, *args: Any, module: str = BRIDGE_MODULE) -> Any:
        """``module:predicate(*args, Result)``, deterministic; returns Result."""
        try:
            return self._janus.apply_once(module, predicate, *args)
        except self._janus.PrologError as exc:
            raise self._error(exc) from None

    def _error(self, exc: Exception) -> PrologError:
        message = str(exc)
        term = getattr(exc, "term", None)
        if term is not None:
            try:
                kind = self._janus.apply_once(BRIDGE_MODULE, "error_kind", term)
            except self._janus.PrologError:
                kind = "prolog"
            if kind == "database":
                return DatabaseError(message)
        return PrologError(message)

    def toplevel(self) -> None:
        """Run the interactive Prolog toplevel on standard input (until end of input)."""
        self._janus.prolog()

    # ------------------------------------------------------------------ the r-state layer

    def rstate_raction(
        self, facts: FrameFacts, key_elements: tuple[str, ...] | None = None
    ) -> tuple[RState, RAction]:
        """The r-state and r-action of one frame, computed by the Prolog predicates; the
        r-state is keyed on ``key_elements`` (default :attr:`key_elements`)."""
        py_rstate, py_raction = self.call("py_rstate_raction", frame_to_prolog(facts))
        return (
            rstate_from_prolog(py_rstate, self.key_or_default(key_elements)),
            raction_from_prolog(py_raction),
        )

    def rstate(self, facts: FrameFacts, key_elements: tuple[str, ...] | None = None) -> RState:
        """The r-state of one frame (see :meth:`rstate_raction`)."""
        return self.rstate_raction(facts, key_elements)[0]

    def rstate_key(self, rstate: RState, key_elements: tuple[str, ...] | None = None) -> RStateKey:
        """The key of an r-state on ``key_elements`` (default :attr:`key_elements`) as
        Prolog's ``rstate_key/3`` computes it."""
        kinds = list(self.key_or_default(key_elements))
        return key_from_prolog(self.call("py_rstate_key", kinds, rstate_to_prolog(rstate)))

    def key_or_default(self, key_elements: tuple[str, ...] | None) -> tuple[str, ...]:
        """``key_elements`` checked (ValueError naming a bad entry), or :attr:`key_elements`
        when None."""
        return self.key_elements if key_elements is None else check_key_elements(key_elements)

    def settings(self) -> RelationalSettings:
        """The settings the Prolog predicates use now, with this bridge's key."""
        return RelationalSettings(**dict(self.call("py_settings")), key_elements=self.key_elements)

    def configure(self, settings: RelationalSettings) -> None:
        """Make the Prolog predicates use the numeric ``settings`` (the thresholds and dead
        bands; the key is not a setting of the engine: :meth:`keyed`).

        Raises:
            ValueError: ``settings.key_elements`` is not this bridge's key.
        """
        if settings.key_elements != self._key_elements:
            raise ValueError(
                f"key_elements: this bridge keys on {','.join(self._key_elements)}, the "
                f"settings on {','.join(settings.key_elements)}; take bridge().keyed(...) "
                "for a bridge with another key"
            )
        pairs = [
            (f.name, float(getattr(settings, f.name)))
            for f in dataclasses.fields(settings)
            if f.name != "key_elements"
        ]
        self.query_once("tsrrlca_bridge:py_set_settings(Settings)", {"Settings": pairs})


@functools.cache
def bridge() -> PrologBridge:
    """The process's Prolog bridge, created (and ``prolog/`` loaded) on first use, keyed on
    Prolog's default key (:meth:`PrologBridge.keyed` for another)."""
    return PrologBridge()


# ---------------------------------------------------------------------- data shapes
# The shapes are documented in prolog/tsrrlca_bridge.pl: tuples are -(...) terms, strings
# atoms, lists lists.


def frame_to_prolog(facts: FrameFacts) -> tuple[Any, ...]:
    """A frame in the shape ``py_frame/2`` reads.

    :class:`~tsrrlca.vocabulary.Landmark` and :class:`FrameFacts` hold floats already (they
    convert on construction), and their kinds and place are string enums, which janus
    passes as atoms: they go across as they are.
    """
    return (
        [(m.distance, m.angle_deg, m.attribute, m.kind) for m in facts.landmarks],
        facts.place,
        float(facts.robot.x),
        float(facts.robot.y),
        float(facts.robot.theta),
        facts.goal[0],
        facts.goal[1],
        facts.speed,
        facts.turn_deg,
        list(facts.wall_segments),
    )


def _point_from_prolog(item: list[Any]) -> Element:
    orientation, distance, angle_deg, metres = item
    return Element(ORIENTATIONS[orientation], DISTANCES[distance], float(angle_deg), float(metres))


def _wall_from_prolog(item: list[Any]) -> WallElement:
    orientation, distance, length, angle_deg, metres = item
    return WallElement(
        ORIENTATIONS[orientation],
        DISTANCES[distance],
        WALL_LENGTHS[length],
        float(angle_deg),
        float(metres),
    )


def rstate_from_prolog(
    shape: tuple[Any, ...], key_elements: tuple[str, ...] = KEY_ELEMENTS
) -> RState:
    """An :class:`RState` from its Prolog shape, keyed on ``key_elements``."""
    place, doors, walls, corners, obstacles, goal_orientation, goal_distance, reached = shape
    return RState(
        PLACES[place],
        tuple([_point_from_prolog(e) for e in doors]),
        tuple([_wall_from_prolog(e) for e in walls]),
        tuple([_point_from_prolog(e) for e in corners]),
        tuple([_point_from_prolog(e) for e in obstacles]),
        (ORIENTATIONS[goal_orientation], DISTANCES[goal_distance]),
        _truth(reached),
        key_elements,
    )


def _truth(value: Any) -> bool:
    if value in (True, "true"):
        return True
    if value in (False, "false"):
        return False
    raise PrologError(f"goal_reached: expected true or false from Prolog, got {value!r}")


def rstate_to_prolog(rstate: RState) -> tuple[Any, ...]:
    """The Prolog shape of an :class:`RState`."""
    return (
        rstate.place.value,
        [e.as_list() for e in rstate.doors],
        [w.as_list() for w in rstate.walls],
        [e.as_list() for e in rstate.corners],
        [e.as_list() for e in rstate.obstacles],
        rstate.goal_position[0].value,
        rstate.goal_position[1].value,
        "true" if rstate.goal_reached else "false",
    )


def raction_from_prolog(shape: tuple[Any, ...]) -> RAction:
    """An :class:`RAction` from its Prolog shape."""
    go, speed, turn, turn_deg = shape
    return RAction(GOS[go], float(speed), TURNS[turn], float(turn_deg))


def raction_to_prolog(raction: RAction) -> tuple[Any, ...]:
    """The Prolog shape of an :class:`RAction`."""
    return (raction.go.value, float(raction.speed), raction.turn.value, float(raction.turn_deg))


def key_to_prolog(key: RStateKey) -> tuple[Any, ...]:
    """The Prolog shape of an :class:`RStateKey`."""
    return (
        key.place,
        [list(e) for e in key.doors],
        [list(e) for e in key.walls],
        [list(e) for e in key.corners],
        [list(e) for e in key.obstacles],
        key.goal_position[0],
        key.goal_position[1],
        "true" if key.goal_reached else "false",
    )


def key_from_prolog(shape: tuple[Any, ...]) -> RStateKey:
    """An :class:`RStateKey` from its Prolog shape."""
    place, doors, walls, corners, obstacles, goal_orientation, goal_distance, reached = shape
    return RStateKey(
        str(place),
        tuple(tuple(e) for e in doors),
        tuple(tuple(e) for e in walls),
        tuple(tuple(e) for e in corners),
        tuple(tuple(e) for e in obstacles),
        (str(goal_orientation), str(goal_distance)),
        _truth(reached),
    )
