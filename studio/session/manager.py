"""The sessions of a studio's :class:`~studio.store.folder.Store`, each open one a :class:`Session`:
listed, opened on use, closed when idle, made, deleted, exported and imported.

Start-up reads only what the listing needs (each ``session.json`` and its jobs), so a folder of 1,000
sessions opens in a second without a thread per session. A session's demonstrations, model, recorder and
simulation are loaded when a command or a read first needs them, and let go after ``idle_seconds`` without
use (never while it records, runs a job or a browser follows it) and on delete. A session that cannot be
read is listed as damaged, with the reason, and can still be deleted.
"""

from __future__ import annotations

import hashlib
import hmac
import logging
import os
import threading
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from studio.exceptions import Conflict, InvalidInput, NotFound, StudioError
from studio.session.checks import check_choice
from studio.session.data import task_scene
from studio.session.importing import check_archive_session, rebuild_recording
from studio.session.listing import disk_summary
from studio.session.records import damaged_summary
from studio.session.session import TASKS, Session
from studio.sim.robot import ROBOTS
from studio.store.folder import Store
from studio.store.folder import default_root as _default_root
from studio.store.upkeep import FolderLock

_log = logging.getLogger(__name__)
WATCH_KEY_LENGTH = 24
"""Hex digits of a watch link's key (96 bits)."""
IDLE_SECONDS = 600.0
"""How long an open session may go unused before its recorder, simulation and files are let go [s]."""


def default_root() -> Path:
    """The sessions folder: ``$STUDIO_SESSIONS`` if set, else ``./sessions``."""
    return _default_root()


def folder_lock(root: str | os.PathLike[str]) -> FolderLock:
    """The sessions folder's lock, taken: one server per folder (:class:`~studio.exceptions.Conflict`
    naming the process that holds it)."""
    return FolderLock(Path(root)).acquire()


def recording_file(session_id: str, root: str | os.PathLike[str] | None = None) -> Path:
    """Where session ``session_id``'s Rerun recording lies in the sessions folder ``root``."""
    return Store(root).path_of(session_id, "recording.rrd")


@dataclass
class _Entry:
    """One session of the folder: its listing snapshot, and the open session while it is in use."""

    summary: dict[str, Any]
    owner: str | None = None
    damaged: str | None = None
    session: Session | None = None
    used: float = 0.0
    opening: threading.Lock = field(default_factory=threading.Lock)


