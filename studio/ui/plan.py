"""The live plan: the hand path the trained model would take while the learner drags an object (4.6).

Nothing is stored: it answers a dragged object at once, on the live worker's preview thread.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from studio.arm.ds_model import as_ds_model
from studio.exceptions import StudioError
from studio.learn.reproduce import reproduce
from studio.session.job import RolloutAdapter
from studio.session.state import SIM_METHODS
from studio.session.teaching_summary import DEFAULT_METHOD
from studio.sim.robot import load_robot
from studio.sim.scene import Scene

PLAN_METHOD = DEFAULT_METHOD
"""The method of the live plan until the learner picks another: the one "Try it" uses by default."""


def planning_model(session: Any) -> Any:
    """The model the live plan uses: with :mod:`studio.arm.rollout` (the default adapter), the
    dynamical-system
    model it would fit from the session's task model on every call (chapter 5), fitted once here; with any
    other rollout, the task model itself."""
    model = session.model
    if model is None or not isinstance(session.rollout, RolloutAdapter):
        return model
    try:
        return as_ds_model(model, None, session.task or "box")
    except StudioError:
        return model


def preview_path(session: Any, scene: Scene, plan_model: Any = None, method: str = PLAN_METHOD) -> np.ndarray:
    """The hand path (T, 3) the trained model would take in ``scene`` from the demonstrations' start with
    ``method``: a dynamical system of chapters 4-5 (``plan_model``, :func:`planning_model`, replaces the
    session's model for the rollout), else gamma-IK (3.33-3.40) or constraint IK (3.47) on arrays alone,
    weighted by the alphas; gamma-IK too when the rollout refuses. Nothing is stored: this is the live
    answer to a dragged object."""
    with session.lock:
        model, robot, side = session.model, session.robot, session.arm
        demonstrations = [session.demonstrations[k] for k in sorted(session.demonstrations)]
    objects = {o.name: o.position for o in scene}
    arms = {side: load_robot(robot).arm(side)}
    if method not in SIM_METHODS:
        return np.asarray(reproduce(model, arms, None, objects, method).hand_path, dtype=float)
    inputs = {"robot": robot, "arm": side, "scene": scene, "demonstrations": demonstrations,
              "model": model if plan_model is None else plan_model}  # fmt: skip
    try:
        result = session.rollout.reproduce_ds(**inputs, method=method, start=None, seed=0)
    except StudioError:
        result = reproduce(model, arms, None, objects, "gamma-ik")
    return np.asarray(result.hand_path, dtype=float)
