"""A learner's session: robot, arm, task, scene, demonstrations, trained model, reproductions and relearning.

Every command validates its input, changes the state, writes it to the :class:`~studio.store.Store` before
it returns (a demonstration is on disk the moment it ends) and emits an :class:`~studio.jobs.Event`.
Nothing is half-applied: new files are written first and ``session.json``, which lists them, last.

Threads: a per-session re-entrant lock serialises every command, and with it every use of the session's
:class:`~studio.sim.World`: the thread holding the lock owns the simulation. A relearning job runs in its
own worker thread on a problem it builds there, so the session answers while it runs.

Files of a session (under ``sessions/<id>/``): ``session.json``, ``demonstrations/<k>.npz``, ``model.json``,
``reproductions/<r>.npz``, ``runs/<job>.json``, ``recording.rrd`` (see :mod:`studio.store`).
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from studio.demos import Demonstration, demonstration_arrays, demonstration_from_arrays
from studio.ds_model import DSModel, fit_ds_model
from studio.exceptions import (
    Conflict,
    DemonstrationError,
    InvalidInput,
    ModelError,
    NotFound,
    SceneError,
    StudioError,
)
from studio.jobs import (
    Event,
    EventBus,
    RelearningJob,
    RolloutAdapter,
    check_no_running,
    interrupted,
    new_job_id,
    record_event,
)
from studio.learn.correspondence import arm_length_ratio, joint_map, rescale_path, retarget
from studio.learn.reproduce import TaskModel, fit_task_model, reproduce
from studio.record import Recorder
from studio.robot import ROBOTS, Arm, load_robot
from studio.scene import Scene, SceneObject, place
from studio.sim import World
from studio.store import Store
from studio.tasks import TASKS as TASK_REGISTRY
from studio.tasks import get_task
from studio.teacher import GOAL_HEIGHT

_log = logging.getLogger(__name__)
TASKS: tuple[str, ...] = tuple(TASK_REGISTRY)
MAX_BUDGET = 10_000  # the thesis capped its runs at 10 000 trials (4.6.1)
REPRODUCTION_METHODS = ("gamma-ik", "constraint-ik", "ds", "potential-field", "learned-ds")
SIM_METHODS = ("ds", "potential-field", "learned-ds")
IMITATOR_METHODS = ("gamma-ik", "constraint-ik")
"""Methods that reproduce on an imitator robot other than the demonstrator (chapter 3, 3.4.1)."""
RELEARNING_METHODS = ("nac", "taguchi", "cmaes")
MAX_REPRODUCTIONS = 50
"""Reproductions kept per session (the oldest are removed)."""
REACH_TOLERANCE = 0.03
"""A reproduction succeeds when its simulated hand ends this close to the goal [m] without a collision."""
DRAG_STEP = 0.05
"""Simulated time a drag target advances the arm by default [s] (the browser sends targets at 20 Hz)."""


def _choice(value: object, options: Sequence[object], name: str) -> None:
    if value not in options:
        raise InvalidInput(f"{name}: {value!r}, expected one of {list(options)}", field=name)


def task_scene(task: str | None, robot_name: str, arm: str) -> Scene:
    """The task's objects where ``arm`` reaches them, less its obstacles: the learner adds those (ux.md)."""
    if task is None:
        return Scene()
    scene = get_task(task).default_scene(robot_name, arm)
    return Scene(tuple(o for o in scene if o.kind != "obstacle"))


