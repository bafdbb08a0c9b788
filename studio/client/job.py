"""A relearning job seen from Python: progress callbacks and :meth:`Job.wait`."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

from studio.client.results import RelearningResult
from studio.session.job import Event
from studio.session.session import Session

Progress = Callable[[int, int, dict[str, Any]], None]
"""``progress(done, total, trial)``: ``done`` trials of the budget ``total``; ``trial`` has index, reward,
success and exploratory."""


class Job:
    """A relearning job running in the session's worker thread (:meth:`studio.Session.relearn`).

    Listens to the session's events from before the job starts, so no trial is missed; progress callbacks
    are called from the worker thread and must return quickly.
    """

    def __init__(
        self, session: Session, start: Callable[[], dict[str, Any]], budget: int, progress: Progress | None
    ) -> None:
        self._session, self.budget = session, int(budget)
        self.id: str | None = None
        self._lock = threading.Lock()
        self._trials: list[dict[str, Any]] = []
        self._listeners: list[Progress] = [progress] if progress is not None else []
        self._done = threading.Event()
        self._ended: set[str] = set()  # jobs whose end was announced before start() gave this one's id
        self._unsubscribe = session.subscribe(self._on_event)
        try:
            state = start()
        except BaseException:
            self._unsubscribe()
            raise
        with self._lock:
            self.id, self.method = str(state["id"]), str(state["method"])
            ended = self.id in self._ended
        if ended or state["status"] != "running":
            self._finish()

    def _on_event(self, event: Event) -> None:
        # One job runs per session at a time, so every trial seen here is this job's, even those that
        # arrive before start() has returned the id.
        if event.kind == "trial":
            with self._lock:
                self._trials.append(dict(event.data))
                done, listeners = len(self._trials), list(self._listeners)
            for listener in listeners:
                listener(done, self.budget, dict(event.data))
        elif event.kind == "job_done":
            # The previous job's end can be announced after its state reads as ended, while this one's id
            # is not known yet: only this job's own end finishes it.
            with self._lock:
                if self.id is None:
                    self._ended.add(str(event.data.get("id")))
                    return
                mine = self.id == event.data.get("id")
            if mine:
                self._finish()

    def _finish(self) -> None:
        self._unsubscribe()
        self._done.set()

    @property
    def state(self) -> dict[str, Any]:
        """The job's state now (status, trials, best reward, success), as the HTTP API answers it."""
        return self._session.job(str(self.id))

    @property
    def done(self) -> bool:
        """Whether the job has ended (done, cancelled, failed or interrupted)."""
        return self._done.is_set() or self.state["status"] != "running"

    def wait(self, timeout: float | None = None, progress: Progress | None = None) -> RelearningResult:
        """Block until the job ends; ``progress(done, total, trial)`` is called for each trial (those that
        already ran first). :class:`TimeoutError` after ``timeout`` seconds (the job goes on)."""
        if progress is not None:
            with self._lock:
                seen = list(self._trials)
                self._listeners.append(progress)
            for k, trial in enumerate(seen, 1):
                progress(k, self.budget, trial)
        deadline = None if timeout is None else time.monotonic() + timeout
        try:
            while not self.done:  # the event, and the state as a fallback (a job that ended very early)
                left = None if deadline is None else deadline - time.monotonic()
                if left is not None and left <= 0:
                    raise TimeoutError(f"relearning job {self.id}: still running after {timeout} s")
                self._done.wait(0.5 if left is None else min(0.5, left))
        finally:
            if progress is not None:
                with self._lock:
                    self._listeners.remove(progress)
        return RelearningResult.from_state(self.state)

    def cancel(self) -> RelearningResult:
        """Stop before the next trial (the best trial so far is kept) and return the result."""
        self._session.cancel_job(str(self.id))
        return self.wait()

    def __repr__(self) -> str:
        return f"<Job {self.id} {self.method} {'done' if self.done else 'running'}>"
