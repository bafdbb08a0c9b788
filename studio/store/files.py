"""Session files: the names a session may hold, and writes that replace a file whole.

A crash during :func:`atomic_write` leaves either the old file or the new one, never half of one.
"""

import os
import re
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO

from studio.exceptions import InvalidInput

RELPATH_PATTERN = re.compile(
    r"(?:[a-z][a-z0-9_-]{0,31}/)?[A-Za-z0-9][A-Za-z0-9_-]{0,63}\.(?:json|jsonl|npz|rrd)"
)


def check_relpath(relpath: object) -> str:
    """Return ``relpath`` if it names a session file allowed by :data:`RELPATH_PATTERN`, else raise.

    Accepted: ``name.ext`` or ``dir/name.ext`` with ``dir`` lowercase ``[a-z][a-z0-9_-]*``, ``name`` of
    letters, digits, ``_`` and ``-`` (not starting with either), ``ext`` in json, jsonl, npz, rrd. No
    ``..``, no absolute path, no backslash, no hidden file.
    """
    if not isinstance(relpath, str) or not RELPATH_PATTERN.fullmatch(relpath):
        raise InvalidInput(
            f"file name {str(relpath)[:80]!r} is not accepted: use 'name.ext' or 'dir/name.ext' with "
            "letters, digits, '_' or '-' and ext in json, jsonl, npz, rrd",
            field="relpath",
        )
    return relpath


def atomic_write(path: Path, write: Callable[[IO[bytes]], None]) -> None:
    """Write ``path`` atomically: ``write(f)`` into a temporary sibling, fsync, :func:`os.replace`, fsync dir.

    If ``write`` (or anything before the rename) raises, the temporary file is removed and ``path`` is
    untouched.
    """
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=path.suffix)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    fsync_dir(path.parent)


def append_line(path: Path, line: bytes) -> None:
    """Append ``line`` and a newline to ``path`` (created if missing) and fsync: the cost of one append does
    not grow with the file. A crash mid-append leaves at most an unfinished last line, which readers skip."""
    new = not path.exists()
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        os.write(fd, line + b"\n")
        os.fsync(fd)
    finally:
        os.close(fd)
    if new:
        fsync_dir(path.parent)


def fsync_dir(directory: Path) -> None:
    """Flush a directory's entries (a rename, a new or removed file) to disk."""
    fd = os.open(directory, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
