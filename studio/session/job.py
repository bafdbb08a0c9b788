"""Events of a session, its background relearning jobs, and the adapter to the simulated-arm rollouts.

Every session command emits an :class:`Event` to its subscribers (the API's event stream, the browser
studio, the Rerun recorder). A :class:`RelearningJob` runs :func:`studio.learn.improve.registry.run` (NAC,
Taguchi or CMA-ES, thesis 4.5, 4.7) in its own worker thread, builds its relearning problem in that thread
(so any simulation it needs is owned by it), writes ``runs/<job>.json`` after every trial, and can be
cancelled, keeping the best trial so far.

The methods that need the simulated arm ("ds", "potential-field", "learned-ds" reproductions and the
relearning problem of the box task with obstacles) come from :mod:`studio.arm.rollout` through
:class:`RolloutAdapter`, which imports it when first used.
"""

from __future__ import annotations

import importlib
import logging
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any

import numpy as np

from studio.exceptions import StudioError
from studio.learn.improve.base import RelearningProblem, Trial
from studio.learn.improve.registry import run
from studio.store.record import Recorder

_log = logging.getLogger(__name__)
ROLLOUT_MODULE = "studio.arm.rollout"
JOB_STATES = ("running", "done", "cancelled", "failed", "interrupted")
PRIVATE = ("best_hand_path", "best_params")
"""Fields of a job's state kept on disk but not in its public view."""


@dataclass(frozen=True)
class Event:
    """Something that happened in a session.

    Attributes
    ----------
    kind : str
        ``session_configured``, ``scene_changed``, ``demonstration_recorded``, ``demonstration_deleted``,
        ``recording_started``, ``model_trained``, ``reproduction``, ``job_started``, ``trial``, ``job_done``.
    session : str
        Session id.
    data : dict
        JSON-safe payload (what the API's event stream sends).
    arrays : mapping of str to ndarray
        Trajectories for the 3-D view and the recorder (not sent over the event stream).
    time : float
        Wall clock [s since the epoch].
    """

    kind: str
    session: str
    data: dict[str, Any]
    arrays: Mapping[str, np.ndarray] = field(default_factory=dict)
    time: float = field(default_factory=time.time)


Subscriber = Callable[[Event], None]


class EventBus:
    """Callbacks called, in subscription order, with every event; a failing callback is logged and kept."""

    def __init__(self) -> None:
        self._subscribers: list[Subscriber] = []
        self._lock = threading.Lock()

    def subscribe(self, callback: Subscriber) -> Callable[[], None]:
        """Add ``callback``; return a function that removes it."""
        with self._lock:
            self._subscribers.append(callback)

        def unsubscribe() -> None:
            with self._lock:
                if callback in self._subscribers:
                    self._subscribers.remove(callback)

        return unsubscribe

    def emit(self, event: Event) -> None:
        """Call every subscriber with ``event`` (from the calling thread; they must not block)."""
        with self._lock:
            subscribers = list(self._subscribers)
        for callback in subscribers:
            try:
                callback(event)
            except Exception:
                _log.exception("event subscriber failed on %s", event.kind)


class RolloutAdapter:
    """The simulated-arm methods of :mod:`studio.arm.rollout`, imported when first used.

    Expected there (keyword arguments)::

        reproduce_ds(*, robot: str, arm: str, scene: Scene, demonstrations: list[Demonstration],
                     model: TaskModel, method: str, start: np.ndarray | None, seed: int) -> Reproduction
            method in "ds", "potential-field", "learned-ds"; returns an object with t (T,), joint_angles
            (T, n), hand_path (T, 3), gripper (T,), H (float), H_per_frame (dict), gamma (float | None),
            like studio.learn.reproduce.Reproduction.
        relearning_problem(*, robot: str, arm: str, scene: Scene, demonstrations: list[Demonstration],
                           model: TaskModel, start: np.ndarray | None, seed: int) -> RelearningProblem
            the box task with the scene's obstacles; Trial.trajectory is the hand path (T, 3) (or the
            joint angles (T, n)). Called in the job's own thread.
    """

    def function(self, name: str) -> Callable[..., Any]:
        """``studio.arm.rollout.<name>``, or :class:`StudioError` saying which methods need it."""
        try:
            module: ModuleType | None = importlib.import_module(ROLLOUT_MODULE)
        except ModuleNotFoundError as error:
            if error.name != ROLLOUT_MODULE:
                raise
            module = None
        if not callable(getattr(module, name, None)):
            raise StudioError(
                f"methods 'ds', 'potential-field', 'learned-ds' and relearning need {ROLLOUT_MODULE}."
                f"{name}, which this installation lacks; use method 'gamma-ik' or 'constraint-ik'"
            )
        return getattr(module, name)

    def reproduce_ds(self, **kwargs: Any) -> Any:
        """``studio.arm.rollout.reproduce_ds(**kwargs)``."""
        return self.function("reproduce_ds")(**kwargs)

    def relearning_problem(self, **kwargs: Any) -> RelearningProblem:
        """``studio.arm.rollout.relearning_problem(**kwargs)``."""
        return self.function("relearning_problem")(**kwargs)


