"""The state every command of a session shares: robot, arm, task, scene, demonstrations, model, jobs.

Every command validates its input, changes the state, writes it to the :class:`~studio.store.folder.Store`
before
it returns (a demonstration is on disk the moment it ends) and emits an :class:`~studio.session.job.Event`.
Nothing is half-applied: new files are written first and ``session.json``, which lists them, last.

Threads: a per-session re-entrant lock serialises every command, and with it every use of the session's
:class:`~studio.sim.world.World`: the thread holding the lock owns the simulation. A relearning job runs in
its own worker thread on a problem it builds there, so the session answers while it runs. Reads of the
summary never wait for a command: they answer the snapshot taken after the last change (:meth:`summary`).

Files of a session (under ``sessions/<id>/``): ``session.json``, ``demonstrations/<k>.npz``, ``model.json``,
``reproductions/<r>.npz``, ``runs/<job>.json``, ``recording.rrd`` (see :mod:`studio.store.folder`).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Mapping
from functools import partial
from typing import Any

import numpy as np

from studio.arm.ds_model import DSModel
from studio.arm.imitation import Imitations
from studio.exceptions import Conflict, InvalidInput
from studio.lazy_imports import HEAVY
from studio.learn.reproduce import TaskModel
from studio.session.checks import check_choice
from studio.session.data import default_start
from studio.session.files import (
    load_demonstrations,
    load_models,
)
from studio.session.job import Event, EventBus, RolloutAdapter, record_event
from studio.session.jobs import SessionJobs
from studio.session.practice import TrialPaths, job_state
from studio.session.records import check_session_record
from studio.session.teaching_summary import DEFAULT_METHOD, teaching_fields
from studio.sim.robot import ROBOTS, load_robot
from studio.sim.scene import Scene, place
from studio.sim.world import World
from studio.store.folder import Store
from studio.tasks import TASKS as TASK_REGISTRY
from studio.tasks.lessons import get_lesson

TASKS: tuple[str, ...] = tuple(TASK_REGISTRY)
MAX_BUDGET = 10_000  # the thesis capped its runs at 10 000 trials (4.6.1)
REPRODUCTION_METHODS = ("gamma-ik", "constraint-ik", "ds", "potential-field", "learned-ds")
SIM_METHODS = ("ds", "potential-field", "learned-ds")
IMITATOR_METHODS = ("gamma-ik", "constraint-ik")
"""Methods that reproduce on an imitator robot other than the demonstrator (chapter 3, 3.4.1)."""
RELEARNING_METHODS = ("nac", "taguchi", "cmaes")
MAX_REPRODUCTIONS = 50
"""Reproductions kept per session (the oldest are removed)."""
JOB_WORKER_EVENTS = ("trial", "job_done")
"""Events a relearning job's worker emits, without the session's lock."""
DRAG_STEP = 0.05
"""Simulated time a drag target advances the arm by default [s] (the browser sends targets at 20 Hz)."""


class SessionState:
    """One learner's world. Build it with :class:`SessionManager`; every public method is a command.

    Commands return JSON-safe dicts (what the API answers) and raise :class:`~studio.exceptions.InvalidInput`
    (bad value), :class:`~studio.exceptions.Conflict` (a command that conflicts with the state),
    :class:`~studio.exceptions.NotFound` or :class:`~studio.exceptions.ModelError` (train first).
    """

    def __init__(self, store: Store, session_id: str, *, recording: bool = True, rollout: Any = None) -> None:
        self.store, self.id = store, session_id
        self.rollout = rollout if rollout is not None else RolloutAdapter()
        self._lock = threading.RLock()
        self.events = EventBus()
        meta = check_session_record(store.load_meta(session_id), f"{session_id}/session.json")
        try:
            self.robot, self.arm, self.task = meta["robot"], meta["arm"], meta.get("task")
            check_choice(self.robot, ROBOTS, "robot")
            check_choice(self.arm, ("left", "right"), "arm")
            check_choice(self.task, (*TASKS, None), "task")
            self.scene = place(Scene.from_dict(meta["scene"]), load_robot(self.robot))
            self.created = float(meta.get("created", time.time()))
            self._next_demo = int(meta.get("next_demonstration", 0))
            self._next_reproduction = int(meta.get("next_reproduction", 0))
            self.reproductions: list[dict[str, Any]] = list(meta.get("reproductions", []))
            self.model_info: dict[str, Any] | None = meta.get("model")
            self.owner: str | None = meta.get("owner")
            self.record_each_drag = meta.get("record_each_drag", True)
            variant = meta.get("variant")
            self.variant: str | None = (
                None if self.task is None else get_lesson(self.task).check_variant(variant)
            )
            self.method: str = meta.get("method", DEFAULT_METHOD)
            check_choice(self.method, REPRODUCTION_METHODS, "method")
            self.checks: dict[int, dict[str, Any]] = {int(k): v for k, v in meta.get("checks", {}).items()}
            self.practice: dict[str, Any] | None = meta.get("practice")
            if not isinstance(self.record_each_drag, bool):
                raise TypeError(f"record_each_drag: {self.record_each_drag!r}, expected true or false")
        except (KeyError, TypeError, ValueError) as error:
            raise InvalidInput(f"{session_id}/session.json: {error}", field="session.json") from None
        self.demonstrations = load_demonstrations(store, session_id, meta.get("demonstrations", []))
        self.deleted = load_demonstrations(store, session_id, meta.get("deleted_demonstrations", []))
        """Demonstrations deleted in this session, kept on disk until restored (undo)."""
        self.model: TaskModel | None = None
        self.ds_model: DSModel | None = None
        if self.model_info is not None:
            self.model, self.ds_model = load_models(store, session_id)
        self.jobs = SessionJobs(store, session_id, meta.get("jobs", []))
        self._world: World | None = None
        self._imitations = Imitations()
        self._trial_paths: dict[str, TrialPaths] = {}
        """The running (or last) job's trial paths, before and while they are written."""
        self._recording, self._recording_since = False, 0.0
        with HEAVY:  # not beside the server's warm-up (:mod:`studio.lazy_imports`)
            from studio.store.record import Recorder  # rerun (0.6 s) imported with the first session

        self.recorder = Recorder(store.path_of(session_id, "recording.rrd"), session_id, enabled=recording)
        # The recorder, not ``self``: a callback holding the session would make a cycle (session -> bus ->
        # callback -> session) that only the cyclic collector frees, and deleted sessions piled up.
        self.events.subscribe(partial(record_event, self.recorder))
        self._snapshot = self._summary_now()

    # --- state -----------------------------------------------------------------------------------------
    def _meta(self) -> dict[str, Any]:
        return {
            "robot": self.robot,
            "arm": self.arm,
            "task": self.task,
            "scene": self.scene.to_dict(),
            "created": self.created,
            "demonstrations": sorted(self.demonstrations),
            "next_demonstration": self._next_demo,
            "next_reproduction": self._next_reproduction,
            "reproductions": self.reproductions,
            "model": self.model_info,
            "jobs": self.jobs.ids(),
            "record_each_drag": self.record_each_drag,
            "variant": self.variant,
            "method": self.method,
            "checks": {str(k): v for k, v in sorted(self.checks.items())},
            "deleted_demonstrations": sorted(self.deleted),
            "practice": self.practice,
            "owner": self.owner,
        }

    def _job_state(self, job_id: str) -> dict[str, Any] | None:
        """Job ``job_id``'s full state, with its best parameters (None if unknown)."""
        return job_state(self.jobs, job_id)

    def _save(self) -> None:
        self.store.save_meta(self.id, self._meta())

    def _emit(self, kind: str, data: dict[str, Any], arrays: Mapping[str, np.ndarray] | None = None) -> None:
        if kind not in JOB_WORKER_EVENTS:  # a command's event: it holds the lock, the state is whole
            self._snapshot = self._summary_now()
        self.events.emit(Event(kind, self.id, data, dict(arrays or {})))

    def subscribe(self, callback: Callable[[Event], None]) -> Callable[[], None]:
        """Call ``callback(event)`` on every event of this session; returns the unsubscribe function."""
        return self.events.subscribe(callback)

    def world(self) -> World:
        """The session's simulated world (built on first use); call it only while holding :attr:`lock`."""
        if self._world is None:
            self._world = World(self.robot, self.arm, self.scene)
            default_start(self._world)  # the hand above the table, not the hanging home pose
        return self._world

    @property
    def lock(self) -> threading.RLock:
        """The lock that serialises the session's commands and its simulation."""
        return self._lock

    def summary(self) -> dict[str, Any]:
        """Robot, arm, task, scene, counts, model summary and jobs, without waiting for a running command:
        while one holds the lock, the snapshot taken at its last change (jobs are always current)."""
        if self._lock.acquire(blocking=False):
            try:
                self._snapshot = self._summary_now()
            finally:
                self._lock.release()
        return {**self._snapshot, "jobs": self.jobs.list()}

    def busy(self) -> bool:
        """True while a demonstration is being recorded, a job runs or someone (a browser) follows the
        session's events: the manager keeps such a session open."""
        return self._recording or self.jobs.any_running() or self.events.count() > 1

    def _summary_now(self) -> dict[str, Any]:
        with self._lock:
            return {
                "id": self.id,
                "robot": self.robot,
                "arm": self.arm,
                "task": self.task,
                "created": self.created,
                "scene": self.scene_view(),
                "demonstrations": sorted(self.demonstrations),
                "recording": self._recording,
                "model": self.model_info,
                "reproductions": len(self.reproductions),
                "record_each_drag": self.record_each_drag,
                **teaching_fields(self._meta(), self._job_state),
                "owner": self.owner,
            }

    def scene_view(self) -> dict[str, Any]:
        """The objects on the table."""
        return {"objects": [o.to_dict() for o in self.scene]}

    def _idle(self, what: str) -> None:
        if self._recording:
            raise Conflict(f"a demonstration is being recorded: stop it (recording/stop) before {what}")
