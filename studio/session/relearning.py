"""Relearning jobs: NAC (4.5), Taguchi (4.7) or CMA-ES in a worker thread; their state,
cancelling.

One group of :class:`~studio.session.session.Session`'s commands, on the shared state of
:class:`~studio.session.state.SessionState`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from studio.exceptions import InvalidInput, ModelError, NotFound
from studio.learn.improve.base import STOPS
from studio.session.checks import check_choice, check_integer, start_angles
from studio.session.jobs import trial_hand_path
from studio.session.practice import TrialPaths, practice_view, situation, stored_trial_paths
from studio.session.state import MAX_BUDGET, RELEARNING_METHODS, SessionState
from studio.sim.robot import load_robot


class RelearningCommands(SessionState):
    """The session's relearning commands."""

    def start_relearning(
        self,
        method: str = "taguchi",
        budget: int = 30,
        seed: int = 0,
        start: Mapping[str, Any] | None = None,
        stop_on_success: bool = True,
        reward_threshold: float | None = None,
        stop_if_first_succeeds: bool = False,
        stop: str | None = None,
        threshold: float | None = None,
    ) -> dict[str, Any]:
        """Start relearning in a worker thread (NAC 4.5, Taguchi 4.7, CMA-ES); :class:`Conflict` if one runs.

        The problem is ``rollout.relearning_problem`` for the scene (the box task with its obstacles); the
        stopping options are those of :func:`studio.learn.improve.registry.run`: ``stop`` "reached" |
        "threshold" | "convergence" (None: the older ``stop_on_success`` / ``reward_threshold``) and
        ``threshold`` R_t (None: the task's, -35 for the box).
        Returns the job ``{id, status, ...}`` at once; progress comes as ``trial`` events, then ``job_done``.
        """
        with self._lock:
            self._idle("relearning")
            check_choice(method, RELEARNING_METHODS, "method")
            check_integer(budget, "budget", 1, MAX_BUDGET)
            check_integer(seed, "seed", 0)
            if reward_threshold is not None and not np.isfinite(reward_threshold):
                raise InvalidInput("reward_threshold: a finite number or null", field="reward_threshold")
            if stop is not None:
                check_choice(stop, STOPS, "stop")
            if threshold is not None and not np.isfinite(threshold):
                raise InvalidInput("threshold: a finite reward R_t or null", field="threshold")
            self.jobs.check_no_running()
            if self.model is None:
                raise ModelError("relearning: train a model first (Teach in the studio, POST .../model)")
            arm = load_robot(self.robot).arm(self.arm)
            q0 = self._clear_start(start_angles(start, arm))
            kwargs = self._rollout_inputs()
            paths = TrialPaths(self.store, self.id, lambda kind, data, arrays: self._emit(kind, data, arrays))
            job = self.jobs.start(
                method,
                budget,
                seed,
                make_problem=self._problem_maker(kwargs, q0, seed),
                emit=paths.emit,
                hand_path=lambda trajectory: trial_hand_path(arm, trajectory),
                options={
                    "stop_on_success": bool(stop_on_success),
                    "reward_threshold": reward_threshold,
                    "stop_if_first_succeeds": bool(stop_if_first_succeeds),
                    "stop": stop,
                    "threshold": threshold,
                },
                save_session=self._save,
            )
            # What the job practises: once it succeeds, "ds" from this start in this scene plays its best.
            self.practice = {"job": job["id"], "method": method, **situation(self.scene, q0, self.model_info)}
            self._trial_paths = {job["id"]: paths}
            self._save()
            return job

    def _problem_maker(self, kwargs: dict[str, Any], q0: np.ndarray | None, seed: int) -> Any:
        """The job's ``make_problem``: the previous job's problem again when what it was built from is the
        same (the rollout adapter, model, scene, demonstrations, start and seed), else a new one, built in
        the job's thread and kept for the next job (building one costs ~0.15 s: the world, its collision
        model, the goal posture). Jobs of a session run one at a time, so the kept one is never shared."""
        build = self.rollout.relearning_problem
        key = (build, id(kwargs["model"]), self.scene, tuple(sorted(map(str, self.demonstrations))), seed,
               None if q0 is None else np.asarray(q0, float).tobytes())  # fmt: skip
        kept = getattr(self, "_kept_problem", None)
        if kept is not None and kept[0] == key:
            return lambda: kept[2]

        def make() -> Any:
            problem = build(**kwargs, start=q0, seed=seed)
            self._kept_problem = (key, kwargs["model"], problem)  # the model held: its id stays its own
            return problem

        return make

    def forget_practice(self) -> dict[str, Any]:
        """Go back to the taught model: the practice no longer plays "ds" (the job and its trials stay)."""
        with self._lock:
            if self.practice is not None:
                self.practice = None
                self._save()
                self._emit("practice_forgotten", {})
            return self.summary()

    def practice_details(self) -> dict[str, Any]:
        """The practice (:func:`~studio.session.practice.practice_view`) with its job's trials and the best
        trial's hand path (T, 3) [m], what the studio redraws after a reload; :class:`NotFound` without."""
        with self._lock:
            view = practice_view(self.practice, self._job_state, self.scene.to_dict(), self.model_info)
            if view is None or self.practice is None:
                raise NotFound(f"session {self.id} has no practice: start a relearning job first")
            job_id = self.practice["job"]
            state = self._job_state(job_id) or {}
            running = self._trial_paths.get(job_id)
            paths = running.views() if running else stored_trial_paths(self.store, self.id, job_id)
            return {
                **view,
                "trials": state.get("trials", []),
                "best_hand_path": state.get("best_hand_path"),
                "trial_paths": paths,
            }

    def job(self, job_id: str) -> dict[str, Any]:
        """State of a relearning job: status, trials, best reward, success (:class:`NotFound` if unknown)."""
        with self._lock:
            return self.jobs.get(job_id)

    def list_jobs(self) -> list[dict[str, Any]]:
        """Every relearning job of the session, oldest first."""
        with self._lock:
            return self.jobs.list()

    def cancel_job(self, job_id: str) -> dict[str, Any]:
        """Cancel a running job (it stops before its next trial); the best trial so far is kept."""
        return self.jobs.cancel(job_id)