METHOD_SETTINGS: dict[str, dict[str, Any]] = {
    # On the box task, action-space exploration with the angle test alone had not updated the policy after
    # 400 episodes; parameter-space exploration with an update forced every 30 episodes solves it in ~50-200.
    "nac": {"exploration": "parameter", "max_episodes": 30},
}
"""Settings of each relearning method for the simulated arm's reaching problem (the rest are defaults)."""


class RelearningJob:
    """One relearning run of a session in its own worker thread.

    Parameters
    ----------
    job_id, method, budget, seed : as given to :func:`studio.learn.improve.registry.run`
    make_problem : callable
        Builds the :class:`RelearningProblem`; called in the worker thread.
    save : callable
        ``save(state)`` writes the job's state (a JSON-safe dict) to disk; called after every trial.
    emit : callable
        ``emit(kind, data, arrays)`` sends an event (``job_started``, ``trial``, ``job_done``).
    hand_path : callable
        Turns a trial's trajectory into a hand path (T, 3) for the recorder and the 3-D view.
    options : dict
        ``stop_on_success``, ``reward_threshold`` and ``stop_if_first_succeeds`` of
        :func:`~studio.learn.improve.registry.run`.
    """

    def __init__(
        self,
        job_id: str,
        method: str,
        budget: int,
        seed: int,
        make_problem: Callable[[], RelearningProblem],
        save: Callable[[dict[str, Any]], None],
        emit: Callable[[str, dict[str, Any], Mapping[str, np.ndarray]], None],
        hand_path: Callable[[np.ndarray], np.ndarray],
        options: Mapping[str, Any],
    ) -> None:
        self.cancel_event = threading.Event()
        self._lock = threading.Lock()
        self._interrupting = False
        self._make_problem, self._save, self._emit, self._hand_path = make_problem, save, emit, hand_path
        self.state: dict[str, Any] = {
            "id": job_id,
            "method": method,
            "budget": budget,
            "seed": seed,
            "options": dict(options),
            "status": "running",
            "reason": None,
            "error": None,
            "trials": [],
            "best_reward": None,
            "success": False,
            "best_trial": None,
            "best_hand_path": None,
            "best_params": None,
            "created": time.time(),
            "finished": None,
        }
        self._thread = threading.Thread(target=self._work, name=f"relearning-{job_id}", daemon=True)

    @property
    def id(self) -> str:
        return str(self.state["id"])

    def start(self) -> None:
        """Write the job to disk, announce it and start the worker."""
        self._save(self.snapshot())
        self._emit("job_started", self.public(), {})
        self._thread.start()

    def snapshot(self) -> dict[str, Any]:
        """A copy of the full state (what is on disk)."""
        with self._lock:
            return {**self.state, "trials": list(self.state["trials"])}

    def public(self) -> dict[str, Any]:
        """The state without the best trajectory and parameters."""
        return {k: v for k, v in self.snapshot().items() if k not in PRIVATE}

    def running(self) -> bool:
        return self.state["status"] == "running"

    def cancel(self, timeout: float = 30.0) -> dict[str, Any]:
        """Ask the worker to stop before its next trial and wait for it; the best trial so far is kept."""
        self.cancel_event.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout)
        return self.public()

    def interrupt(self, timeout: float = 30.0) -> None:
        """Stop the worker for a shutdown: the job ends as ``interrupted`` (as after a crash)."""
        with self._lock:
            self._interrupting = True
        self.cancel(timeout)

    def _on_trial(self, trial: Trial) -> None:
        path = self._hand_path(np.asarray(trial.trajectory, float))
        entry = {
            "index": int(trial.index),
            "reward": float(trial.reward),
            "success": bool(trial.success),
            "exploratory": bool(trial.exploratory),
        }
        with self._lock:
            self.state["trials"].append(entry)
            best = self.state["best_trial"]
            old = None if best is None else self.state["trials"][best]
            if not trial.exploratory and (
                old is None or (entry["success"], entry["reward"]) > (old["success"], old["reward"])
            ):
                self.state.update(
                    best_trial=entry["index"],
                    best_reward=entry["reward"],
                    success=entry["success"],
                    best_hand_path=path.tolist(),
                    best_params=np.asarray(trial.params, float).tolist(),
                )
        self._save(self.snapshot())
        self._emit("trial", {"job": self.id, **entry}, {"hand_path": path})

    def _work(self) -> None:
        status, reason, error = "done", None, None
        try:
            problem = self._make_problem()
            options = self.state["options"]
            result = run(
                self.state["method"],
                problem,
                self.state["budget"],
                self.state["seed"],
                on_trial=self._on_trial,
                cancel=self.cancel_event,
                stop_on_success=bool(options.get("stop_on_success", True)),
                reward_threshold=options.get("reward_threshold"),
                stop_if_first_succeeds=bool(options.get("stop_if_first_succeeds", False)),
                **METHOD_SETTINGS.get(self.state["method"], {}),
            )
            reason = result.reason
            if reason == "cancelled":
                status = "interrupted" if self._interrupting else "cancelled"
        except Exception as exc:  # A failed run is reported in the job, never lost in the thread.
            _log.exception("relearning job %s failed", self.id)
            status, error = "failed", f"{type(exc).__name__}: {exc}"
        with self._lock:
            self.state.update(status=status, reason=reason, error=error, finished=time.time())
        try:
            self._save(self.snapshot())
        finally:
            self._emit("job_done", self.public(), {})


