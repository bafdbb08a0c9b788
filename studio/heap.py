"""glibc's malloc, tuned for a server that runs for a term (issue 12's soak).

A session's MuJoCo model and data are blocks of megabytes, its training and reproduction arrays many
smaller ones; sessions come and go all day. :func:`cap_malloc_arenas` and :func:`fix_mmap_threshold` are
set once before the server's threads start; :func:`trim_heap` hands the free pages inside the heap back to
the system after a long command or a closed session. Off glibc each one does nothing and returns False.
"""

from __future__ import annotations

import ctypes
import os
import threading
import time

MALLOC_ARENAS = 2
"""glibc malloc arenas of the server (``MALLOC_ARENA_MAX``; glibc's default is 8 per core), see
:func:`cap_malloc_arenas`."""
MMAP_THRESHOLD = 1 << 20
"""Bytes from which glibc's malloc maps a block of its own, unmapped when freed (``MALLOC_MMAP_THRESHOLD_``),
see :func:`fix_mmap_threshold`."""
TRIM_EVERY = 1.0
"""Seconds between two :func:`trim_heap` passes at most (a pass over a 600 MB heap takes about a ms)."""
_M_MMAP_THRESHOLD, _M_ARENA_MAX = -3, -8  # mallopt's parameter numbers, from glibc's malloc.h
_trimmed = {"at": -float("inf")}
_trim_lock = threading.Lock()


def _libc() -> ctypes.CDLL | None:
    try:
        return ctypes.CDLL("libc.so.6")
    except OSError:
        return None


def cap_malloc_arenas(arenas: int = MALLOC_ARENAS) -> bool:
    """Let glibc's malloc keep at most ``arenas`` arenas, before the server's worker threads start: with
    one arena per worker thread, the memory freed by a deleted session stays scattered over the arenas and
    RSS grows. ``$MALLOC_ARENA_MAX``, when set, is left to rule. Returns True when the cap was set."""
    return _mallopt("MALLOC_ARENA_MAX", _M_ARENA_MAX, arenas)


def fix_mmap_threshold(threshold: int = MMAP_THRESHOLD) -> bool:
    """Let glibc's malloc map every block of ``threshold`` bytes or more on its own, and unmap it when it is
    freed. A session's MuJoCo data is two such blocks (a 14 MB arena and a 5 MB buffer for HOAP-3, and its
    model another 5 MB). By default glibc raises the threshold to the size of the last large block freed,
    up to 32 MB, so after the first session is deleted these blocks come from the heap; freed in its middle
    they stay mapped, and a new one that fits no gap grows the heap by about 20 MB. Setting the threshold
    also ends its raising. ``$MALLOC_MMAP_THRESHOLD_``, when set, is left to rule. Returns True when set."""
    return _mallopt("MALLOC_MMAP_THRESHOLD_", _M_MMAP_THRESHOLD, threshold)


def trim_heap(every: float = TRIM_EVERY) -> bool:
    """glibc's ``malloc_trim(0)``: give the free pages of every arena back to the system, also those
    between live blocks, which ``free`` keeps mapped. Skipped (False) if another thread is trimming or the
    last pass was under ``every`` seconds ago; True when a pass ran."""
    libc = _libc()
    if libc is None or not hasattr(libc, "malloc_trim"):
        return False
    if not _trim_lock.acquire(blocking=False):
        return False
    try:
        now = time.monotonic()
        if now - _trimmed["at"] < every:
            return False
        libc.malloc_trim(0)
        _trimmed["at"] = time.monotonic()
        return True
    finally:
        _trim_lock.release()


def _mallopt(variable: str, parameter: int, value: int) -> bool:
    """glibc's ``mallopt(parameter, value)`` unless the environment ``variable`` sets it; True when set."""
    if os.environ.get(variable):
        return False
    libc = _libc()
    if libc is None or not hasattr(libc, "mallopt"):
        return False
    return libc.mallopt(parameter, value) == 1
