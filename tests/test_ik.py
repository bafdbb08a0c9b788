"""IK along trajectories: pseudo-inverse (3.30)-(3.32), gamma balance (3.33) and search (3.34)-(3.40),
constraint-based IK (3.47) and its PCA form (3.51)."""

import numpy as np
import pytest

from studio.exceptions import InvalidInput
from studio.learn.gamma import search_gamma
from studio.learn.ik import (
    constraint_ik,
    constraint_step,
    forward_many,
    gamma_rollout,
    latent_frame,
    pseudo_inverse_ik,
)
from studio.learn.kinematics import Hoap3ArmGeometry, PlanarChain
from studio.learn.latent import LatentSpace

T = 100


def _arm() -> Hoap3ArmGeometry:
    return Hoap3ArmGeometry("right", shoulder=(0.0, -0.1, 0.0))


def _demo_joints(arm: Hoap3ArmGeometry) -> np.ndarray:
    s = np.linspace(0.0, 1.0, T)
    s = 3 * s**2 - 2 * s**3
    a = np.array([1.2, -0.3, 0.2, -0.6])
    b = np.array([0.4, -0.6, -0.3, -1.2])
    return a + np.outer(s, b - a)


def _eye(d: int) -> np.ndarray:
    return np.broadcast_to(np.eye(d), (T, d, d)).copy()


def test_constraint_step_is_damped_least_squares() -> None:
    """W^theta = lambda I, W^x = I, no object term, c_1 = 0: theta. = J^T (J J^T + lambda I)^-1 c_2."""
    rng = np.random.default_rng(0)
    for lam in (1e-3, 0.05, 1.0):
        jac = rng.normal(size=(3, 4))
        c2 = rng.normal(size=3)
        step = constraint_step(jac, lam * np.eye(4), np.zeros(4), np.eye(3), c2)
        dls = jac.T @ np.linalg.solve(jac @ jac.T + lam * np.eye(3), c2)
        np.testing.assert_allclose(step, dls, atol=1e-9)
    # A singular Jacobian stays finite.
    assert np.all(
        np.isfinite(constraint_step(np.zeros((3, 4)), np.zeros((4, 4)), np.zeros(4), np.eye(3), c2))
    )


def test_constraint_ik_copies_joints_without_cartesian_weights() -> None:
    arm = _arm()
    joints = _demo_joints(arm)
    hand = forward_many(arm, joints)[0] + 0.05  # a conflicting hand path, weighted 0
    q = constraint_ik(arm, joints[0], joints, _eye(4), hand, np.zeros((T, 3, 3)))
    np.testing.assert_allclose(np.diff(q, axis=0), np.diff(joints, axis=0), atol=1e-9)


def test_constraint_ik_tracks_the_hand_without_joint_weight() -> None:
    arm = _arm()
    joints = _demo_joints(arm)
    hand = forward_many(arm, joints)[0]
    start = arm.posture_for(hand[0])  # a different posture (elbow angle) on the same hand point
    q = constraint_ik(arm, start, joints + 0.3, np.zeros((T, 4, 4)), hand, _eye(3))
    error = np.linalg.norm(forward_many(arm, q)[0] - hand, axis=1)
    assert error.max() < 1e-3
    assert np.all(q >= arm.lower) and np.all(q <= arm.upper)


def test_constraint_ik_follows_a_moving_object() -> None:
    """The object term asks J theta. = y.^d + o. (c_4 = c_3 + o., errata of 3.47)."""
    arm = _arm()
    joints = _demo_joints(arm)
    hand = forward_many(arm, joints)[0]
    o = np.array([0.2, -0.1, -0.1]) + np.outer(np.linspace(0, 1, T), [0.0, 0.02, 0.01])  # moving 2.2 cm
    y = hand - o[0]  # the demonstrated approach to the object, seen when it stood still
    q = constraint_ik(
        arm, joints[0], joints, 1e-6 * _eye(4), hand, np.zeros((T, 3, 3)),
        object_target=y[None], w_y=_eye(3)[None], object_path=o[None],
    )  # fmt: skip
    error = np.linalg.norm(forward_many(arm, q)[0] - (y + o), axis=1)
    assert error.max() < 1e-3


def test_pseudo_inverse_tracks_and_pulls_to_rest() -> None:
    arm = _arm()
    joints = _demo_joints(arm)
    hand = forward_many(arm, joints)[0]
    pulled = pseudo_inverse_ik(arm, joints[0], hand, null_gain=0.1)
    free = pseudo_inverse_ik(arm, joints[0], hand, null_gain=0.0)
    for q in (pulled, free):
        assert np.linalg.norm(forward_many(arm, q)[0] - hand, axis=1).max() < 1e-3
    span = arm.upper - arm.lower
    assert np.linalg.norm((pulled[-1] - arm.rest) / span) < np.linalg.norm((free[-1] - arm.rest) / span)


