"""The arm's links along a joint trajectory, for the Rerun recording to replay the robot moving.

Forward kinematics (3.1) of the robot's positioning chain (Pinocchio) gives the pose of every joint's link
and of the hand, downsampled to :data:`REPLAY_HZ` so that a recording stays small.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from studio.lazy_imports import HEAVY
from studio.sim.robot import Arm, load_robot

REPLAY_HZ = 20.0
"""Samples per second of the replayed arm (a demonstration is sampled at 100 Hz)."""


def matching_arm(robot: str, joint_names: Sequence[str]) -> Arm | None:
    """The arm of ``robot`` whose positioning joints are ``joint_names`` (in that order), or None."""
    arms = load_robot(robot).arms.values()
    return next((arm for arm in arms if arm.joint_names == tuple(joint_names)), None)


def replay_times(t: np.ndarray, hz: float = REPLAY_HZ) -> np.ndarray:
    """Indices of ``t`` (T,) [s] about ``1/hz`` apart, first and last included."""
    t = np.asarray(t, float)
    if t.size == 0:
        return np.zeros(0, dtype=int)
    ticks = np.searchsorted(t, np.arange(t[0], t[-1], 1.0 / hz))
    return np.unique(np.append(ticks, t.size - 1))


def arm_motion(arm: Arm, t: np.ndarray, joint_angles: np.ndarray) -> dict[str, np.ndarray]:
    """The arm's link poses in the world frame along ``joint_angles`` (T, n) at times ``t`` (T,) [s].

    Returns
    -------
    dict
        ``t`` (S,) the times kept (:func:`replay_times`); ``links`` (L,) the names (each positioning joint's
        link, then ``hand``); ``translations`` (S, L, 3) [m] and ``quaternions`` (S, L, 4) (x, y, z, w);
        ``segments`` (L, 3): each link's bone, from its origin to the next link's, in its own frame.
    """
    import pinocchio as pin  # imported on first use: the server starts without it

    with HEAVY:  # not beside the server's warm-up (:mod:`studio.lazy_imports`)
        from scipy.spatial.transform import Rotation

    keep = replay_times(t)
    q = np.asarray(joint_angles, float).reshape(len(t), -1)[keep]
    model, data = arm.model, arm.data
    hand = model.getFrameId(arm.hand_site)
    translations = np.zeros((len(keep), model.njoints, 3))
    rotations = np.zeros((len(keep), model.njoints, 3, 3))
    for s, row in enumerate(q):
        pin.framesForwardKinematics(model, data, row)
        poses = [data.oMi[j] for j in range(1, model.njoints)] + [data.oMf[hand]]
        translations[s] = [p.translation for p in poses]
        rotations[s] = [p.rotation for p in poses]
    if len(keep):
        steps = np.diff(translations[0], axis=0, append=translations[0][-1:])
        segments = np.einsum("lji,lj->li", rotations[0], steps)  # R^T (p_next - p)
    else:
        segments = np.zeros((model.njoints, 3))
    quaternions = Rotation.from_matrix(rotations.reshape(-1, 3, 3)).as_quat().reshape(len(keep), -1, 4)
    links = np.array([*(model.names[j] for j in range(1, model.njoints)), "hand"])
    return {
        "t": np.asarray(t, float)[keep],
        "links": links,
        "translations": translations,
        "quaternions": quaternions,
        "segments": segments,
    }
