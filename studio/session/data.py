"""What a session keeps and shows: demonstrations in and out, the trained model's summary and arrays, the
task's scene and goal, and the judgement of a reproduction played back on the simulated arm.

Pure helpers of :class:`~studio.session.session.Session`: arrays and small dicts in, validated values out;
the only
simulation they touch is the :class:`~studio.sim.world.World` handed to :func:`evaluate`.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from studio.demos.demonstration import Demonstration
from studio.exceptions import DemonstrationError, ModelError
from studio.learn.reproduce import TaskModel
from studio.sim.robot import Arm
from studio.sim.scene import Scene
from studio.sim.world import World
from studio.tasks.lessons import Judge, get_lesson
from studio.tasks.teacher import GOAL_HEIGHT, START_SPREAD, start_offset

START_ATTEMPTS = 50
"""Start postures drawn at most until one leaves the arm clear of the table and the objects."""

REACH_TOLERANCE = 0.03
"""A reproduction succeeds when its simulated hand ends this close to the goal [m] without a collision."""


def task_scene(task: str | None, robot_name: str, arm: str, variant: str | None = None) -> Scene:
    """The lesson's table for ``task`` (and its ``variant``) where ``arm`` reaches it, less its obstacles:
    the learner adds those (ux.md)."""
    if task is None:
        return Scene()
    scene = get_lesson(task).scene(robot_name, arm, variant)
    return Scene(tuple(o for o in scene if o.kind != "obstacle"))


def new_start(world: World, seed: int) -> np.ndarray:
    """Set ``world``'s arm at a start posture drawn near rest as the scripted teacher draws its starts
    (:data:`studio.tasks.teacher.START_OFFSETS` + N(0, START_SPREAD)), clear of the table and the objects, and
    return it (n,) [rad]. The same ``seed`` gives the same posture."""
    arm, rng = world.arm, np.random.default_rng(seed)
    mean = start_offset(world.robot.name, arm.side)
    q = np.asarray(arm.rest, float)
    for _ in range(START_ATTEMPTS):
        offset = mean + rng.normal(0.0, START_SPREAD, size=len(arm.rest))
        q = np.clip(arm.rest + offset, arm.lower, arm.upper)
        world.set_joint_positions(q)
        if not world.arm_contacts():
            return q
    world.set_joint_positions(arm.rest)
    return np.asarray(arm.rest, float)


def default_start(world: World) -> np.ndarray:
    """Set ``world``'s arm at the demonstrations' default start, the scripted teacher's mean start posture
    (rest + :data:`studio.tasks.teacher.START_OFFSETS`: the arm lifted, the hand above the table where it
    can be grabbed), and return it (n,) [rad]. When that posture touches the table or an object, the first
    clear one :func:`new_start` draws (seed 0) is taken instead."""
    arm = world.arm
    q = np.clip(arm.rest + start_offset(world.robot.name, arm.side), arm.lower, arm.upper)
    world.set_joint_positions(q)
    return q if not world.arm_contacts() else new_start(world, 0)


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
        "robot": demo.robot,
        "arm": demo.arm,
        "joint_names": list(demo.joint_names),
        "objects": {n: {"position": p[0].tolist()} for n, p in demo.objects.items()},
        "hand_path": demo.hand_path.tolist(),
    }
    if arrays:
        out.update(t=demo.t.tolist(), joint_angles=demo.joint_angles.tolist(), gripper=demo.gripper.tolist())
    return out


def default_frames(demonstrations: Sequence[Demonstration], scene: Scene) -> list[str]:
    """The frames a model is trained in by default (3.18): "joints", "hand" and "object:<name>" for each
    box or dot of ``scene`` that every demonstration saw."""
    shared = set.intersection(*(set(d.objects) for d in demonstrations))
    targets = [o.name for o in scene if o.kind in ("box", "dot") and o.name in shared]
    return ["joints", "hand", *(f"object:{n}" for n in targets)]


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
        "explanation": f"{what} matters most, at the {part} of the motion "
        f"({weights[top] / max(sum(weights.values()), 1e-12):.0%} of the importance).",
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


def evaluate(world: World, reproduction: Any, goal: np.ndarray, judge: Judge | None = None) -> dict[str, Any]:
    """Play a reproduction's joint trajectory back on the simulated arm; judge it against ``goal`` (3,) [m].

    Success: the simulated hand ends within :data:`REACH_TOLERANCE` of the goal, the arm touched no obstacle
    and not the table (touching the box it reaches into is allowed), the hand never entered a forbidden
    volume (appendix A) and, with ``judge``, the task's own success test passes on the simulated hand path
    (:meth:`studio.tasks.lessons.Lesson.judge`).
    """
    t = np.asarray(reproduction.t, float)
    playback = world.playback(np.asarray(reproduction.joint_angles, float), float(t[1] - t[0]))
    reached = float(np.linalg.norm(playback.hand_path[-1] - goal))
    boxes = {o.name for o in world.scene if o.kind == "box"}
    hit = [name for name in playback.collided_with if name not in boxes]
    forbidden = [
        o.name
        for o in world.scene
        if o.kind == "forbidden" and any(o.contains(p) for p in playback.hand_path)
    ]
    success = reached < REACH_TOLERANCE and not hit and not forbidden
    if success and judge is not None:
        success = judge(playback.hand_path, world.scene, bool(hit), world.arm.side)
    return {
        "success": bool(success),
        "reached_distance": reached,
        "goal": goal.tolist(),
        "collided_with": list(playback.collided_with),
        "entered_forbidden": forbidden,
        "simulated_hand_path": playback.hand_path,
    }


def reproduction_record(
    view: Mapping[str, Any], reproduction: Any, outcome: Mapping[str, Any]
) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """What ``reproductions/<id>.npz`` holds: ``view`` (id, method, robot, ...) completed with the cost H
    (3.29), H per frame, gamma and the :func:`evaluate` judgement (JSON-safe), and the arrays t (T,),
    joint_angles (T, n), hand_path (T, 3) and simulated_hand_path (T, 3).

    ``reproduction`` is a :class:`~studio.learn.reproduce.Reproduction` or what ``reproduce_ds`` returns.
    """
    record = {
        **view,
        "H": float(reproduction.H),
        "H_per_frame": {f: float(h) for f, h in reproduction.H_per_frame.items()},
        "gamma": None if reproduction.gamma is None else float(reproduction.gamma),
        "out_of_reach": "out of reach" in str(getattr(reproduction, "reason", "") or ""),
        **{k: v for k, v in outcome.items() if k != "simulated_hand_path"},
        "created": time.time(),
    }
    arrays = {
        "t": np.asarray(reproduction.t, float),
        "joint_angles": np.asarray(reproduction.joint_angles, float),
        "hand_path": np.asarray(reproduction.hand_path, float),
        "simulated_hand_path": outcome["simulated_hand_path"],
    }
    return record, arrays
