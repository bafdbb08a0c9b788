"""Robota II (demonstrator) to HOAP (imitator) joint correspondence and workspace rescaling."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from studio.exceptions import InvalidInput
from studio.learn.correspondence import (
    ROBOTA2_TO_HOAP,
    JointMap,
    arm_length_ratio,
    map_joints,
    rescale_path,
    retarget,
)
from studio.learn.kinematics import Hoap3ArmGeometry
from studio.learn.reproduce import DemoArrays

L1, L2 = 0.111, 0.171


def _rot(axis, angle: float) -> np.ndarray:
    return Rotation.from_rotvec(np.asarray(axis, float) * angle).as_matrix()


def _robota_hand(q: np.ndarray, shoulder: np.ndarray) -> np.ndarray:
    """Robota II arm on its own terms: hanging zero pose, flexion, abduction, humeral rotation, elbow."""
    flexion, abduction, rotation, elbow = q
    down = np.array([0.0, 0.0, -1.0])
    r_shoulder = _rot([0, -1, 0], flexion) @ _rot([1, 0, 0], abduction) @ _rot(down, rotation)
    forearm = r_shoulder @ _rot([0, -1, 0], elbow) @ down
    return shoulder + L1 * r_shoulder @ down + L2 * forearm


def test_mapped_joints_put_the_hand_at_the_same_place() -> None:
    shoulder = np.array([0.0, 0.1, 0.0])
    wide = np.full(4, 2 * np.pi)
    hoap = Hoap3ArmGeometry("left", shoulder=shoulder, lower=-wide, upper=wide)
    rng = np.random.default_rng(0)
    q = rng.uniform([-0.5, -0.3, -1.5, 0.0], [2.5, 1.5, 1.5, 2.0], size=(50, 4))
    mapped = map_joints(q, ROBOTA2_TO_HOAP, hoap.lower, hoap.upper)
    for demo, imit in zip(q, mapped, strict=True):
        np.testing.assert_allclose(hoap.hand_position(imit), _robota_hand(demo, shoulder), atol=1e-12)
    np.testing.assert_allclose(mapped[:, 0], np.pi / 2 - q[:, 0])  # hanging arm = pitch pi/2
    np.testing.assert_allclose(mapped[:, 3], -q[:, 3])  # the elbow flexes the other way


def test_mapped_joints_are_clipped_into_the_imitator_limits() -> None:
    hoap = Hoap3ArmGeometry("left")
    q = np.array([[-1.2, 2.5, 2.5, 3.0], [0.5, 0.2, 0.1, 1.0]])
    mapped = map_joints(q, ROBOTA2_TO_HOAP, hoap.lower, hoap.upper)
    assert np.all(mapped >= hoap.lower) and np.all(mapped <= hoap.upper)
    np.testing.assert_allclose(mapped[0], [hoap.upper[0], hoap.upper[1], hoap.upper[2], hoap.lower[3]])
    np.testing.assert_allclose(mapped[1], [np.pi / 2 - 0.5, 0.2, 0.1, -1.0])
    with pytest.raises(InvalidInput, match="joint_angles"):
        map_joints(np.zeros((3, 3)), ROBOTA2_TO_HOAP, hoap.lower, hoap.upper)
    with pytest.raises(InvalidInput, match="sign"):
        JointMap(sign=(2.0,), offset=(0.0,))


def test_hand_path_rescaled_about_the_shoulders() -> None:
    demo_shoulder, imit_shoulder = np.array([0.0, 0.2, 1.3]), np.array([0.0, 0.1, 0.3])
    ratio = arm_length_ratio(0.6, 0.282)
    assert ratio == pytest.approx(0.47)
    rng = np.random.default_rng(1)
    path = demo_shoulder + rng.normal(scale=0.3, size=(20, 3))
    scaled = rescale_path(path, demo_shoulder, imit_shoulder, ratio)
    np.testing.assert_allclose(
        np.linalg.norm(scaled - imit_shoulder, axis=1), ratio * np.linalg.norm(path - demo_shoulder, axis=1)
    )
    with pytest.raises(InvalidInput, match="arm lengths"):
        arm_length_ratio(0.0, 0.3)
    with pytest.raises(InvalidInput, match="path"):
        rescale_path(np.zeros((4, 2)), demo_shoulder, imit_shoulder, ratio)


def test_retarget_a_demonstration() -> None:
    hoap = Hoap3ArmGeometry("left")
    t = np.linspace(0.0, 1.0, 10)
    demo = DemoArrays(
        t=t,
        joint_angles=np.zeros((10, 4)),
        hand_path=np.tile([0.0, 0.2, 0.7], (10, 1)),
        objects={"cup": np.tile([0.3, 0.2, 1.0], (10, 1))},
        gripper=np.zeros(10),
        arm="left",
    )
    seen = retarget(demo, ROBOTA2_TO_HOAP, hoap.lower, hoap.upper, [0.0, 0.2, 1.3], [0.0, 0.1, 0.0], 0.5)
    np.testing.assert_allclose(seen.joint_angles, np.tile([np.pi / 2, 0, 0, 0], (10, 1)))  # hanging arms
    np.testing.assert_allclose(seen.hand_path[0], [0.0, 0.1, -0.3])
    np.testing.assert_allclose(seen.objects["cup"][0], [0.15, 0.1, -0.15])
    assert seen.arm == "left"
