"""A private scripted demonstrator for the reaching experiment (figs. 3.7-3.8), the one chapter-3 experiment
that does not use its task's teacher. The dots teacher (:mod:`studio.tasks.dots`) starts each reach near the
arm's rest posture; on its demonstrations the left arm's H is 0.63-0.78 against the right arm's 0.22-0.45
with the dot, so the ipsilateral substitution of fig. 3.8 does not appear. This demonstrator, like the
thesis's, reaches from the middle of the body.

The demonstrations are made by pure kinematics through :class:`studio.sim.robot.Arm`: minimum-jerk hand
paths (:func:`studio.tasks.teacher.minimum_jerk_via`) turned into joint angles by damped least squares with
a null-space pull to rest (3.30)-(3.32), plus a millimetre of noise. The demonstrator has a person's shoulder
(the roll may swing 45 deg inward, where the robots stop at 0): the thesis's human demonstrator could cross
the arms further than HOAP-2.
Demonstration sets depend on (robot, dot, n, seed) only.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from studio.learn.kinematics import HOAP_MIRROR_SIGN
from studio.learn.task_model import DemoArrays
from studio.sim.robot import Arm, load_robot
from studio.tasks.teacher import minimum_jerk_via

SAMPLES = 100
"""T of every demonstration."""
HUMAN_ROLL = np.deg2rad(45.0)
"""How far the demonstrator's shoulder rolls inward [rad]; the robots stop at 0."""


def _smooth(s: np.ndarray) -> np.ndarray:
    """Minimum-jerk time scaling 10 s^3 - 15 s^4 + 6 s^5 on [0, 1]."""
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def _reach_length(arm: Arm) -> float:
    return float(np.linalg.norm(arm.hand_position(np.zeros(arm.n)) - arm.shoulder))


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


def _demo(arm: Arm, t: np.ndarray, q: np.ndarray, objects: dict, gripper: np.ndarray) -> DemoArrays:
    hand = np.array([arm.hand_position(row) for row in q])
    return DemoArrays(t, q, hand, objects, gripper, arm.side)


def _posture_at(arm: Arm, hand: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """A posture with the hand at ``hand``, reached from rest along a straight line."""
    return follow(arm, arm.rest, np.linspace(arm.hand_position(arm.rest), hand, 30), lower, upper)[-1]


def dot_position(robot: str) -> np.ndarray:
    """The target dot (3,) [m]: 2 cm left of the furthest the right hand reaches there within its limits."""
    r = load_robot(robot)
    arm = r.arm("right")
    dot = np.array([arm.shoulder[0] + 0.5 * _reach_length(arm), 0.0, r.table_height + 0.03])
    postures = np.random.default_rng(0).uniform(arm.lower, arm.upper, size=(30000, arm.n))
    hands = np.array([arm.hand_position(q) for q in postures])
    near = (np.abs(hands[:, 0] - dot[0]) < 0.01) & (np.abs(hands[:, 2] - dot[2]) < 0.01)
    dot[1] = hands[near, 1].max() + 0.02
    return dot


def reaching_demos(robot: str, dot: bool, n: int, seed: int) -> tuple[list[DemoArrays], np.ndarray]:
    """Contralateral reaches of the right hand from the middle to the dot on the left (3.4.1).

    With the dot the hand aims at it (a minimum-jerk hand path); without it the demonstrator repeats the
    gesture in joint space (a minimum-jerk joint motion to the reach's end posture, 0.1 rad of noise), as the
    children of Bekkering et al. copy the movement when no target is shown.
    """
    r = load_robot(robot)
    arm = r.arm("right")
    lower, upper = np.array(arm.lower), np.array(arm.upper)
    upper[1] = HUMAN_ROLL
    target = dot_position(robot)
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 2.0, SAMPLES)
    middle = np.array([arm.shoulder[0] + 0.45 * _reach_length(arm), -0.01, r.table_height + 0.06])
    demos = []
    for _ in range(n):
        q0 = _posture_at(arm, middle + rng.normal(0, 0.004, 3), lower, upper)
        o = target + np.array([rng.normal(0, 0.015), rng.normal(0, 0.005), 0.0])
        p0 = arm.hand_position(q0)
        via = 0.5 * (p0 + o) + np.array([0.01, 0.0, 0.03])
        path = minimum_jerk_via(p0, via, o, 1.0, 2.0)(t) + rng.normal(0, 0.001, (SAMPLES, 3))
        q = follow(arm, q0, path, lower, upper)
        if not dot:
            end = q[-1] + rng.normal(0, 0.1, arm.n)
            q = q0 + _smooth(t / t[-1])[:, None] * (end - q0)
        objects = {"dot": np.repeat(o[None], SAMPLES, axis=0)} if dot else {}
        demos.append(_demo(arm, t, q, objects, np.zeros(SAMPLES)))
    return demos, target


def anatomical(demos: Sequence[DemoArrays]) -> list[DemoArrays]:
    """The left arm's view: the same Cartesian goals (mirror imitation is a translation, 3.4.3), joint angles
    mapped anatomically (shoulder roll and yaw change sign)."""
    return [
        DemoArrays(d.t, d.joint_angles * HOAP_MIRROR_SIGN, d.hand_path, d.objects, d.gripper, "left")
        for d in demos
    ]
