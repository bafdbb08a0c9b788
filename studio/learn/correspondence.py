"""The correspondence problem (1.2, 3.4.1): a demonstrator's arm motion mapped onto another robot's arm.

Joint conventions assumed (both arms of a robot turn about the same world axes; world x forward, y left, z
up):

- Robota II (demonstrator), zero pose arms hanging: flexion raises the arm forward (rotation about -y), then
  abduction about the forward axis (+ outward for the left arm), humeral rotation about the upper arm, and the
  elbow (+ flexes, the forearm coming forward from the hanging pose).
- HOAP-3 / HOAP-2 (imitator), zero pose arms stretched forward: shoulder pitch about +y (pi/2 = hanging), roll
  about +z, yaw about +x along the upper arm, elbow about +y (- flexes); see :mod:`studio.learn.kinematics`.

With these, the Robota chain R_y(-f) R_x(a) R_z(-r) R_y(-e) applied to the hanging arm equals HOAP's chain
R_y(pi/2 - f) R_z(a) R_x(r) R_y(-e) applied to the forward arm, so pitch = pi/2 - flexion, roll = abduction,
yaw = humeral rotation and elbow = -elbow (:data:`ROBOTA2_TO_HOAP`). The hand path is rescaled about the
shoulder by the ratio of the arm lengths.
"""

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from studio.exceptions import InvalidInput
from studio.learn.task_model import DemoArrays


@dataclass(frozen=True)
class JointMap:
    """q_imitator = sign * q_demonstrator + offset, joint by joint (then clipped to the imitator's limits).

    Attributes
    ----------
    sign : (n,) of +-1
    offset : (n,) [rad]
    """

    sign: tuple[float, ...]
    offset: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.sign) != len(self.offset) or not all(s in (-1.0, 1.0) for s in self.sign):
            raise InvalidInput("sign must be +-1 per joint and offset as long as sign", field="sign")


ROBOTA2_TO_HOAP = JointMap(sign=(-1.0, 1.0, 1.0, -1.0), offset=(np.pi / 2, 0.0, 0.0, 0.0))


def map_joints(
    joint_angles: ArrayLike, joint_map: JointMap, lower: ArrayLike, upper: ArrayLike
) -> np.ndarray:
    """Demonstrator joint angles (T, n) or (n,) [rad] -> imitator's, clipped into [lower, upper]."""
    q = np.asarray(joint_angles, float)
    n = len(joint_map.sign)
    if q.shape[-1] != n or not np.all(np.isfinite(q)):
        raise InvalidInput(
            f"joint_angles must be finite with {n} columns, got shape {q.shape}", field="joint_angles"
        )
    mapped = np.asarray(joint_map.sign) * q + np.asarray(joint_map.offset)
    return np.clip(mapped, np.asarray(lower, float), np.asarray(upper, float))


def arm_length_ratio(demonstrator_length: float, imitator_length: float) -> float:
    """Workspace scale imitator / demonstrator from the arm lengths (shoulder to hand) [m]."""
    if not demonstrator_length > 0 or not imitator_length > 0:
        raise InvalidInput("arm lengths must be positive [m]", field="arm_length")
    return float(imitator_length) / float(demonstrator_length)


def rescale_path(
    path: ArrayLike, demonstrator_shoulder: ArrayLike, imitator_shoulder: ArrayLike, ratio: float
) -> np.ndarray:
    """Points (T, 3) about the demonstrator's shoulder -> about the imitator's, scaled by `ratio` (3.4.3)."""
    p = np.asarray(path, float)
    if p.shape[-1] != 3 or not np.all(np.isfinite(p)):
        raise InvalidInput(f"path must be finite (T, 3) points, got shape {p.shape}", field="path")
    if not ratio > 0:
        raise InvalidInput(f"ratio must be positive, got {ratio}", field="ratio")
    return np.asarray(imitator_shoulder, float) + ratio * (p - np.asarray(demonstrator_shoulder, float))


def retarget(
    demo: Any,
    joint_map: JointMap,
    lower: ArrayLike,
    upper: ArrayLike,
    demonstrator_shoulder: ArrayLike,
    imitator_shoulder: ArrayLike,
    ratio: float,
) -> DemoArrays:
    """A demonstration (DemoArrays-like) seen from the imitator: joints mapped, hand and objects rescaled."""
    return DemoArrays(
        t=np.asarray(demo.t, float),
        joint_angles=map_joints(demo.joint_angles, joint_map, lower, upper),
        hand_path=rescale_path(demo.hand_path, demonstrator_shoulder, imitator_shoulder, ratio),
        objects={
            name: rescale_path(o, demonstrator_shoulder, imitator_shoulder, ratio)
            for name, o in demo.objects.items()
        },
        gripper=getattr(demo, "gripper", None),
        arm=getattr(demo, "arm", None),
    )
