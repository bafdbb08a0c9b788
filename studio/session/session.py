"""A learner's session: robot, arm, task, scene, demonstrations, trained model, reproductions and relearning.

Every command validates its input, changes the state, writes it to the :class:`~studio.store.folder.Store`
before
it returns (a demonstration is on disk the moment it ends) and emits an :class:`~studio.session.job.Event`.
Nothing is half-applied: new files are written first and ``session.json``, which lists them, last.

Threads: a per-session re-entrant lock serialises every command, and with it every use of the session's
:class:`~studio.sim.world.World`: the thread holding the lock owns the simulation. A relearning job runs in
its
own worker thread on a problem it builds there, so the session answers while it runs.

Files of a session (under ``sessions/<id>/``): ``session.json``, ``demonstrations/<k>.npz``, ``model.json``,
``reproductions/<r>.npz``, ``runs/<job>.json``, ``recording.rrd`` (see :mod:`studio.store.folder`).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from studio.arm.ds_model import DSModel, fit_ds_model
from studio.arm.imitation import Imitations
from studio.demos.demonstration import Demonstration
from studio.exceptions import Conflict, InvalidInput, ModelError, NotFound
from studio.learn.reproduce import TaskModel, fit_task_model, reproduce
from studio.session.checks import check_alphas, check_choice, check_components, check_integer, start_angles
from studio.session.data import (
    default_frames,
    demonstration_from_upload,
    describe_demonstration,
    evaluate,
    model_arrays,
    model_summary,
    new_start,
    reproduction_record,
    task_goal,
    task_scene,
)
from studio.session.files import (
    load_demonstrations,
    load_models,
    prune_reproductions,
    save_demonstration,
    save_models,
    save_reproduction,
)
from studio.session.job import Event, EventBus, RolloutAdapter, record_event
from studio.session.jobs import SessionJobs, trial_hand_path
from studio.sim.robot import ROBOTS, load_robot
from studio.sim.scene import Scene, SceneObject, place
from studio.sim.world import World
from studio.store.folder import Store
from studio.store.record import Recorder
from studio.tasks import TASKS as TASK_REGISTRY
from studio.tasks import get_task

TASKS: tuple[str, ...] = tuple(TASK_REGISTRY)
MAX_BUDGET = 10_000  # the thesis capped its runs at 10 000 trials (4.6.1)
REPRODUCTION_METHODS = ("gamma-ik", "constraint-ik", "ds", "potential-field", "learned-ds")
SIM_METHODS = ("ds", "potential-field", "learned-ds")
IMITATOR_METHODS = ("gamma-ik", "constraint-ik")
"""Methods that reproduce on an imitator robot other than the demonstrator (chapter 3, 3.4.1)."""
RELEARNING_METHODS = ("nac", "taguchi", "cmaes")
MAX_REPRODUCTIONS = 50
"""Reproductions kept per session (the oldest are removed)."""
DRAG_STEP = 0.05
"""Simulated time a drag target advances the arm by default [s] (the browser sends targets at 20 Hz)."""


class Session:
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
        meta = store.load_meta(session_id)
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
            self.record_each_drag = meta.get("record_each_drag", True)
            if not isinstance(self.record_each_drag, bool):
                raise TypeError(f"record_each_drag: {self.record_each_drag!r}, expected true or false")
        except (KeyError, TypeError, ValueError) as error:
            raise InvalidInput(f"{session_id}/session.json: {error}", field="session.json") from None
        self.demonstrations = load_demonstrations(store, session_id, meta.get("demonstrations", []))
        self.model: TaskModel | None = None
        self.ds_model: DSModel | None = None
        if self.model_info is not None:
            self.model, self.ds_model = load_models(store, session_id)
        self.jobs = SessionJobs(store, session_id, meta.get("jobs", []))
        self._world: World | None = None
        self._imitations = Imitations()
        self._recording, self._recording_since = False, 0.0
        self.recorder = Recorder(store.path_of(session_id, "recording.rrd"), session_id, enabled=recording)
        self.events.subscribe(lambda event: record_event(self.recorder, event))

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
        }

    def _save(self) -> None:
        self.store.save_meta(self.id, self._meta())

    def _emit(self, kind: str, data: dict[str, Any], arrays: Mapping[str, np.ndarray] | None = None) -> None:
        self.events.emit(Event(kind, self.id, data, dict(arrays or {})))

    def subscribe(self, callback: Callable[[Event], None]) -> Callable[[], None]:
        """Call ``callback(event)`` on every event of this session; returns the unsubscribe function."""
        return self.events.subscribe(callback)

    def world(self) -> World:
        """The session's simulated world (built on first use); call it only while holding :attr:`lock`."""
        if self._world is None:
            self._world = World(self.robot, self.arm, self.scene)
        return self._world

    @property
    def lock(self) -> threading.RLock:
        """The lock that serialises the session's commands and its simulation."""
        return self._lock

    def summary(self) -> dict[str, Any]:
        """Robot, arm, task, scene, counts, model summary and jobs."""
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
                "jobs": self.list_jobs(),
                "record_each_drag": self.record_each_drag,
            }

    def scene_view(self) -> dict[str, Any]:
        """The objects on the table."""
        return {"objects": [o.to_dict() for o in self.scene]}

    def _idle(self, what: str) -> None:
        if self._recording:
            raise Conflict(f"a demonstration is being recorded: stop it (recording/stop) before {what}")

    # --- commands: setup ---------------------------------------------------------------------------------
    def configure(self, robot: str | None = None, arm: str | None = None, task: str | None = "keep") -> dict:
        """Choose the robot, the arm and the task (``None`` = free task; ``"keep"`` leaves it).

        Changing robot or arm needs a session without demonstrations (:class:`Conflict` otherwise) and puts
        the task's box where the new arm reaches.
        """
        with self._lock:
            self._idle("changing the robot")
            robot = self.robot if robot is None else robot
            arm = self.arm if arm is None else arm
            task = self.task if task == "keep" else task
            check_choice(robot, ROBOTS, "robot")
            check_choice(arm, ("left", "right"), "arm")
            check_choice(task, (*TASKS, None), "task")
            if (robot, arm) != (self.robot, self.arm) and self.demonstrations:
                raise Conflict(
                    "robot/arm: the demonstrations were recorded on another arm; delete them first"
                )
            # A new task, robot or arm brings the task's objects where the arm reaches them; the learner's
            # own objects stay.
            scene = self.scene
            if (robot, arm, task) != (self.robot, self.arm, self.task):
                ours = task_scene(task, robot, arm)
                theirs = task_scene(self.task, self.robot, self.arm).names
                kept = tuple(o for o in self.scene if o.name not in theirs and o.name not in ours)
                scene = Scene((*ours, *kept))
            scene = place(scene, load_robot(robot))
            world = World(robot, arm, scene)
            self.robot, self.arm, self.task, self.scene, self._world = robot, arm, task, world.scene, world
            self._save()
            self._emit("session_configured", {"robot": robot, "arm": arm, "task": task})
            self._emit("scene_changed", self.scene_view())
            return self.summary()

    def set_record_each_drag(self, on: bool) -> dict[str, Any]:
        """Whether a drag of the hand in the studio records a demonstration (grab starts it, letting go
        stops it); kept in the session so that a reload or another browser shows it as it was left."""
        if not isinstance(on, bool):
            raise InvalidInput(f"record_each_drag: {on!r}, expected true or false", field="record_each_drag")
        with self._lock:
            if on != self.record_each_drag:
                self.record_each_drag = on
                self._save()
                self._emit("preferences_changed", {"record_each_drag": on})
            return self.summary()

    def set_scene(self, objects: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
        """Replace the objects on the table (validated and snapped by :mod:`studio.sim.scene`)."""
        with self._lock:
            self._idle("changing the scene")
            if not isinstance(objects, Sequence) or len(objects) > 32:
                raise InvalidInput("objects: a list of at most 32 objects", field="objects")
            scene = Scene(tuple(SceneObject.from_dict(o) for o in objects))
            if self.task == "box" and "box" not in scene:
                raise InvalidInput("objects: the box task needs an object named 'box'", field="objects")
            world = self._world
            if world is not None and scene.geometry == self.scene.geometry:
                world.rearrange(scene)  # Only positions changed: no recompilation (PUT scene stays fast).
            else:
                world = World(self.robot, self.arm, scene)
            self.scene, self._world = world.scene, world
            self._save()
            self._emit("scene_changed", self.scene_view())
            return self.scene_view()

    # --- commands: demonstrations ------------------------------------------------------------------------
    def _add_demonstration(self, demo: Demonstration) -> dict[str, Any]:
        k = self._next_demo
        save_demonstration(self.store, self.id, k, demo)
        self._next_demo = k + 1
        self.demonstrations[k] = demo
        self._save()
        view = describe_demonstration(k, demo, arrays=False)
        self._emit(
            "demonstration_recorded",
            {key: view[key] for key in ("index", "samples", "duration", "source", "joint_names")},
            {"t": demo.t, "joint_angles": demo.joint_angles, "hand_path": demo.hand_path},
        )
        return view

    def auto_demonstrate(self, count: int = 4, seed: int = 1) -> list[dict[str, Any]]:
        """Record ``count`` demonstrations of the session's task by its scripted teacher through a sim arm.

        The teacher works on its own world (the task's table, varied object positions and starts, as in the
        thesis), so the learner's obstacles never get in its way.
        """
        with self._lock:
            self._idle("auto-demonstrating")
            if self.task is None:
                raise Conflict(f"auto-demonstrate: choose a task first (one of {list(TASKS)})")
            check_integer(count, "count", 1, 100)
            check_integer(seed, "seed", 0)
            demos = get_task(self.task).demonstrate(self.robot, self.arm, count, seed)
            return [self._add_demonstration(d) for d in demos]

    def upload_demonstration(self, payload: Mapping[str, Any]) -> dict[str, Any]:
        """Add a demonstration given as arrays (see :func:`demonstration_from_upload`)."""
        with self._lock:
            arm = load_robot(self.robot).arm(self.arm)
            return self._add_demonstration(demonstration_from_upload(payload, arm, self.scene, self.robot))

    def start_recording(self) -> dict[str, Any]:
        """Start a kinesthetic demonstration: the arm samples at 100 Hz while drag targets move its hand."""
        with self._lock:
            if self._recording:
                raise Conflict("recording: a demonstration is already being recorded; stop it first")
            world = self.world()
            world.start_recording()
            self._recording, self._recording_since = True, world.time
            self._emit("recording_started", {})
            return self.recording_state()

    def set_target(self, position: Sequence[float], dt: float = DRAG_STEP) -> dict[str, Any]:
        """Move the drag target to ``position`` (3,) [m] and advance the simulation by ``dt`` [s]."""
        with self._lock:
            if not isinstance(dt, int | float) or not 0.002 <= dt <= 1.0:
                raise InvalidInput(f"dt: {dt!r}, expected a number in [0.002, 1.0] s", field="dt")
            world = self.world()
            world.set_target(position)
            world.step(float(dt))
            return self.recording_state()

    def new_start(self, seed: int = 0) -> dict[str, Any]:
        """Put the arm at a new start posture near rest (seeded, like the scripted teacher's starts), so
        the next demonstration begins somewhere else without recording the move there."""
        with self._lock:
            self._idle("moving the arm to a new start")
            check_integer(seed, "seed", 0)
            new_start(self.world(), seed)
            return self.recording_state()

    def recording_state(self) -> dict[str, Any]:
        """Whether a demonstration is being recorded, the hand position and the joint angles."""
        with self._lock:
            world = self.world()
            return {
                "recording": self._recording,
                "elapsed": world.time - self._recording_since if self._recording else 0.0,
                "hand": world.hand_position().tolist(),
                "joint_angles": world.joint_positions().tolist(),
            }

    def stop_recording(self) -> dict[str, Any]:
        """End the kinesthetic demonstration and store it (on disk before this returns)."""
        with self._lock:
            if not self._recording:
                raise Conflict("recording: no demonstration is being recorded; start one first")
            self._recording = False
            demo = self.world().stop_recording(meta={"source": "kinesthetic"})
            return self._add_demonstration(demo)

    def list_demonstrations(self) -> list[dict[str, Any]]:
        """Every demonstration (hand paths only)."""
        with self._lock:
            return [
                describe_demonstration(k, d, arrays=False) for k, d in sorted(self.demonstrations.items())
            ]

    def demonstration(self, k: int) -> dict[str, Any]:
        """Demonstration ``k`` with every array."""
        with self._lock:
            if k not in self.demonstrations:
                raise NotFound(f"demonstration {k} not found; demonstrations: {sorted(self.demonstrations)}")
            return describe_demonstration(k, self.demonstrations[k], arrays=True)

    def delete_demonstration(self, k: int) -> None:
        """Remove demonstration ``k`` (the model stays until the next training)."""
        with self._lock:
            self.demonstration(k)
            del self.demonstrations[k]
            self._save()
            self.store.delete_file(self.id, f"demonstrations/{k}.npz")
            self._emit("demonstration_deleted", {"index": k})

    # --- commands: learning ------------------------------------------------------------------------------
    def train(
        self,
        components: int | str = "auto",
        frames: Sequence[str] | None = None,
        alphas: Sequence[float] = (1 / 3, 1 / 3, 1 / 3),
        seed: int = 0,
    ) -> dict[str, Any]:
        """Encode the demonstrations per frame with GMMs (3.18-3.21) and weight the frames (3.27-3.29).

        ``frames`` defaults to "joints", "hand" and "object:<name>" for each box or dot every demonstration
        saw; ``components`` is K in 1..10 or "auto" (BIC); ``alphas`` are alpha_1..3 of (3.29).
        """
        with self._lock:
            if not self.demonstrations:
                raise ModelError("train: record at least one demonstration first")
            check_components(components)
            weights = check_alphas(alphas)
            demos = [self.demonstrations[k] for k in sorted(self.demonstrations)]
            frames = default_frames(demos, self.scene) if frames is None else frames
            model = fit_task_model(demos, frames, components, weights, seed)
            # The dynamical systems of chapters 4-5 reach the box: their speed profiles and goal frame are
            # fitted on the same demonstrations, once here rather than at every reproduction or trial.
            ds_model = fit_ds_model(demos, seed=seed) if all("box" in d.objects for d in demos) else None
            info = {
                **model_summary(model, sorted(self.demonstrations), seed),
                "requested_components": components,
            }
            save_models(self.store, self.id, model, ds_model)
            self.model, self.ds_model, self.model_info = model, ds_model, info
            self._save()
            self._emit("model_trained", info, model_arrays(model, self.scene))
            return info

    def goal(self) -> np.ndarray:
        """Where the hand must end: over the box (4.6) for the box task, else the learned hand path's end."""
        return task_goal(self.task, self.scene, self.model)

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
            model, scene = self.model, self.scene
            if imitator is not None:
                demonstrator = load_robot(self.robot).arm(self.arm)
                model, scene = self._imitations.task(
                    imitator, demonstrator, self.demonstrations, self.scene, self.model, self.model_info or {}
                )
            if method in SIM_METHODS:
                result = self.rollout.reproduce_ds(**self._rollout_inputs(), method=method, start=q0, seed=0)
            else:
                objects = {o.name: o.position for o in scene}
                result = reproduce(
                    model, {self.arm: arm}, None if q0 is None else {self.arm: q0}, objects, method
                )
            world = self.world() if imitator is None else World(robot, self.arm, scene)
            outcome = evaluate(world, result, task_goal(self.task, scene, model))
            r = self._next_reproduction
            view = {"id": r, "method": method, "arm": self.arm, "robot": robot, "imitator": imitator}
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
        """What :mod:`studio.arm.rollout` needs besides the method, the start and the seed."""
        return {
            "robot": self.robot,
            "arm": self.arm,
            "scene": self.scene,
            "demonstrations": [self.demonstrations[k] for k in sorted(self.demonstrations)],
            "model": self.ds_model if self.ds_model is not None else self.model,
        }

    # --- commands: relearning ----------------------------------------------------------------------------
    def start_relearning(
        self,
        method: str = "taguchi",
        budget: int = 30,
        seed: int = 0,
        start: Mapping[str, Any] | None = None,
        stop_on_success: bool = True,
        reward_threshold: float | None = None,
        stop_if_first_succeeds: bool = False,
    ) -> dict[str, Any]:
        """Start relearning in a worker thread (NAC 4.5, Taguchi 4.7, CMA-ES); :class:`Conflict` if one runs.

        The problem is ``rollout.relearning_problem`` for the scene (the box task with its obstacles); the
        stopping options are those of :func:`studio.learn.improve.registry.run`.
        Returns the job ``{id, status, ...}`` at once; progress comes as ``trial`` events, then ``job_done``.
        """
        with self._lock:
            self._idle("relearning")
            check_choice(method, RELEARNING_METHODS, "method")
            check_integer(budget, "budget", 1, MAX_BUDGET)
            check_integer(seed, "seed", 0)
            if reward_threshold is not None and not np.isfinite(reward_threshold):
                raise InvalidInput("reward_threshold: a finite number or null", field="reward_threshold")
            self.jobs.check_no_running()
            if self.model is None:
                raise ModelError("relearning: train a model first (Teach in the studio, POST .../model)")
            arm = load_robot(self.robot).arm(self.arm)
            q0 = start_angles(start, arm)
            kwargs = self._rollout_inputs()
            return self.jobs.start(
                method,
                budget,
                seed,
                make_problem=lambda: self.rollout.relearning_problem(**kwargs, start=q0, seed=seed),
                emit=lambda kind, data, arrays: self._emit(kind, data, arrays),
                hand_path=lambda trajectory: trial_hand_path(arm, trajectory),
                options={
                    "stop_on_success": bool(stop_on_success),
                    "reward_threshold": reward_threshold,
                    "stop_if_first_succeeds": bool(stop_if_first_succeeds),
                },
                save_session=self._save,
            )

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

    def announce(self) -> None:
        """Emit the session's robot, arm, task and scene, as a newly created session does (its Rerun
        recording starts with them)."""
        self._emit("session_configured", {"robot": self.robot, "arm": self.arm, "task": self.task})
        self._emit("scene_changed", self.scene_view())

    def recording_snapshot(self) -> bytes:
        """A complete .rrd of the session's recording so far (:class:`NotFound` when recording is off)."""
        data = self.recorder.snapshot()
        if data is None:
            raise NotFound(f"session {self.id} has no Rerun recording (recording is off)")
        return data

    def close(self) -> None:
        """Stop running jobs (they end as ``interrupted``) and close the recording."""
        self.jobs.interrupt()
        self.recorder.close()
