"""One lock for the heavy packages that threads import on first use (SciPy's spatial tools, Rerun).

Two threads importing one package at once can be handed its partially initialised module: CPython breaks
the import deadlock it sees, and ``scipy.spatial``'s submodules import each other. ``studio serve``'s
warm-up thread (:func:`studio.serve.warm_kernels`) and the first session's recorder met this way and the
request answered 500. Both import under :data:`HEAVY`; the lock is re-entrant, so a nested import is fine.
"""

from __future__ import annotations

import threading

HEAVY = threading.RLock()
"""Held while a thread imports a heavy package on first use."""
