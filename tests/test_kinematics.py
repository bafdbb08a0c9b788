"""Planar chain and HOAP-3 arm kinematics, and the geometric IK with the elbow angle alpha^e (3.5)-(3.17)."""

import numpy as np
import pytest

from studio.exceptions import InvalidInput, RobotError
from studio.learn.kinematics import HOAP3_FOREARM, HOAP3_UPPER_ARM, Hoap3ArmGeometry, Kinematics, PlanarChain

REACH = HOAP3_UPPER_ARM + HOAP3_FOREARM


def _finite_difference_jacobian(kin: Kinematics, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    cols = [(kin.hand_position(q + h * e) - kin.hand_position(q - h * e)) / (2 * h) for e in np.eye(q.size)]
    return np.stack(cols, axis=1)


@pytest.mark.parametrize("plane", ["xz", "xy"])
def test_planar_chain_forward_and_jacobian(plane: str) -> None:
    chain = PlanarChain([0.3, 0.2, 0.1], plane=plane, base=(0.1, 0.2, 0.3))
    assert isinstance(chain, Kinematics)
    np.testing.assert_allclose(chain.hand_position(np.zeros(3)), [0.7, 0.2, 0.3], atol=1e-15)
    q = np.array([np.pi / 2, 0.0, 0.0])
    expected = [0.1, 0.2, 0.9] if plane == "xz" else [0.1, 0.8, 0.3]
    np.testing.assert_allclose(chain.hand_position(q), expected, atol=1e-15)
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = rng.uniform(-np.pi, np.pi, 3)
        np.testing.assert_allclose(chain.hand_jacobian(q), _finite_difference_jacobian(chain, q), atol=1e-8)


def test_planar_chain_rejects_bad_lengths() -> None:
    with pytest.raises(RobotError, match="lengths"):
        PlanarChain([0.3, -0.1])


def test_hoap3_conventions() -> None:
    arm = Hoap3ArmGeometry("left", shoulder=(0.0, 0.1, 0.2))
    assert isinstance(arm, Kinematics)
    np.testing.assert_allclose(arm.hand_position(np.zeros(4)), [REACH, 0.1, 0.2], atol=1e-15)  # forward
    np.testing.assert_allclose(arm.hand_position([np.pi / 2, 0, 0, 0]), [0, 0.1, 0.2 - REACH], atol=1e-15)
    assert arm.hand_position([0, 0.3, 0, 0])[1] > 0.1 + 0.05  # + roll moves the left arm outward (+y)
    hand = arm.hand_position([np.pi / 2, 0, 0, -np.pi / 2])  # hanging upper arm, elbow flexed 90 deg
    np.testing.assert_allclose(hand, [HOAP3_FOREARM, 0.1, 0.2 - HOAP3_UPPER_ARM], atol=1e-15)
    assert np.all(arm.lower < arm.rest) and np.all(arm.rest < arm.upper)


@pytest.mark.parametrize("side", ["left", "right"])
def test_hoap3_jacobian_and_batch(side: str) -> None:
    arm = Hoap3ArmGeometry(side, shoulder=(0.01, 0.1 if side == "left" else -0.1, 0.3))
    rng = np.random.default_rng(1)
    q = rng.uniform(arm.lower, arm.upper, size=(30, 4))
    positions, jacobians = arm.forward_batch(q)
    for k in range(30):
        p, jac = arm.forward(q[k])
        np.testing.assert_allclose(positions[k], p, atol=1e-15)
        np.testing.assert_allclose(jacobians[k], jac, atol=1e-15)
        np.testing.assert_allclose(jac, _finite_difference_jacobian(arm, q[k]), atol=1e-8)


def test_right_arm_is_the_mirrored_left_arm() -> None:
    left = Hoap3ArmGeometry("left", shoulder=(0.0, 0.1, 0.0))
    right = Hoap3ArmGeometry("right", shoulder=(0.0, -0.1, 0.0))
    np.testing.assert_allclose(right.lower, np.minimum(left.lower, left.upper * right.mirror_sign))
    rng = np.random.default_rng(2)
    for q in rng.uniform(left.lower, left.upper, size=(20, 4)):
        mirrored = right.hand_position(right.mirror_sign * q)
        np.testing.assert_allclose(mirrored, left.hand_position(q) * [1, -1, 1], atol=1e-15)


@pytest.mark.parametrize("side", ["left", "right"])
def test_geometric_ik_round_trip(side: str) -> None:
    """FK(IK(x, alpha^e)) = x to 1e-9 over random reachable points, and alpha^e is recovered."""
    arm = Hoap3ArmGeometry(side, shoulder=(0.02, 0.1 if side == "left" else -0.1, 0.25))
    rng = np.random.default_rng(3)
    checked = 0
    while checked < 300:
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        if abs(direction[2]) > 0.99:  # vertically aligned with the shoulder: singular (3.10)
            continue
        x = arm.shoulder + rng.uniform(0.25 * REACH, 0.999 * REACH) * direction
        alpha = rng.uniform(-np.pi, np.pi)
        q = arm.inverse(x, alpha)
        np.testing.assert_allclose(arm.hand_position(q), x, atol=1e-9)
        assert abs(np.angle(np.exp(1j * (arm.elbow_angle(q) - alpha)))) < 1e-9
        assert -np.pi <= q[3] <= 0.0
        checked += 1


def test_geometric_ik_errors_and_posture_choice() -> None:
    arm = Hoap3ArmGeometry("left")
    with pytest.raises(InvalidInput, match="hand_position"):
        arm.inverse([REACH + 0.01, 0.0, 0.0], 0.0)
    with pytest.raises(InvalidInput, match="singular"):
        arm.inverse([0.0, 0.0, -0.2], 0.0)
    target = np.array([0.15, 0.05, -0.1])
    q = arm.posture_for(target)
    assert np.all(q >= arm.lower) and np.all(q <= arm.upper)
    np.testing.assert_allclose(arm.hand_position(q), target, atol=1e-9)