def demonstration_bundle(demo: Demonstration, index: int) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Arrays and metadata of ``demonstrations/<index>.npz``."""
    arrays, description = demonstration_arrays(demo)
    return arrays, {"index": index, **description}


def _numbers(value: Any, name: str) -> np.ndarray:
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise DemonstrationError(f"{name}: not a rectangular array of numbers", field=name) from None


def demonstration_from_upload(
    payload: Mapping[str, Any], arm: Arm, scene: Scene, robot_name: str
) -> Demonstration:
    """A :class:`Demonstration` from uploaded arrays (the API's body), validated.

    ``joint_names`` must be the arm's positioning joints in any order (columns are reordered);
    ``hand_path`` is computed by forward kinematics (3.1) when absent; ``gripper`` defaults to open; object
    positions default to the scene's; ``joint_velocities`` are finite differences of the angles.
    """
    t = _numbers(payload.get("t"), "t")
    names = list(payload.get("joint_names") or [])
    if sorted(names) != sorted(arm.joint_names) or len(set(names)) != len(names):
        raise DemonstrationError(
            f"joint_names: {names[:8]} must be the {arm.side} arm's joints {list(arm.joint_names)} "
            "(any order)",
            field="joint_names",
        )
    q = _numbers(payload.get("joint_angles"), "joint_angles")
    if q.ndim != 2 or q.shape != (t.size, len(names)):
        raise DemonstrationError(
            f"joint_angles: shape {q.shape}, expected ({t.size}, {len(names)}) (one row per time)",
            field="joint_angles",
        )
    q = q[:, [names.index(j) for j in arm.joint_names]]
    if not np.all(np.isfinite(q)) or not np.all(np.isfinite(t)):
        raise DemonstrationError("joint_angles and t must be finite numbers", field="joint_angles")
    lower, upper = np.asarray(arm.lower), np.asarray(arm.upper)
    if np.any(q < lower - 1e-9) or np.any(q > upper + 1e-9):
        raise DemonstrationError(
            f"joint_angles: outside the joint limits [{lower.round(3).tolist()}, "
            f"{upper.round(3).tolist()}] rad",
            field="joint_angles",
        )
    hand = payload.get("hand_path")
    hand_path = (
        np.array([arm.hand_position(row) for row in q]) if hand is None else _numbers(hand, "hand_path")
    )
    gripper = payload.get("gripper")
    positions = {o.name: o.position for o in scene}
    for name, obj in dict(payload.get("objects") or {}).items():
        positions[name] = _numbers(obj["position"] if isinstance(obj, Mapping) else obj, f"objects[{name}]")
    dt = np.diff(t) if t.size > 1 else np.ones(1)
    velocities = np.gradient(q, t, axis=0) if t.size > 1 and np.all(dt > 0) else np.zeros_like(q)
    return Demonstration(
        t=t - t[0] if t.size else t,
        joint_names=tuple(arm.joint_names),
        joint_angles=q,
        joint_velocities=velocities,
        hand_path=hand_path,
        gripper=np.zeros(t.size) if gripper is None else _numbers(gripper, "gripper"),
        objects={name: np.repeat(np.reshape(p, (1, 3)), t.size, axis=0) for name, p in positions.items()},
        robot=robot_name,
        arm=arm.side,
        meta={"source": "upload"},
    )


def describe_demonstration(index: int, demo: Demonstration, arrays: bool) -> dict[str, Any]:
    """JSON-safe view of a demonstration; with ``arrays`` every array, else only the hand path."""
    out: dict[str, Any] = {
        "index": index,
        "samples": int(demo.t.size),
        "duration": demo.duration,
        "source": str(demo.meta.get("source", "unknown")),
        "joint_names": list(demo.joint_names),
        "objects": {n: {"position": p[0].tolist()} for n, p in demo.objects.items()},
        "hand_path": demo.hand_path.tolist(),
    }
    if arrays:
        out.update(t=demo.t.tolist(), joint_angles=demo.joint_angles.tolist(), gripper=demo.gripper.tolist())
    return out


def model_summary(model: TaskModel, demo_ids: Sequence[int], seed: int) -> dict[str, Any]:
    """K, BIC and per-frame weights (3.27) of a trained model, and one sentence saying what it learned."""
    weights = model.frame_weights
    top = max(weights, key=weights.get)
    when = float(np.argmax(model.relevance[top])) / max(1, model.t.size - 1)
    part = "start" if when < 1 / 3 else "middle" if when < 2 / 3 else "end"
    what = {"joints": "the arm's posture", "hand": "the hand's position"}.get(
        top, f"where the hand is relative to the {top.removeprefix('object:')}"
    )
    return {
        "components": {f: int(g.n_components_) for f, g in model.gmms.items()},
        "bic": {f: {str(k): float(v) for k, v in g.bic_.items()} for f, g in model.gmms.items()},
        "frame_weights": {f: float(w) for f, w in weights.items()},
        "alphas": {f: float(a) for f, a in model.alphas.items()},
        "frames": list(model.frames),
        "n_demonstrations": model.n_demonstrations,
        "demonstrations": list(demo_ids),
        "seed": seed,
        "duration": float(model.t[-1] - model.t[0]),
        "explanation": f"{what} matters most, at the {part} of the motion (weight {weights[top]:.2f}).",
        "trained": time.time(),
    }


def model_arrays(model: TaskModel, scene: Scene) -> dict[str, np.ndarray]:
    """Spatial GMM parts and GMR of the Cartesian frames, in the world frame, for the 3-D view (3.19-3.24)."""
    out = {"t": model.t}
    for frame, gmm in model.gmms.items():
        if frame == "joints":
            continue
        name = frame.removeprefix("object:")
        offset = np.zeros(3) if frame == "hand" else scene[name].position if name in scene else None
        if offset is None:
            continue
        out[f"{frame}/means"] = gmm.means_[:, 1:4] + offset
        out[f"{frame}/covariances"] = gmm.covariances_[:, 1:4, 1:4]
        out[f"{frame}/gmr_mean"] = model.generalized[frame].mean + offset
        out[f"{frame}/gmr_cov"] = model.generalized[frame].covariance
    return out


def task_goal(task: str | None, scene: Scene, model: TaskModel | None) -> np.ndarray:
    """Where the hand must end: over the box (4.6) for the box task, else the learned hand path's end."""
    if task == "box" and "box" in scene:
        box = scene["box"]
        return np.array([*box.position[:2], box.position[2] + box.half_size[2] + GOAL_HEIGHT])
    if model is None:
        raise ModelError("goal: train a model first")
    return model.generalized["hand"].mean[-1].copy()


def arm_reach(arm: Arm) -> float:
    """Shoulder-to-hand length of the stretched arm [m] (every arm's zero pose is stretched)."""
    return float(np.linalg.norm(arm.hand_position(np.zeros(arm.n)) - arm.shoulder))


def imitator_scene(scene: Scene, demonstrator: Arm, imitator: Arm, ratio: float) -> Scene:
    """The scene rescaled about the shoulders to the imitator's workspace (3.4.3), set on its table."""
    low, high = 0.006, 0.29
    objects = tuple(
        SceneObject(
            o.name,
            o.kind,
            rescale_path(o.position[None], demonstrator.shoulder, imitator.shoulder, ratio)[0],
            np.clip(ratio * o.size, low, high),
        )
        for o in scene
    )
    try:
        return place(Scene(objects), load_robot(imitator.robot))
    except SceneError as error:
        raise InvalidInput(
            f"imitator: the scene rescaled to {imitator.robot}'s workspace does not fit there: {error}",
            field="imitator",
        ) from None


def evaluate(world: World, joint_angles: np.ndarray, dt: float, goal: np.ndarray) -> dict[str, Any]:
    """Play a joint trajectory back on the simulated arm and judge it against ``goal`` (3,) [m].

    Success: the simulated hand ends within :data:`REACH_TOLERANCE` of the goal, the arm touched no obstacle
    and not the table (touching the box it reaches into is allowed) and the hand never entered a forbidden
    volume (appendix A).
    """
    playback = world.playback(joint_angles, dt)
    reached = float(np.linalg.norm(playback.hand_path[-1] - goal))
    boxes = {o.name for o in world.scene if o.kind == "box"}
    hit = [name for name in playback.collided_with if name not in boxes]
    forbidden = [
        o.name
        for o in world.scene
        if o.kind == "forbidden" and any(o.contains(p) for p in playback.hand_path)
    ]
    return {
        "success": bool(reached < REACH_TOLERANCE and not hit and not forbidden),
        "reached_distance": reached,
        "goal": goal.tolist(),
        "collided_with": list(playback.collided_with),
        "entered_forbidden": forbidden,
        "simulated_hand_path": playback.hand_path,
    }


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
            _choice(self.robot, ROBOTS, "robot")
            _choice(self.arm, ("left", "right"), "arm")
            _choice(self.task, (*TASKS, None), "task")
            self.scene = place(Scene.from_dict(meta["scene"]), load_robot(self.robot))
            self.created = float(meta.get("created", time.time()))
            self._next_demo = int(meta.get("next_demonstration", 0))
            self._next_reproduction = int(meta.get("next_reproduction", 0))
            self.reproductions: list[dict[str, Any]] = list(meta.get("reproductions", []))
            self.model_info: dict[str, Any] | None = meta.get("model")
        except (KeyError, TypeError, ValueError) as error:
            raise InvalidInput(f"{session_id}/session.json: {error}", field="session.json") from None
        self.demonstrations: dict[int, Demonstration] = {}
        for k in meta.get("demonstrations", []):
            arrays, bundle_meta = store.load_array_bundle(session_id, f"demonstrations/{int(k)}.npz")
            self.demonstrations[int(k)] = demonstration_from_arrays(arrays, bundle_meta)
        self.model: TaskModel | None = None
        self.ds_model: DSModel | None = None
        if self.model_info is not None:
            self.model = TaskModel.from_dict(store.load_json(session_id, "model.json"))
            if store.path_of(session_id, "ds_model.json").is_file():
                self.ds_model = DSModel.from_dict(store.load_json(session_id, "ds_model.json"))
        self.jobs: dict[str, RelearningJob] = {}
        self.past_jobs: dict[str, dict[str, Any]] = {}
        for job_id in meta.get("jobs", []):
            stored = store.load_json(session_id, f"runs/{job_id}.json")
            self.past_jobs[job_id] = state = interrupted(stored)
            if state != stored:
                store.save_json(session_id, f"runs/{job_id}.json", state)
        self._world: World | None = None
        self._imitations: dict[tuple[str, float], TaskModel] = {}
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
            "jobs": [*self.past_jobs, *self.jobs],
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
            _choice(robot, ROBOTS, "robot")
            _choice(arm, ("left", "right"), "arm")
            _choice(task, (*TASKS, None), "task")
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

    def set_scene(self, objects: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
        """Replace the objects on the table (validated and snapped by :mod:`studio.scene`)."""
        with self._lock:
            self._idle("changing the scene")
            if not isinstance(objects, Sequence) or len(objects) > 32:
                raise InvalidInput("objects: a list of at most 32 objects", field="objects")
            scene = Scene(tuple(SceneObject.from_dict(o) for o in objects))
            if self.task == "box" and "box" not in scene:
                raise InvalidInput("objects: the box task needs an object named 'box'", field="objects")
            world = World(self.robot, self.arm, scene)
            self.scene, self._world = world.scene, world
            self._save()
            self._emit("scene_changed", self.scene_view())
            return self.scene_view()

    # --- commands: demonstrations ------------------------------------------------------------------------
    def _add_demonstration(self, demo: Demonstration) -> dict[str, Any]:
        k = self._next_demo
        arrays, meta = demonstration_bundle(demo, k)
        self.store.save_array_bundle(self.id, f"demonstrations/{k}.npz", arrays, meta)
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
            if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= 100:
                raise InvalidInput(f"count: {count!r}, expected an integer in [1, 100]", field="count")
            if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
                raise InvalidInput(f"seed: {seed!r}, expected an integer >= 0", field="seed")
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
            if components != "auto" and (
                isinstance(components, bool) or not isinstance(components, int) or not 1 <= components <= 10
            ):
                raise InvalidInput(
                    f"components: {components!r}, expected 1..10 or 'auto'", field="components"
                )
            a = np.asarray(alphas, dtype=float)
            if a.shape != (3,) or not np.all(np.isfinite(a)) or np.any(a < 0) or a.sum() <= 0:
                raise InvalidInput("alphas: 3 numbers >= 0 (alpha_1..3), not all 0", field="alphas")
            demos = [self.demonstrations[k] for k in sorted(self.demonstrations)]
            if frames is None:
                shared = set.intersection(*(set(d.objects) for d in demos))
                targets = [o.name for o in self.scene if o.kind in ("box", "dot") and o.name in shared]
                frames = ["joints", "hand", *(f"object:{n}" for n in targets)]
            model = fit_task_model(demos, frames, components, tuple(a / a.sum()), seed)
            # The dynamical systems of chapters 4-5 reach the box: their speed profiles and goal frame are
            # fitted on the same demonstrations, once here rather than at every reproduction or trial.
            ds_model = fit_ds_model(demos, seed=seed) if all("box" in d.objects for d in demos) else None
            info = {
                **model_summary(model, sorted(self.demonstrations), seed),
                "requested_components": components,
            }
            if ds_model is not None:
                self.store.save_json(self.id, "ds_model.json", ds_model.to_dict())
            elif self.store.path_of(self.id, "ds_model.json").is_file():
                self.store.delete_file(self.id, "ds_model.json")
            self.store.save_json(self.id, "model.json", model.to_dict())
            self.model, self.ds_model, self.model_info = model, ds_model, info
            self._save()
            self._emit("model_trained", info, model_arrays(model, self.scene))
            return info

    def goal(self) -> np.ndarray:
        """Where the hand must end: over the box (4.6) for the box task, else the learned hand path's end."""
        return task_goal(self.task, self.scene, self.model)

    def _start(self, start: Mapping[str, Any] | None, robot: str | None = None) -> np.ndarray | None:
        if not start or start.get("joint_angles") is None:
            return None
        arm = load_robot(robot or self.robot).arm(self.arm)
        q = np.asarray(start["joint_angles"], dtype=float)
        if q.shape != (arm.n,) or not np.all(np.isfinite(q)):
            raise InvalidInput(f"start.joint_angles: {arm.n} finite angles [rad]", field="start.joint_angles")
        if np.any(q < arm.lower) or np.any(q > arm.upper):
            raise InvalidInput(
                f"start.joint_angles: outside [{np.round(arm.lower, 3).tolist()}, "
                f"{np.round(arm.upper, 3).tolist()}] rad",
                field="start.joint_angles",
            )
        return q

    def _imitation(self, imitator: str, model: TaskModel, info: Mapping[str, Any]) -> tuple[TaskModel, Scene]:
        """The task seen by ``imitator`` (3.4.1): the demonstrations retargeted and the scene rescaled.

        Each demonstration's shoulder angles and elbow are mapped to the imitator's joints and clipped to
        its limits (:func:`~studio.learn.correspondence.joint_map`), its hand path and objects rescaled
        about the shoulders by the ratio of the arm lengths; a task model is fitted on them with the
        session's training settings (frames, K, alphas, seed), cached until the next training.
        """
        demonstrator = load_robot(self.robot).arm(self.arm)
        arm = load_robot(imitator).arm(self.arm)
        ratio = arm_length_ratio(arm_reach(demonstrator), arm_reach(arm))
        key = (imitator, float(info["trained"]))
        if key not in self._imitations:
            mapping = joint_map(self.robot, imitator, self.arm)
            demos = [
                retarget(d, mapping, arm.lower, arm.upper, demonstrator.shoulder, arm.shoulder, ratio)
                for k, d in sorted(self.demonstrations.items())
                if k in info["demonstrations"]
            ]
            if not demos:
                raise ModelError("imitator: the trained demonstrations were deleted; record, train again")
            kept = {k: m for k, m in self._imitations.items() if k[1] == key[1]}  # this training's
            self._imitations = {
                **kept,
                key: fit_task_model(
                    demos,
                    model.frames,
                    info.get("requested_components", "auto"),
                    dict(model.alphas),
                    int(info["seed"]),
                ),
            }
        return self._imitations[key], imitator_scene(self.scene, demonstrator, arm, ratio)

    def reproduce(
        self, method: str = "gamma-ik", start: Mapping[str, Any] | None = None, imitator: str | None = None
    ) -> dict[str, Any]:
        """Reproduce the task in the current scene and play it back on the simulated arm.

        ``method``: "gamma-ik" (3.33-3.40), "constraint-ik" (3.47), or "ds", "potential-field",
        "learned-ds" (chapters 4-5, from :mod:`studio.rollout`). ``start``: ``{"joint_angles": (n,)}`` of
        the reproducing arm or None (the weighted compromise of the frames at t = 0). ``imitator``: a robot
        other than the session's (the demonstrator) reproduces the retargeted task on its own arm, in the
        scene rescaled to its workspace (:meth:`_imitation`; methods :data:`IMITATOR_METHODS`); None or the
        session's robot: the demonstrator. Returns the trajectory, the cost H (3.29) and H per frame of the
        robot that reproduced, success and the distance the simulated hand ended from the goal.
        """
        with self._lock:
            self._idle("reproducing")
            _choice(method, REPRODUCTION_METHODS, "method")
            imitator = None if imitator in (None, self.robot) else imitator
            if imitator is not None:
                _choice(imitator, ROBOTS, "imitator")
                if method not in IMITATOR_METHODS:
                    raise InvalidInput(
                        f"imitator: {imitator!r} reproduces with the methods {list(IMITATOR_METHODS)}, not "
                        f"{method!r} (the dynamical systems run on the demonstrator {self.robot!r})",
                        field="imitator",
                    )
            if self.model is None:
                raise ModelError("reproduce: train a model first (POST .../model)")
            robot = imitator or self.robot
            q0 = self._start(start, robot)
            arm = load_robot(robot).arm(self.arm)
            model, scene = self.model, self.scene
            if imitator is not None:
                model, scene = self._imitation(imitator, self.model, self.model_info or {})
            if method in SIM_METHODS:
                result = self.rollout.reproduce_ds(**self._rollout_inputs(), method=method, start=q0, seed=0)
            else:
                objects = {o.name: o.position for o in scene}
                result = reproduce(
                    model, {self.arm: arm}, None if q0 is None else {self.arm: q0}, objects, method
                )
            q = np.asarray(result.joint_angles, float)
            t = np.asarray(result.t, float)
            world = self.world() if imitator is None else World(robot, self.arm, scene)
            outcome = evaluate(world, q, float(t[1] - t[0]), task_goal(self.task, scene, model))
            r = self._next_reproduction
            view = {
                "id": r,
                "method": method,
                "arm": self.arm,
                "robot": robot,
                "imitator": imitator,
                "H": float(result.H),
                "H_per_frame": {f: float(h) for f, h in result.H_per_frame.items()},
                "gamma": None if result.gamma is None else float(result.gamma),
                **{k: v for k, v in outcome.items() if k != "simulated_hand_path"},
                "created": time.time(),
            }
            arrays = {
                "t": t,
                "joint_angles": q,
                "hand_path": np.asarray(result.hand_path, float),
                "simulated_hand_path": outcome["simulated_hand_path"],
            }
            self.store.save_array_bundle(self.id, f"reproductions/{r}.npz", arrays, view)
            self._next_reproduction = r + 1
            self.reproductions = [*self.reproductions, view][-MAX_REPRODUCTIONS:]
            self._save()
            for old in self.store.files(self.id, "reproductions"):
                if int(old.split("/")[1].removesuffix(".npz")) < self.reproductions[0]["id"]:
                    self.store.delete_file(self.id, old)
            full = {
                **view,
                "joint_names": list(arm.joint_names),
                **{k: v.tolist() for k, v in arrays.items()},
            }
            self._emit("reproduction", {**view, "joint_names": full["joint_names"]}, arrays)
            return full

    def _rollout_inputs(self) -> dict[str, Any]:
        """What :mod:`studio.rollout` needs besides the method, the start and the seed."""
        return {
            "robot": self.robot,
            "arm": self.arm,
            "scene": self.scene,
            "demonstrations": [self.demonstrations[k] for k in sorted(self.demonstrations)],
            "model": self.ds_model if self.ds_model is not None else self.model,
        }

    # --- commands: relearning ----------------------------------------------------------------------------
    def _trial_hand_path(self, trajectory: np.ndarray) -> np.ndarray:
        arm = load_robot(self.robot).arm(self.arm)
        if trajectory.ndim == 2 and trajectory.shape[1] == 3:
            return trajectory
        if trajectory.ndim == 2 and trajectory.shape[1] == arm.n:
            return np.array([arm.hand_position(q) for q in trajectory])
        return np.zeros((0, 3))

    def start_relearning(
        self,
        method: str = "taguchi",
        budget: int = 30,
        seed: int = 0,
        start: Mapping[str, Any] | None = None,
        stop_on_success: bool = True,
        reward_threshold: float | None = None,
    ) -> dict[str, Any]:
        """Start relearning in a worker thread (NAC 4.5, Taguchi 4.7, CMA-ES); :class:`Conflict` if one runs.

        The problem is ``rollout.relearning_problem`` for the scene (the box task with its obstacles).
        Returns the job ``{id, status, ...}`` at once; progress comes as ``trial`` events, then ``job_done``.
        """
        with self._lock:
            self._idle("relearning")
            _choice(method, RELEARNING_METHODS, "method")
            if isinstance(budget, bool) or not isinstance(budget, int) or not 1 <= budget <= MAX_BUDGET:
                raise InvalidInput(
                    f"budget: {budget!r}, expected an integer in [1, {MAX_BUDGET}]", field="budget"
                )
            if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
                raise InvalidInput(f"seed: {seed!r}, expected an integer >= 0", field="seed")
            if reward_threshold is not None and not np.isfinite(reward_threshold):
                raise InvalidInput("reward_threshold: a finite number or null", field="reward_threshold")
            check_no_running(self.jobs)
            if self.model is None:
                raise ModelError("relearning: train a model first (POST .../model)")
            q0 = self._start(start)
            job_id = new_job_id()
            while job_id in self.jobs or job_id in self.past_jobs:
                job_id = new_job_id()
            kwargs = self._rollout_inputs()
            job = RelearningJob(
                job_id,
                method,
                budget,
                seed,
                make_problem=lambda: self.rollout.relearning_problem(**kwargs, start=q0, seed=seed),
                save=lambda state: self.store.save_json(self.id, f"runs/{job_id}.json", state),
                emit=lambda kind, data, arrays: self._emit(kind, data, arrays),
                hand_path=self._trial_hand_path,
                options={"stop_on_success": bool(stop_on_success), "reward_threshold": reward_threshold},
            )
            self.jobs[job_id] = job
            try:
                job.start()
                self._save()
            except BaseException:
                del self.jobs[job_id]
                job.cancel()
                raise
            return job.public()

    def job(self, job_id: str) -> dict[str, Any]:
        """State of a relearning job: status, trials, best reward, success (:class:`NotFound` if unknown)."""
        with self._lock:
            if job_id in self.jobs:
                return self.jobs[job_id].public()
            if job_id in self.past_jobs:
                return {k: v for k, v in self.past_jobs[job_id].items() if k != "best_hand_path"}
            raise NotFound(f"relearning job {str(job_id)[:20]!r} not found in session {self.id}")

    def list_jobs(self) -> list[dict[str, Any]]:
        """Every relearning job of the session, oldest first."""
        with self._lock:
            jobs = [self.job(j) for j in (*self.past_jobs, *self.jobs)]
        return sorted(jobs, key=lambda j: j["created"])

    def cancel_job(self, job_id: str) -> dict[str, Any]:
        """Cancel a running job (it stops before its next trial); the best trial so far is kept."""
        self.job(job_id)
        job = self.jobs.get(job_id)
        return job.cancel() if job is not None else self.job(job_id)

    def recording_snapshot(self) -> bytes:
        """A complete .rrd of the session's recording so far (:class:`NotFound` when recording is off)."""
        data = self.recorder.snapshot()
        if data is None:
            raise NotFound(f"session {self.id} has no Rerun recording (recording is off)")
        return data

    def close(self) -> None:
        """Stop running jobs (they end as ``interrupted``) and close the recording."""
        for job in list(self.jobs.values()):
            if job.running():
                job.interrupt()
        self.recorder.close()


class SessionManager:
    """Every session of a store, loaded at start-up; jobs that were running are reported ``interrupted``.

    Parameters
    ----------
    store : Store
    recording : bool, default True
        Write a Rerun recording per session.
    rollout : object, optional
        Provides ``reproduce_ds`` and ``relearning_problem`` (default :class:`~studio.jobs.RolloutAdapter`).
    """

    def __init__(self, store: Store, recording: bool = True, *, rollout: Any = None) -> None:
        self.store, self.recording, self.rollout = store, recording, rollout
        self._lock = threading.Lock()
        self._sessions: dict[str, Session] = {}
        for session_id in store.ids():
            try:
                self._sessions[session_id] = self._open(session_id)
            except StudioError as error:
                _log.warning("session %s not loaded: %s", session_id, error)

    def _open(self, session_id: str) -> Session:
        return Session(self.store, session_id, recording=self.recording, rollout=self.rollout)

    def create(self, robot: str = "hoap3", arm: str = "right", task: str | None = "box") -> Session:
        """A new session (id generated by the store), with the task's default scene."""
        _choice(robot, ROBOTS, "robot")
        _choice(arm, ("left", "right"), "arm")
        _choice(task, (*TASKS, None), "task")
        scene = task_scene(task, robot, arm)
        session_id = self.store.create({"robot": robot, "arm": arm, "task": task, "scene": scene.to_dict()})
        session = self._open(session_id)
        with self._lock:
            self._sessions[session_id] = session
        session._emit("session_configured", {"robot": robot, "arm": arm, "task": task})
        session._emit("scene_changed", session.scene_view())
        return session

    def get(self, session_id: str) -> Session:
        """The session ``session_id`` (:class:`NotFound` for an unknown or malformed id)."""
        with self._lock:
            session = self._sessions.get(session_id) if isinstance(session_id, str) else None
        if session is None:
            raise NotFound(f"session {str(session_id)[:40]!r} not found")
        return session

    def list(self) -> list[dict[str, Any]]:
        """Summaries of every session, oldest first."""
        with self._lock:
            sessions = list(self._sessions.values())
        return sorted((s.summary() for s in sessions), key=lambda s: (s["created"], s["id"]))

    def delete(self, session_id: str) -> None:
        """Stop the session's jobs, close its recording and remove it from disk."""
        session = self.get(session_id)
        with self._lock:
            self._sessions.pop(session_id, None)
        session.close()
        self.store.delete(session_id)

    def export(self, session_id: str) -> bytes:
        """A single-file archive of the session (:meth:`studio.store.Store.export`)."""
        with self.get(session_id).lock:
            return self.store.export(session_id)

    def import_archive(self, data: bytes) -> Session:
        """Store an archive as a new session and load it; on any failure nothing stays on disk."""
        session_id = self.store.import_archive(data)
        try:
            session = self._open(session_id)
        except (StudioError, KeyError, TypeError, ValueError) as error:
            self.store.delete(session_id)
            raise InvalidInput(f"archive: not a valid session ({error})", field="archive") from None
        with self._lock:
            self._sessions[session_id] = session
        return session

    def close(self) -> None:
        """Stop every running job (``interrupted``) and close every recording."""
        with self._lock:
            sessions = list(self._sessions.values())
        for session in sessions:
            session.close()
