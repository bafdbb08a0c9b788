"""What the administrator's view lists of each session: who owns it, how much it holds and weighs on disk,
when it was last used, and why it is damaged (read from snapshots and the folder; nothing is opened)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from studio.session.manager import SessionManager

OWNER_PREFIX = 8
"""Hex digits of the owner hash shown: enough to tell a classroom's learners apart, not the whole hash."""


def folder_bytes(folder: Path) -> int:
    """Bytes of every file under ``folder`` (0 if it is gone)."""
    total = 0
    for directory, _, names in os.walk(folder):
        for name in names:
            try:
                total += os.lstat(os.path.join(directory, name)).st_size
            except OSError:  # removed while walking
                continue
    return total


def _last_modified(folder: Path) -> float | None:
    try:
        return (folder / "session.json").stat().st_mtime
    except OSError:
        return None


def inventory(manager: SessionManager) -> list[dict[str, Any]]:
    """One row per session, oldest first: ``id``, ``owner`` (a prefix of its hash, None if nobody's),
    ``demonstrations`` (how many), ``bytes`` on disk, ``last_used`` [s since the epoch: the last command or
    read since start, else the last change on disk], ``open`` and ``damaged`` (the reason, or None)."""
    rows = []
    for summary, is_open, used in manager.usage():
        folder = manager.store.root / summary["id"]
        owner = summary.get("owner")
        rows.append(
            {
                "id": summary["id"],
                "created": summary["created"],
                "owner": owner[:OWNER_PREFIX] if isinstance(owner, str) else None,
                "demonstrations": len(summary.get("demonstrations") or []),
                "bytes": folder_bytes(folder),
                "last_used": used if used is not None else _last_modified(folder),
                "open": is_open,
                "damaged": summary.get("damaged"),
            }
        )
    return sorted(rows, key=lambda r: (r["created"], r["id"]))