def record_event(recorder: Recorder, event: Event) -> None:
    """Log ``event`` in the session's Rerun recording (a subscriber of every session)."""
    data, arrays = event.data, event.arrays
    if event.kind != "trial":
        recorder.log_command(f"{event.kind}: {_brief(data)}")
    if event.kind == "scene_changed":
        recorder.log_scene(data["objects"])
    elif event.kind == "demonstration_recorded":
        recorder.log_demonstration(
            data["index"], arrays["t"], data["joint_names"], arrays["joint_angles"], arrays["hand_path"]
        )
    elif event.kind == "model_trained":
        for frame in (key.removesuffix("/means") for key in arrays if key.endswith("/means")):
            recorder.log_gmm(frame, arrays[f"{frame}/means"], arrays[f"{frame}/covariances"])
            recorder.log_gmr(frame, arrays["t"], arrays[f"{frame}/gmr_mean"], arrays[f"{frame}/gmr_cov"])
    elif event.kind == "reproduction":
        recorder.log_reproduction(
            f"{data['id']}-{data['method']}",
            arrays["t"],
            arrays["simulated_hand_path"],
            arrays["joint_angles"],
            data["success"],
            data["H"],
            data["joint_names"],
        )
    elif event.kind == "trial":
        recorder.log_trial(data["job"], data["index"], data["reward"], data["success"], arrays["hand_path"])


def _brief(data: Mapping[str, Any]) -> str:
    keys = ("id", "index", "method", "status", "reason", "success", "H", "best_reward", "trials")
    parts = []
    for key in keys:
        value = data.get(key)
        if isinstance(value, list):
            value = len(value)
        if value is not None:
            parts.append(f"{key}={value:.4g}" if isinstance(value, float) else f"{key}={value}")
    return ", ".join(parts)
