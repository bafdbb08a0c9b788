"""A private scripted demonstrator for the chapter-3 experiments that do not use a task's teacher yet: dots,
chess, sugar and bucket (stirring uses :func:`studio.tasks.stirring.demonstrate`).

The demonstrations are made here by
pure kinematics through :class:`studio.sim.robot.Arm`: minimum-jerk hand paths
(:func:`studio.tasks.teacher.minimum_jerk_via`) turned into joint angles by damped least squares with a
null-space
pull to rest (3.30)-(3.32), plus a millimetre of noise. For the reaching experiment the demonstrator has a
person's shoulder (the roll may swing 45 deg inward, where the robots stop at 0): the thesis's human
demonstrator could cross the arms further than HOAP-2.
Demonstration sets depend on (robot, task, n, seed) only.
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


def task_layout(robot: str, task: str) -> dict:
    """Where the object is demonstrated and where it is carried to, for chess, sugar and bucket (3.4.5)."""
    r = load_robot(robot)
    right = r.arm("right")
    reach, half = _reach_length(right), float(abs(right.shoulder[1]))
    front = right.shoulder[0] + 0.55 * reach
    table = r.table_height + 0.01
    if task == "chess":  # a piece in front of the right arm, moved one square forward-left
        return {
            "object": np.array([front, -half, table]),
            "carry": np.array([0.03, 0.04, 0.0]),
            "spread": 0.02,
        }
    if task == "sugar":  # a box in the middle; the sugar on its right half, brought up to the mouth
        mouth = np.array([right.shoulder[0] + 0.35 * reach, 0.0, right.shoulder[2] + 0.02])
        return {"object": np.array([front, -0.4 * half, table]), "to": mouth, "spread": 0.015}
    return {"object": np.array([front, 0.0, table]), "carry": np.array([-0.02, 0.0, 0.06]), "spread": 0.02}


def carry_demos(robot: str, task: str, side: str, n: int, seed: int) -> list[DemoArrays]:
    """Grasp an object (closing the hand at 1.5 s) and carry it (until 3 s), one arm (3.4.5).

    The bucket is held by both hands at its handles, 0.7 shoulder half-widths either side of its centre, so
    each arm's demonstration is this function with its own side and the same seed.
    """
    r = load_robot(robot)
    arm = r.arm(side)
    layout = task_layout(robot, task)
    flip = np.array([1.0, -1.0, 1.0]) if side == "left" else np.ones(3)
    handle = np.array([0.0, -0.7 * abs(arm.shoulder[1]), 0.0])  # the right hand's handle, from the centre
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 3.0, SAMPLES)
    demos = []
    for _ in range(n):
        centre = layout["object"] if task == "bucket" else layout["object"] * flip
        o = centre + np.r_[rng.normal(0, layout["spread"], 2), 0.0]
        grasp = o + (handle * flip if task == "bucket" else 0.0)
        goal = layout["to"] * flip if "to" in layout else grasp + layout["carry"] * flip
        q0 = np.clip(arm.rest + rng.normal(0, 0.05, arm.n), arm.lower, arm.upper)
        p0 = arm.hand_position(q0)
        take = minimum_jerk_via(p0, grasp + np.array([0, 0, 0.04]), grasp, 1.0, 1.5)
        bring = minimum_jerk_via(grasp, grasp + np.array([0, 0, 0.04]), goal, 0.5, 1.5)
        path = np.where((t <= 1.5)[:, None], take(t), bring(t - 1.5)) + rng.normal(0, 0.001, (SAMPLES, 3))
        q = follow(arm, q0, path, np.asarray(arm.lower), np.asarray(arm.upper))
        grip = (t >= 1.5).astype(float)
        demos.append(_demo(arm, t, q, {task: np.repeat(o[None], SAMPLES, axis=0)}, grip))
    return demos
