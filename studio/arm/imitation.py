"""The task seen by an imitator robot other than the demonstrator (chapter 3, 3.4.1, 3.4.3).

The demonstrations are retargeted to the imitator's arm (its joints mapped and clipped, hand path and
objects rescaled about the shoulders by the ratio of the arm lengths), the scene rescaled to its
workspace, and a task model fitted on them with the demonstrator's training settings, once per training.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from studio.demos.demonstration import Demonstration
from studio.exceptions import InvalidInput, ModelError, SceneError
from studio.learn.correspondence import arm_length_ratio, joint_map, rescale_path, retarget
from studio.learn.reproduce import TaskModel, fit_task_model
from studio.learn.task_model import DemoArrays
from studio.sim.robot import Arm, load_robot
from studio.sim.scene import Scene, SceneObject, place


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


def retargeted(demo: Demonstration, imitator: Arm) -> DemoArrays:
    """``demo``, recorded on ``demo.robot``'s arm, as ``imitator``'s arm of the same side sees it through
    the correspondence map (3.4.1): joints mapped and clipped to its limits, hand path and objects rescaled
    about the shoulders by the ratio of the arm lengths (3.4.3)."""
    if demo.arm != imitator.side:
        raise InvalidInput(
            f"arm: a demonstration of the {demo.arm} arm cannot be retargeted to a {imitator.side} arm",
            field="arm",
        )
    demonstrator = load_robot(demo.robot).arm(demo.arm)
    ratio = arm_length_ratio(arm_reach(demonstrator), arm_reach(imitator))
    mapping = joint_map(demo.robot, imitator.robot, imitator.side)
    return retarget(
        demo, mapping, imitator.lower, imitator.upper, demonstrator.shoulder, imitator.shoulder, ratio
    )


class Imitations:
    """The imitators' task models of one session, each fitted once per training and weighting (keyed by the
    training's time and the alphas)."""

    def __init__(self) -> None:
        self._models: dict[tuple[str, float, tuple], TaskModel] = {}

    def task(
        self,
        imitator: str,
        demonstrator: Arm,
        demonstrations: Mapping[int, Demonstration],
        scene: Scene,
        model: TaskModel,
        info: Mapping[str, Any],
    ) -> tuple[TaskModel, Scene]:
        """The task model and the scene of ``imitator``'s arm on the same side as ``demonstrator``.

        Parameters
        ----------
        imitator : str
            The robot that reproduces.
        demonstrator : Arm
            The arm the demonstrations were recorded on.
        demonstrations : mapping of int to Demonstration
            The session's demonstrations; those listed in ``info["demonstrations"]`` are retargeted.
        scene : Scene
            The demonstrator's scene.
        model : TaskModel
            The demonstrator's model, whose frames and alphas (3.29) the imitator's model keeps.
        info : mapping
            The training summary: "trained" (the cache key), "demonstrations", "seed" and
            "requested_components" (K or "auto").
        """
        arm = load_robot(imitator).arm(demonstrator.side)
        ratio = arm_length_ratio(arm_reach(demonstrator), arm_reach(arm))
        key = (imitator, float(info["trained"]), tuple(sorted(model.alphas.items())))
        if key not in self._models:
            demos = [
                retargeted(d, arm) if d.robot != imitator else d
                for k, d in sorted(demonstrations.items())
                if k in info["demonstrations"]
            ]
            if not demos:
                raise ModelError("imitator: the trained demonstrations were deleted; record, train again")
            kept = {k: m for k, m in self._models.items() if k[1] == key[1]}  # this training's
            self._models = {
                **kept,
                key: fit_task_model(
                    demos,
                    model.frames,
                    info.get("requested_components", "auto"),
                    dict(model.alphas),
                    int(info["seed"]),
                ),
            }
        return self._models[key], imitator_scene(scene, demonstrator, arm, ratio)
