"""The on-disk store of sessions: schema-versioned JSON and .npz under ``sessions/<id>/``, written atomically.

Layout of one session (names are checked against :data:`RELPATH_PATTERN`; user text never becomes a path)::

    sessions/<id>/session.json            schema_version, robot, arm, task, scene, settings, model, jobs
    sessions/<id>/demonstrations/<k>.npz  one array bundle per demonstration (arrays + JSON metadata inside)
    sessions/<id>/model.json              the trained model (GMM.to_dict() and friends)
    sessions/<id>/runs/<job>.json         one relearning run
    sessions/<id>/recording.rrd           the Rerun recording (studio.store.record)

Every write goes through :func:`studio.store.files.atomic_write`, so a crash leaves either the old file or
the new one, never half of one; archives are packed and checked by :mod:`studio.store.archive`. Files in an
archive or on disk are validated when read; a bad file raises :class:`InvalidInput` naming it and nothing is
overwritten. What a crash leaves (``.deleted-*``, ``.import-*`` directories, ``.tmp-*`` files) is removed
when the store opens.
"""

from __future__ import annotations

import builtins
import os
import re
import secrets
import shutil
import time
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from studio.exceptions import InvalidInput, NotFound
from studio.store.archive import ARCHIVE_SUFFIXES, install_directory, pack_archive, read_archive
from studio.store.codec import MIGRATIONS as MIGRATIONS
from studio.store.codec import SCHEMA_VERSION as SCHEMA_VERSION
from studio.store.codec import decode_array_bundle, dumps_json, encode_array_bundle, loads_json_lines, migrate
from studio.store.codec import loads_json as loads_json
from studio.store.files import RELPATH_PATTERN, append_line, fsync_dir
from studio.store.files import atomic_write as atomic_write
from studio.store.files import check_relpath as check_relpath
from studio.store.upkeep import KEY_FILE, folder_key, remove_leftovers

SESSION_FILE = "session.json"
ID_PATTERN = re.compile(r"[0-9a-f]{12}")


def default_root() -> Path:
    """The sessions directory: ``$STUDIO_SESSIONS`` if set, else ``./sessions``."""
    return Path(os.environ.get("STUDIO_SESSIONS") or "sessions")


def check_id(session_id: object) -> str:
    """Return ``session_id`` if it is a well-formed id (12 hex digits), else raise :class:`NotFound`."""
    if not isinstance(session_id, str) or not ID_PATTERN.fullmatch(session_id):
        raise NotFound(f"session id {str(session_id)[:40]!r} is not a session id (12 lowercase hex digits)")
    return session_id


