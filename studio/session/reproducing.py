"""Reproductions: chapter 3's IK methods and chapters 4-5's dynamical systems, on the
demonstrator or on an imitator robot (3.4.1).

One group of :class:`~studio.session.session.Session`'s commands, on the shared state of
:class:`~studio.session.state.SessionState`.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from typing import Any

import numpy as np

from studio.arm.ds_model import as_ds_model
from studio.exceptions import InvalidInput, ModelError, NotFound, StudioError
from studio.learn.reproduce import reproduce
from studio.session.checks import check_choice, plain_start_error, start_angles, start_refusal
from studio.session.data import (
    evaluate,
    reproduction_record,
    task_goal,
)
from studio.session.files import (
    prune_reproductions,
    save_reproduction,
)
from studio.session.practice import (
    PRACTISED_METHOD,
    TAUGHT,
    best_parameters,
    playing,
    replay,
    situation,
)
from studio.session.state import (
    IMITATOR_METHODS,
    MAX_REPRODUCTIONS,
    REPRODUCTION_METHODS,
    SIM_METHODS,
    SessionState,
)
from studio.session.teaching import training_set
from studio.sim.arm_collision import borrowed_world
from studio.sim.robot import ROBOTS, load_robot
from studio.sim.world import World
from studio.tasks.lessons import get_lesson

START_TRIES = 60
"""Postures tried near the demonstrations' start when it lies in a learner's object (:meth:`_clear_start`)."""
START_NUDGE = 0.1
"""Standard deviation of the first nudge of the demonstrations' start [rad]; it grows with each try."""


