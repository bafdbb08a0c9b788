"""Events of a session, its background relearning jobs, and the adapter to the simulated-arm rollouts.

Every session command emits an :class:`Event` to its subscribers (the API's event stream, the browser
studio, the Rerun recorder). A :class:`RelearningJob` runs :func:`studio.learn.improve.registry.run` (NAC,
Taguchi or CMA-ES, thesis 4.5, 4.7) in its own worker thread, builds its relearning problem in that thread
(so any simulation it needs is owned by it), appends its trials to ``runs/<job>-trials.jsonl`` and rewrites
the small ``runs/<job>.json`` (status, best trial) after them, so the cost of a trial does not grow with the
run, and can be cancelled, keeping the best trial so far. The trials go to disk together, at most every
:data:`WRITE_INTERVAL` (in a thread beside the worker) and when the job ends: two writes a trial (with
their fsyncs) cost several times a kinematic trial; a crash loses at most the trials of the last interval
and of the write under way, and the job reads back interrupted.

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
from types import ModuleType
from typing import Any

import numpy as np

from studio.exceptions import StudioError
from studio.learn.improve.base import RelearningProblem, Trial
from studio.learn.improve.registry import run
from studio.session.events import Event as Event
from studio.session.events import EventBus as EventBus
from studio.session.events import record_event as record_event

_log = logging.getLogger(__name__)
ROLLOUT_MODULE = "studio.arm.rollout"
JOB_STATES = ("running", "done", "cancelled", "failed", "interrupted")
PRIVATE = ("best_hand_path", "best_params")
"""Fields of a job's state kept on disk but not in its public view."""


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


WRITE_INTERVAL = 0.25
"""Seconds between a running job's writes of its new trials and its state."""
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
        ``save(state)`` writes the job's state without its trials (a JSON-safe dict) to disk; called at the
        start, after new trials (at most every :data:`WRITE_INTERVAL`) and at the end.
    append : callable
        ``append(trials)`` adds trials (JSON-safe dicts, in order) to the job's trials on disk, before
        ``save``.
    emit : callable
        ``emit(kind, data, arrays)`` sends an event (``job_started``, ``trial``, ``job_done``).
    hand_path : callable
        Turns a trial's trajectory into a hand path (T, 3) for the recorder and the 3-D view.
    options : dict
        ``stop`` ("reached", "threshold", "convergence"), ``threshold`` (R_t), ``stop_if_first_succeeds``
        (and the older ``stop_on_success``, ``reward_threshold``) of
        :func:`~studio.learn.improve.registry.run`. The job reports the trials to the first reached trial, to
        R_t and to convergence.
    """

    def __init__(
        self,
        job_id: str,
        method: str,
        budget: int,
        seed: int,
        make_problem: Callable[[], RelearningProblem],
        save: Callable[[dict[str, Any]], None],
        append: Callable[[list[dict[str, Any]]], None],
        emit: Callable[[str, dict[str, Any], Mapping[str, np.ndarray]], None],
        hand_path: Callable[[np.ndarray], np.ndarray],
        options: Mapping[str, Any],
    ) -> None:
        self.cancel_event = threading.Event()
        self._lock = threading.Lock()
        self._interrupting = False
        self._make_problem, self._save, self._emit, self._hand_path = make_problem, save, emit, hand_path
        self._append = append
        self._unwritten: list[dict[str, Any]] = []
        self._written = time.monotonic()
        self._writer: threading.Thread | None = None  # the write under way beside the worker
        self._write_error: Exception | None = None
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
            "stop": options.get("stop"),
            "threshold": options.get("threshold"),
            "trials_to_reached": None,
            "trials_to_threshold": None,
            "trials_to_convergence": None,
            "created": time.time(),
            "finished": None,
        }
        self._thread = threading.Thread(target=self._work, name=f"relearning-{job_id}", daemon=True)

    @property
    def id(self) -> str:
        return str(self.state["id"])

    def start(self) -> None:
        """Write the job to disk, announce it and start the worker."""
        self._save(self.header())
        self._emit("job_started", self.public(), {})
        self._thread.start()

    def snapshot(self) -> dict[str, Any]:
        """A copy of the full state (what is on disk)."""
        with self._lock:
            return {**self.state, "trials": list(self.state["trials"])}

    def header(self) -> dict[str, Any]:
        """The state without its trials (``runs/<job>.json``; the trials are appended apart)."""
        with self._lock:
            return {**{k: v for k, v in self.state.items() if k != "trials"}, "trials_file": True}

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
            self._unwritten.append(entry)
        if self._write_error is not None:
            raise self._write_error
        if time.monotonic() - self._written >= WRITE_INTERVAL and self._writer is None:
            self._written = time.monotonic()
            self._writer = threading.Thread(target=self._write, name=f"write-{self.id}", daemon=True)
            self._writer.start()
        self._emit("trial", {"job": self.id, **entry}, {"hand_path": path})

    def _write(self) -> None:
        """Append the trials not yet on disk, then write the state (:data:`WRITE_INTERVAL`), in a thread
        beside the worker (the fsyncs wait on the disk, not on the run); an error ends the run."""
        try:
            self._append_unwritten()
            self._save(self.header())
        except Exception as error:  # raised in the worker at its next trial
            self._write_error = error
        finally:
            self._writer = None

    def _wait_for_write(self) -> None:
        """Let the write under way finish, so that the appends stay in order."""
        writer = self._writer
        if writer is not None:
            writer.join()

    def _append_unwritten(self) -> None:
        """Append the trials not yet on disk."""
        with self._lock:
            unwritten, self._unwritten = self._unwritten, []
        if unwritten:
            self._append(unwritten)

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
                stop=options.get("stop"),
                threshold=options.get("threshold"),
                stop_on_success=bool(options.get("stop_on_success", True)),
                reward_threshold=options.get("reward_threshold"),
                stop_if_first_succeeds=bool(options.get("stop_if_first_succeeds", False)),
                **METHOD_SETTINGS.get(self.state["method"], {}),
            )
            reason = result.reason
            with self._lock:
                self.state.update(
                    stop=result.stop,
                    threshold=result.threshold,
                    trials_to_reached=result.trials_to_reached,
                    trials_to_threshold=result.trials_to_threshold,
                    trials_to_convergence=result.trials_to_convergence,
                )
            if reason == "cancelled":
                status = "interrupted" if self._interrupting else "cancelled"
        except Exception as exc:  # A failed run is reported in the job, never lost in the thread.
            _log.exception("relearning job %s failed", self.id)
            status, error = "failed", f"{type(exc).__name__}: {exc}"
        self._wait_for_write()
        if self._write_error is not None and status != "failed":  # the last write beside the run failed
            status, error = "failed", f"{type(self._write_error).__name__}: {self._write_error}"
        ending = {"status": status, "reason": reason, "error": error, "finished": time.time()}
        try:  # On disk before the job reads as ended.
            self._append_unwritten()
            self._save({**self.header(), **ending})
        finally:
            with self._lock:
                self.state.update(ending)
            self._emit("job_done", self.public(), {})