class Store:
    """Sessions on disk under ``root`` (default :func:`default_root`).

    Parameters
    ----------
    root : Path or None
        Directory holding one sub-directory per session; created if missing.
    max_file_bytes : int, default 64 MiB
        Largest single file accepted in an archive (and largest array bundle read).
    max_archive_bytes : int, default 256 MiB
        Largest archive accepted by :meth:`import_archive`, and the cap on its total uncompressed size.
    max_array_elements : int, default 10_000_000
        Largest array accepted in an array bundle.
    """

    def __init__(
        self,
        root: Path | None = None,
        *,
        max_file_bytes: int = 64 << 20,
        max_archive_bytes: int = 256 << 20,
        max_array_elements: int = 10_000_000,
    ) -> None:
        self.root = Path(root) if root is not None else default_root()
        self.root.mkdir(parents=True, exist_ok=True)
        remove_leftovers(self.root)
        self.max_file_bytes = max_file_bytes
        self.max_archive_bytes = max_archive_bytes
        self.max_array_elements = max_array_elements

    def key(self) -> bytes:
        """A random key kept in the folder (:func:`studio.store.upkeep.folder_key`): the studio signs its
        watch links with it, so they survive a restart."""
        return folder_key(self.root / KEY_FILE)

    # --- sessions -------------------------------------------------------------------------------------------
    def create(self, meta: Mapping[str, Any]) -> str:
        """Create a session whose session.json holds ``meta`` (plus id, times, version); return its id."""
        while True:
            session_id = secrets.token_hex(6)
            try:
                (self.root / session_id).mkdir()
                break
            except FileExistsError:
                continue
        now = time.time()
        self.save_meta(session_id, {**meta, "id": session_id, "created": now})
        return session_id

    def ids(self) -> list[str]:
        """Ids of every session directory holding a session.json, sorted."""
        return sorted(
            p.name
            for p in self.root.iterdir()
            if ID_PATTERN.fullmatch(p.name) and (p / SESSION_FILE).is_file()
        )

    def list(self) -> list[dict[str, Any]]:
        """The session.json of every readable session, oldest first (unreadable ones are skipped)."""
        metas = []
        for session_id in self.ids():
            try:
                metas.append(self.load_meta(session_id))
            except InvalidInput:
                continue
        return sorted(metas, key=lambda m: (m.get("created", 0.0), m["id"]))

    def exists(self, session_id: object) -> bool:
        """True if ``session_id`` is a well-formed id naming a stored session."""
        return (
            isinstance(session_id, str)
            and ID_PATTERN.fullmatch(session_id) is not None
            and (self.root / session_id / SESSION_FILE).is_file()
        )

    def session_dir(self, session_id: str) -> Path:
        """The directory of an existing session; :class:`NotFound` for a malformed or unknown id."""
        directory = self.root / check_id(session_id)
        if not (directory / SESSION_FILE).is_file():
            raise NotFound(f"session {session_id!r} not found")
        return directory

    def load_meta(self, session_id: str) -> dict[str, Any]:
        """Read session.json, migrated to :data:`SCHEMA_VERSION`."""
        return migrate(self.load_json(session_id, SESSION_FILE), f"{session_id}/{SESSION_FILE}")

    def save_meta(self, session_id: str, meta: Mapping[str, Any]) -> None:
        """Write session.json atomically, stamping ``schema_version``, ``id`` and ``updated``."""
        check_id(session_id)
        if not (self.root / session_id).is_dir():
            raise NotFound(f"session {session_id!r} not found")
        full = {**meta, "schema_version": SCHEMA_VERSION, "id": session_id, "updated": time.time()}
        self._write_capped(
            self.root / session_id / SESSION_FILE, dumps_json(full, SESSION_FILE), SESSION_FILE
        )

    def delete(self, session_id: str) -> None:
        """Delete a session: renamed out of sight first (atomic), then removed."""
        directory = self.session_dir(session_id)
        trash = self.root / f".deleted-{session_id}-{secrets.token_hex(4)}"
        os.replace(directory, trash)
        fsync_dir(self.root)
        shutil.rmtree(trash, ignore_errors=True)

    # --- files ----------------------------------------------------------------------------------------------
    def path_of(self, session_id: str, relpath: str) -> Path:
        """Absolute path of ``relpath`` in the session; raises if the name or the resolved path is outside."""
        directory = self.session_dir(session_id).resolve()
        path = (directory / check_relpath(relpath)).resolve()
        if not path.is_relative_to(directory):
            raise InvalidInput(f"file name {relpath!r} leads outside the session", field="relpath")
        return path

    def files(self, session_id: str, under: str | None = None) -> builtins.list[str]:
        """Relative paths of the session's files (optionally only those in directory ``under``), sorted."""
        directory = self.session_dir(session_id)
        names = (p.relative_to(directory).as_posix() for p in directory.rglob("*") if p.is_file())
        return sorted(
            n for n in names if RELPATH_PATTERN.fullmatch(n) and (under is None or n.startswith(f"{under}/"))
        )

    def _writable(self, session_id: str, relpath: str, suffix: str) -> Path:
        if not relpath.endswith(suffix):
            raise InvalidInput(f"file name {relpath!r} must end in {suffix}", field="relpath")
        path = self.path_of(session_id, relpath)
        path.parent.mkdir(exist_ok=True)
        return path

    def save_json(self, session_id: str, relpath: str, obj: Any) -> None:
        """Write ``obj`` as JSON to ``relpath`` (a ``.json`` name) atomically."""
        path = self._writable(session_id, relpath, ".json")
        self._write_capped(path, dumps_json(obj, relpath), relpath)

    def _write_capped(self, path: Path, data: bytes, name: str) -> None:
        """Atomically write ``data``, refusing files over the cap an archive import would refuse."""
        if len(data) > self.max_file_bytes:
            raise InvalidInput(f"{name}: {len(data)} bytes, at most {self.max_file_bytes}", field=name)
        atomic_write(path, lambda f: f.write(data))

    def append_json_line(self, session_id: str, relpath: str, obj: Any) -> None:
        """Append ``obj`` as one JSON line to ``relpath`` (a ``.jsonl`` name), on disk before it returns."""
        path = self._writable(session_id, relpath, ".jsonl")
        append_line(path, dumps_json(obj, relpath).replace(b"\n", b""))

    def append_json_lines(self, session_id: str, relpath: str, objs: Iterable[Any]) -> None:
        """Append each of ``objs`` as one JSON line to ``relpath`` (a ``.jsonl`` name), in one write, on disk
        before it returns."""
        lines = [dumps_json(obj, relpath).replace(b"\n", b"") for obj in objs]
        if lines:
            append_line(self._writable(session_id, relpath, ".jsonl"), b"\n".join(lines))

    def load_json_lines(self, session_id: str, relpath: str) -> builtins.list[Any]:
        """The JSON lines of ``relpath``; an unfinished last line (a crash while appending) is left out."""
        return loads_json_lines(self._read(session_id, relpath), f"{session_id}/{relpath}")

    def load_json(self, session_id: str, relpath: str) -> Any:
        """Read the JSON file ``relpath``; :class:`NotFound` if absent, :class:`InvalidInput` if corrupted."""
        return loads_json(self._read(session_id, relpath), f"{session_id}/{relpath}")

    def save_array_bundle(
        self, session_id: str, relpath: str, arrays: Mapping[str, Any], meta: Mapping[str, Any]
    ) -> None:
        """Write ``arrays`` and the JSON metadata ``meta`` as one ``.npz`` file, atomically.

        The metadata travels inside the archive as the string array ``__meta__`` so that arrays and metadata
        are replaced together. Arrays must be numeric, bool or str, finite and within the size cap.
        """
        path = self._writable(session_id, relpath, ".npz")
        self._write_capped(path, encode_array_bundle(arrays, meta, relpath, self.max_array_elements), relpath)

    def load_array_bundle(
        self, session_id: str, relpath: str
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Read an array bundle written by :meth:`save_array_bundle`: ``(arrays, meta)``, validated."""
        return self.parse_array_bundle(self._read(session_id, relpath), f"{session_id}/{relpath}")

    def parse_array_bundle(
        self, data: bytes, name: str, *, require_meta: bool = True
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """:func:`studio.store.codec.decode_array_bundle` under this store's caps."""
        return decode_array_bundle(
            data,
            name,
            max_bytes=self.max_file_bytes,
            max_elements=self.max_array_elements,
            require_meta=require_meta,
        )

    def delete_file(self, session_id: str, relpath: str) -> None:
        """Remove one file of a session; :class:`NotFound` if it is not there."""
        path = self.path_of(session_id, relpath)
        if not path.is_file():
            raise NotFound(f"{session_id}/{relpath} not found")
        path.unlink()
        fsync_dir(path.parent)

    def _read(self, session_id: str, relpath: str) -> bytes:
        path = self.path_of(session_id, relpath)
        try:
            return path.read_bytes()
        except FileNotFoundError:
            raise NotFound(f"{session_id}/{relpath} not found") from None

    # --- archives -------------------------------------------------------------------------------------------
    def export(self, session_id: str) -> bytes:
        """A zip archive of the session's JSON and .npz files (names relative to the session directory)."""
        return pack_archive(
            {
                relpath: self._read(session_id, relpath)
                for relpath in self.files(session_id)
                if relpath.endswith(ARCHIVE_SUFFIXES)
            }
        )

    def import_archive(
        self, data: bytes, check: Callable[[dict[str, Any], dict[str, bytes]], None] | None = None
    ) -> str:
        """Validate an archive made by :meth:`export` and store it as a new session; return the new id.

        Checked: the archive itself as :func:`studio.store.archive.read_archive` says, every JSON parses,
        every .npz loads without pickle with finite arrays, session.json has a known schema version, and
        ``check(meta, members)`` (the session's own checks) passes. On any failure nothing is written.
        """
        members = read_archive(
            data, SESSION_FILE, max_file_bytes=self.max_file_bytes, max_archive_bytes=self.max_archive_bytes
        )
        meta = migrate(loads_json(members.pop(SESSION_FILE), SESSION_FILE), f"archive {SESSION_FILE}")
        for name, content in members.items():
            if name.endswith(".json"):
                loads_json(content, f"archive member {name}")
            elif name.endswith(".jsonl"):
                loads_json_lines(content, f"archive member {name}")
            else:
                self.parse_array_bundle(content, f"archive member {name}", require_meta=False)
        if check is not None:
            check(meta, members)
        session_id = secrets.token_hex(6)
        meta = {**meta, "imported_from": meta.get("id"), "id": session_id, "updated": time.time()}
        install_directory(self.root / session_id, {**members, SESSION_FILE: dumps_json(meta, SESSION_FILE)})
        return session_id
