"""One reaching problem on the simulated arm, resolved and checked once: world, model, goal, start (4.6, 5.3).

:func:`arm_setup` builds the :class:`ArmSetup` every rollout of a problem shares; :func:`reached` is the
task-success test on the final hand position; :func:`obstacle_repulsors` gives the repulsors (5.5) of a
scene's obstacles.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from studio.arm.ds_model import DSModel, as_ds_model
from studio.arm.posture import remembered_goal_posture
from studio.exceptions import InvalidInput
from studio.learn.dynamics import Repulsor
from studio.sim.arm_collision import ArmCollision
from studio.sim.robot import Arm
from studio.sim.scene import Scene, SceneObject
from studio.sim.world import World

GOAL_LIFT = 0.01
"""The goal point is this much above the demonstrations' mean final hand point [m]: they end 2-6 mm clear of
the box's wall, less than the played arm's sag."""
GOAL_TOLERANCE = 0.02
"""d of the success test |x_T - x^g| < d for goals that are not boxes [m]."""
ENTRY_MARGIN = 0.01
"""The hand must end this far inside the box's footprint [m] (box-entry test)."""
ENTRY_HEIGHT = 0.08
"""... and at most this high above the rim [m]."""
REPULSOR_MARGIN = 0.04
"""Sigma_R of an obstacle's repulsor: diag((half size + margin)^2) [m]."""
REPULSOR_AMPLITUDE = 0.2
"""A_R of each repulsor (5.5) [m^4/s^2, the Gaussian density being in 1/m^3]."""


def reached(hand: np.ndarray, goal: np.ndarray, target: SceneObject | None) -> bool:
    """The task-success test on the final hand position (3,) [m].

    A box is reached from above when the hand ends over its opening, :data:`ENTRY_MARGIN` inside the
    footprint, between the rim and :data:`ENTRY_HEIGHT` above it (box-entry test); any other goal when
    |x_T - x^g| < :data:`GOAL_TOLERANCE` (4.5.5).
    """
    if target is not None and target.kind == "box":
        half = target.half_size
        rim = target.position[2] + half[2]
        inside = np.all(np.abs(hand[:2] - target.position[:2]) <= half[:2] - ENTRY_MARGIN)
        return bool(inside and rim < hand[2] < rim + ENTRY_HEIGHT)
    return bool(np.linalg.norm(hand - goal) < GOAL_TOLERANCE)


def obstacle_repulsors(scene: Scene) -> list[Repulsor]:
    """One Gaussian repulsor (5.5) per obstacle of ``scene``, centred on it, Sigma_R from its size."""
    return [
        Repulsor(
            o.position.copy(), np.diag((o.half_size + REPULSOR_MARGIN) ** 2), REPULSOR_AMPLITUDE, 0.0,
            float(np.linalg.norm(o.half_size)),
        )
        for o in scene
        if o.kind == "obstacle"
    ]  # fmt: skip


@dataclass(frozen=True, eq=False)
class ArmSetup:
    """What every rollout of one reaching problem shares, resolved and checked once.

    Attributes: ``world`` (its own :class:`World`, also used for physics playback), ``arm``, ``collision``
    (a private MjData), ``model`` (:class:`~studio.arm.ds_model.DSModel`), ``target`` (the goal object),
    ``goal_point`` (3,) [m], ``goal_joints`` (n,) [rad] (IK of the goal point), ``goal_error`` [m] (how far
    that IK ends from it), ``start_joints`` (n,) [rad].
    """

    world: World
    arm: Arm
    collision: ArmCollision
    model: DSModel
    target: SceneObject
    goal_point: np.ndarray
    goal_joints: np.ndarray
    goal_error: float
    start_joints: np.ndarray


def arm_setup(
    robot: str,
    arm: str,
    scene: Scene,
    demonstrations: Sequence[Any] | None,
    start: np.ndarray | None,
    goal: str | None,
    model: Any,
    *,
    built: tuple[World, ArmCollision] | None = None,
) -> ArmSetup:
    """Build the world, the model and the goal of a reaching problem, or raise :class:`InvalidInput`.

    ``goal`` names the goal object (default: the model's, "box" for the box task). ``start`` is the initial
    joint posture (n,) or None for the demonstrations' mean start. Raises when the start is outside the joint
    limits or touches an object or the table, when the goal object is missing, and when the goal posture
    touches an obstacle (obstacles enclose the goal). ``built`` is the world and collision test to use
    instead of new ones (:func:`studio.sim.arm_collision.borrowed_world` of the same robot, arm and scene).
    """
    world = World(robot, arm, scene) if built is None else built[0]
    ds_model = as_ds_model(model, demonstrations, goal or "box")
    name = goal or ds_model.goal
    if name not in world.scene:
        raise InvalidInput(f"goal: object {name!r} not in the scene {list(world.scene.names)}", field="goal")
    target = world.scene[name]
    the_arm = world.arm
    if start is None:
        q0 = np.clip(ds_model.start_posture, the_arm.lower, the_arm.upper)
    else:
        q0 = np.asarray(start, float)
        if q0.shape != (the_arm.n,) or not np.all(np.isfinite(q0)):
            raise InvalidInput(
                f"start: {the_arm.n} finite joint angles [rad], got {q0.tolist()}", field="start"
            )
        if np.any(q0 < the_arm.lower - 1e-9) or np.any(q0 > the_arm.upper + 1e-9):
            raise InvalidInput(
                f"start: {np.round(q0, 3).tolist()} outside the joint limits "
                f"[{np.round(the_arm.lower, 3).tolist()}, {np.round(the_arm.upper, 3).tolist()}] rad",
                field="start",
            )
    collision = ArmCollision(world) if built is None else built[1]
    touching = collision.contact_at(q0)
    if touching is not None:
        raise InvalidInput(f"start: the arm touches {touching} at the start posture", field="start")
    point = target.position + ds_model.goal_offset + np.array([0.0, 0.0, GOAL_LIFT])
    q_goal, error = remembered_goal_posture(the_arm, point, ds_model.end_posture)
    touching = collision.contact_at(q_goal)
    if touching is not None and error < GOAL_TOLERANCE:
        raise InvalidInput(
            f"goal: the arm touches {touching} at the goal posture (obstacles enclose the goal)", field="goal"
        )
    return ArmSetup(world, the_arm, collision, ds_model, target, point, q_goal, error, q0)
