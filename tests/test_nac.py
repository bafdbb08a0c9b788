"""eNAC (thesis 4.16-4.28) and Rprop (4.30-4.31)."""

from dataclasses import dataclass

import numpy as np
import pytest

from studio.exceptions import InvalidInput
from studio.learn.improve.base import Rollout
from studio.learn.improve.nac import angle, enac_gradient, enac_regression, reward_slope
from studio.learn.improve.policy import GMRPolicy
from studio.learn.improve.registry import run
from studio.learn.improve.rprop import Rprop


def _policy(rng: np.random.Generator, T: int = 40, K: int = 3, o: int = 2) -> GMRPolicy:
    weights = rng.uniform(0.1, 1.0, (T, K))
    h = weights / weights.sum(axis=1, keepdims=True)
    a = rng.normal(size=(T, o, o))
    covariance = 0.05 * np.eye(o) + 0.02 * a @ np.swapaxes(a, 1, 2)
    means = rng.normal(size=(K, o))
    return GMRPolicy(h @ means, h, means, covariance)


def test_enac_gradient_matches_the_analytic_natural_gradient_of_a_linear_gaussian_problem() -> None:
    rng = np.random.default_rng(0)
    policy = _policy(rng, T=10)
    T, K, o = policy.responsibilities.shape + (policy.means0.shape[1],)
    r = rng.normal(size=(T, o))  # return R = sum_t r_t . u_t, u_t ~ N(xi^m_t, S_t)
    theta = policy.means0.ravel()
    episodes = [policy.sample(theta, rng) for _ in range(20000)]
    psis = np.array([psi for _, psi in episodes])
    returns = np.array([float(np.sum(r * u)) for u, _ in episodes])
    w, v = enac_gradient(psis, returns)
    # Analytic: grad J = sum_t h_t (x) r_t, Fisher F = sum_t (h_t h_t^T) (x) S_t^-1, natural F^-1 grad.
    h, S_inv = policy.responsibilities, np.linalg.inv(policy.covariance)
    gradient = np.einsum("tk,to->ko", h, r).ravel()
    fisher = sum(np.kron(np.outer(h[t], h[t]), S_inv[t]) for t in range(T))
    natural = np.linalg.solve(fisher, gradient)
    assert np.linalg.norm(w - natural) / np.linalg.norm(natural) < 0.05
    assert v == pytest.approx(float(np.sum(r * policy.profile(theta))), abs=0.1 * np.abs(returns).std())


def test_score_function_is_h_times_inverse_covariance_times_noise() -> None:
    rng = np.random.default_rng(1)
    policy = _policy(rng, T=5, K=2, o=2)
    theta = policy.means0.ravel() + 0.3
    u, psi = policy.sample(theta, np.random.default_rng(5))
    noise = u - policy.profile(theta)
    expected = sum(
        np.outer(policy.responsibilities[t], np.linalg.solve(policy.covariance[t], noise[t]))
        for t in range(5)
    )
    np.testing.assert_allclose(psi, expected.ravel())
    np.testing.assert_allclose(policy.profile(policy.means0.ravel()), policy.profile0)


def test_an_rprop_step_never_exceeds_its_bound() -> None:
    rng = np.random.default_rng(2)
    delta_max = np.array([0.05, 0.2, 1.0])
    rprop = Rprop(3, delta0=0.5, delta_max=delta_max)
    for _ in range(500):
        gradient = rng.normal(size=3) * 10.0 ** rng.uniform(-3, 6)
        assert np.all(np.abs(rprop.step(gradient)) <= delta_max + 1e-15)


def test_rprop_grows_shrinks_and_skips_like_4_30_4_31() -> None:
    rprop = Rprop(2, delta0=0.1, delta_max=1.0)
    np.testing.assert_allclose(rprop.step(np.array([3.0, -1.0])), [0.1, -0.1])
    np.testing.assert_allclose(rprop.step(np.array([2.0, -5.0])), [0.12, -0.12])  # same sign: x 1.2
    np.testing.assert_allclose(rprop.step(np.array([-2.0, 0.0])), [0.0, 0.0])  # flip: no step; 0: no change
    np.testing.assert_allclose(rprop.delta, [0.06, 0.12])
    np.testing.assert_allclose(rprop.step(np.array([-2.0, 1.0])), [-0.06, 0.12])
    with pytest.raises(InvalidInput, match="eta"):
        Rprop(2, eta_plus=0.9)


