"""What a task bundles (issue 7): scene, scripted teacher, success test, alpha weights, method."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from studio.demos.demonstration import Demonstration
from studio.sim.scene import Scene


@dataclass(frozen=True)
class Task:
    """A ready-made scenario.

    Attributes
    ----------
    name : str
    description : str
        What the robot must do, in plain words.
    default_scene : callable
        ``default_scene(robot: str, arm: str) -> Scene``, already placed on the robot's table.
    demonstrate : callable
        ``demonstrate(robot: str, arm: str, count: int, seed: int) -> list[Demonstration]``, the scripted
        teacher dragging the simulated arm.
    success : callable
        ``success(hand_path, scene: Scene, collided: bool) -> bool``; ``hand_path`` is ``(T, 3)``, or
        ``(T, 6)`` (right hand, then left) for the two-arm bucket task.
    alphas : tuple of float
        Default weights alpha_1..3 of the reproduction (5.1 for the potential field).
    method : str
        The reproduction method that suits the task ("potential-field", "ds", "gamma-ik", ...).
    """

    name: str
    description: str
    default_scene: Callable[[str, str], Scene]
    demonstrate: Callable[[str, str, int, int], Sequence[Demonstration]]
    success: Callable[[np.ndarray, Scene, bool], bool]
    alphas: tuple[float, ...]
    method: str
