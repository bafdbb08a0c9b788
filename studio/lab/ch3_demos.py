"""Kinematic helpers of the chapter-3 experiments' demonstrations: following a hand path by damped least
squares with a pull to rest (3.30)-(3.32), and the left arm's anatomical view of right-arm demonstrations
(3.4.3). The reaching experiment (figs. 3.7-3.8) uses the dots teacher (:mod:`studio.tasks.dots`, reaching
from the body's middle).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from studio.learn.kinematics import HOAP_MIRROR_SIGN
from studio.learn.task_model import DemoArrays
from studio.sim.robot import Arm


def follow(
    arm: Arm, start: np.ndarray, hand_path: np.ndarray, lower: np.ndarray, upper: np.ndarray
) -> np.ndarray:
    """Joint angles (T, n) following a hand path by damped least squares (3.30) with a pull to rest (3.32)."""
    q = np.clip(np.asarray(start, float), lower, upper)
    out = np.empty((len(hand_path), q.size))
    out[0] = q
    for k, target in enumerate(hand_path[1:], start=1):
        for _ in range(2):
            x, jac = arm.forward(q)
            step = jac.T @ np.linalg.solve(jac @ jac.T + 4e-4 * np.eye(3), target - x)
            null = np.eye(q.size) - np.linalg.pinv(jac) @ jac
            q = np.clip(q + step + 0.05 * null @ (arm.rest - q), lower, upper)
        out[k] = q
    return out


def anatomical(demos: Sequence[DemoArrays]) -> list[DemoArrays]:
    """The left arm's view: the same Cartesian goals (mirror imitation is a translation, 3.4.3), joint angles
    mapped anatomically (shoulder roll and yaw change sign)."""
    return [
        DemoArrays(d.t, d.joint_angles * HOAP_MIRROR_SIGN, d.hand_path, d.objects, d.gripper, "left")
        for d in demos
    ]
