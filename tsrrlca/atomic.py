"""Files written atomically: a crash or an interruption leaves the old file or the new one,
never part of it (a temporary ``.part`` file in the same directory, flushed and synced, then
renamed over the path; after a hard kill a stray ``.part`` file may stay beside it); and the
JSON objects written so, read back with errors that name the file."""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

from tsrrlca.errors import TsrrlcaError


def atomic_write(
    path: str | os.PathLike[str], write: Callable[[IO[bytes]], object], *, sync_dir: bool = False
) -> Path:
    """Call ``write`` on a binary file that becomes ``path`` only once written and synced;
    with ``sync_dir`` the rename is made durable too (the directory is synced, POSIX).
    The parent directory is created if missing."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    tmp = Path(tmp_name)
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    if sync_dir:
        _fsync_dir(path.parent)
    return path


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """:func:`atomic_write` of ``text`` in UTF-8."""
    return atomic_write(path, lambda fh: fh.write(text.encode("utf-8")))


def atomic_write_json(path: str | os.PathLike[str], data: Any, indent: int | None = 1) -> Path:
    """:func:`atomic_write_text` of ``data`` as JSON (NaN and infinities refused)."""
    return atomic_write_text(path, json.dumps(data, indent=indent, allow_nan=False) + "\n")


def read_json_object(path: str | os.PathLike[str], what: str = "") -> dict[str, Any]:
    """The JSON object in ``path``.

    Raises:
        TsrrlcaError: the file cannot be read (``what`` it should hold, e.g. "the results",
            names it), is not JSON (the line) or holds another JSON value.
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        reading = f"cannot read {what}" if what else "cannot read"
        raise TsrrlcaError(f"{path}: {reading} ({exc.strerror})") from None
    except json.JSONDecodeError as exc:
        raise TsrrlcaError(f"{path}: not JSON (line {exc.lineno}: {exc.msg})") from None
    if not isinstance(data, dict):
        raise TsrrlcaError(f"{path}: expected a JSON object")
    return data


def _fsync_dir(directory: Path) -> None:
    """Make a rename durable (POSIX); a no-op where directories cannot be opened."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        with contextlib.suppress(OSError):  # some file systems refuse to sync a directory
            os.fsync(fd)
    finally:
        os.close(fd)
