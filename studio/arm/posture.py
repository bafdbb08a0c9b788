"""Joint postures for the hand: the damped-least-squares IK step and the goal posture (thesis 3.3, 4.6).

:func:`ik_step` moves the joints one step toward a hand target (the Cartesian rollouts follow the DS's hand
targets with it); :func:`goal_posture` solves for the posture that puts the hand at a point, and
:func:`remembered_goal_posture` remembers it per point and seed (a re-plan after an obstacle moved keeps
the goal).
"""

from __future__ import annotations

import threading
from collections import OrderedDict

import numpy as np

from studio.sim.robot import Arm

IK_DAMPING = 0.02
"""Damping lambda of the least-squares IK [m] (as the kinesthetic world's)."""
_IK_REGULARISER = IK_DAMPING**2 * np.eye(3)


def ik_step(arm: Arm, q: np.ndarray, target: np.ndarray, dt: float) -> np.ndarray:
    """One damped-least-squares step of the joints ``q`` (n,) toward the hand ``target`` (3,) [m].

    dq = J^T (J J^T + lambda^2 I)^-1 (x* - x(q)), scaled so |dq_i| <= velocity_limit_i dt, then clipped to the
    joint limits (3.3 with damping).
    """
    x, J = arm.forward(q)
    dq = J.T @ np.linalg.solve(J @ J.T + _IK_REGULARISER, target - x)
    dq /= max(1.0, float(np.max(np.abs(dq) / (arm.velocity_limit * dt))))
    return np.clip(q + dq, arm.lower, arm.upper)


def goal_posture(
    arm: Arm, point: np.ndarray, seed: np.ndarray, iterations: int = 200
) -> tuple[np.ndarray, float]:
    """Joint angles that put the hand at ``point`` [m] by damped least squares from ``seed`` (n,).

    Returns the posture and the distance [m] its hand stays from ``point`` (> 0 when out of reach).
    """
    q = np.clip(np.asarray(seed, float), arm.lower, arm.upper)
    for _ in range(iterations):
        x, J = arm.forward(q)
        q = np.clip(q + J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(3), point - x), arm.lower, arm.upper)
    return q, float(np.linalg.norm(arm.hand_position(q) - point))


_GOAL_POSTURES: OrderedDict[tuple, tuple[np.ndarray, float]] = OrderedDict()
_GOAL_POSTURES_LOCK = threading.Lock()
GOAL_POSTURES_KEPT = 64
"""Goal postures :func:`remembered_goal_posture` keeps (a re-plan after an obstacle moved keeps the goal)."""


def remembered_goal_posture(arm: Arm, point: np.ndarray, seed: np.ndarray) -> tuple[np.ndarray, float]:
    """:func:`goal_posture` of ``arm`` (a robot's cached arm), remembered per exact point and seed."""
    key = (arm.robot, arm.side, np.asarray(point, float).tobytes(), np.asarray(seed, float).tobytes())
    with _GOAL_POSTURES_LOCK:
        found = _GOAL_POSTURES.get(key)
        if found is not None:
            _GOAL_POSTURES.move_to_end(key)
    if found is None:
        found = goal_posture(arm, point, seed)
        with _GOAL_POSTURES_LOCK:
            _GOAL_POSTURES[key] = found
            while len(_GOAL_POSTURES) > GOAL_POSTURES_KEPT:
                _GOAL_POSTURES.popitem(last=False)
    return found[0].copy(), found[1]
