"""The relearning jobs of one session: those this process runs and those read from ``runs/<job>.json``
(state and best trial) and ``runs/<job>-trials.jsonl`` (one trial a line, appended as the job runs).

At most one job runs per session at a time. A job that was running when the process died is read back as
``interrupted`` (and written so); the best trial of every job is kept. Every file is checked against
:class:`~studio.session.records.JobRecord` when it is read.
"""

from __future__ import annotations

import secrets
import threading
from collections.abc import Callable, Iterable, Mapping
from typing import Any

import numpy as np

from studio.exceptions import Conflict, InvalidInput, NotFound
from studio.learn.improve.base import RelearningProblem
from studio.session.job import PRIVATE, RelearningJob
from studio.session.records import check_job_record
from studio.sim.robot import Arm
from studio.store.folder import Store


def new_job_id() -> str:
    """A fresh job id: 8 lowercase hex digits."""
    return secrets.token_hex(4)


def interrupted(state: Mapping[str, Any]) -> dict[str, Any]:
    """A job state read from disk: one still ``running`` (its process died) becomes ``interrupted``."""
    out = dict(state)
    if out.get("status") == "running":
        out.update(status="interrupted", reason="the studio stopped while the job ran")
    return out


def state_file(job_id: str) -> str:
    """The job's state: ``runs/<job>.json``."""
    return f"runs/{job_id}.json"


def trials_file(job_id: str) -> str:
    """The job's trials, one JSON line each: ``runs/<job>-trials.jsonl``."""
    return f"runs/{job_id}-trials.jsonl"


def read_job(store: Store, session_id: str, job_id: str) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(state as stored, state as the studio sees it)`` of job ``job_id``: its trials joined in, checked,
    ``running`` read as ``interrupted`` (:func:`interrupted`)."""
    stored = store.load_json(session_id, state_file(job_id))
    state = dict(stored) if isinstance(stored, dict) else stored
    if isinstance(state, dict) and state.pop("trials_file", False):
        state["trials"] = store.load_json_lines(session_id, trials_file(job_id))
    check_job_record(state, f"{session_id}/{state_file(job_id)}")
    if state["id"] != job_id:
        raise InvalidInput(f"{session_id}/{state_file(job_id)}: id {state['id']!r} is not {job_id!r}")
    return stored, interrupted(state)


def trial_hand_path(arm: Arm, trajectory: np.ndarray) -> np.ndarray:
    """A trial's hand path (T, 3): the trajectory itself, or the forward kinematics (3.1) of its joint
    angles (T, n); empty (0, 3) for any other shape."""
    if trajectory.ndim == 2 and trajectory.shape[1] == 3:
        return trajectory
    if trajectory.ndim == 2 and trajectory.shape[1] == arm.n:
        return np.array([arm.hand_position(q) for q in trajectory])
    return np.zeros((0, 3))


class SessionJobs:
    """The jobs of session ``session_id`` in ``store``; ``job_ids`` are those its ``session.json`` lists."""

    def __init__(self, store: Store, session_id: str, job_ids: Iterable[str]) -> None:
        self.store, self.session_id = store, session_id
        self._lock = threading.Lock()  # guards the two dicts: reads come from other threads
        self.running: dict[str, RelearningJob] = {}
        self.past: dict[str, dict[str, Any]] = {}
        for job_id in job_ids:
            stored, state = read_job(store, session_id, job_id)
            self.past[job_id] = state
            if state["status"] != stored["status"]:
                store.save_json(session_id, state_file(job_id), {**stored, **_status(state)})

    def ids(self) -> list[str]:
        """Every job id, those read from disk first."""
        with self._lock:
            return [*self.past, *self.running]

    def any_running(self) -> bool:
        """True while a job of this session runs."""
        with self._lock:
            jobs = list(self.running.values())
        return any(job.running() for job in jobs)

    def check_no_running(self) -> None:
        """Raise :class:`Conflict` if a job is running (one relearning run per session at a time)."""
        with self._lock:
            jobs = list(self.running.values())
        for job in jobs:
            if job.running():
                raise Conflict(
                    f"relearning job {job.id} is running: wait for it or cancel it "
                    f"(DELETE .../relearning/{job.id}) before starting another"
                )

    def start(
        self,
        method: str,
        budget: int,
        seed: int,
        *,
        make_problem: Callable[[], RelearningProblem],
        emit: Callable[[str, dict[str, Any], Mapping[str, np.ndarray]], None],
        hand_path: Callable[[np.ndarray], np.ndarray],
        options: Mapping[str, Any],
        save_session: Callable[[], None],
    ) -> dict[str, Any]:
        """Start a :class:`~studio.session.job.RelearningJob` and ``save_session()`` (which lists it); on
        failure
        the job is cancelled and forgotten. Returns its public state."""
        job_id = new_job_id()
        while job_id in self.running or job_id in self.past:
            job_id = new_job_id()
        job = RelearningJob(
            job_id,
            method,
            budget,
            seed,
            make_problem=make_problem,
            save=lambda state: self.store.save_json(self.session_id, state_file(job_id), state),
            append=lambda trials: self.store.append_json_lines(self.session_id, trials_file(job_id), trials),
            emit=emit,
            hand_path=hand_path,
            options=options,
        )
        with self._lock:
            self.running[job_id] = job
        try:
            job.start()
            save_session()
        except BaseException:
            with self._lock:
                del self.running[job_id]
            job.cancel()
            raise
        return job.public()

    def get(self, job_id: str) -> dict[str, Any]:
        """State of a job: status, trials, best reward, success (:class:`NotFound` if unknown)."""
        with self._lock:
            job, past = self.running.get(job_id), self.past.get(job_id)
        if job is not None:
            return job.public()
        if past is not None:
            return {k: v for k, v in past.items() if k not in PRIVATE}
        raise NotFound(f"relearning job {str(job_id)[:20]!r} not found in session {self.session_id}")

    def list(self) -> list[dict[str, Any]]:
        """Every job, oldest first."""
        return sorted((self.get(j) for j in self.ids()), key=lambda j: j["created"])

    def cancel(self, job_id: str) -> dict[str, Any]:
        """Cancel a running job (it stops before its next trial); the best trial so far is kept."""
        self.get(job_id)
        with self._lock:
            job = self.running.get(job_id)
        return job.cancel() if job is not None else self.get(job_id)

    def interrupt(self) -> None:
        """Stop the running jobs for a shutdown (they end as ``interrupted``)."""
        with self._lock:
            jobs = list(self.running.values())
        for job in jobs:
            if job.running():
                job.interrupt()


def _status(state: Mapping[str, Any]) -> dict[str, Any]:
    return {"status": state["status"], "reason": state.get("reason")}
