"""The project's errors. Messages name the file, the field and what was expected."""

from __future__ import annotations


class TsrrlcaError(Exception):
    """Base of every error tsrrlca raises on purpose; the CLI prints it and exits 1."""


class MapError(TsrrlcaError):
    """A map file is malformed or describes an impossible building."""


class TraceError(TsrrlcaError):
    """A trace file is malformed."""


class PrologError(TsrrlcaError):
    """SWI-Prolog is missing, a Prolog file does not load, or a Prolog goal raised."""


class DatabaseError(TsrrlcaError):
    """The trace DB cannot be opened, is locked by another process, or its journal is corrupt."""
