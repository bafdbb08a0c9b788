"""The sessions folder's own files: its key, the lock that keeps a second server out, and the leftovers of
a crash (removed when the store opens)."""

from __future__ import annotations

import fcntl
import os
import re
import secrets
import shutil
from pathlib import Path

from studio.exceptions import Conflict, InvalidInput

KEY_FILE = ".studio-key"
"""The folder's key (:func:`folder_key`)."""
LOCK_FILE = ".studio-lock"
"""Held by the one server of the folder (:class:`FolderLock`); it holds that server's pid."""
_SESSION_DIR = re.compile(r"[0-9a-f]{12}")


def folder_key(path: Path) -> bytes:
    """The 32 random bytes in ``path``, created on first use (readable by its owner only)."""
    if not path.is_file():
        try:
            with open(path, "xb") as f:  # the first caller writes it; a concurrent one reads it
                os.chmod(path, 0o600)
                f.write(secrets.token_bytes(32))
                f.flush()
                os.fsync(f.fileno())
        except FileExistsError:
            pass
    key = path.read_bytes()
    if len(key) != 32:
        raise InvalidInput(f"{path}: expected a 32-byte key; delete it to make a new one", field="key")
    return key


def remove_leftovers(root: Path) -> None:
    """Remove what a crash leaves in a sessions folder: ``.deleted-*`` and ``.import-*`` directories at the
    top, ``.tmp-*`` files of unfinished atomic writes in the sessions and their sub-directories."""
    for entry in os.scandir(root):
        if entry.name.startswith((".deleted-", ".import-")) and entry.is_dir(follow_symlinks=False):
            shutil.rmtree(entry.path, ignore_errors=True)
        elif _SESSION_DIR.fullmatch(entry.name) and entry.is_dir(follow_symlinks=False):
            _remove_tmp_files(Path(entry.path), depth=1)


def _remove_tmp_files(directory: Path, depth: int) -> None:
    for entry in os.scandir(directory):
        if entry.name.startswith(".tmp-") and entry.is_file(follow_symlinks=False):
            Path(entry.path).unlink(missing_ok=True)
        elif depth > 0 and entry.is_dir(follow_symlinks=False) and not entry.name.startswith("."):
            _remove_tmp_files(Path(entry.path), depth - 1)


class FolderLock:
    """An exclusive lock on a sessions folder (``flock`` on ``.studio-lock``), so two servers never write
    the same sessions; the lock file names the holder's pid. The kernel drops the lock when the process
    dies, so a crash never leaves the folder locked."""

    def __init__(self, root: Path) -> None:
        self.path = Path(root) / LOCK_FILE
        self._fd: int | None = None

    def acquire(self) -> FolderLock:
        """Take the lock; :class:`Conflict` naming the holder's pid if another process has it."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o600)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode("ascii", "replace").strip() or "unknown"
            os.close(fd)
            raise Conflict(
                f"sessions folder {self.path.parent} is in use by another studio (process {holder}); "
                "stop that one or give another --sessions folder"
            ) from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        self._fd = fd
        return self

    def release(self) -> None:
        """Give the lock up (idempotent)."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> FolderLock:
        return self.acquire()

    def __exit__(self, *exc: object) -> None:
        self.release()
