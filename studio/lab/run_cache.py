"""The finished jobs of a sweep, kept on disk so that an interrupted sweep continues where it stopped.

Each finished job is one JSON line of ``runs.jsonl`` in the experiment's output folder: its key (a digest of
its function, arguments and seed), name, seed, value, wall and CPU time. A line is written, flushed and
synced before the sweep moves on, so a kill loses at most the jobs still running; a torn last line is
skipped on reading. Delete the file to start the sweep over.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any

import numpy as np

CACHE_NAME = "runs.jsonl"
"""The cache's file name inside an experiment's output folder."""


def _plain(value: Any) -> Any:
    """numpy scalars and arrays as plain JSON values."""
    if isinstance(value, np.generic | np.ndarray):
        return value.tolist()
    raise TypeError(f"a cached job's value must be JSON data, got {type(value).__name__}")


def as_json(value: Any) -> Any:
    """``value`` as it comes back from the cache (tuples as lists, numpy as plain numbers)."""
    return json.loads(json.dumps(value, default=_plain))


def job_key(fn: Any, kwargs: dict, seed: int) -> str:
    """A digest of the job's function, arguments and seed: a cached value is reused only for the same."""
    text = json.dumps(
        {"fn": f"{fn.__module__}.{fn.__qualname__}", "kwargs": kwargs, "seed": int(seed)},
        sort_keys=True,
        default=_plain,
    )
    return hashlib.sha256(text.encode()).hexdigest()


class RunCache:
    """The cache of finished jobs at ``path`` (created on the first :meth:`add`)."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self._done: dict[str, dict] = {}
        text = self.path.read_text() if self.path.exists() else ""
        self._torn = bool(text) and not text.endswith("\n")
        for line in text.splitlines():
            try:
                record = json.loads(line)
            except json.JSONDecodeError:
                continue  # a line torn by a kill
            self._done[record["key"]] = record

    def __len__(self) -> int:
        return len(self._done)

    def get(self, key: str) -> dict | None:
        """The record of the job with ``key`` (value, wall_s, cpu_s), or None."""
        return self._done.get(key)

    def add(self, key: str, name: str, seed: int, value: Any, wall_s: float, cpu_s: float) -> None:
        """Append one finished job, on disk before this returns."""
        record = {
            "key": key,
            "name": name,
            "seed": int(seed),
            "value": value,
            "wall_s": wall_s,
            "cpu_s": cpu_s,
        }
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with self.path.open("a") as f:
            if self._torn:
                f.write("\n")
                self._torn = False
            f.write(json.dumps(record, default=_plain) + "\n")
            f.flush()
            os.fsync(f.fileno())
        self._done[key] = record