def test_angle_and_reward_slope() -> None:
    assert angle(np.array([1.0, 0.0]), np.array([1.0, 1.0])) == pytest.approx(np.pi / 4)
    assert angle(np.zeros(2), np.ones(2)) == pytest.approx(np.pi)
    assert reward_slope(np.array([1.0, 3.0, 5.0])) == pytest.approx(2.0)


@dataclass
class Bowl:
    """reward = -|x - x*|^2 - 1 on [-2, 2]^P."""

    optimum: np.ndarray

    def initial_parameters(self) -> np.ndarray:
        return np.zeros_like(self.optimum)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return -2.0 * np.ones_like(self.optimum), 2.0 * np.ones_like(self.optimum)

    def rollout(self, params: np.ndarray, rng: np.random.Generator) -> Rollout:
        del rng
        return Rollout(-1.0 - float(np.sum((params - self.optimum) ** 2)), False, params[None, :].copy())


@pytest.mark.parametrize("update", ["rprop", "gradient"])
def test_nac_climbs_a_bowl_in_parameter_space(update: str) -> None:
    problem = Bowl(np.array([1.0, -0.5, 0.5]))
    result = run("nac", problem, 1500, seed=4, update=update, max_episodes=8, learning_rate=0.2)
    assert result.best_reward > -1.05
    assert any(t.exploratory for t in result.history)


def test_nac_stops_on_reward_slope_convergence() -> None:
    problem = Bowl(np.array([1.0, -0.5, 0.5]))
    result = run("nac", problem, 5000, seed=4, max_episodes=8, convergence_window=10, slope_tolerance=1e-3)
    assert result.reason == "converged"
    assert len(result.history) < 5000


def test_nac_same_seed_same_history() -> None:
    problem = Bowl(np.array([1.0, -0.5, 0.5]))
    a = run("nac", problem, 300, seed=9, max_episodes=8)
    b = run("nac", problem, 300, seed=9, max_episodes=8)
    assert [t.reward for t in a.history] == [t.reward for t in b.history]
    c = run("nac", problem, 300, seed=10, max_episodes=8)
    assert [t.reward for t in a.history] != [t.reward for t in c.history]


def test_nac_bad_settings_are_rejected() -> None:
    problem = Bowl(np.zeros(2))
    with pytest.raises(InvalidInput, match="update"):
        run("nac", problem, 10, seed=0, update="adam")
    with pytest.raises(InvalidInput, match="explore"):
        run("nac", problem, 10, seed=0, exploration="action")
    with pytest.raises(InvalidInput, match="forgetting"):
        run("nac", problem, 10, seed=0, forgetting=2.0)


def test_forgetting_keeps_part_of_the_statistics() -> None:
    problem = Bowl(np.array([1.0, -0.5, 0.5]))
    result = run("nac", problem, 400, seed=4, max_episodes=8, forgetting=0.5, stop_on_success=False)
    evaluations = [t for t in result.history if not t.exploratory]
    assert len(evaluations) == 1 + (400 - 1) // 9  # an update and its evaluation every 8 episodes
    assert result.best_reward > evaluations[0].reward + 0.5


def test_explore_batch_equals_explore_one_by_one() -> None:
    from studio.learn.improve.policy import toy_reaching_problem

    problem = toy_reaching_problem(n_components=3)
    theta = problem.initial_parameters()
    batch = problem.explore_batch(theta, 4, np.random.default_rng(5))
    rng = np.random.default_rng(5)
    for rollout, psi in batch:
        single, single_psi = problem.explore(theta, rng)
        assert rollout.reward == pytest.approx(single.reward, abs=1e-9)
        np.testing.assert_allclose(psi, single_psi)


def test_one_regression_per_component_equals_separate_regressions() -> None:
    from studio.learn.improve.nac import _regression

    rng = np.random.default_rng(0)
    psis, rewards = rng.normal(size=(40, 6)), rng.normal(size=40)
    phi = np.column_stack([psis, np.ones(40)])
    w = _regression(phi.T @ phi, phi.T @ rewards, 1e-8, blocks=3)
    for k in range(3):
        alone, _ = enac_gradient(psis[:, 2 * k : 2 * k + 2], rewards)
        np.testing.assert_allclose(w[2 * k : 2 * k + 2], alone, atol=1e-9)
    np.testing.assert_allclose(
        _regression(phi.T @ phi, phi.T @ rewards, 1e-8, 1), enac_gradient(psis, rewards)[0]
    )
    a, b = phi.T @ phi, phi.T @ rewards
    blocks = [np.append(i, 6) for i in np.split(np.arange(6), 3)]
    one_by_one = [enac_regression(a[np.ix_(c, c)], b[c], 1e-8)[0] for c in blocks]
    assert np.array_equal(w, np.concatenate(one_by_one))  # the stacked solve, bit for bit