class ReproductionCommands(SessionState):
    """The session's reproducing commands."""

    def reproduce(
        self, method: str = "gamma-ik", start: Mapping[str, Any] | None = None, imitator: str | None = None
    ) -> dict[str, Any]:
        """Reproduce the task in the current scene and play it back on the simulated arm.

        ``method``: "gamma-ik" (3.33-3.40), "constraint-ik" (3.47), or "ds", "potential-field",
        "learned-ds" (chapters 4-5, from :mod:`studio.arm.rollout`). ``start``: ``{"joint_angles": (n,)}`` of
        the reproducing arm or None (the weighted compromise of the frames at t = 0). ``imitator``: a robot
        other than the session's (the demonstrator) reproduces the retargeted task on its own arm, in the
        scene rescaled to its workspace (:class:`~studio.arm.imitation.Imitations`; methods
        :data:`IMITATOR_METHODS`); None or the session's robot: the demonstrator. Returns the trajectory,
        the cost H (3.29) and H per frame of the robot that reproduced, success and the distance the
        simulated hand ended from the goal.
        """
        with self._lock:
            self._idle("reproducing")
            check_choice(method, REPRODUCTION_METHODS, "method")
            imitator = None if imitator in (None, self.robot) else imitator
            if imitator is not None:
                check_choice(imitator, ROBOTS, "imitator")
                if method not in IMITATOR_METHODS:
                    raise InvalidInput(
                        f"imitator: {imitator!r} reproduces with the methods {list(IMITATOR_METHODS)}, not "
                        f"{method!r} (the dynamical systems run on the demonstrator {self.robot!r})",
                        field="imitator",
                    )
            if self.model is None:
                raise ModelError("reproduce: train a model first (Teach in the studio, POST .../model)")
            robot = imitator or self.robot
            arm = load_robot(robot).arm(self.arm)
            q0 = start_angles(start, arm)
            if imitator is None:
                q0 = self._clear_start(q0)
            model, scene = self.model, self.scene
            if imitator is not None:
                demonstrator = load_robot(self.robot).arm(self.arm)
                model, scene = self._imitations.task(
                    imitator, demonstrator, self.demonstrations, self.scene, self.model, self.model_info or {}
                )
            played = TAUGHT
            if imitator is None and method == PRACTISED_METHOD:
                played = playing(self.practice, self._job_state, situation(self.scene, q0, self.model_info))
            try:
                if played != TAUGHT:  # the practice's best trial, replayed on its own problem
                    problem = self.rollout.relearning_problem(**self._rollout_inputs(), start=q0, seed=0)
                    result = replay(problem, best_parameters(self.practice, self._job_state))
                elif method in SIM_METHODS:
                    inputs = self._rollout_inputs()
                    result = self.rollout.reproduce_ds(**inputs, method=method, start=q0, seed=0)
                else:
                    objects = {o.name: o.position for o in scene}
                    result = reproduce(
                        model, {self.arm: arm}, None if q0 is None else {self.arm: q0}, objects, method
                    )
            except InvalidInput as error:  # a start in contact, said in the learner's words
                plain = plain_start_error(error, self.scene)
                if plain is error:
                    raise
                raise plain from error
            world = self.world() if imitator is None else World(robot, self.arm, scene)
            judge = None if self.task is None else get_lesson(self.task).judge
            outcome = evaluate(world, result, task_goal(self.task, scene, model), judge)
            r = self._next_reproduction
            view = {
                "id": r, "method": method, "arm": self.arm, "robot": robot, "imitator": imitator,
                "played": played,
            }  # fmt: skip
            if imitator is None:
                self.method = method
            view, arrays = reproduction_record(view, result, outcome)
            save_reproduction(self.store, self.id, view, arrays)
            self._next_reproduction = r + 1
            self.reproductions = [*self.reproductions, view][-MAX_REPRODUCTIONS:]
            self._save()
            prune_reproductions(self.store, self.id, self.reproductions[0]["id"])
            full = {
                **view,
                "joint_names": list(arm.joint_names),
                **{k: v.tolist() for k, v in arrays.items()},
            }
            self._emit("reproduction", {**view, "joint_names": full["joint_names"]}, arrays)
            return full

    def practised_from(self, start: Mapping[str, Any] | None = None) -> str:
        """Which model the demonstrator's "ds" plays from ``start`` (as :meth:`reproduce` takes it) in the
        scene now: "practised: <method>, job <id>" while a successful practice holds there, else "taught"
        (also when that start is refused)."""
        with self._lock:
            if self.model is None:
                return TAUGHT
            try:
                q0 = self._clear_start(start_angles(start, load_robot(self.robot).arm(self.arm)))
            except InvalidInput:
                return TAUGHT
            return playing(self.practice, self._job_state, situation(self.scene, q0, self.model_info))

    def _clear_start(self, q0: np.ndarray | None) -> np.ndarray | None:
        """Where the demonstrator starts, clear of the table and the learner's objects.

        ``q0`` (the learner's start) when the arm touches nothing there, else the refusal in plain words
        (:func:`~studio.session.checks.start_refusal`). For None: None while the demonstrations' start (the
        DS's, 4.3) is clear; when it is not, the nearest clear demonstration's first posture, else that start
        nudged (seeded, so the same situation gives the same start, and a kept practice still holds).
        """
        with borrowed_world(self.robot, self.arm, self.scene) as (world, collision):
            if q0 is not None:
                touching = collision.contact_at(q0)
                if touching is not None:
                    raise start_refusal(touching, self.scene)
                return q0
            inputs, arm = self._rollout_inputs(), world.arm
            try:
                ds = as_ds_model(inputs["model"], inputs["demonstrations"], self.task or "box")
            except StudioError:
                return None  # no DS start to check: the method's own start
            default = np.clip(ds.start_posture, arm.lower, arm.upper)
            touching = collision.contact_at(default)
            if touching is None:
                return None
            firsts = [np.clip(d.joint_angles[0], arm.lower, arm.upper) for d in inputs["demonstrations"]]
            firsts.sort(key=lambda q: float(np.linalg.norm(q - default)))
            rng = np.random.default_rng(0)
            nudged = (
                np.clip(default + rng.normal(0.0, START_NUDGE * (1 + k / 10), arm.n), arm.lower, arm.upper)
                for k in range(START_TRIES)
            )
            for q in itertools.chain(firsts, nudged):
                if collision.contact_at(q) is None:
                    return np.asarray(q, float)
            raise start_refusal(touching, self.scene)

    def list_reproductions(self) -> list[dict[str, Any]]:
        """The kept reproductions (the last :data:`MAX_REPRODUCTIONS`), oldest first, without their arrays."""
        with self._lock:
            return [dict(view) for view in self.reproductions]

    def reproduction(self, r: int) -> dict[str, Any]:
        """Reproduction ``r`` as :meth:`reproduce` returned it, read back from disk."""
        with self._lock:
            kept = [view["id"] for view in self.reproductions]
            if r not in kept:
                raise NotFound(f"reproduction {r} not found; reproductions kept: {kept}")
            arrays, view = self.store.load_array_bundle(self.id, f"reproductions/{r}.npz")
            arm = load_robot(view["robot"]).arm(view["arm"])
            return {
                **view,
                "joint_names": list(arm.joint_names),
                **{k: v.tolist() for k, v in arrays.items()},
            }

    def _rollout_inputs(self) -> dict[str, Any]:
        """What :mod:`studio.arm.rollout` needs besides the method, the start and the seed: the
        demonstrations the model was trained on, as the session's arm sees them (3.4.1)."""
        keys = [k for k in (self.model_info or {}).get("demonstrations", []) if k in self.demonstrations]
        keys = keys or sorted(self.demonstrations)
        return {
            "robot": self.robot,
            "arm": self.arm,
            "scene": self.scene,
            "demonstrations": training_set(self.demonstrations, keys, self.robot, self.arm),
            "model": self.ds_model if self.ds_model is not None else self.model,
        }

    # --- commands: relearning ----------------------------------------------------------------------------
