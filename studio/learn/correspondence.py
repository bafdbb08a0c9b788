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
yaw = humeral rotation and elbow = -elbow (:data:`ROBOTA2_TO_HOAP`, the analytic chains of
:mod:`studio.learn.kinematics`). The MJCF arms of ``robots/`` keep each joint's sign per side instead of
mirroring it, so HOAP's right roll and Robota II's left humeral rotation turn the other way there
(:data:`ROBOTA2_TO_HOAP_ARMS`, one map per arm; :func:`joint_map` picks it for a demonstrator / imitator pair,
HOAP-3 and HOAP-2 share their joints, HOAP to Robota II is the inverse map). The hand path is rescaled about
the shoulder by the ratio of the arm lengths.
"""

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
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

    def inverse(self) -> "JointMap":
        """The map back: q_demonstrator = sign * (q_imitator - offset) (sign = 1 / sign for +-1)."""
        return JointMap(self.sign, tuple(-s * o for s, o in zip(self.sign, self.offset, strict=True)))


ROBOTA2_TO_HOAP = JointMap(sign=(-1.0, 1.0, 1.0, -1.0), offset=(np.pi / 2, 0.0, 0.0, 0.0))
ROBOTA2_TO_HOAP_ARMS: Mapping[str, JointMap] = MappingProxyType(
    {
        "right": JointMap(sign=(-1.0, -1.0, 1.0, -1.0), offset=(np.pi / 2, 0.0, 0.0, 0.0)),
        "left": JointMap(sign=(-1.0, 1.0, -1.0, -1.0), offset=(np.pi / 2, 0.0, 0.0, 0.0)),
    }
)
"""Robota II -> HOAP-3/HOAP-2 per arm for the MJCF models of ``robots/`` (pitch = pi/2 - flexion, roll =
-+abduction, yaw = +-humeral rotation, elbow = -elbow): with the elbows straight the hand points the same
way from both shoulders."""
HOAP_FAMILY = ("hoap3", "hoap2")
"""Robots with the same four arm joints (shoulder pitch, roll, yaw, elbow): the identity maps them."""


def joint_map(demonstrator: str, imitator: str, side: str) -> JointMap:
    """The joint correspondence of ``side``'s arm from ``demonstrator`` to ``imitator`` (robot names).

    Identity within the HOAP family and for the same robot, :data:`ROBOTA2_TO_HOAP_ARMS` from Robota II to
    HOAP and its inverse back; any other pair is refused naming the pairs known.
    """
    if side not in ROBOTA2_TO_HOAP_ARMS:
        raise InvalidInput(f"arm: {side!r}, expected one of {list(ROBOTA2_TO_HOAP_ARMS)}", field="arm")
    family = (*HOAP_FAMILY, "robota2")
    if demonstrator not in family or imitator not in family:
        raise InvalidInput(
            f"imitator: no joint correspondence from {demonstrator!r} to {imitator!r}; known robots "
            f"{list(family)}",
            field="imitator",
        )
    if demonstrator == imitator or {demonstrator, imitator} <= set(HOAP_FAMILY):
        return JointMap(sign=(1.0,) * 4, offset=(0.0,) * 4)
    to_hoap = ROBOTA2_TO_HOAP_ARMS[side]
    return to_hoap if demonstrator == "robota2" else to_hoap.inverse()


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