def test_gamma_rollout_balances_the_two_frames() -> None:
    arm = _arm()
    joints = _demo_joints(arm)
    hand = forward_many(arm, joints)[0] + [0.0, 0.0, 0.03]  # the hand path 3 cm above the demonstrated one
    start = arm.posture_for(hand[0])
    q = gamma_rollout(arm, start, hand, joints, np.array([0.0, 0.5, 1.0]))
    assert q.shape == (3, T, 4)
    np.testing.assert_allclose(q[0] - q[0, 0], joints - joints[0], atol=1e-12)  # gamma 0: joint velocities
    error = np.linalg.norm(forward_many(arm, q[2])[0] - hand, axis=1)
    assert error.max() < 2e-3  # gamma 1: the hand path
    np.testing.assert_allclose(gamma_rollout(arm, start, hand, joints, 0.5), q[1], atol=1e-12)
    unreachable = gamma_rollout(arm, start, hand + [0.3, 0.0, 0.0], joints, np.array([1.0]))
    assert np.all(unreachable >= arm.lower) and np.all(unreachable <= arm.upper)
    assert np.all(np.isfinite(unreachable))


def _two_basins(g: np.ndarray) -> np.ndarray:
    broad = 0.3 * np.exp(-(((g - 0.25) / 0.15) ** 2))
    narrow = 0.42 * np.exp(-(((g - 0.8) / 0.04) ** 2))
    return 0.6 - broad - narrow + 0.05 * g


@pytest.mark.parametrize("cost", [_two_basins, lambda g: (g - 0.3) ** 2 + 0.1])
def test_gamma_search_finds_the_global_minimum(cost) -> None:
    grid = np.linspace(0.0, 1.0, 200001)
    values = cost(grid)
    result = search_gamma(cost)
    assert abs(result.gamma - grid[values.argmin()]) < 2e-3
    assert result.cost - values.min() < 1e-5
    assert np.all(np.diff(result.explored_gamma) >= 0)
    assert result.explored_gamma[0] == pytest.approx(0.0) and result.explored_gamma[-1] == pytest.approx(1.0)
    assert result.explored_gamma.size < 200


def test_gamma_search_two_basins_finds_both_and_ends() -> None:
    result = search_gamma(_two_basins)
    assert result.zeros.size == 2
    np.testing.assert_allclose(np.sort(result.minima), [0.249, 0.8], atol=5e-3)
    monotone = search_gamma(lambda g: 1.0 - 0.5 * g)
    assert monotone.gamma == pytest.approx(1.0) and monotone.zeros.size == 0
    with pytest.raises(InvalidInput, match="non-finite"):
        search_gamma(lambda g: np.full_like(g, np.nan))


def test_latent_frame_with_full_basis_is_the_data_frame() -> None:
    rng = np.random.default_rng(1)
    a, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    m = rng.normal(size=(T, 3, 3))
    covariance = m @ np.swapaxes(m, 1, 2) + 0.1 * np.eye(3)
    z = rng.normal(size=(T, 3))
    target, weight = latent_frame(a, np.ones(3), z, covariance, reg=0.0)
    np.testing.assert_allclose(target, z @ a.T + 1.0)
    # Sigma_data = A Sigma_zeta A^T, so W_data = A W_zeta A^T = Sigma_data^-1.
    identity = np.broadcast_to(np.eye(3), (T, 3, 3))
    np.testing.assert_allclose(weight @ (a @ covariance @ a.T), identity, atol=1e-6)


def test_constraint_ik_in_a_pca_latent_space() -> None:
    """(3.51): joint velocities restricted to the demonstrations' principal joint directions."""
    chain = PlanarChain([0.3, 0.25, 0.2, 0.1], plane="xz")
    s = np.linspace(0.0, 1.0, T)
    direction = np.array([[1.0, -0.5, 0.3, 0.2], [0.0, 0.4, -0.2, 0.6]])  # a 2-D joint motion
    joints = 0.2 + np.column_stack([s, s**2]) @ direction
    space = LatentSpace(n_components=2).fit(joints)
    basis = space.components_  # (n, D)
    latent = space.project(joints)
    target, w_theta = latent_frame(basis, space.mean_, latent, _eye(2) * 1e-4)
    np.testing.assert_allclose(target, joints, atol=1e-9)
    hand = forward_many(chain, joints)[0]
    q = constraint_ik(chain, joints[0], target, w_theta, hand, 1e-3 * _eye(3), basis=basis)
    np.testing.assert_allclose(q, joints, atol=1e-6)
    moved = (q - joints[0]) @ (np.eye(4) - basis @ basis.T)
    np.testing.assert_allclose(moved, 0.0, atol=1e-9)  # never leaves the latent joint subspace
