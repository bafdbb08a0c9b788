"""Long commands in a bounded pool of their own (issue 12, Build 4: reads never wait for a command).

Auto-demonstrations, uploads and imports (each demonstration checked), training, reproductions, a
relearning start and a change of robot run in worker threads limited to :data:`COMMAND_THREADS` at once;
reads, short commands (a drag target, a keep, a delete) and the reads that wait for a session's lock use
starlette's default pool (40 threads), which long commands never fill. Long commands of one session queue
on the event loop (an ``asyncio.Lock`` per session) before they take a thread, so a session busy with a
long command holds one of the pool's threads, not all of them.
"""

from __future__ import annotations

import asyncio
import weakref
from collections.abc import Callable
from functools import partial
from typing import Any, TypeVar

import anyio.to_thread
from anyio import CapacityLimiter
from fastapi import Request

from studio.heap import trim_heap
from studio.session.session import Session

T = TypeVar("T")
COMMAND_THREADS = 2
"""Long commands running at once, all sessions together (the cores of a classroom's laptop: more would
only share them, and the GIL, with the event loop that answers reads)."""


class CommandPool:
    """The limiter of the long commands' threads and the queue of each session's long commands; made by
    the app's lifespan, on its event loop (:func:`run_command` finds it in ``app.state.commands``)."""

    def __init__(self, threads: int = COMMAND_THREADS) -> None:
        self.limiter = CapacityLimiter(threads)
        self._queues: weakref.WeakKeyDictionary[Session, asyncio.Lock] = weakref.WeakKeyDictionary()

    def queue(self, session: Session | None) -> asyncio.Lock | None:
        """The queue of ``session``'s long commands (None: a command of no session)."""
        if session is None:
            return None
        queue = self._queues.get(session)
        if queue is None:
            queue = self._queues[session] = asyncio.Lock()
        return queue

    async def run(self, session: Session | None, func: Callable[..., T], *args: Any, **kwargs: Any) -> T:
        """``func(*args, **kwargs)`` in a worker thread of the pool, after ``session``'s earlier long
        commands."""
        queue = self.queue(session)
        command = partial(_then_trim, func, *args, **kwargs)
        if queue is None:
            return await anyio.to_thread.run_sync(command, limiter=self.limiter)
        async with queue:
            return await anyio.to_thread.run_sync(command, limiter=self.limiter)


def _then_trim(func: Callable[..., T], *args: Any, **kwargs: Any) -> T:
    """``func(*args, **kwargs)``, then the heap's free pages back to the system (:func:`trim_heap`): a long
    command frees tens of megabytes of arrays, which glibc would keep mapped between live blocks."""
    try:
        return func(*args, **kwargs)
    finally:
        trim_heap()


async def run_command(
    request: Request, session: Session | None, func: Callable[..., T], *args: Any, **kwargs: Any
) -> T:
    """Run a long command of ``session`` (None: of none) in the app's :class:`CommandPool`."""
    pool: CommandPool = request.app.state.commands
    return await pool.run(session, func, *args, **kwargs)