class SessionManager:
    """Every session of a store; jobs that were running are reported ``interrupted``.

    Parameters
    ----------
    store : Store or path
        The sessions folder, or its :class:`~studio.store.folder.Store`.
    recording : bool, default True
        Write a Rerun recording per session.
    rollout : object, optional
        Provides ``reproduce_ds`` and ``relearning_problem`` (default
        :class:`~studio.session.job.RolloutAdapter`).
    idle_seconds : float, default :data:`IDLE_SECONDS`
        An open session unused this long is closed (opened again on its next use).
    """

    def __init__(
        self,
        store: Store | str | os.PathLike[str],
        recording: bool = True,
        *,
        rollout: Any = None,
        idle_seconds: float = IDLE_SECONDS,
    ) -> None:
        store = store if isinstance(store, Store) else Store(store)
        self.store, self.recording, self.rollout = store, recording, rollout
        self.idle_seconds = float(idle_seconds)
        self._lock = threading.Lock()
        self._key = store.key()
        self._entries: dict[str, _Entry] = {sid: self._read_entry(sid) for sid in store.ids()}
        self._closing = threading.Event()
        self._reaper = threading.Thread(target=self._reap, name="sessions-idle", daemon=True)
        self._reaper.start()

    def _read_entry(self, session_id: str) -> _Entry:
        try:
            summary = disk_summary(self.store, session_id)
            return _Entry(summary, owner=summary.get("owner"))
        except (StudioError, KeyError, TypeError, ValueError, OSError) as error:
            _log.warning("session %s is damaged: %s", session_id, error)
            return self._damaged(session_id, str(error))

    def _damaged(self, session_id: str, reason: str) -> _Entry:
        try:
            created = (self.store.root / session_id).stat().st_mtime
            owner = self.store.load_json(session_id, "session.json").get("owner")
        except (StudioError, OSError, AttributeError):
            created, owner = 0.0, None
        owner = owner if isinstance(owner, str) else None
        summary = {**damaged_summary(session_id, reason, created), "owner": owner}
        return _Entry(summary, owner=owner, damaged=reason)

    def _entry(self, session_id: str) -> _Entry:  # NotFound for an unknown id
        with self._lock:
            entry = self._entries.get(session_id) if isinstance(session_id, str) else None
        if entry is None:
            raise NotFound(f"session {str(session_id)[:40]!r} not found")
        return entry

    def list(self) -> list[dict[str, Any]]:
        """Summaries of every session, oldest first; none waits for a command (a snapshot is answered)."""
        with self._lock:
            entries = list(self._entries.values())
        summaries = [e.summary if e.session is None else e.session.summary() for e in entries]
        return sorted(summaries, key=lambda s: (s["created"], s["id"]))

    def summary(self, session_id: str) -> dict[str, Any]:
        """The listing's summary of one session, without opening it (:class:`NotFound` if unknown)."""
        entry = self._entry(session_id)
        session = entry.session
        return entry.summary if session is None else session.summary()

    def ids(self) -> list[str]:
        """Ids of every session, damaged ones included."""
        with self._lock:
            return list(self._entries)

    def owner(self, session_id: str) -> str | None:
        """The owner (the hash of its key) of session ``session_id``; None for a session without one
        (:class:`NotFound` for an unknown id)."""
        return self._entry(session_id).owner

    def _open(self, session_id: str) -> Session:
        return Session(self.store, session_id, recording=self.recording, rollout=self.rollout)

    def get(self, session_id: str) -> Session:
        """The session ``session_id``, opened if it was not (:class:`NotFound` for an unknown or malformed
        id, :class:`Conflict` for a damaged session, which can only be deleted)."""
        entry = self._entry(session_id)
        with entry.opening:
            if entry.session is None and entry.damaged is None:
                try:
                    entry.session = self._open(session_id)
                except (StudioError, KeyError, TypeError, ValueError, OSError) as error:
                    _log.warning("session %s cannot be opened: %s", session_id, error)
                    damaged = self._damaged(session_id, str(error))
                    entry.summary, entry.damaged = damaged.summary, damaged.damaged
            entry.used = time.monotonic()
            if entry.damaged is not None:
                raise Conflict(
                    f"session {session_id} is damaged ({entry.damaged}); it can only be deleted "
                    f"(DELETE /api/sessions/{session_id})"
                )
            assert entry.session is not None
            return entry.session

    def opened(self, session_id: str) -> Session | None:
        """The session ``session_id`` if it is open and nobody is opening or closing it, without waiting (None
        otherwise): for the event loop, which must not read a session from disk, nor wait for it."""
        with self._lock:
            entry = self._entries.get(session_id) if isinstance(session_id, str) else None
        if entry is None or not entry.opening.acquire(blocking=False):
            return None
        session = entry.session
        if session is not None:
            entry.used = time.monotonic()
        entry.opening.release()
        return session

    def usage(self) -> list[tuple[dict[str, Any], bool, float | None]]:
        """Each session's (summary, open now, last used [s since the epoch], None if unused since start)."""
        wall, now = time.time(), time.monotonic()
        with self._lock:
            entries = list(self._entries.values())
        return [
            (
                e.summary if e.session is None else e.session.summary(),
                e.session is not None,
                wall - (now - e.used) if e.used else None,
            )
            for e in entries
        ]

    def open_count(self) -> int:
        """How many sessions are open now."""
        with self._lock:
            return sum(e.session is not None for e in self._entries.values())

    def close_idle(self, idle_seconds: float | None = None) -> int:
        """Close the sessions unused for ``idle_seconds`` (default :attr:`idle_seconds`) that are not busy
        (:meth:`~studio.session.state.SessionState.busy`); return how many were closed."""
        limit = self.idle_seconds if idle_seconds is None else idle_seconds
        now, closed = time.monotonic(), 0
        with self._lock:
            entries = [e for e in self._entries.values() if e.session is not None]
        for entry in entries:
            with entry.opening:
                session = entry.session
                if session is None or now - entry.used < limit or session.busy():
                    continue
                if not session.lock.acquire(blocking=False):  # a command runs: it is in use
                    continue
                try:
                    entry.summary = session.summary()
                    session.close()
                    entry.session = None
                    closed += 1
                finally:
                    session.lock.release()
        return closed

    def _reap(self) -> None:
        while not self._closing.wait(max(1.0, min(self.idle_seconds / 4, 60.0))):
            try:
                self.close_idle()
            except Exception:  # the reaper must outlive any one session's failure
                _log.exception("closing idle sessions")

    def create(
        self, robot: str = "hoap3", arm: str = "right", task: str | None = "box", *, owner: str | None = None
    ) -> Session:
        """A new session (id generated by the store), with the task's default scene, belonging to ``owner``
        (the hash of an owner key, :func:`studio.api.owners.owner_of_key`; None: nobody's)."""
        check_choice(robot, ROBOTS, "robot")
        check_choice(arm, ("left", "right"), "arm")
        check_choice(task, (*TASKS, None), "task")
        meta = {"robot": robot, "arm": arm, "task": task, "scene": task_scene(task, robot, arm).to_dict()}
        session_id = self.store.create({**meta, "owner": owner})
        session = self._open(session_id)
        with self._lock:
            self._entries[session_id] = _Entry(
                session.summary(), owner=owner, session=session, used=time.monotonic()
            )
        session.announce()
        return session

    def watch_key(self, session_id: str) -> str:
        """The key of session ``session_id``'s read-only watch link: an HMAC of the id under the store's key
        (:meth:`studio.store.folder.Store.key`), so a watch link does not give away the id, which commands the
        session."""
        return hmac.new(self._key, session_id.encode(), hashlib.sha256).hexdigest()[:WATCH_KEY_LENGTH]

    def watched(self, key: str) -> Session:
        """The session whose :meth:`watch_key` is ``key`` (:class:`NotFound` if none)."""
        for session_id in self.ids():
            if isinstance(key, str) and hmac.compare_digest(self.watch_key(session_id), key):
                return self.get(session_id)
        raise NotFound("watch link: no session has this key (the session was deleted, or the link is wrong)")

    def delete(self, session_id: str) -> None:
        """Stop the session's jobs, close its recording and remove it from disk (damaged ones too)."""
        with self._lock:
            entry = self._entries.pop(session_id, None) if isinstance(session_id, str) else None
        if entry is None:
            raise NotFound(f"session {str(session_id)[:40]!r} not found")
        with entry.opening:
            if entry.session is not None:
                entry.session.close()
                entry.session = None
        self.store.delete(session_id)

    def export(self, session_id: str) -> bytes:
        """A single-file archive of the session (:meth:`studio.store.folder.Store.export`)."""
        with self.get(session_id).lock:
            return self.store.export(session_id)

    def import_archive(self, data: bytes, *, owner: str | None = None) -> Session:
        """Store an archive as a new session (checked by
        :func:`~studio.session.importing.check_archive_session`) and open it; its recording is rebuilt from
        its files; it belongs to ``owner``. On any failure nothing stays on disk."""

        def check(meta: dict[str, Any], members: Mapping[str, bytes]) -> None:
            check_archive_session(meta, members)
            meta["owner"] = owner  # the importer's, not the exporter's

        session_id = self.store.import_archive(data, check)
        try:
            session = self._open(session_id)
            rebuild_recording(session)
        except Exception as error:  # whatever a bad archive raises, it leaves nothing behind
            self.store.delete(session_id)
            raise InvalidInput(f"archive: not a valid session ({error})", field="archive") from None
        with self._lock:
            self._entries[session_id] = _Entry(
                session.summary(), owner=owner, session=session, used=time.monotonic()
            )
        return session

    def close(self) -> None:
        """Stop every running job (``interrupted``) and close every open session."""
        self._closing.set()
        with self._lock:
            entries = list(self._entries.values())
        for entry in entries:
            with entry.opening:
                if entry.session is not None:
                    entry.summary = entry.session.summary()
                    entry.session.close()
                    entry.session = None
