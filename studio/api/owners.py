"""Owners of sessions: the key a client gets when it creates a session, and who may read or command one.

Creating a session (``POST /api/sessions``, an import, or the browser's ``POST /viser/`` from the studio's
own page) answers an owner key: the ``owner_key`` field, and for a browser the ``studio_owner`` cookie. A
client sends it back as the ``X-Owner-Key`` header (or the cookie); a client that already has a key keeps
it for every session it creates, so one key owns all of a learner's sessions. ``session.json`` holds only a
hash of it (:func:`owner_of_key`).

With a token (``--token``: a classroom) every request about a session needs its owner's key (another key:
403), and the listing shows the caller's own sessions; a watch key (``X-Watch-Key``, the read-only link's
key) reads one session and commands nothing. Without a token (the studio on loopback, one user) nothing is
checked: scripts work as the README shows, with no key.
"""

from __future__ import annotations

import hashlib
import hmac
import re
import secrets
from collections.abc import Mapping

from fastapi import HTTPException

from studio.api.settings import Settings
from studio.session.manager import SessionManager

OWNER_HEADER = "x-owner-key"
OWNER_COOKIE = "studio_owner"
WATCH_HEADER = "x-watch-key"
KEY_PATTERN = re.compile(r"[A-Za-z0-9_-]{32}")
READS = ("GET", "HEAD")


def new_owner_key() -> str:
    """A fresh owner key (32 URL-safe characters, 192 bits)."""
    return secrets.token_urlsafe(24)


def owner_of_key(key: str) -> str:
    """What ``session.json`` keeps of an owner key: a hash, so the files do not give the key away."""
    return hashlib.sha256(f"studio-owner:{key}".encode()).hexdigest()[:32]


def presented_key(headers: Mapping[str, str], cookies: Mapping[str, str]) -> str | None:
    """The owner key a request carries (``X-Owner-Key``, else the ``studio_owner`` cookie), if well formed."""
    for key in (headers.get(OWNER_HEADER), cookies.get(OWNER_COOKIE)):
        if isinstance(key, str) and KEY_PATTERN.fullmatch(key):
            return key
    return None


def owner_cookie(key: str) -> str:
    """The ``Set-Cookie`` value that keeps ``key`` in the browser (a year; not readable by scripts)."""
    return f"{OWNER_COOKIE}={key}; Path=/; HttpOnly; SameSite=Strict; Max-Age=31536000"


def is_owner(manager: SessionManager, session_id: str, key: str | None) -> bool:
    """True if ``key`` is the owner key of session ``session_id``."""
    owner = manager.owner(session_id)
    return key is not None and owner is not None and hmac.compare_digest(owner_of_key(key), owner)


def check_access(
    settings: Settings,
    manager: SessionManager,
    session_id: str,
    method: str,
    headers: Mapping[str, str],
    cookies: Mapping[str, str],
) -> None:
    """Refuse (403) a request about session ``session_id`` that may not have it, in token mode: it must
    carry the owner's key, or, to read, the session's watch key. 404 first for an unknown session."""
    manager.owner(session_id)  # NotFound for an unknown id, whoever asks
    if settings.token is None or is_owner(manager, session_id, presented_key(headers, cookies)):
        return
    watch = headers.get(WATCH_HEADER)
    if method in READS and isinstance(watch, str):
        if hmac.compare_digest(manager.watch_key(session_id), watch):
            return
    raise HTTPException(
        403,
        detail=f"session {session_id} belongs to another client: send its owner key "
        "(X-Owner-Key, answered when the session was created) or, to read it, its watch key (X-Watch-Key)",
    )


def caller_owner(headers: Mapping[str, str], cookies: Mapping[str, str]) -> str | None:
    """The owner hash of the caller's key, or None if it sent none."""
    key = presented_key(headers, cookies)
    return None if key is None else owner_of_key(key)
