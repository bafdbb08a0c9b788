"""The administrator's view: every session (owner, size, last use, damage), deleting one, the server's health.

A classroom's students all hold the server token (``--token``), so it cannot be the administrator's
credential: these routes need ``X-Admin-Token`` set to ``$STUDIO_ADMIN_TOKEN`` (or ``--admin-token``), and
answer 403 without it, with a student's token or owner key, or when the server has no admin token. The
header is never read from a URL or a cookie, so no page of another site can make a browser send it.
"""

from __future__ import annotations

import hmac
import os
import threading
import time
from typing import Any

from fastapi import APIRouter, Depends, Request, Response
from fastapi.exceptions import HTTPException
from pydantic import Field

from studio import __version__
from studio.api.deps import ManagerDep, SettingsDep
from studio.api.schemas import Public
from studio.session.inventory import inventory

ADMIN_HEADER = "x-admin-token"
STARTED = time.time()
"""When the server process loaded its routes [s since the epoch]."""


class AdminSessionPublic(Public):
    id: str
    created: float
    owner: str | None = Field(description="first 8 hex digits of the owner's key hash; null: nobody's")
    demonstrations: int = Field(ge=0)
    bytes: int = Field(ge=0, description="size of the session's files on disk")
    last_used: float | None = Field(description="last command or read [s since the epoch]")
    open: bool = Field(description="loaded now (recorder and simulation held); closed after an idle time")
    damaged: str | None = Field(description="why the session cannot be read; null if it can")


class AdminHealthPublic(Public):
    version: str
    uptime: float = Field(description="seconds since the server started")
    sessions: int = Field(description="sessions in the folder, damaged ones included")
    open_sessions: int
    damaged_sessions: int
    threads: int = Field(description="operating-system threads of the server process")
    rss_bytes: int | None = Field(description="resident memory of the server process (null off Linux)")
    fds: int | None = Field(description="open file descriptors (null off Linux)")


async def require_admin(request: Request, settings: SettingsDep) -> None:
    """403 unless the request carries the server's admin token in ``X-Admin-Token``."""
    expected = settings.admin_token
    if expected is None:
        raise HTTPException(403, detail="no admin view: start the server with $STUDIO_ADMIN_TOKEN set")
    presented = request.headers.get(ADMIN_HEADER, "")
    if not hmac.compare_digest(presented.encode("utf-8", "replace"), expected.encode()):
        raise HTTPException(403, detail="admin: send the admin token in X-Admin-Token (not the server token)")


router = APIRouter(prefix="/admin", tags=["admin"], dependencies=[Depends(require_admin)])


@router.get("/sessions", response_model=list[AdminSessionPublic])
def admin_sessions(manager: ManagerDep) -> list[dict[str, Any]]:
    """Every session of the folder, whoever owns it, oldest first, with its size on disk and last use."""
    return inventory(manager)


@router.delete("/sessions/{session_id}", status_code=204, response_class=Response)
def admin_delete_session(session_id: str, manager: ManagerDep) -> Response:
    """Delete any session and its files (running jobs are stopped, its recorder and threads let go)."""
    manager.delete(session_id)
    return Response(status_code=204)


def _proc_count(path: str) -> int | None:
    try:
        return len(os.listdir(path))
    except OSError:
        return None


def _rss_bytes() -> int | None:
    try:
        with open("/proc/self/statm") as statm:
            return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return None


@router.get("/health", response_model=AdminHealthPublic)
async def admin_health(manager: ManagerDep) -> dict[str, Any]:
    """The server's load: sessions in the folder and open now, threads, resident memory, file descriptors."""
    rows = manager.usage()
    return {
        "version": __version__,
        "uptime": time.time() - STARTED,
        "sessions": len(rows),
        "open_sessions": sum(is_open for _, is_open, _ in rows),
        "damaged_sessions": sum(summary.get("damaged") is not None for summary, _, _ in rows),
        "threads": _proc_count("/proc/self/task") or threading.active_count(),
        "rss_bytes": _rss_bytes(),
        "fds": _proc_count("/proc/self/fd"),
    }
