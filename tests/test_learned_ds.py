"""A DS learned by GMM on [xi, xi., xi..], integrated step by step (thesis 5.4-5.5)."""

import numpy as np
import pytest

from studio.exceptions import InvalidInput
from studio.learn.dynamics import Context, ModulatedDS, integrate
from studio.learn.gmm import GMM
from studio.learn.gmr import gmr
from studio.learn.learned_ds import LearnedDS


@pytest.fixture(scope="module")
def learned() -> LearnedDS:
    """GMM trained on VITE demonstrations from random starts around (0.5, 0.5) to the origin (5.5)."""
    rng = np.random.default_rng(0)
    ds = ModulatedDS()
    rows = []
    for start in rng.uniform(0.3, 0.7, (8, 2)):
        trajectory = integrate(ds, ds.initial_state(start), Context(np.zeros(2)), 200)
        acceleration = np.diff(trajectory.velocity, axis=0) / ds.dt
        rows.append(np.column_stack([trajectory.position[:-1], trajectory.velocity[:-1], acceleration])[::3])
    gmm = GMM(n_components=6, n_init=1, time_column=None, random_state=0).fit(np.concatenate(rows))
    return LearnedDS(gmm)


def test_the_learned_ds_reaches_the_demonstrated_goal(learned: LearnedDS) -> None:
    for start in ([0.55, 0.45], [0.4, 0.6], [0.65, 0.65]):
        trajectory = integrate(learned, learned.initial_state(np.array(start)), Context(np.zeros(2)), 300)
        assert np.linalg.norm(trajectory.position[-1]) < 0.05
        assert np.linalg.norm(trajectory.position[0]) > 0.5


def test_acceleration_is_gmr_given_position_and_velocity(learned: LearnedDS) -> None:
    state = learned.initial_state(np.array([0.5, 0.4]), np.array([-0.3, -0.2]))
    expected = gmr(learned.gmm, np.array([[0.5, 0.4, -0.3, -0.2]]), [0, 1, 2, 3], [4, 5]).mean[0]
    np.testing.assert_allclose(learned.acceleration(state, Context(np.zeros(2))), expected)


def test_output_means_are_the_parameters(learned: LearnedDS) -> None:
    shifted = learned.with_output_means(learned.output_means + 0.5)
    state = learned.initial_state(np.array([0.5, 0.4]))
    delta = shifted.acceleration(state, Context(np.zeros(2))) - learned.acceleration(
        state, Context(np.zeros(2))
    )
    np.testing.assert_allclose(delta, [0.5, 0.5], atol=1e-9)  # d xi.. / d mu_k = h_k, sum_k h_k = 1
    np.testing.assert_allclose(learned.output_means + 0.5, shifted.output_means)
    assert not np.allclose(learned.gmm.means_, shifted.gmm.means_)  # the original is unchanged


def test_attraction_follows_a_moved_goal(learned: LearnedDS) -> None:
    follow = LearnedDS(learned.gmm, attract=20.0)
    goal = np.array([0.1, -0.1])
    trajectory = integrate(follow, follow.initial_state(np.array([0.5, 0.5])), Context(goal), 400)
    plain = integrate(learned, learned.initial_state(np.array([0.5, 0.5])), Context(goal), 400)
    assert np.linalg.norm(trajectory.position[-1] - goal) < np.linalg.norm(plain.position[-1] - goal)


def test_a_gmm_without_3d_columns_is_rejected() -> None:
    gmm = GMM.from_parameters([1.0], [[0.0, 0.0]], [np.eye(2)])
    with pytest.raises(InvalidInput, match="3 d columns"):
        LearnedDS(gmm)