def test_per_component_updates_after_fewer_episodes() -> None:
    problem = Bowl(np.array([1.0, -0.5, 0.5, 0.2]))
    whole = run("nac", problem, 40, seed=1, max_episodes=100, window=1, angle_tolerance=180.0)
    split = run(
        "nac", problem, 40, seed=1, max_episodes=100, window=1, angle_tolerance=180.0, per_component=2
    )
    first = [t.index for t in whole.history if not t.exploratory][1]
    first_split = [t.index for t in split.history if not t.exploratory][1]
    assert first == 1 + 5 + 1 and first_split == 1 + 3 + 1  # P + 1 = 5 episodes, P / K + 1 = 3 (+ one check)
    with pytest.raises(InvalidInput, match="per_component"):
        run("nac", problem, 10, seed=0, per_component=3)


def test_action_exploration_of_4_12_needs_more_trials_than_taguchi_over_10_starts() -> None:
    """The thesis's ordering of chapter 4 (fig. 4.23, final fitness 142 vs 14): on the toy stand-in of the
    box task (modulated DS, GMR profile, reward 4.14-4.15, an obstacle on the way), eNAC exploring with the
    noisy profile of (4.12) needs more trials to R_t than Taguchi, on average over 10 starts."""
    from studio.learn.improve.policy import toy_reaching_problem

    budget, nac, taguchi = 300, [], []
    for i in range(10):
        problem = toy_reaching_problem(start=(0.0, -0.04 + 0.008 * i), n_components=3)
        a = run(
            "nac", problem, budget, seed=i, stop="threshold", threshold=-10.0, exploration="action", batch=5
        )
        b = run("taguchi", problem, budget, seed=i, stop="threshold", threshold=-10.0)
        nac.append(a.trials_to_threshold or budget)
        taguchi.append(b.trials_to_threshold or budget)
    assert np.mean(nac) > np.mean(taguchi)
    assert sum(t < budget for t in taguchi) >= 5  # Taguchi reaches R_t from most starts within the budget


class _OneByOne:
    """The toy problem seen through explore only: eNAC rolls its episodes one at a time."""

    def __init__(self, inner) -> None:
        self.inner = inner

    def initial_parameters(self) -> np.ndarray:
        return self.inner.initial_parameters()

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.inner.bounds()

    def rollout(self, params, rng):
        return self.inner.rollout(params, rng)

    def explore(self, params, rng):
        return self.inner.explore(params, rng)


@pytest.mark.parametrize("ahead", [1, 3, 8])
def test_episodes_rolled_ahead_equal_episodes_rolled_one_by_one(ahead: int) -> None:
    from studio.learn.improve.policy import toy_reaching_problem

    problem = toy_reaching_problem(n_components=2)
    settings = dict(stop="convergence", exploration="action", window=2, max_episodes=12)
    ahead_run = run("nac", problem, 160, seed=3, ahead=ahead, **settings)
    single_run = run("nac", _OneByOne(problem), 160, seed=3, **settings)
    assert len(ahead_run.history) == len(single_run.history)
    assert sum(not t.exploratory for t in ahead_run.history) > 3  # several updates, so rewinds happened
    for rolled, single in zip(ahead_run.history, single_run.history, strict=True):
        assert rolled.exploratory == single.exploratory
        np.testing.assert_array_equal(rolled.params, single.params)  # the same draws and updates, bit for bit
        assert rolled.reward == pytest.approx(single.reward, abs=1e-9)  # reward_batch sums in another order


def test_sample_batch_equals_samples_one_by_one_bit_for_bit() -> None:
    from studio.learn.improve.policy import toy_reaching_problem

    policy = toy_reaching_problem(n_components=3).policy
    theta = policy.means0.ravel() + 0.1
    rng = np.random.default_rng(9)
    noisy, psis, states = policy.sample_batch(theta, 5, rng)
    single = np.random.default_rng(9)
    for k in range(5):
        profile, psi = policy.sample(theta, single)
        np.testing.assert_array_equal(noisy[:, k], profile)
        np.testing.assert_array_equal(psis[k], psi)
        assert states[k] == single.bit_generator.state
    assert rng.standard_normal() == single.standard_normal()


def test_ahead_must_be_positive() -> None:
    from studio.learn.improve.policy import toy_reaching_problem

    with pytest.raises(InvalidInput, match="ahead"):
        run("nac", toy_reaching_problem(n_components=2), 10, seed=0, ahead=0)
